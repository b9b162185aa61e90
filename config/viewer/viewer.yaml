# The viewer (web page) and the AR overlay topics. Every key, its range and its default:
# build/bin/endoscan run viewer --list-params
viewer:
  ros__parameters:
    address: 127.0.0.1        # 0.0.0.0 serves the LAN
    port: 8080
    camera_rate_hz: 10.0      # the AR camera view to the browsers (JPEG)
    mosaic_rate_hz: 2.0
    cloud_rate_hz: 0.5        # the fused cloud, when it changed
    max_cloud_points: 200000  # per cloud sent to a browser
    jpeg_quality: 80
    overlay_size_mm: 6.0      # the pCLE frame's square on the marker's plane
    overlay_opacity: 0.85
    pattern: spiral           # a click's scan unless the page says otherwise
    width_mm: 1.5
    stats_period_s: 10.0
