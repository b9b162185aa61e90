# A second tissue: cellular gastric mucosa on a flatter, wider surface, a little farther away.
sim:
  ros__parameters:
    tissue:
      texture: cellular
      seed: 3
      distance_mm: 85.0
      tilt_deg: 10.0
      dome_height_mm: 5.0
      ripple_mm: 0.3
      size_x_mm: 45.0
    psm:
      rcm_camera_mm: [-20.0, 15.0, 10.0]
      error_seed: 3
