#!/usr/bin/env bash
# Installs the Debian packages endoscan builds and tests with, when any is missing.
# Safe to run again: it does nothing when everything is there. Needs root (or sudo).
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  fastddsgen libfastrtps-dev libfastcdr-dev          # the middleware and its IDL compiler
  fastdds-tools                                      # `fastdds shm clean` for crashed runs
  cyclonedds-dev cyclonedds-tools                    # second DDS, for the interop test
  libyaml-cpp-dev libspdlog-dev libfmt-dev libcli11-dev nlohmann-json3-dev libeigen3-dev
  libopencv-dev                                      # simulator rendering, stereo, tracking
  libpcl-dev                                         # surface normals (NormalEstimation)
  opencv-doc                                         # real test data: chessboards, Middlebury Aloe
  libgtest-dev libgmock-dev libbenchmark-dev
  clang-tidy
)

missing=()
for package in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" ||
    missing+=("$package")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "setup: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
