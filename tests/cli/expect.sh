#!/usr/bin/env bash
# Runs a command and checks its exit code and that its output matches a regex.
# Usage: expect.sh EXIT_CODE REGEX command args...
set -u
want=$1; regex=$2; shift 2
out=$("$@" 2>&1); got=$?
if [ "$got" != "$want" ]; then
  printf 'exit code %s, expected %s\n--- output ---\n%s\n' "$got" "$want" "$out"; exit 1
fi
# A regex of one line is matched line by line. grep reads a newline in a
# pattern as "or", so a regex over several lines is matched against the output
# as one line instead, each line end as \x01 in both.
if [[ $regex == *$'\n'* ]]; then
  sep=$'\x01'
  regex=${regex//$'\n'/$sep}
  haystack=${out//$'\n'/$sep}
else
  haystack=$out
fi
if ! grep -Eq -- "$regex" <<<"$haystack"; then
  printf 'output does not match /%s/\n--- output ---\n%s\n' "$regex" "$out"; exit 1
fi
if grep -Eq 'terminate called|Segmentation|Aborted|stack trace' <<<"$out"; then
  printf 'crash in output\n%s\n' "$out"; exit 1
fi
exit 0
