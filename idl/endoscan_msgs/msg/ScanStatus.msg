# State of the scan executive (/scan/status, 10 Hz and on every change).
# Units: metres, radians, seconds, except fields whose names end in a unit
# (_mm, _um, _mm_s, _px).

# stamp: when the status was produced. frame_id: unused (empty).
std_msgs/Header header

# Executive state, one of:
#   IDLE            waiting for a request
#   RECONSTRUCTING  building the 3D surface from the stereo cameras
#   STANDBY         probe held at the standby pose, ready for a target
#   GLOBAL          global trajectory: standby -> scan start pose, normal to the surface
#   LOCAL           local scan (raster or spiral) in contact, mosaicking
#   RETURNING       moving back to the standby pose
#   DONE            region scanned; mosaic complete
#   STOPPED         aborted by a request or by /safety/stop (see message)
#   FAULT           error; robot commands stopped (see message)
string state

# Region being scanned; empty if none.
string region_id

# Index (from 0) of the waypoint being tracked in the current trajectory.
uint32 waypoint_index
# Number of waypoints in the current trajectory; 0 if there is none.
uint32 waypoint_count

# Progress of the current state's work, 0..1.
float64 progress_fraction
# Fraction of the planned scan area covered by the mosaic so far, 0..1.
float64 coverage_fraction

# True when the probe is in contact with the tissue (pCLE frames usable).
bool in_contact

# Human-readable detail; for STOPPED and FAULT the reason.
string message
