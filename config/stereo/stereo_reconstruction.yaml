# The surface from the stereo laparoscope (the stereo_reconstruction component).
# Every key, its range and its default: build/bin/endoscan run stereo_reconstruction --list-params
stereo_reconstruction:
  ros__parameters:
    method: elas            # elas | sgbm
    preset: robotics        # ELAS parameter set: robotics | middlebury
    disp_min: 0
    disp_max: 127           # px; 127 covers the tissue down to 33 mm at 5 mm baseline
    threads: 2
    calibration_file: ""    # empty: rectify from /stereo/{left,right}/camera_info
    reconstruct_on_start: true
    surface:
      stride_px: 4
      normal_radius_m: 0.002
      depth_min_m: 0.01
      depth_max_m: 0.30
