#!/usr/bin/env bash
# Configures and builds MonoTag (Release, Ninja, ccache) into build/. Used by test.sh and demo.sh.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${MONOTAG_BUILD_DIR:-$root/build}"
build_type="${MONOTAG_BUILD_TYPE:-Release}"
jobs="${MONOTAG_JOBS:-2}"

export CCACHE_DIR="${CCACHE_DIR:-$HOME/.cache/ccache}"
cmake -S "$root" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE="$build_type"
cmake --build "$build_dir" -j "$jobs"
