#!/usr/bin/env bash
# SIGINT and SIGTERM to `ccfm reproduce` mid-run: exit 130, no output directory,
# no staging directory, no python3 child left running.
set -u
ccfm=$1; base=$2
rm -rf "$base"; mkdir -p "$base"
for sig in INT TERM; do
  "$ccfm" reproduce --out "$base/out" -q 2>/dev/null & pid=$!
  # Signal once the run is under way: its staging directory exists (python3 has
  # started and installed its handlers), however slow a loaded machine is.
  for _ in $(seq 600); do
    compgen -G "$base/.out.partial-*" >/dev/null && break
    sleep 0.1
  done
  sleep 0.5
  kill -"$sig" "$pid"; wait "$pid"; rc=$?
  [ "$rc" = 130 ] || { echo "SIG$sig: exit $rc, expected 130"; exit 1; }
  sleep 0.5
  if [ -n "$(ls -A "$base")" ]; then echo "SIG$sig left:"; ls -A "$base"; exit 1; fi
  if pgrep -f "ccfm reproduce --out $base/out" >/dev/null; then echo "SIG$sig: the python3 child is still running"; exit 1; fi
done
echo ok
