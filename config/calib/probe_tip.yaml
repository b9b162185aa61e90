# endoscan probe-tip calibration: probe tip D (looking along +z_D) in marker frame M.
# Transforms follow ROS/tf: T_a_b maps coordinates in frame b into frame a.
# translation_m in metres, rotation_xyzw a unit quaternion [x, y, z, w].
T_marker_tip: {translation_m: [-1.2312775343992752e-05, -0.013083913551842793, -0.01554015874379689], rotation_xyzw: [0, 0.90630778703664994, -0.42261826174069939, 0]}
# Poses used, and the RMS distance (mm) of each pose's tip from the pivot point.
samples: 11
residual_mm_rms: 0.010966081299159299
method: "divot-pivot+design"
created: "2026-12-13T05:01:27Z"
