# Everything on one machine. For now the simulated twin alone (the perception, mosaicking and
# autonomy components join it as they land); watch it with
#   build/bin/endoscan topic hz /stereo/left/image_raw
#   build/bin/endoscan topic echo /PSM1/operating_state
environment:
  ROS_LOCALHOST_ONLY: "1"
processes:
  - name: sim
    components:
      - component: sim
        params: ../config/sim/kidney_phantom.yaml
