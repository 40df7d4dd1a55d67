#!/usr/bin/env bash
# ccfm and ccfm-full (apps/ccfm/full_binary.hpp): ccfm loads none of NetCDF,
# Ceres and Open MPI; what needs them runs in ccfm-full, with the same results
# as running ccfm-full itself; without ccfm-full, ccfm says where it looked.
# Usage: full_binary.sh CCFM CCFM_FULL COLLISION_TOML OUT_DIR
set -euo pipefail
ccfm=$1; full=$2; collision=$3; out=$4
rm -rf "$out"; mkdir -p "$out"
needed=$(readelf -d "$ccfm" | grep NEEDED || true)
if grep -Eiq "netcdf|ceres|glog|mpi|hdf5" <<<"$needed"; then
  echo "ccfm links a library it should leave to ccfm-full:"; echo "$needed"; exit 1
fi
readelf -d "$full" | grep NEEDED | grep -q netcdf || { echo "ccfm-full does not link NetCDF"; exit 1; }
# Forwarded: calibrate (its help), a NetCDF trajectory (from the scenario file, not a flag).
"$ccfm" calibrate --help | grep -q -- "--tau-max"
printf 'm = 2\nl = 1\n[leader]\nspeed = 10\n[[vehicle]]\nalpha = 0.5\ntau = 0.4\nheadway = 20\n[simulation]\nduration = 5\nwindow = 5\noutput = "netcdf"\n' > "$out/nc.toml"
"$ccfm" simulate "$out/nc.toml" -q --out "$out/a" > "$out/a.txt"
"$full" simulate "$out/nc.toml" -q --out "$out/b" > "$out/b.txt"
test -s "$out/a/trajectory.nc"
cmp <(sed 's/[0-9.]* s wall//; s#/a/#/x/#g' "$out/a.txt") <(sed 's/[0-9.]* s wall//; s#/b/#/x/#g' "$out/b.txt")
# The exit code comes through exec: a NetCDF run that collides.
rc=0; "$ccfm" simulate "$collision" --format netcdf -q --out "$out/c" > /dev/null 2>&1 || rc=$?
test "$rc" -eq 3 || { echo "forwarded collision exit code $rc, expected 3"; exit 1; }
# ccfm alone.
mkdir -p "$out/alone"; cp "$ccfm" "$out/alone/ccfm"
rc=0; msg=$("$out/alone/ccfm" calibrate x.csv 2>&1) || rc=$?
test "$rc" -eq 1 && grep -q "runs in ccfm-full" <<<"$msg" && grep -q "$out/alone/ccfm-full" <<<"$msg" || {
  echo "ccfm without ccfm-full: exit $rc, $msg"; exit 1; }
"$out/alone/ccfm" simulate -q --out "$out/alone/csv" > /dev/null  # CSV needs nothing else
echo "ccfm / ccfm-full: ok"
