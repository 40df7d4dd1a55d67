#!/usr/bin/env bash
# The whole `ccfm simulate` process (start, parse, metrics, trajectory.csv every
# 1 s, summary.json) against the bare stepper and the stepper with its metrics
# (ccfm_bench) on the same platoon: the numpy baseline's, written out as
# [[vehicle]] tables. Interleaved rounds, the best and the median of each (a
# shared machine's speed drifts: compare only what ran in the same rounds);
# OTHER_CCFM (say, an earlier build) is timed in the same rounds.
# Usage: bench/whole_process.sh CCFM CCFM_BENCH N T METHOD [ROUNDS] [OTHER_CCFM]
set -euo pipefail
ccfm=$1; bench=$2; n=$3; T=$4; method=$5; rounds=${6:-5}; other=${7:-}
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
/usr/bin/python3 - "$n" "$T" "$method" "$work/p.toml" <<'PY'
import sys
n, T, method, path = int(sys.argv[1]), float(sys.argv[2]), sys.argv[3], sys.argv[4]
s = ['m = 2.0\nl = 1.0\n[leader]\nspeed = 10.0\nprofile = "sine"\namplitude = 0.5\nperiod = 31.41592653589793\n']
for k in range(n):  # bench/baseline_platoon.hpp's platoon
    s.append(f"[[vehicle]]\nalpha = {0.15 + 0.05 * (k % 4) / 3!r}\ntau = {0.3 + 0.2 * (k % 3) / 2!r}\nheadway = 20.0\n")
s.append(f'[simulation]\nduration = {T!r}\nstep = 0.01\nmethod = "{method}"\nstart = "cruise"\nsample_every = 1.0\n')
open(path, "w").write("".join(s))
PY
seconds() { local s; s=$(date +%s%N); "$@" > /dev/null 2>&1; echo $(( $(date +%s%N) - s )) | awk '{ print $1 / 1e9 }'; }
wall() { "$@" | sed 's/.*wall=\([0-9.]*\).*/\1/'; }
for r in $(seq "$rounds"); do
  echo "whole $(seconds "$ccfm" simulate -q --out "$work/a" "$work/p.toml")"
  [ -n "$other" ] && echo "other $(seconds "$other" simulate -q --out "$work/b" "$work/p.toml")"
  echo "bare $(wall "$bench" "$n" "$T" 0.01 "$method" 0 1)"
  echo "metrics $(wall "$bench" "$n" "$T" 0.01 "$method" 0 1 0 metrics)"
done | sort -k1,1 -k2,2g | awk '{ v[$1, ++n[$1]] = $2 }
  function best(k) { return v[k, 1] }
  function median(k) { return n[k] % 2 ? v[k, (n[k] + 1) / 2] : (v[k, n[k] / 2] + v[k, n[k] / 2 + 1]) / 2 }
  function show(name, k) { printf "%s %.4f s (%.2fx bare), median %.4f s (%.2fx)", name, best(k), best(k) / best("bare"), median(k), median(k) / median("bare") }
  END { printf "best of %d / median: bare %.4f / %.4f s, with metrics %.4f / %.4f s\n", n["bare"], best("bare"), median("bare"), best("metrics"), median("metrics")
        show("whole process", "whole"); printf "\n"
        if ("other" in n) { show("other", "other"); printf "\n" } }'
