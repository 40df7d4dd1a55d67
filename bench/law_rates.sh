#!/usr/bin/env bash
# Each law's vehicle-step rate as a fraction of GHR's (ccfm_microbench's
# BM_LawSimulate: 10^4 followers, tau = 0.3 s, 1000 steps of 0.01 s, one
# thread). The VM's speed drifts within minutes, so the whole set is run
# REPEATS times in turn and each benchmark's best rate is kept.
# Usage: bash bench/law_rates.sh [BUILD_DIR] [REPEATS]
set -euo pipefail
build=${1:-build} repeats=${2:-5}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for r in $(seq "$repeats"); do
  "$build/ccfm_microbench" --benchmark_filter=BM_LawSimulate --benchmark_format=json >"$out/$r.json" 2>/dev/null
done
/usr/bin/python3 - "$out" <<'PY'
import glob, json, sys
best = {}
for f in glob.glob(sys.argv[1] + "/*.json"):
    for b in json.load(open(f))["benchmarks"]:
        name = b["name"].split("/")[1]
        best[name] = max(best.get(name, 0.0), b["vehicle_steps_per_s"])
print(f"{'law':8} {'method':6} {'vehicle-steps/s':>16} {'/ GHR':>7}")
for name in sorted(best, key=lambda n: (n.rsplit('_', 1)[1], n != "ghr_" + n.rsplit('_', 1)[1], n)):
    law, method = name.rsplit("_", 1)
    print(f"{law:8} {method:6} {best[name]:16.3e} {best[name] / best['ghr_' + method]:7.2f}")
PY
