//! Plane geometry shared by every layer: the vector type, angles and the swept-segment
//! distance that decides collisions.
//!
//! Everything is `f64`, SI units, in whatever frame the caller names (world frame in the
//! simulator, agent-centric frame in the policy).

mod angle;
mod contact;
mod limits;
mod segment;

pub use angle::{heading_of, wrap_angle};
pub use contact::time_to_contact;
pub use limits::{cap_speed, limit_accel, limit_velocity};
pub use segment::{point_segment_distance, swept_min_distance};

/// A 2-D vector or point, metres (or m/s for velocities).
pub type Vec2 = nalgebra::Vector2<f64>;

/// Builds a [`Vec2`] without naming nalgebra at the call site.
#[inline]
pub fn vec2(x: f64, y: f64) -> Vec2 {
    Vec2::new(x, y)
}
