#!/usr/bin/env bash
# Installs the Debian packages endoscan builds and tests with, when any is missing.
# Safe to run again: it does nothing when everything is there. Needs root (or sudo).
set -euo pipefail
cd "$(dirname "$0")/.."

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
  libboost-dev libboost-system-dev                   # Boost.Beast: the viewer's HTTP + WebSocket server
  chromium                                           # the viewer's browser test (headless, playwright-core)
  clang-tidy
)
# The front end's npm packages (web/package-lock.json), when they are not there yet.
install_web_packages() {
  if [ ! -d web/node_modules/three ] || [ ! -d web/node_modules/playwright-core ]; then
    echo "setup: installing the viewer's npm packages (web/)"
    npm ci --prefix web --no-audit --no-fund
  fi
}

missing=()
# Node.js and npm (the viewer's front end) may come from elsewhere than Debian (nodesource):
# Debian's packages are asked for only when the commands are missing.
command -v npm > /dev/null 2>&1 || missing+=(nodejs npm)
for package in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" ||
    missing+=("$package")
done
if [ ${#missing[@]} -eq 0 ]; then
  install_web_packages
  exit 0
fi

echo "setup: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
install_web_packages
