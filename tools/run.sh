#!/usr/bin/env bash
# The main job: installs what is missing, builds, launches the simulated one-box system
# (bringup/sim_one_box.yaml) and scans two regions of the kidney phantom autonomously, a
# spiral and a raster, then stops. Results in out/: the mosaics (out/mosaics/*.png), the
# planned and true trajectories (out/<region>_planned.csv, _tip.csv, _trajectory.png), an
# accuracy summary per region (out/<region>_accuracy.yaml), the mosaics laid onto the surface
# (out/fusion/fusion.ply and .pcd) and the launch's log.
#   ./tools/run.sh              the two-region scan
#   ./tools/run.sh --launch     only the launch, until Ctrl-C (scan with `endoscan scan`)
set -euo pipefail
cd "$(dirname "$0")/.."
./tools/setup.sh
cmake --preset default > /dev/null
cmake --build --preset default -j "$(nproc)"
launch_file=bringup/sim_one_box.yaml
if [[ "${1:-}" == "--launch" ]]; then
  echo "endoscan: launching $launch_file (Ctrl-C stops everything)"
  exec build/bin/endoscan launch "$launch_file"
fi

out=out
rm -rf "$out"
mkdir -p "$out/mosaics"
echo "endoscan: launching $launch_file (log: $out/launch.log)"
build/bin/endoscan launch "$launch_file" > "$out/launch.log" 2>&1 &
launch_pid=$!
stop_launch() {
  if kill -0 "$launch_pid" 2> /dev/null; then
    kill -INT "$launch_pid"
    wait "$launch_pid" || true
  fi
}
trap stop_launch EXIT
# The viewer logs its address once it serves (its port may be taken: then it says so).
for _ in $(seq 1 60); do
  viewer=$(grep -oE 'viewer at http://[^ ]+' "$out/launch.log" | head -1 || true)
  if [[ -n "$viewer" ]]; then break; fi
  sleep 0.5
done
if [[ -n "$viewer" ]]; then
  echo "endoscan: ${viewer} (open it in a browser to watch the scan, or click the camera view to pick a region)"
else
  echo "endoscan: the viewer is not serving (see $out/launch.log; its port is set in config/viewer/viewer.yaml)"
fi

status=0
echo "endoscan: region r1, spiral (the executive first homes the arm and waits for the surface)"
build/bin/endoscan scan --target-px 330,230 --pattern spiral --width-mm 1.5 --region r1 --out "$out" || status=1
echo "endoscan: region r2, raster"
build/bin/endoscan scan --target-px 470,260 --pattern raster --width-mm 1.5 --region r2 --out "$out" || status=1
stop_launch
trap - EXIT

echo
echo "endoscan: results in $out/"
ls -1 "$out" "$out/mosaics" "$out/fusion" 2> /dev/null || true
for summary in "$out"/*_accuracy.yaml; do
  [[ -f "$summary" ]] && { echo "--- $summary"; cat "$summary"; }
done
if [[ $status -ne 0 ]]; then
  echo "endoscan: a scan did not finish; the last lines of $out/launch.log:"
  tail -n 30 "$out/launch.log"
fi
exit $status
