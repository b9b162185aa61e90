# The visual servo (/servo/path -> /PSM1/servo_cp through the safety supervisor). Every key
# is declared with its range in components/scan/component/visual_servo_component.cpp and
# depth_servo_shell.cpp; these are the defaults.
visual_servo:
  ros__parameters:
    mode: vs                    # vs: the paper's visual servoing on /probe/pose; km: kinematics only
    correction_time_constant_s: 0.2  # low-pass of the camera's correction of the kinematics (VS)
    contact_time_constant_s: 0.3     # the same during the local scan (the depth servo takes up what it moves along the axis)
    rate_hz: 100.0              # servo_cp commands per second
    # hand_eye_file, probe_tip_file: default config/calib/hand_eye.yaml, probe_tip.yaml of the source tree
    max_step_mm: 1.0            # largest end-effector translation per command
    max_step_deg: 2.0           # largest end-effector rotation per command
    max_penetration_mm: 2.0     # deepest below the path's deepest pose, along its probe axis
    outside_box: clamp          # clamp: slide along the workspace box; hold: send nothing
    box_margin_mm: 5.0          # the workspace box is the path's bounding box grown by this
    pose_timeout_ms: 100.0      # hold when /probe/pose is older
    tracking_timeout_ms: 200.0  # hold when the marker has not been tracked for this long
    measured_cp_timeout_ms: 50.0  # hold when /PSM1/measured_cp is older
    depth_servo: true           # in LOCAL, the depth along the probe axis from the pCLE images
    depth_target_indentation_um: 15.0  # depth dither peak to peak (the deep phase's indentation)
    depth_approach_speed_mm_s: 0.5     # advance while the pCLE frames are dark
    depth_max_search_mm: 1.5           # give up (no contact) after advancing this far
    depth_dither_hold_frames: 2        # pCLE frames each dither phase is held
    depth_arm_time_constant_s: 0.03    # the arm's servo lag the depth servo predicts through
    depth_frame_delay_frames: 1        # pCLE frames reach the depth servo this many frames late
    depth_noise_um: 3.0                # tip depth jitter the depth servo cannot see (the arm's)
    depth_measured_gain: 0.2           # per frame: the arm's measured insertion corrects the predicted depth (0: off)
    depth_jump_contrast_ratio: 0.7     # contrast below this fraction of the running one, twice: back off at once
    depth_dark_offset_dn: 6.0          # pCLE black level
    depth_texture_scale_px: 8.0        # texture contrast against its local level at this scale (ink, holes left out)
    stats_period_s: 10.0
