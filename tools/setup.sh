#!/usr/bin/env bash
# Installs the Debian packages HIGS needs (idempotent, non-interactive) and
# configures + builds Release into build/. Usage: tools/setup.sh [--no-build]
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(build-essential cmake ninja-build ccache git pkg-config
  libtorch-dev libeigen3-dev libopencv-dev libpcl-dev nlohmann-json3-dev
  libspdlog-dev libcli11-dev libgtest-dev libopenblas0-pthread python3-torch zlib1g-dev libgloo-dev python3-scipy
  libjemalloc-dev)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  sudo_cmd=""
  [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

[ "${1:-}" = "--no-build" ] && exit 0

# ccache across build folders and precompiled headers.
export CCACHE_BASEDIR="$PWD"
export CCACHE_SLOPPINESS="pch_defines,time_macros,include_file_mtime,include_file_ctime"
build_dir="${HIGS_BUILD_DIR:-build}"
jobs="${HIGS_JOBS:-$(nproc)}"
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release ${HIGS_CMAKE_ARGS:-} >/dev/null
cmake --build "$build_dir" -j "$jobs" ${HIGS_BUILD_TARGETS:+--target $HIGS_BUILD_TARGETS}
