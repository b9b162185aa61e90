# The probe pose from the laparoscope (the marker_tracker component).
# Every key, its range and its default: build/bin/endoscan run marker_tracker --list-params
marker_tracker:
  ros__parameters:
    calibration_file: ""        # empty: the camera model from /stereo/{left,right}/camera_info
    use_stereo: false           # right image's dots refine the pose: no gain measured on the sim (README)
    min_dots: 5                 # fewer identified dots: no pose (EPnP needs 4)
    max_reprojection_px: 1.0    # RMS above this: no pose
    max_jump_mm: 10.0           # a pose this far from the last one (at 25 Hz) is refused
    max_jump_deg: 20.0
    max_coast_frames: 5         # failed frames the track survives (0.2 s at 25 Hz)
    # marker_file and probe_tip_file default to config/marker/keydot.yaml and
    # config/calib/probe_tip.yaml in the source tree.
