# Geometry of a region's mosaic image (/mosaic/info, with each /mosaic/image).
# Mosaic frame mosaic_<region_id>: origin at the centre of the region's first frame,
# x along mosaic image columns (right), y along rows (down), z = x cross y.
# Units: metres, radians, seconds, except fields whose names end in a unit
# (_mm, _um, _mm_s, _px).

# stamp: the newest pCLE frame in the mosaic. frame_id: "mosaic_<region_id>".
std_msgs/Header header

# Region this mosaic belongs to.
string region_id

# Mosaic pixel size, micrometres per pixel (square pixels).
float64 um_per_pixel

# Size of the mosaic image (/mosaic/image), px.
uint32 width_px
uint32 height_px

# Where the first frame's centre (the mosaic frame origin) lies in the mosaic
# image, px: x = column, y = row.
float64 origin_x_px
float64 origin_y_px

# Size of the bounding box of all frames placed so far, micrometres.
float64 extent_x_um
float64 extent_y_um

# Number of pCLE frames blended into the mosaic.
uint64 frame_count

# True once origin_pose is known.
bool origin_pose_known
# T_C^I: pose of the mosaic frame origin in the camera frame (metres, unit
# quaternion). Meaningful only if origin_pose_known.
geometry_msgs/Pose origin_pose
