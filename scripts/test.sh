#!/usr/bin/env bash
# Runs the whole test suite through ctest.
#
#   scripts/test.sh                 tests of build/
#   scripts/test.sh build-asan      tests of another build folder
#   scripts/test.sh build -L unit   extra arguments go to ctest (here: only the fast label)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
build_dir=${1:-build}
shift || true
if [ ! -f "$build_dir/CTestTestfile.cmake" ]; then
  echo "test.sh: error: no build in '$build_dir' (run scripts/setup.sh first)" >&2
  exit 1
fi
# Sanitizer builds: fail on the first report, and keep UBSan's stack for the log.
export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/tests/lsan.supp:print_suppressions=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
ctest --test-dir "$build_dir" --output-on-failure --timeout 600 -j "$(nproc)" "$@"
