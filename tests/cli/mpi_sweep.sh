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
# stdout names the folder it wrote into, the one difference.
cmp <(sed "s|$out/serial|DIR|g" "$out/serial.stdout") <(sed "s|$out/mpi|DIR|g" "$out/mpi.stdout")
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
# Bad input: said once (by rank 0), not once per rank.
if "${mpi[@]}" "$ccfm" sweep --vary kapa=1,2 -q > "$out/bad.log" 2>&1; then echo "a bad key did not fail the run"; exit 1; fi
[ "$(grep -c '^ccfm: error:' "$out/bad.log")" = 1 ] || { echo "the error was not said once:"; cat "$out/bad.log"; exit 1; }
# A stopped rank is named and the job ends (rank 0 waited for it forever), nothing written.
long=(sweep --vary kappa=0.5:0.9:10 --simulate --set simulation.duration=20000 --threads 1 -q)
CCFM_MPI_TIMEOUT=2 timeout 300 "${mpi[@]}" "$ccfm" "${long[@]}" --out "$out/stopped" > "$out/stopped.log" 2>&1 &
job=$!
rank1=""
for _ in $(seq 100); do
  for p in $(pgrep -f "kappa=0.5:0.9:10 " || true); do
    if tr '\0' '\n' < "/proc/$p/environ" 2>/dev/null | grep -qx OMPI_COMM_WORLD_RANK=1; then rank1=$p; fi
  done
  [ -n "$rank1" ] && break
  sleep 0.1
done
[ -n "$rank1" ] || { echo "rank 1 not found"; kill "$job"; exit 1; }
sleep 0.5; kill -STOP "$rank1"
set +e; wait "$job"; rc=$?; set -e
kill -CONT "$rank1" 2>/dev/null || true
[ "$rc" != 0 ] && [ "$rc" != 124 ] || { echo "a stopped rank: exit $rc"; cat "$out/stopped.log"; exit 1; }
grep -q "MPI rank 1 of 2 has not reported for" "$out/stopped.log" || { cat "$out/stopped.log"; exit 1; }
[ ! -e "$out/stopped/sweep.csv" ]
# SIGINT to mpirun: the ranks end at once and say so; nothing is written.
"${mpi[@]}" "$ccfm" sweep --vary kappa=0.5:0.9:60 --simulate --set simulation.duration=20000 --threads 1 -q \
  --out "$out/int" > "$out/int.log" 2>&1 & job=$!
sleep 2; kill -INT "$job"
set +e; wait "$job"; rc=$?; set -e
[ "$rc" != 0 ] || { echo "an interrupted job exited 0"; exit 1; }
grep -q "ccfm: interrupted (under mpirun); nothing written" "$out/int.log" || { cat "$out/int.log"; exit 1; }
[ ! -e "$out/int/sweep.csv" ]
echo "mpi sweep: byte-identical to serial; failure handled"
