#!/usr/bin/env bash
# Builds the extension and the town generator (build/) and, with --asan,
# the unit tests built with AddressSanitizer and UBSan (build-asan/).
# Installs nothing: missing Debian packages are named, with the command
# that installs them (scripts/install-deps.sh). PG_CONFIG names the
# PostgreSQL to build for (default: pg_config on the PATH).
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
if ! missing=$(scripts/install-deps.sh --check); then
  echo "$missing" >&2
  echo "build: install them first with: scripts/install-deps.sh (as root, or with sudo)" >&2
  exit 1
fi
pg_config=${PG_CONFIG:-pg_config}
pg_config=$(command -v "$pg_config" || echo "$pg_config")
jobs=$(nproc)
unset MAKEFLAGS MFLAGS MAKELEVEL # cmake's own make, not nested in ours (no "Entering directory" noise)
echo "build: the extension and the town generator for $("$pg_config" --version) (build/)"
cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo -DBUILD_TESTING=OFF -DPG_CONFIG="$pg_config" \
  >build.cmake.log 2>&1 || { cat build.cmake.log; rm -f build.cmake.log; exit 1; }
rm -f build.cmake.log
cmake --build build -j "$jobs" --target ppc ppc_sql ppc_gentown
if [ "${1:-}" = "--asan" ]; then
  echo "build: the unit tests with ASan and UBSan (build-asan/)"
  cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DPPC_SANITIZE=ON -DBUILD_TESTING=ON -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g1" \
    >build-asan.cmake.log 2>&1 || { cat build-asan.cmake.log; rm -f build-asan.cmake.log; exit 1; }
  rm -f build-asan.cmake.log
  cmake --build build-asan -j "$jobs" --target ppc_unit_tests
fi
