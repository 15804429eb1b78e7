#!/usr/bin/env bash
# Fails when a C or C++ source differs from its clang-format rendering (.clang-format).
# Fix with: clang-format -i $(git ls-files '*.cc' '*.h' '*.c')
set -euo pipefail
cd "$(dirname "$0")/.."
command -v clang-format >/dev/null || { echo "check_format: clang-format missing (apt-get install clang-format)" >&2; exit 1; }
mapfile -t files < <(git ls-files 'lib/*.cc' 'lib/*.h' 'bin/*.cc' 'bin/*.h' 'tests/*.cc' 'tests/*.h' 'tests/*.c' 'benchmarks/*.cc' 'python/*.cc')
clang-format --dry-run --Werror "${files[@]}"
echo "check_format: ${#files[@]} files formatted"
