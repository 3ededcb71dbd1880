//! Integration tests, built as one binary. Each module's purpose is on its line.

// Navigation core scenarios: stale/invalid/goal output rule, limits, frames, closed loop with the simulator.
mod nav_core;
// Training end to end on a tiny budget: loss, model file, resume.
mod train_smoke;
// ROS 2 over DDS: a Twist crosses two loopback-only participants on a resolved topic (5 s timeout).
#[cfg(feature = "ros")]
mod ros_pubsub;
