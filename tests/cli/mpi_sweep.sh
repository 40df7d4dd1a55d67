#!/usr/bin/env bash
# mpirun -n 2 ccfm sweep writes files byte-identical to a single process's, and
# a failing rank ends the run with rank 0's error and no files.
# Usage: mpi_sweep.sh CCFM OUT_DIR
set -euo pipefail
ccfm=$1; out=$2
# Under the sanitizer build, leak checking is off for these runs only: Open MPI
# keeps allocations to the end, in components it dlopens and unloads at
# MPI_Finalize (so they cannot be suppressed by library name). Every other
# check (overflows, use after free, UB) stays on, and every other test checks leaks.
export ASAN_OPTIONS="${ASAN_OPTIONS:-}${ASAN_OPTIONS:+:}detect_leaks=0"
rm -rf "$out"; mkdir -p "$out"
command -v mpirun >/dev/null || { echo "mpirun not found (scripts/setup.sh installs openmpi-bin)"; exit 1; }
mpi=(mpirun --oversubscribe -n 2)
[ "$(id -u)" = 0 ] && mpi=(mpirun --allow-run-as-root --oversubscribe -n 2)
args=(sweep --vary 'vehicle.*.alpha=0.2:0.8:7' --vary vehicle.2.tau=0.2:0.6:5 --vary l=0.9,1,bad --simulate
      --set simulation.duration=30 -q --threads 1)
"$ccfm" "${args[@]}" --out "$out/serial" > "$out/serial.stdout"
"${mpi[@]}" "$ccfm" "${args[@]}" --out "$out/mpi" > "$out/mpi.stdout"
cmp "$out/serial/sweep.csv" "$out/mpi/sweep.csv"
cmp "$out/serial/sweep.json" "$out/mpi/sweep.json"
cmp "$out/serial.stdout" "$out/mpi.stdout"
grep -q ',invalid,' "$out/mpi/sweep.csv"
# bifurcation is such a study too.
"$ccfm" bifurcation --kappa 0.99:1.02:6 --threads 1 -q --out "$out/bif1" > /dev/null 2>&1
"${mpi[@]}" "$ccfm" bifurcation --kappa 0.99:1.02:6 --threads 1 -q --out "$out/bif2" > /dev/null 2>&1
cmp "$out/bif1/bifurcation.csv" "$out/bif2/bifurcation.csv"
cmp "$out/bif1/bifurcation.json" "$out/bif2/bifurcation.json"
# robust --simulate shares its samples the same way.
rob=(robust "$(dirname "$0")/../../examples/uncertain_platoon.toml" --samples 40 --simulate --set simulation.duration=20
     --threads 1 -q)
"$ccfm" "${rob[@]}" --out "$out/rob1" > /dev/null
"${mpi[@]}" "$ccfm" "${rob[@]}" --out "$out/rob2" > /dev/null
cmp "$out/rob1/samples.csv" "$out/rob2/samples.csv"
cmp "$out/rob1/robust.json" "$out/rob2/robust.json"
# A rank that fails: a clear error from rank 0, nonzero exit, no files.
if CCFM_SWEEP_FAIL_RANK=1 "${mpi[@]}" "$ccfm" "${args[@]}" --out "$out/failed" > "$out/failed.log" 2>&1; then
  echo "a failed rank did not fail the run"; exit 1
fi
grep -q "MPI rank 1 of 2 failed" "$out/failed.log"
[ ! -e "$out/failed/sweep.csv" ] && [ ! -e "$out/failed/sweep.json" ]
echo "mpi sweep: byte-identical to serial; failure handled"
