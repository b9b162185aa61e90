# The endomicroscope frame server -> /pcle/image (the pcle_bridge component).
# Every key, its range and its default: build/bin/endoscan run pcle_bridge --list-params
pcle_bridge:
  ros__parameters:
    host: "127.0.0.1"       # frame server's IPv4 address or name: the endomicroscope PC, or the sim
    port: 7100              # its TCP port; the sim's scenarios serve on 7100 (pcle.port)
    frame_id: "pcle"        # frame_id of the published images
    reconnect_min_s: 0.1    # first retry after a failed connect or a lost server; doubles per failure ...
    reconnect_max_s: 2.0    # ... up to this; a successful connect resets it to the minimum
    idle_timeout_s: 3.0     # no byte for this long (240 frames at 80 Hz) counts as a lost server; 0 = never
    stats_period_s: 10.0    # one-line summary (frames, rate, gaps, errors) this often
