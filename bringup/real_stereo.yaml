# The host PC's stereo half on a real laparoscope: the camera driver and the surface.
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
