# One tracked human, in the frame of the enclosing TrackedHumanArray's header.

# Track id, stable for as long as the tracker follows this human.
uint64 id
# Position of the body centre, m.
geometry_msgs/Point position
# Velocity, m/s (z ignored by camrl).
geometry_msgs/Vector3 velocity
# Body radius, m. <= 0: unknown; the node uses its human radius parameter.
float32 radius
# Track confidence in [0, 1].
float32 confidence
# True while the tracker predicts this human without a measurement.
bool is_occluded
