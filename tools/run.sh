#!/usr/bin/env bash
# Set-up, build, then the main job on the built-in default: the demo, which
# maps the synthetic room synth:0 (100 frames) end to end with the shipped
# decoder and prints a summary table (outputs in out/demo/).
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
build_dir="${HIGS_BUILD_DIR:-build}"
mkdir -p out
"$build_dir/bin/higs_infer" demo --out out/demo "$@"
