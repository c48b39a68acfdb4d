#!/usr/bin/env bash
# Set-up, build, then the main job on the built-in default. Currently: the
# fused hierarchical-grid query benchmark (writes out/bench_query.json).
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
build_dir="${HIGS_BUILD_DIR:-build}"
mkdir -p out
"$build_dir/bin/bench_query" --json out/bench_query.json "$@"
