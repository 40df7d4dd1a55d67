#!/usr/bin/env bash
# Installs what is missing (Debian 12 packages), then configures and builds ccfm.
# Usage: bash scripts/setup.sh [--tests] [BUILD_DIR] [extra cmake args...]
#   (default)  what the main job needs, `ccfm reproduce`: the CLI and the Python
#              package, nothing else (no tests, benchmarks or explorer)
#   --tests    everything: the test suite and its tools, the benchmarks, the
#              explorer (emscripten), the second CLI binary (NetCDF, Ceres, MPI)
#              and the documentation site (Doxygen, Sphinx; built by its test)
set -euo pipefail
cd "$(dirname "$0")/.."
mode=main
if [ "${1:-}" = "--tests" ]; then
  mode=tests
  shift
fi
build_dir=${1:-build}
shift || true

# Chosen for the job; see docs/getting-started.md, "Dependencies".
packages=(
  build-essential cmake
  libeigen3-dev libtomlplusplus-dev libcli11-dev nlohmann-json3-dev libfmt-dev libnetcdf-dev libceres-dev
  python3 python3-dev python3-numpy python3-pybind11 pybind11-dev python3-matplotlib python3-xarray python3-netcdf4
)
if [ "$mode" = tests ]; then
  packages+=(
    libgtest-dev libgmock-dev libbenchmark-dev libopenmpi-dev openmpi-bin
    clang libclang-rt-14-dev clang-format flake8 python3-pytest
    chromium emscripten python3-websocket
    doxygen python3-sphinx python3-myst-parser python3-breathe python3-sphinx-gallery furo
  )
fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  sudo_cmd=""
  [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi

options=()
if [ "$mode" = tests ]; then
  options=(-DCCFM_BUILD_TESTS=ON -DCCFM_BUILD_BENCH=ON -DCCFM_BUILD_EXPLORER=ON -DCCFM_BUILD_DOCS=ON)
elif [ ! -f "$build_dir/CMakeCache.txt" ]; then
  # A new build directory for the main job only; one the tests were configured in keeps them.
  options=(-DCCFM_BUILD_TESTS=OFF -DCCFM_BUILD_BENCH=OFF -DCCFM_BUILD_EXPLORER=OFF)
fi
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DPython_EXECUTABLE=/usr/bin/python3 "${options[@]}" "$@" >&2
if [ "$mode" = tests ]; then
  cmake --build "$build_dir" -j"$(nproc)" >&2
else
  # `ccfm reproduce` runs the Python package beside the light CLI: those two targets only.
  cmake --build "$build_dir" -j"$(nproc)" --target ccfm_cli _ccfm >&2
fi
