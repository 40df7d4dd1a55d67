#!/usr/bin/env bash
# The bare stepper (ccfm_bench, one thread) with the machine's other core idle,
# busy with a loop whose data stays in its own core's caches (alu), or busy
# streaming stores through the shared cache and memory (stream). `ccfm
# simulate` writes its trajectory on a second thread while the first steps; if
# the stepping slows under `alu` too, what slows it is the processor sharing
# its power or core between the two (boost clocks, or a host's hyperthreads
# under a VM), not the writer's cache traffic. Interleaved rounds (a shared
# machine's speed drifts), the best and the median of each.
# Usage: bench/second_core.sh CCFM_BENCH N T METHOD [ROUNDS]
set -euo pipefail
bench=$1; n=$2; T=$3; method=$4; rounds=${5:-10}
wall() { "$bench" "$n" "$T" 0.01 "$method" 0 1 | sed 's/.*wall=\([0-9.]*\).*/\1/'; }
with() {  # run the stepper while "$@" keeps the other core busy
  "$@" & local p=$!
  sleep 0.1
  wall
  kill "$p"; wait "$p" 2> /dev/null || true
}
for _ in $(seq "$rounds"); do
  echo "idle $(wall)"
  echo "alu $(with sh -c 'while :; do :; done')"
  echo "stream $(with dd if=/dev/zero of=/dev/null bs=16M status=none)"
done | sort -k1,1 -k2,2g | awk '{ v[$1, ++n[$1]] = $2 }
  function median(k) { return n[k] % 2 ? v[k, (n[k] + 1) / 2] : (v[k, n[k] / 2] + v[k, n[k] / 2 + 1]) / 2 }
  END { for (k in n) if (k != "idle")
          printf "%s: best %.4f s (%.2fx idle), median %.4f s (%.2fx)\n", k, v[k, 1], v[k, 1] / v["idle", 1], median(k), median(k) / median("idle")
        printf "idle: best %.4f s, median %.4f s (best and median of %d rounds)\n", v["idle", 1], median("idle"), n["idle"] }'
