# The 3-D fusion (the fusion3d component): /mosaic/image + /mosaic/info + /surface/points -> /fusion/cloud.
# Every key, its range and its default: build/bin/endoscan run fusion3d --list-params
fusion3d:
  ros__parameters:
    stride_px: 1                  # every mosaic pixel a point (of /mosaic/image, the <= 2048 px preview)
    max_points_per_region: 250000 # ... unless the region has more pixels: the stride grows to keep within this
    min_intensity: 1              # 0 = never imaged
    neighbours: 8                 # surface points averaged into the plane a pixel is laid on
    max_gap_mm: 1.0               # no surface point this near: the pixel is off the surface
    max_incidence_deg: 75.0       # the probe's axis more oblique to the surface: not laid
    publish_rate_hz: 1.0          # /fusion/cloud at most this often, when something changed
    frame_id: camera              # until a surface names its frame
    export_dir: ""                # e.g. out/fusion: fusion.ply + fusion.pcd on stop; empty = off
    stats_period_s: 10.0
