#!/usr/bin/env bash
# SIGINT to a long `ccfm calibrate` (a single pair's fit, about 10 s): exit 130
# within about a second, nothing written (it once ran to the end, silent).
set -u
ccfm=$1; base=$2
rm -rf "$base"; mkdir -p "$base"
awk 'BEGIN { print "time_s,leader_position_m,leader_speed_mps,follower_position_m,follower_speed_mps";
             x = 30; for (k = 0; k < 20000; k++) { t = k / 10; v = 15 + 2 * sin(2 * 3.14159265 * t / 20);
             printf "%.1f,%.4f,%.4f,%.4f,%.4f\n", t, x, v, x - 30 - 0.5 * sin(t / 7), v - 0.07 * cos(t / 7); x += v / 10 } }' \
  > "$base/long.csv"
"$ccfm" calibrate "$base/long.csv" --threads 1 -q --out "$base/out" > /dev/null 2> "$base/err" & pid=$!
sleep 2
start=$(date +%s.%N); kill -INT "$pid"; wait "$pid"; rc=$?; end=$(date +%s.%N)
[ "$rc" = 130 ] || { echo "exit $rc, expected 130"; cat "$base/err"; exit 1; }
awk -v a="$start" -v b="$end" 'BEGIN { exit !(b - a < 2.0) }' || { echo "took $(awk -v a="$start" -v b="$end" 'BEGIN{print b-a}') s to stop"; exit 1; }
grep -q "interrupted; nothing written" "$base/err" || { cat "$base/err"; exit 1; }
[ -z "$(ls -A "$base/out" 2>/dev/null)" ] || { echo "left:"; ls -A "$base/out"; exit 1; }
echo ok
