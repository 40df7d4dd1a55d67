#!/usr/bin/env bash
# An installed ccfm runs the installed Python package: install into a scratch
# prefix, check that the binary picks the installed package (not the build
# tree's), and make the main job with it.
set -euo pipefail
build=$1
work=$(mktemp -d); trap 'chmod -R u+w "$work" 2>/dev/null; rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" >/dev/null
ccfm="$work/prefix/bin/ccfm"
"$ccfm" reproduce --help | grep -q "package in $work/prefix/lib/ccfm/python" || {
  echo "installed ccfm does not use the installed package:"; "$ccfm" reproduce --help | tail -2; exit 1; }
# What the installed ccfm hands to the installed ccfm-full (libexec) runs there.
"$ccfm" calibrate --help | grep -q -- "--tau-max"
cd "$work"
"$ccfm" simulate --format netcdf --out nc -q > /dev/null && test -s nc/trajectory.nc
env -u PYTHONPATH -u CCFM_PYTHONPATH "$ccfm" reproduce --out results -q
test -s results/index.html && test -s results/bifurcation_diagram.png
echo "installed reproduce: ok"
