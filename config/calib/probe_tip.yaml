# endoscan probe-tip calibration: probe tip D (looking along +z_D) in marker frame M.
# Transforms follow ROS/tf: T_a_b maps coordinates in frame b into frame a.
# translation_m in metres, rotation_xyzw a unit quaternion [x, y, z, w].
T_marker_tip: {translation_m: [-0.00018657828918177414, -0.013512111299043367, -0.016277107476579154], rotation_xyzw: [0, 0.90630778703664994, -0.42261826174069939, 0]}
# Poses used, and the RMS distance (mm) of each pose's tip from the pivot point.
samples: 12
residual_mm_rms: 0.18031841123388673
method: "pivot+design"
created: "2026-12-12T20:42:35Z"
