#!/usr/bin/env bash
# Installs what is missing (Debian 12 packages), then configures and builds ccfm.
# Usage: bash scripts/setup.sh [BUILD_DIR] [extra cmake args...]
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${1:-build}
shift || true

# Chosen for the job; see README "Dependencies".
packages=(
  build-essential cmake
  libeigen3-dev libtomlplusplus-dev libcli11-dev nlohmann-json3-dev libfmt-dev
  libgtest-dev libgmock-dev libbenchmark-dev libnetcdf-dev libceres-dev libopenmpi-dev openmpi-bin
  clang libclang-rt-14-dev clang-format flake8
  python3 python3-dev python3-numpy python3-pybind11 pybind11-dev python3-pytest python3-matplotlib python3-xarray python3-netcdf4
  chromium emscripten python3-websocket
)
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

cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DPython_EXECUTABLE=/usr/bin/python3 "$@" >&2
cmake --build "$build_dir" -j"$(nproc)" >&2
