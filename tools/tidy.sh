#!/usr/bin/env bash
# clang-tidy over our own sources (not generated code), with the checks in .clang-tidy.
# Needs the compile database of the default preset (build/compile_commands.json).
#   ./tools/tidy.sh           every .cpp file (about an hour on 2 cores: clang-tidy 14 spends
#                             30-50 s on a file that includes OpenCV, PCL or Fast DDS); when
#                             clean, records HEAD in .ci/tidy-baseline (commit that file)
#   ./tools/tidy.sh --changed the .cpp files changed since .ci/tidy-baseline, and those that
#                             include a header changed since then (what CI runs)
set -euo pipefail
cd "$(dirname "$0")/.."
[ -f build/compile_commands.json ] || cmake --preset default > /dev/null

baseline_file=.ci/tidy-baseline
all_sources() { git ls-files '*.cpp' | grep -vE '^(build|third_party)/'; }

# The .cpp files that include one of the given headers (matched by file name).
includers_of() {
  local header
  for header in "$@"; do
    git grep -lE "#include [<\"]([^\">]*/)?$(basename "$header")[\">]" -- '*.cpp' || true
  done
}

changed_sources() {
  local base
  base=$(cat "$baseline_file" 2>/dev/null || true)
  if [ -z "$base" ] || ! git cat-file -e "$base^{commit}" 2>/dev/null; then
    echo "tidy: baseline '${base}' from $baseline_file is not in this clone's history;" \
         "checking the files of the last commit only (run ./tools/tidy.sh for all)" >&2
    base=$(git rev-parse -q --verify HEAD~1 || git hash-object -t tree /dev/null)
  fi
  local changed
  changed=$(git diff --name-only --diff-filter=d "$base" HEAD -- '*.cpp' '*.hpp')
  { echo "$changed" | grep -E '\.cpp$' || true
    includers_of $(echo "$changed" | grep -E '\.hpp$' || true)
  } | { grep -vE '^(build|third_party)/' || true; } | sort -u  # grep finds none: no change
}

mode=all
if [ "${1:-}" = "--changed" ]; then mode=changed; fi
if [ "$mode" = changed ]; then files=$(changed_sources); else files=$(all_sources); fi
count=$(echo "$files" | grep -c . || true)
if [ "$count" -eq 0 ]; then
  echo "clang-tidy: no source changed since $(cat "$baseline_file")"
  exit 0
fi
echo "clang-tidy: $count files"
# shellcheck disable=SC2086  # one argument per file
run-clang-tidy -quiet -p build -j "$(nproc)" $files > build/clang-tidy.log 2>&1 || true
if grep -E "(warning|error): " build/clang-tidy.log | grep -v "^Error while processing" ; then
  echo "clang-tidy: findings above (full log: build/clang-tidy.log)"
  exit 1
fi
echo "clang-tidy: clean ($count files)"
if [ "$mode" = all ]; then git rev-parse HEAD > "$baseline_file"; fi
