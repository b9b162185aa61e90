# The host PC's camera half on a real laparoscope: the camera driver, the surface and the probe
# marker tracker (which also wants config/calib/probe_tip.yaml: `endoscan calibrate probe-tip`).
# Calibrate first (writes config/calib/stereo.yaml; see README, "Stereo"):
#   build/bin/endoscan calibrate stereo --left 'calib/left*.png' --right 'calib/right*.png' \
#       --board 9x6 --square-mm 2.5 --out config/calib/stereo.yaml
# then, from the repository root:  build/bin/endoscan launch bringup/real_stereo.yaml
processes:
  - name: stereo_camera
    respawn: true
    components:
      - component: stereo_camera
        params: ../config/stereo/stereo_camera.yaml
  - name: stereo_reconstruction
    respawn: true
    components:
      - component: stereo_reconstruction
        params: ../config/stereo/stereo_reconstruction.yaml
        parameters: {calibration_file: config/calib/stereo.yaml}
  - name: marker_tracker
    respawn: true
    components:
      - component: marker_tracker
        params: ../config/marker/marker_tracker.yaml
        parameters: {calibration_file: config/calib/stereo.yaml}
