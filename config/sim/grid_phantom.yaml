# The printed grid phantom with holes (the paper's accuracy experiment): a flat plate of known
# geometry, tilted toward the camera. The grid is sim::GridConfig's default (1 mm pitch, 0.1 mm
# lines, 0.2 mm holes at the squares' centres), which `endoscan evaluate mosaic-accuracy` takes
# as the truth (GridLayout): its 2 mm raster (+ the 240 um view) crosses >= 2 lines each way.
sim:
  ros__parameters:
    tissue:
      texture: grid
      flat: true
      distance_mm: 70.0
      tilt_deg: 25.0
    psm:
      error_seed: 2
