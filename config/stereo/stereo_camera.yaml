# A real stereo laparoscope (the stereo_camera component). Pick one source.kind:
#   two_devices      source.left / source.right: V4L2 devices (/dev/video0), indices or URLs
#   side_by_side     source.left: one capture, left half | right half
#   line_interlaced  source.left: one capture, even rows left, odd rows right
#   video_files      source.left / source.right: a recorded session (source.loop to repeat)
# Every key, its range and its default: build/bin/endoscan run stereo_camera --list-params
stereo_camera:
  ros__parameters:
    source:
      kind: two_devices
      left: /dev/video0
      right: /dev/video1
      width_px: 720         # asked of live cameras; 0 = the device's default
      height_px: 576
    rate_hz: 25.0
    retry_period_s: 1.0     # a missing or dropped camera is retried, never fatal
    calibration_file: config/calib/stereo.yaml   # from `endoscan calibrate stereo`
