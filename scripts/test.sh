#!/usr/bin/env bash
# Installs what is missing, builds from scratch if needed, and runs every test.
# --sanitize runs the suite under AddressSanitizer + UBSan instead.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/bootstrap.sh "$@"
echo "test.sh: installed and built in ${SECONDS} s"
build_dir=build
[ "${1:-}" = "--sanitize" ] && build_dir=build-asan
build_dir=${BUILD_DIR:-$build_dir}
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
ctest --test-dir "$build_dir" --output-on-failure --parallel "$(nproc)" --timeout 600
