#!/usr/bin/env bash
# ccfm_bench of two builds side by side: each configuration run alternately
# (old, new) REPEATS times, the best wall time of each kept, their ratio
# printed with both checksums (identical when the numbers are bit for bit).
# Usage: bash bench/compare_builds.sh OLD_BUILD_DIR NEW_BUILD_DIR [REPEATS]
# (an old build: git worktree add /tmp/old REV && cmake -S /tmp/old -B /tmp/old/build
#  -DCMAKE_BUILD_TYPE=Release -DCCFM_BUILD_TESTS=OFF -DCCFM_BUILD_PYTHON=OFF
#  -DCCFM_BUILD_EXPLORER=OFF && cmake --build /tmp/old/build --target ccfm_bench)
set -euo pipefail
old=$1/ccfm_bench new=$2/ccfm_bench repeats=${3:-5}
configs=("1000 100 0.01 euler" "1000 100 0.01 rk4" "10000 20 0.01 euler" "10000 20 0.01 rk4"
         "100000 2 0.01 euler" "100000 2 0.01 rk4" "1000 20 0.01 euler 1e-8 1 0 rows"
         "1000 20 0.01 rk4 1e-8 1 0 rows" "1000 20 0.01 adaptive 1e-8 1 0 rows")
field() { grep -o "$1=[0-9.e+-]*" | cut -d= -f2; }
for cfg in "${configs[@]}"; do
  best_old="" best_new=""
  for _ in $(seq "$repeats"); do
    # shellcheck disable=SC2086
    o=$("$old" $cfg 2>&1); n=$("$new" $cfg 2>&1)
    wo=$(field wall <<<"$o"); wn=$(field wall <<<"$n")
    best_old=$(printf '%s\n%s\n' "$wo" "$best_old" | grep . | sort -g | head -1)
    best_new=$(printf '%s\n%s\n' "$wn" "$best_new" | grep . | sort -g | head -1)
    co=$(field checksum <<<"$o"); cn=$(field checksum <<<"$n")
  done
  printf '%-36s old %8s s  new %8s s  new/old %.3f  checksum %s %s\n' "$cfg" "$best_old" "$best_new" \
    "$(echo "$best_new / $best_old" | bc -l)" "$co" "$([ "$co" = "$cn" ] && echo same || echo "DIFFERS: $cn")"
done
