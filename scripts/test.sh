#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite with ctest.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
build_dir="${MONOTAG_BUILD_DIR:-$root/build}"
ctest --test-dir "$build_dir" --output-on-failure -j "${MONOTAG_JOBS:-2}"
