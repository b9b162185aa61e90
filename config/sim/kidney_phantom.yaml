# Default scenario: a kidney-like phantom covered with stained lens tissue paper (the paper's
# phantom), 75 mm in front of the laparoscope. Parameters of the `sim` component; every key is
# declared (with range) in components/sim/component/scenario.cpp.
sim:
  ros__parameters:
    tissue:
      texture: fibrous
      seed: 1
      distance_mm: 75.0
      tilt_deg: 20.0
      dome_height_mm: 8.0
      ripple_mm: 0.25
    psm:
      rcm_camera_mm: [20.0, 20.0, 10.0]
      error_seed: 1
      tip_beyond_ee_mm: 4.0
    pcle:
      port: 7100
      fov_um: 240.0
    rates:
      camera_hz: 25.0
      pcle_hz: 80.0
      psm_hz: 100.0
    time:
      real_time_factor: 1.0
