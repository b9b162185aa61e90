# The pCLE mosaic (the mosaicker component): /pcle/image -> /mosaic/shift, /mosaic/image, /mosaic/info.
# Every key, its range and its default: build/bin/endoscan run mosaicker --list-params
mosaicker:
  ros__parameters:
    region_id: "region_0"       # first region; a ScanRequest COMMAND_NEW_REGION starts the next
    fov_um: 240.0               # field of view across the frame width: 0.8 um/px on 300 px
    frame_width_px: 300         # other sizes are rejected (MosaicShift valid = false)
    frame_height_px: 300
    drift_correction: true      # register against earlier frames where the path comes back
    max_shift_px: 40.0          # farther from the predicted motion: a jump, rejected
    lost_search_px: 60          # search radius for the first frame after an unusable one
    lost_min_ncc: 0.7           # ... and the NCC it needs (weaker peaks after a gap are mostly false)
    camera_offset_frames: 2000  # registered frames the mosaic-minus-camera offset averages over (25 s at 80 Hz)
    camera_gate_um: 100.0       # a frame registered farther from the camera's track (+ offset) is placed on it
    camera_pull: 0.02           # ... one within it moves by this share toward it (time constant 0.6 s at 80 Hz)
    camera_max_lag_ms: 150.0    # the camera's track is extrapolated at most this far past its newest pose
    max_frame_gap_ms: 50.0      # a frame this much after the previous one counts as after a lost one
    edge_coherence: 1.5         # above 1: off; 0.6: a frame that one-dimensional is a lone edge, registered across it only
    min_ncc: 0.5                # lower NCC peak: low confidence, rejected
    search_px: 24               # search radius around the prediction (80 Hz, up to ~3 mm/s)
    dark_mean_dn: 12.0          # darker frames are out of contact
    image_max_px: 2048          # /mosaic/image is downscaled by an integer factor to this per side
    image_rate_hz: 5.0          # /mosaic/image + /mosaic/info, only when something changed
    origin_pose_max_age_s: 0.1  # /probe/camera_pose this close to the region's first frame sets its origin
    image_rotation_deg: 0.0     # R_D^I: the image's rotation about the probe axis (horizontal line scan)
    save_dir: ""                # e.g. "/tmp/mosaics": PNG + YAML per closed region; empty = off
    stats_period_s: 10.0        # one-line summary (frames, valid %, cost) this often
