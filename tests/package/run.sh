#!/usr/bin/env bash
# Installs the build into a scratch prefix and builds a consumer against it:
# once with the whole package, once with COMPONENTS core io, which must not look
# for NetCDF or Ceres (neither appears in its cache) and must not link them.
set -euo pipefail
build=$1; src=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" >/dev/null
cmake -S "$src" -B "$work/b" -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$work/b" >/dev/null
"$work/b/consumer"
cmake -S "$src" -B "$work/core" -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release "-DCCFM_COMPONENTS=core;io" >/dev/null
cmake --build "$work/core" >/dev/null
if grep -Eq '^(Ceres|netCDF)_DIR:' "$work/core/CMakeCache.txt"; then
  echo "package: COMPONENTS core io looked for Ceres or NetCDF" >&2
  exit 1
fi
if ldd "$work/core/consumer" | grep -Eq 'ceres|netcdf'; then
  echo "package: the core consumer links Ceres or NetCDF" >&2
  exit 1
fi
"$work/core/consumer" | sed 's/^/core: /'
