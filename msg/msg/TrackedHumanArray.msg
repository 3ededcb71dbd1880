# All humans tracked at one instant. An empty list means no humans (valid);
# no message within the node's input timeout means the tracks are stale.

# Stamp of the tracker's estimate; frame_id is the frame of positions and velocities.
std_msgs/Header header
camrl_msgs/TrackedHuman[] humans
