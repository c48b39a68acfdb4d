#!/usr/bin/env bash
# Set-up, build, then the whole test suite through CTest.
# Tests that need ../shared/data read HIGS_DATA_DIR and skip when it is absent.
#
#   tools/test.sh [ctest args]   the full suite in build/ (HIGS_BUILD_DIR)
#   tools/test.sh --sanitize     the core library, its tests and the parser
#                                fuzz replay built with ASan + UBSan in
#                                build-sanitize/, then run (any finding fails)
set -euo pipefail
cd "$(dirname "$0")/.."
export HIGS_DATA_DIR="${HIGS_DATA_DIR:-$PWD/../shared/data}"
if [ "${1:-}" = "--sanitize" ]; then
  shift
  tools/setup.sh --no-build
  dir="${HIGS_SANITIZE_DIR:-build-sanitize}"
  cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHIGS_SANITIZE=ON
  ninja -C "$dir" test_core test_fuzz
  # LibTorch's and OpenCV's own start-up allocations are never freed: leak
  # reports would be theirs, not ours.
  export ASAN_OPTIONS="detect_leaks=0:abort_on_error=1"
  export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
  cd "$dir"
  ctest --output-on-failure -j "$(nproc)" --timeout 1800 "$@"
  exit 0
fi
tools/setup.sh
build_dir="${HIGS_BUILD_DIR:-build}"
cd "$build_dir"
ctest --output-on-failure -j "$(nproc)" --timeout 900 "$@"
