#!/usr/bin/env bash
# clang-tidy over our own sources (not generated code), with the checks in .clang-tidy.
# Needs the compile database of the default preset (build/compile_commands.json).
set -euo pipefail
cd "$(dirname "$0")/.."
[ -f build/compile_commands.json ] || cmake --preset default > /dev/null
files=$(git ls-files '*.cpp' | grep -vE '^(build|third_party)/')
run-clang-tidy -quiet -p build -j "$(nproc)" $files > build/clang-tidy.log 2>&1 || true
if grep -E "(warning|error): " build/clang-tidy.log | grep -v "^Error while processing" ; then
  echo "clang-tidy: findings above (full log: build/clang-tidy.log)"
  exit 1
fi
echo "clang-tidy: clean ($(echo "$files" | wc -l) files)"
