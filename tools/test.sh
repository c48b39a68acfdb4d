#!/usr/bin/env bash
# Set-up, build, then the whole test suite through CTest.
# Tests that need ../shared/data read HIGS_DATA_DIR and skip when it is absent.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
build_dir="${HIGS_BUILD_DIR:-build}"
export HIGS_DATA_DIR="${HIGS_DATA_DIR:-$PWD/../shared/data}"
cd "$build_dir"
ctest --output-on-failure -j "$(nproc)" --timeout 900 "$@"
