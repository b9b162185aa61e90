#!/usr/bin/env bash
# The test command: installs what is missing, builds, and runs every test.
#   ./tools/test.sh          release build + all tests, then ASan/UBSan build + tests,
#                            then clang-tidy on the files changed since .ci/tidy-baseline
#                            (what CI runs)
#   ./tools/test.sh --quick  release build + all tests only
# clang-tidy over every file takes about an hour here: ./tools/tidy.sh (before a submission).
set -euo pipefail
cd "$(dirname "$0")/.."

quick=0
if [ "${1:-}" = "--quick" ]; then quick=1; fi

./tools/setup.sh
jobs=$(nproc)

step() { echo; echo "=== $* ($(date +%H:%M:%S))"; }

step "release build"
cmake --preset default > /dev/null
cmake --build --preset default -j "$jobs"

# Processes killed on purpose (and crashed ones) leave shared-memory segments behind.
clean_shm() { fastdds shm clean > /dev/null 2>&1 || true; }
trap clean_shm EXIT

step "release tests"
clean_shm
ctest --preset default -j "$jobs"

if [ "$quick" -eq 1 ]; then exit 0; fi

step "AddressSanitizer + UBSan build"
cmake --preset asan > /dev/null
cmake --build --preset asan -j "$jobs"

step "AddressSanitizer + UBSan tests"
clean_shm
ctest --preset asan -j "$jobs"

step "clang-tidy (files changed since .ci/tidy-baseline)"
./tools/tidy.sh --changed
