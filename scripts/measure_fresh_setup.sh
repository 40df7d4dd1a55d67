#!/usr/bin/env bash
# Times the README's first command on a bare Debian 12: a minbase debootstrap
# root (no compiler, no CMake, no Python) gets a fresh clone of this repository
# and runs `bash scripts/setup.sh && ./build/ccfm reproduce` in it, each output
# line stamped with the seconds since the start. Needs root, debootstrap and a
# Debian mirror; leaves the root in DIR (default /tmp/ccfm-fresh) for a look.
# Usage: sudo bash scripts/measure_fresh_setup.sh [DIR]
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
dir=${1:-/tmp/ccfm-fresh}
mirror=${CCFM_MIRROR:-http://deb.debian.org/debian}
[ -e "$dir" ] && { echo "measure: $dir exists; remove it or name another" >&2; exit 2; }
debootstrap --variant=minbase bookworm "$dir" "$mirror" >&2
cp /etc/resolv.conf "$dir/etc/"
git clone -q "$repo" "$dir/root/ccfm"
mount -t proc proc "$dir/proc"
trap 'umount "$dir/proc"' EXIT
chroot "$dir" /bin/bash -c '
  cd /root/ccfm
  start=$(date +%s)
  { bash scripts/setup.sh && ./build/ccfm reproduce; echo "exit $?"; } 2>&1 |
    while IFS= read -r line; do echo "$(( $(date +%s) - start )) $line"; done' | tee "$dir/measure.log" |
  grep -E "setup: installing|Configuring done|Built target ccfm$|reproduce: 1/|reproduce: done|^[0-9]+ exit"
