#!/usr/bin/env bash
# tools/tidy.sh --changed in a throwaway repository: it must succeed when nothing changed
# since the baseline (CI's state right after the baseline moves), and list what did change.
# Usage: test_tidy_changed.sh <path to tools/tidy.sh>
set -euo pipefail
tidy_script=$(realpath "$1")
repo=$(mktemp -d)
trap 'rm -rf "$repo"' EXIT
cd "$repo"
git init -q .
git config user.email test@example.invalid
git config user.name test
mkdir -p tools .ci build src
cp "$tidy_script" tools/tidy.sh
echo '[]' > build/compile_commands.json
echo 'int main() { return 0; }' > src/main.cpp
git add -A && git commit -qm base
git rev-parse HEAD > .ci/tidy-baseline
git add -A && git commit -qm baseline

fail() { echo "FAIL: $*"; exit 1; }

out=$(./tools/tidy.sh --changed) || fail "nothing changed, yet exit $?: $out"
echo "$out" | grep -q "no source changed" || fail "unexpected output: $out"

echo '#pragma once' > src/lonely.hpp
git add -A && git commit -qm "a header nobody includes"
out=$(./tools/tidy.sh --changed) || fail "an unincluded header, yet exit $?: $out"
echo "$out" | grep -q "no source changed" || fail "unexpected output: $out"

# A changed .cpp is checked: with run-clang-tidy stubbed to report a finding, the script fails.
echo 'int main() { return 1; }' > src/main.cpp
git add -A && git commit -qm "a source change"
mkdir -p stub
printf '#!/bin/sh\necho "src/main.cpp:1:1: warning: stubbed finding [stub]"\n' > stub/run-clang-tidy
chmod +x stub/run-clang-tidy
if out=$(PATH="$repo/stub:$PATH" ./tools/tidy.sh --changed); then
  fail "a finding in a changed file passed: $out"
fi
echo "$out" | grep -q "clang-tidy: 1 files" || fail "the changed file was not listed: $out"
echo "PASS"
