# Everything on one machine: the simulated twin and the components that have landed so far
# (the tracking, mosaicking and autonomy components join as they land); watch it with
#   build/bin/endoscan topic hz /stereo/left/image_raw
#   build/bin/endoscan topic echo /PSM1/operating_state
#   build/bin/endoscan topic echo /probe/marker_status
#   build/bin/endoscan topic hz /pcle/image             (80 Hz, from the sim's frame server)
#   build/bin/endoscan topic echo /mosaic/info          (the mosaic of /pcle/image, 5 Hz)
#   build/bin/endoscan topic hz /surface/points   (latched: built once at start, and again
#                                                  on each /surface/trigger or ScanRequest
#                                                  with COMMAND_RECONSTRUCT)
environment:
  ROS_LOCALHOST_ONLY: "1"
processes:
  - name: sim
    components:
      - component: sim
        params: ../config/sim/kidney_phantom.yaml
  - name: stereo_reconstruction
    components:
      - component: stereo_reconstruction
        params: ../config/stereo/stereo_reconstruction.yaml
  - name: marker_tracker
    components:
      - component: marker_tracker
        params: ../config/marker/marker_tracker.yaml
  - name: pcle_bridge
    components:
      - component: pcle_bridge
        params: ../config/pcle/pcle_bridge.yaml
  - name: mosaicker
    components:
      - component: mosaicker
        params: ../config/pcle/mosaicker.yaml
