#!/usr/bin/env bash
# Starts two simulate runs into one directory at once: exactly one may write,
# the other must be refused with exit 2 and a message, and the files left are
# one run's, whole (the CSV's last time equals the summary's final time).
set -u
ccfm=$1; scenario=$2; dir=$3
rm -rf "$dir"; mkdir -p "$dir"
for trial in 1 2 3 4 5; do
  "$ccfm" simulate "$scenario" --out "$dir" -q --set simulation.duration=40 >"$dir.1.log" 2>&1 & p1=$!
  "$ccfm" simulate "$scenario" --out "$dir" -q --set simulation.duration=30 >"$dir.2.log" 2>&1 & p2=$!
  wait $p1; r1=$?; wait $p2; r2=$?
  if [ "$r1" != 0 ] && [ "$r2" != 0 ]; then echo "both runs failed ($r1, $r2)"; cat "$dir".*.log; exit 1; fi
  for r in $r1 $r2; do
    if [ "$r" != 0 ] && [ "$r" != 2 ]; then echo "unexpected exit $r"; cat "$dir".*.log; exit 1; fi
  done
  if [ "$r1" = 2 ] || [ "$r2" = 2 ]; then
    grep -q "another ccfm run is writing" "$dir".*.log || { echo "refusal without the message"; cat "$dir".*.log; exit 1; }
  fi
  final=$(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['final_time'])" "$dir/summary.json")
  last=$(tail -1 "$dir/trajectory.csv" | cut -d, -f1)
  /usr/bin/python3 -c "import sys; sys.exit(abs(float(sys.argv[1]) - float(sys.argv[2])) > 1e-9)" "$final" "$last" \
    || { echo "trial $trial: trajectory.csv (t = $last) and summary.json (t = $final) come from different runs"; exit 1; }
  test "$(ls -A "$dir" | wc -l)" -eq 2 || { echo "stray files:"; ls -A "$dir"; exit 1; }
done
echo "ok"
