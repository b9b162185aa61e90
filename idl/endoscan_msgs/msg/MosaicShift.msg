# Registration of one pCLE frame against the previous one (/mosaic/shift, 80 Hz).
# Mosaic frame mosaic_<region_id>: origin at the centre of the region's first frame,
# x along mosaic image columns (right), y along rows (down).
# Units: metres, radians, seconds, except fields whose names end in a unit
# (_mm, _um, _mm_s, _px).

# stamp: the pCLE frame's timestamp (from /pcle/image). frame_id: "mosaic_<region_id>".
std_msgs/Header header

# Region whose mosaic this frame belongs to.
string region_id

# Index of this pCLE frame in the region, from 0, counting valid and invalid frames.
uint64 frame_sequence

# Incremental shift of this frame's centre from the previous frame's, micrometres,
# mosaic frame axes. 0 when valid is false.
float64 dx_um
float64 dy_um

# Cumulative position of this frame's centre in the mosaic frame, micrometres.
# When valid is false: the last valid position.
float64 x_um
float64 y_um

# Normalised cross-correlation score of the match, -1..1.
float64 ncc

# True if the registration was accepted (score and overlap above threshold);
# consumers (the Kalman filter) must ignore shifts with valid == false.
bool valid

# True if x_um, y_um include a drift correction, i.e. are not just the sum of
# the increments dx_um, dy_um.
bool drift_corrected
