#!/usr/bin/env bash
# Configures a project that adds ccfm with add_subdirectory and prints the
# options ccfm chose there; the test's pattern wants all four OFF.
set -euo pipefail
src=$(cd "$(dirname "$0")/../.." && pwd)
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
cmake -S "$src/tests/package/subproject" -B "$work" -DCCFM_SOURCE="$src" -DCMAKE_BUILD_TYPE=Release |
  grep '^-- subproject:'
