# KeyDot-style asymmetric dot marker printed on the pCLE probe adapter (frame M).
# Shared by the simulator (endoscan::sim::Marker renders it) and the marker tracker
# (blob detection + EPnP). Frame M: origin at the plate centre, x_M right and y_M up in the
# drawing, +z_M out of the printed face; dots at z_M = 0. Black dots on a white plate.
#
# 11 dots, 3 of them larger. The layout has no symmetry (no rotation, reflection or scaling
# maps the pattern onto itself), and any 6 of the dots match the pattern in exactly one way
# under a similarity transform with 0.3 mm tolerance (tests/sim/test_stereo_render.cpp checks
# both). At 60 mm from a 835 px camera a 1 mm dot is about 14 px across.
#
# Keys (all required, no others allowed): name, plate_width_mm, plate_height_mm,
# dots: list of {x_mm, y_mm, diameter_mm}. Each dot must lie entirely on the plate, have a
# diameter in [0.2 mm, half the shorter plate side] and keep 0.3 mm of white to its neighbours.
name: keydot_probe_adapter
plate_width_mm: 10.0
plate_height_mm: 8.0
dots:
  - {x_mm: -3.6, y_mm: 2.6, diameter_mm: 1.6}
  - {x_mm: -1.2, y_mm: 2.9, diameter_mm: 1.0}
  - {x_mm: 1.5, y_mm: 2.5, diameter_mm: 1.0}
  - {x_mm: 3.7, y_mm: 2.8, diameter_mm: 1.0}
  - {x_mm: -2.6, y_mm: 0.3, diameter_mm: 1.0}
  - {x_mm: 0.2, y_mm: 0.8, diameter_mm: 1.6}
  - {x_mm: 3.3, y_mm: 0.0, diameter_mm: 1.0}
  - {x_mm: -3.8, y_mm: -2.5, diameter_mm: 1.0}
  - {x_mm: -0.9, y_mm: -1.9, diameter_mm: 1.0}
  - {x_mm: 1.6, y_mm: -2.8, diameter_mm: 1.6}
  - {x_mm: 3.9, y_mm: -2.2, diameter_mm: 1.0}
