#!/usr/bin/env bash
# ccfm simulate --threads 2 (the platoon's halves in a pipeline) writes the same
# trajectory.csv and summary.json as one thread, byte for byte but the wall time,
# for a run that completes and one that collides; a bad --threads is refused.
# Usage: simulate_threads.sh CCFM OUT_DIR
set -euo pipefail
ccfm=$1; out=$2
rm -rf "$out"; mkdir -p "$out"
py=/usr/bin/python3
# 600 followers (halves of 300 and 301), three delays, a dip; 30 s at 0.01 s: several blocks.
"$py" - "$out/p.toml" <<'PY'
import sys
s = 'm = 2.0\nl = 1.0\n[leader]\nspeed = 10\nprofile = "dip"\ndepth = 2\ntime = 2\nduration = 4\n'
for k in range(600):
    s += '[[vehicle]]\nalpha = %g\ntau = %g\nheadway = 20\n' % (0.15 + 0.05 * (k % 3), (0.3, 0.4, 0.45)[k % 3])
s += '[simulation]\nduration = 30\nstep = 0.01\nsample_every = 0.25\n'
open(sys.argv[1], 'w').write(s)
PY
strip() { grep -v '"wall_time_s"' "$1"; }
for method in rk4 euler; do
  for th in 1 2; do
    "$ccfm" simulate "$out/p.toml" --set simulation.method=$method --threads $th -q --out "$out/$method$th" > /dev/null
  done
  cmp "$out/${method}1/trajectory.csv" "$out/${method}2/trajectory.csv"
  diff <(strip "$out/${method}1/summary.json") <(strip "$out/${method}2/summary.json")
done
# A collision in the rear half at t = 11.9 s (the third pipeline block): the same stop, exit code and files.
for th in 1 2; do
  rc=0
  "$ccfm" simulate "$out/p.toml" --set vehicle.451.alpha=2.0 --set simulation.duration=60 --set "simulation.perturbation={vehicle=451,speed=-0.5}" --threads $th -q \
    --out "$out/c$th" > /dev/null 2> "$out/c$th.err" || rc=$?
  [ "$rc" = 3 ] || { echo "collision run exited $rc"; cat "$out/c$th.err"; exit 1; }
done
cmp "$out/c1/trajectory.csv" "$out/c2/trajectory.csv"
diff <(strip "$out/c1/summary.json") <(strip "$out/c2/summary.json")
if "$ccfm" simulate "$out/p.toml" --threads 3 -q --out "$out/bad" 2> "$out/bad.err"; then
  echo "--threads 3 was accepted"; exit 1
fi
grep -q -- "--threads" "$out/bad.err"
echo "simulate --threads 2: the same files as one thread"
