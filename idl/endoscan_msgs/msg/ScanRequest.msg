# A command to the scan executive (/scan/request): scan a tissue region with the
# pCLE probe, abort, (re)build the 3D surface, or start a new region.
# Units: metres, radians, seconds, except fields whose names end in a unit
# (_mm, _um, _mm_s, _px).

# stamp: when the request was made. frame_id: frame of target_point ("camera").
std_msgs/Header header

# Region the request is about, e.g. "r1"; its mosaic frame is "mosaic_<region_id>".
# Empty: the executive uses the current region (or names a new one on COMMAND_NEW_REGION).
string region_id

# How the target is given (target_mode).
uint8 TARGET_PIXEL = 0  # target_u_px, target_v_px on the left camera image
uint8 TARGET_POINT = 1  # target_point, a 3D point in the camera frame
# One of TARGET_*.
uint8 target_mode

# Target pixel on the left image (/stereo/left/image_raw), px: u = column, v = row,
# origin at the top-left pixel's centre. Used when target_mode == TARGET_PIXEL.
float64 target_u_px
float64 target_v_px

# Target point on the tissue surface, camera frame (left optical frame), metres.
# Used when target_mode == TARGET_POINT.
geometry_msgs/Point target_point

# Local scan pattern (pattern).
uint8 PATTERN_SPIRAL = 0  # Archimedean spiral
uint8 PATTERN_RASTER = 1  # raster lines with loading-unloading overshoot
# One of PATTERN_*.
uint8 pattern

# Scan width w, mm: raster = side of the square scanned, spiral = outer diameter.
float64 width_mm
# Line spacing delta_f, micrometres: between raster lines or spiral turns.
# 0 = default, half the pCLE field of view.
float64 line_spacing_um
# Point spacing delta_l, micrometres: between consecutive waypoints along the path.
# 0 = the planner's default.
float64 point_spacing_um
# Probe-tip speed along the local scan path, mm/s. 0 = the planner's default.
float64 speed_mm_s

# What to do (command).
uint8 COMMAND_START = 0        # scan region_id at the target with the pattern above
uint8 COMMAND_ABORT = 1        # stop the current scan and return to standby
uint8 COMMAND_RECONSTRUCT = 2  # (re)build the 3D surface from the stereo cameras
uint8 COMMAND_NEW_REGION = 3   # close the current region and begin region_id
# One of COMMAND_*.
uint8 command
