#!/usr/bin/env bash
# 2 MPI ranks against 1 on a 200-point --simulate sweep (200 s, rk4, step 0.01
# each), one thread per rank, best of REPEATS; the files must be identical.
# Reported raw, and net of mpirun's own start-up (a one-point sweep's time
# with the same rank count), which a cluster job pays once.
# Usage: bash bench/sweep_mpi.sh build/ccfm [REPEATS]
set -euo pipefail
ccfm=$1; repeats=${2:-3}
mpi=(mpirun --oversubscribe)
[ "$(id -u)" = 0 ] && mpi=(mpirun --allow-run-as-root --oversubscribe)
out=$(mktemp -d); trap 'rm -rf "$out"' EXIT
args=(sweep --vary 'vehicle.*.alpha=0.1:0.6:20' --vary 'vehicle.*.tau=0.1:0.4:10' --simulate
      --set simulation.duration=200 --threads 1 -q)
best() {  # best wall time of $repeats runs of "$@", in seconds
  local b=1e9 t
  for _ in $(seq "$repeats"); do
    t=$( { /usr/bin/time -f %e "$@" > /dev/null; } 2>&1 | tail -1)
    b=$(awk -v a="$b" -v c="$t" 'BEGIN { print (c < a) ? c : a }')
  done
  echo "$b"
}
t1=$(best "${mpi[@]}" -n 1 "$ccfm" "${args[@]}" --out "$out/r1")
t2=$(best "${mpi[@]}" -n 2 "$ccfm" "${args[@]}" --out "$out/r2")
s1=$(best "${mpi[@]}" -n 1 "$ccfm" sweep --vary kappa=1 -q)
s2=$(best "${mpi[@]}" -n 2 "$ccfm" sweep --vary kappa=1 -q)
cmp "$out/r1/sweep.csv" "$out/r2/sweep.csv"
awk -v a="$t1" -v b="$t2" -v c="$s1" -v d="$s2" 'BEGIN {
  printf "1 rank %.2f s, 2 ranks %.2f s: %.2fx raw (files identical)\n", a, b, a / b
  printf "mpirun start-up %.2f s / %.2f s; net of it %.2f s, %.2f s: %.2fx\n", c, d, a - c, b - d, (a - c) / (b - d) }'
