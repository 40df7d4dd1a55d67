#!/usr/bin/env bash
# SIGKILL to `ccfm reproduce` mid-run: its python3 child ends with it (it once
# went on and wrote 31 files into the results folder 10 s later) and publishes nothing.
set -u
ccfm=$1; base=$2
rm -rf "$base"; mkdir -p "$base"
"$ccfm" reproduce --out "$base/out" -q 2>/dev/null & pid=$!
for _ in $(seq 600); do
  compgen -G "$base/.out.partial-*" >/dev/null && break
  sleep 0.1
done
sleep 0.5
kill -KILL "$pid"; wait "$pid" 2>/dev/null
for _ in $(seq 100); do
  pgrep -f "ccfm reproduce --out $base/out" >/dev/null || break
  sleep 0.1
done
if pgrep -f "ccfm reproduce --out $base/out" >/dev/null; then echo "the python3 child outlived its parent by 10 s"; exit 1; fi
if [ -e "$base/out" ]; then echo "the results folder was published:"; ls -A "$base/out" | head; exit 1; fi
if [ -n "$(ls -A "$base")" ]; then echo "left:"; ls -A "$base"; exit 1; fi
echo ok
