# endoscan hand-eye calibration (eye-to-hand: camera fixed, marker on the instrument).
# Transforms follow ROS/tf: T_a_b maps coordinates in frame b into frame a.
# translation_m in metres, rotation_xyzw a unit quaternion [x, y, z, w].
# T_ee_marker: marker M in the PSM end-effector frame E (PSM1).
T_ee_marker: {translation_m: [0.00091961836345604855, -0.0032712196407377611, -0.015761070697374625], rotation_xyzw: [0.012739166491847101, 0.90891294979007364, -0.41623976247624872, 0.02143416606066818]}
# T_camera_base: PSM1_base B in the left camera's optical frame C.
T_camera_base: {translation_m: [0.019668967411124439, 0.020209226342041472, 0.0096577000551894224], rotation_xyzw: [0.97831496542660012, -0.010891622515725868, 0.14432901319533967, -0.14815646098427346]}
# Poses used, and the RMS misfit of T_C^B * T_B^E_i * T_E^M against T_C^M_i.
samples: 12
residual_trans_mm_rms: 0.16631302456061767
residual_rot_deg_rms: 1.0928522909026912
method: "tsai"
created: "2026-12-12T20:42:22Z"
