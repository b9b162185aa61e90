# Stop or release all robot motion (/safety/stop, reliable, transient local).
# Units: metres, radians, seconds, except fields whose names end in a unit
# (_mm, _um, _mm_s, _px).

# stamp: when the stop was raised or released. frame_id: unused (empty).
std_msgs/Header header

# True = stop: no motion command may be sent while any source holds a stop.
# False = release the stop held by this source.
bool active

# Who raised or released it (node name, or "user").
string source

# Human-readable reason.
string reason
