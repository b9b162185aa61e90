# The probe pose Kalman filter (the pose_filter component): /probe/camera_pose_with_covariance
# (25 Hz) + /mosaic/shift (80 Hz) + /mosaic/info (the region's T_C^I) -> /probe/pose (camera frame).
# Every key, its range and its default: build/bin/endoscan run pose_filter --list-params
pose_filter:
  ros__parameters:
    fusion: "sequential"               # camera + pCLE in one step: "sequential" (measured better) or "averaged" (the paper's)
    accel_psd_translation: 2.0e-8      # Q: white-acceleration density of the position, m^2/s^3 (probe at ~1 mm/s)
    accel_psd_rotation: 3.0e-5         # Q: the same for the Euler angles, rad^2/s^3
    camera_position_sd_m: 5.0e-5       # R_c when a camera pose comes without covariance: 0.05 mm per axis
    camera_orientation_sd_rad: 0.005235987755982988  # R_c likewise: 0.3 deg per Euler angle
    pcle_position_sd_m: 2.0e-6         # R_p: the mosaic's in-plane position, 2 um per axis
    estimate_pcle_offset: true         # two extra states for the mosaic's drift and T_C^I origin error; false: the paper's 12
    pcle_offset_initial_sd_m: 5.0e-5   # that offset's sd when a region starts, m
    pcle_offset_psd: 1.0e-11           # its random walk, m^2/s (about 3 um of drift per s^0.5)
    pcle_gate_sigma: 8.0               # a pCLE innovation beyond this many sd is a mosaic jump: the offset takes it up, the position stays (0: off)
    initial_velocity_sd_mps: 0.002     # velocity sd at the first camera pose, m/s
    initial_rate_sd_radps: 0.05        # Euler rate sd at the first camera pose, rad/s
    window_s: 0.5                      # late measurements up to this old are replayed in stamp order; older: rejected, counted
    pair_tolerance_s: 0.00625          # averaged fusion only: camera and pCLE this close share a step (half the 80 Hz period)
    max_prediction_s: 0.5              # no estimate further past the newest measurement; a longer camera gap restarts the filter
    rate_hz: 100.0                     # /probe/pose rate, 80-1000 Hz
    stale_after_s: 0.25                # /probe/pose stops (the servo's watchdog holds) when the newest camera pose is older
    stats_period_s: 10.0               # one-line summary (rate, accepted, late replayed, rejected) this often
