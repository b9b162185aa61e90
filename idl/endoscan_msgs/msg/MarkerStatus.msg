# How the marker tracker fared on one left image (/probe/marker_status, every image).
# Units: metres, radians, seconds, except fields whose names end in a unit
# (_mm, _um, _mm_s, _px, _ms).

# stamp: the image's stamp. frame_id: the camera frame (`camera`).
std_msgs/Header header

# Tracker state, one of:
# tracking        pose published (dots followed from the last frame)
# reacquired      pose published (marker identified afresh)
# no_marker       no marker found in the image
# too_few_dots    marker seen, too few dots for a trustworthy pose
# ambiguous       the dots fit two poses (or two identifications) nearly equally
# high_residual   the pose does not explain the dots (reprojection too large)
# jump            the pose moved implausibly far from the last one
# bad_image       wrong encoding or size (see message)
# not_initialised no calibration yet (camera_info or calibration_file)
string state

# True when /probe/marker_pose and /probe/camera_pose were published for this image.
bool pose_valid

# Dots the pose was computed from, and the marker's dot count.
uint32 dots_used
uint32 dots_total

# RMS reprojection error of the used dots, pixels (0 when no pose).
float64 reprojection_rms_px

# True when the right image's dots refined the pose.
bool used_stereo

# Time spent on this image, milliseconds.
float64 processing_ms

# Human-readable detail: why there is no pose, and what to check.
string message
