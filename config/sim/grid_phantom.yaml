# The printed grid phantom with holes (the paper's accuracy experiment): a flat plate of known
# geometry, tilted toward the camera.
sim:
  ros__parameters:
    tissue:
      texture: grid
      flat: true
      distance_mm: 70.0
      tilt_deg: 25.0
    psm:
      error_seed: 2
