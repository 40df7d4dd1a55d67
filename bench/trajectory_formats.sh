#!/usr/bin/env bash
# trajectory.csv against trajectory.nc on one large run: file size, the time
# writing adds to the run (against --no-trajectory, best of REPEATS), and the
# time to read one vehicle's series back (pandas on the CSV, xarray on the .nc).
# Usage: bench/trajectory_formats.sh [CCFM_BINARY] [FOLLOWERS] [DURATION_S] [SAMPLE_EVERY_S] [REPEATS]
set -euo pipefail
ccfm=${1:-build/ccfm}; n=${2:-2000}; T=${3:-1500}; every=${4:-0.1}; repeats=${5:-3}
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
cat > "$work/s.toml" <<TOML
m = 2.0
l = 1.0
[leader]
speed = 10.0
profile = "dip"
depth = 2.0
time = 5.0
duration = 5.0
[[vehicle]]
count = $n
alpha = 0.3
tau = 0.5
headway = 20.0
[simulation]
duration = $T
sample_every = $every
start = "cruise"
TOML
best() {  # best wall time of REPEATS runs of "$@"
  local b=1e9
  for _ in $(seq "$repeats"); do
    local s e; s=$(date +%s.%N); "$@" >/dev/null; e=$(date +%s.%N)
    b=$(/usr/bin/python3 -c "print(min($b, $e - $s))")
  done
  echo "$b"
}
base=$(best "$ccfm" simulate "$work/s.toml" --out "$work/none" --no-trajectory -q --force)
csv=$(best "$ccfm" simulate "$work/s.toml" --out "$work/csv" -q --force)
nc=$(best "$ccfm" simulate "$work/s.toml" --out "$work/nc" --format netcdf -q --force)
csv_bytes=$(stat -c %s "$work/csv/trajectory.csv"); nc_bytes=$(stat -c %s "$work/nc/trajectory.nc")
read_times=$(/usr/bin/python3 - "$work" "$n" <<'PY'
import sys, time
import pandas as pd, xarray as xr
work, n = sys.argv[1], int(sys.argv[2])
k = n // 2
t0 = time.perf_counter()
with xr.open_dataset(f"{work}/nc/trajectory.nc") as d:
    nc = d.speed.sel(vehicle=k).values
t1 = time.perf_counter()
c = pd.read_csv(f"{work}/csv/trajectory.csv", usecols=["vehicle", "speed_mps"])
csv = c.speed_mps.values[c.vehicle.values == k]
t2 = time.perf_counter()
assert len(nc) == len(csv) and abs(nc - csv).max() < 1e-9
print(f"{t2 - t1:.3f} {t1 - t0:.3f}")
PY
)
read -r read_csv read_nc <<<"$read_times"
/usr/bin/python3 - <<PY
base, csv, nc = $base, $csv, $nc
cb, nb = $csv_bytes, $nc_bytes
print(f"run: $n followers, $T s, sampled every $every s (best of $repeats; the run alone {base:.2f} s)")
print(f"trajectory.csv: {cb / 1e6:8.1f} MB, writing adds {csv - base:6.2f} s; one vehicle read back (pandas) in $read_csv s")
print(f"trajectory.nc:  {nb / 1e6:8.1f} MB, writing adds {nc - base:6.2f} s; one vehicle read back (xarray) in $read_nc s")
print(f"netcdf/csv: size {nb / cb:.3f}, write time {(nc - base) / max(csv - base, 1e-9):.3f}")
PY
