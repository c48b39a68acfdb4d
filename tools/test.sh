#!/usr/bin/env bash
# Set-up, build, then the whole test suite through CTest.
# Tests that need ../shared/data read HIGS_DATA_DIR and skip when it is absent.
#
#   tools/test.sh [ctest args]   the full suite in build/ (HIGS_BUILD_DIR)
#   tools/test.sh --sanitize     the core library, its tests and the parser
#                                fuzz replay built with ASan + UBSan in
#                                build-sanitize/ and run (any finding fails);
#                                with clang (installed when missing) also the
#                                libFuzzer targets, each run for
#                                HIGS_FUZZ_SECONDS (default 60) from its seeds
set -euo pipefail
cd "$(dirname "$0")/.."
export HIGS_DATA_DIR="${HIGS_DATA_DIR:-$PWD/../shared/data}"
if [ "${1:-}" = "--sanitize" ]; then
  shift
  tools/setup.sh --no-build
  if ! command -v clang++ > /dev/null; then
    sudo_cmd=""
    [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
    DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends clang libclang-rt-dev || true
  fi
  dir="${HIGS_SANITIZE_DIR:-build-sanitize}"
  fuzz=OFF
  compiler=()
  if command -v clang++ > /dev/null; then
    fuzz=ON
    compiler=(-DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++)
  fi
  cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHIGS_SANITIZE=ON -DHIGS_FUZZ=$fuzz "${compiler[@]}"
  targets=(test_core test_fuzz)
  [ "$fuzz" = ON ] && targets+=($(ninja -C "$dir" -t targets all | sed -n 's/^\(fuzz_[a-z_0-9]*\): .*/\1/p' | sort -u))
  ninja -C "$dir" "${targets[@]}"
  # LibTorch's and OpenCV's own start-up allocations are never freed: leak
  # reports would be theirs, not ours.
  export ASAN_OPTIONS="detect_leaks=0:abort_on_error=1"
  export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
  (cd "$dir" && ctest --output-on-failure -j "$(nproc)" --timeout 1800 -E '_NOT_BUILT$' "$@")
  if [ "$fuzz" = ON ]; then
    mkdir -p "$dir/fuzz_runs"
    for t in "${targets[@]}"; do
      case "$t" in fuzz_*) ;; *) continue ;; esac
      echo "sanitize: $t for ${HIGS_FUZZ_SECONDS:-60} s"
      (cd "$dir/fuzz_runs" && "../bin/$t" -max_total_time="${HIGS_FUZZ_SECONDS:-60}" -rss_limit_mb=4096 \
         -print_final_stats=1 "corpus_${t#fuzz_}" 2>&1 | tail -n 12)
    done
  fi
  exit 0
fi
tools/setup.sh
build_dir="${HIGS_BUILD_DIR:-build}"
cd "$build_dir"
ctest --output-on-failure -j "$(nproc)" --timeout 900 "$@"
