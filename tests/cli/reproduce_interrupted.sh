#!/usr/bin/env bash
# SIGINT and SIGTERM to `ccfm reproduce` mid-run: exit 130, no output directory,
# no staging directory, no python3 child left running. SIGKILL, which ccfm
# cannot forward: its python3 child ends with it all the same (it once went on
# and wrote 31 files into the results folder 10 s later) and publishes nothing.
set -u
ccfm=$1; base=$2
rm -rf "$base"; mkdir -p "$base"
for sig in INT TERM KILL; do
  "$ccfm" reproduce --out "$base/out" -q 2>/dev/null & pid=$!
  # Signal once the run is under way: its staging directory exists (python3 has
  # started and installed its handlers), however slow a loaded machine is.
  for _ in $(seq 600); do
    compgen -G "$base/.out.partial-*" >/dev/null && break
    sleep 0.1
  done
  sleep 0.5
  kill -"$sig" "$pid"; wait "$pid" 2>/dev/null; rc=$?
  want=130; [ "$sig" = KILL ] && want=137
  [ "$rc" = "$want" ] || { echo "SIG$sig: exit $rc, expected $want"; exit 1; }
  # The child may take a moment to clean up after its parent is gone.
  for _ in $(seq 100); do
    pgrep -f "ccfm reproduce --out $base/out" >/dev/null || break
    sleep 0.1
  done
  if pgrep -f "ccfm reproduce --out $base/out" >/dev/null; then echo "SIG$sig: the python3 child is still running"; exit 1; fi
  if [ -n "$(ls -A "$base")" ]; then echo "SIG$sig left:"; ls -A "$base"; exit 1; fi
done
echo ok
