#!/usr/bin/env bash
# The main job: installs what is missing, builds, and runs the one-box launch until Ctrl-C.
#   ./tools/run.sh [launch file]      (default: bringup/sim_one_box.yaml)
set -euo pipefail
cd "$(dirname "$0")/.."
./tools/setup.sh
cmake --preset default > /dev/null
cmake --build --preset default -j "$(nproc)"
launch_file="${1:-bringup/sim_one_box.yaml}"
echo "endoscan: launching $launch_file (Ctrl-C stops everything)"
exec build/bin/endoscan launch "$launch_file"
