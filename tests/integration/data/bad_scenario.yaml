sim:
  ros__parameters:
    tissue:
      distance_mm: 250.0
