#!/usr/bin/env bash
# Builds MonoTag with AddressSanitizer and UndefinedBehaviorSanitizer into its own folder
# (build-sanitize/, or MONOTAG_SANITIZE_DIR) and runs the whole test suite there, with
# more reader-fuzzing mutations than the normal suite. Any sanitizer report fails the run.
# Slow: about three times the normal build and test time on two cores.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${MONOTAG_SANITIZE_DIR:-$root/build-sanitize}"
jobs="${MONOTAG_JOBS:-2}"
"$root/scripts/setup.sh"

export CCACHE_DIR="${CCACHE_DIR:-$HOME/.cache/ccache}"
flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
cmake -S "$root" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_C_FLAGS="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_MODULE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DMONOTAG_WITH_TCMALLOC=OFF -UMONOTAG_TCMALLOC
cmake --build "$build_dir" -j "$jobs"

# halt_on_error: the first report fails its test. Leaks are reported too (detect_leaks).
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:abort_on_error=0:exitcode=86"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:exitcode=87"
export MONOTAG_FUZZ_ITERATIONS="${MONOTAG_FUZZ_ITERATIONS:-5000}"
ctest --test-dir "$build_dir" --output-on-failure --timeout 3000 -j "$jobs"
