#!/usr/bin/env bash
# Temporary files: a link planted under the name a run would once have used is
# never written through, and what dead processes left is removed by the next run
# in that folder while a live process's temporaries are kept.
set -u
ccfm=$1; base=$2
rm -rf "$base"; mkdir -p "$base/o"; cd "$base" || exit 1
fail() { echo "$*"; ls -la o; exit 1; }
echo keep > victim

# The reproducer: the shell's PID is the run's after exec.
bash -c 'ln -s "$PWD/victim" o/.summary.json.tmp.$$; ln -s "$PWD/victim" o/.trajectory.csv.tmp.$$;
         exec "$0" simulate --out o -q --set simulation.duration=2 --set simulation.window=1' "$ccfm" >/dev/null || fail "the run failed"
[ "$(cat victim)" = keep ] || fail "victim was overwritten: $(head -c 80 victim)"
[ -f o/summary.json ] && [ ! -L o/summary.json ] || fail "summary.json is not a regular file"
[ -f o/trajectory.csv ] && [ ! -L o/trajectory.csv ] || fail "trajectory.csv is not a regular file"

# Leftovers of a process that has ended (old and new name forms), and of one still running.
true & dead=$!; wait "$dead"
sleep 30 & live=$!
touch "o/.trajectory.csv.tmp.$dead" "o/.summary.json.tmp.$dead.AbC123" "o/.trajectory.nc.tmp.$live.xyzXYZ"
ln -s "$PWD/victim" "o/.summary.json.tmp.$dead.q1w2e3"
touch o/.notes.tmp.keepme o/.other
"$ccfm" simulate --out o -q --set simulation.duration=2 --set simulation.window=1 >/dev/null || fail "the second run failed"
kill "$live" 2>/dev/null
for f in ".trajectory.csv.tmp.$dead" ".summary.json.tmp.$dead.AbC123" ".summary.json.tmp.$dead.q1w2e3"; do
  [ -e "o/$f" ] || [ -L "o/$f" ] && fail "a dead process's $f was left"
done
[ -e "o/.trajectory.nc.tmp.$live.xyzXYZ" ] || fail "a live process's temporary was removed"
[ -e o/.notes.tmp.keepme ] && [ -e o/.other ] || fail "a file that is no ccfm temporary was removed"
[ "$(cat victim)" = keep ] || fail "victim changed"
# No temporary of the runs themselves is left.
left=$(cd o && ls -A | grep -v -e "^\.trajectory\.nc\.tmp\.$live\." -e '^\.notes\.tmp\.keepme$' -e '^\.other$' \
       -e '^summary\.json$' -e '^trajectory\.csv$')
[ -z "$left" ] || fail "left behind: $left"
echo ok
