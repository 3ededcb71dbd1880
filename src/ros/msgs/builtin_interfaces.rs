//! `builtin_interfaces`: [`Time`] and [`Duration`], with conversions to nanoseconds and
//! `std::time`.

use serde::{Deserialize, Serialize};

use super::ros_message;

const NANOS_PER_SEC: i64 = 1_000_000_000;

/// `builtin_interfaces/msg/Time`: a point in time (ROS time: system or simulated).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize,
)]
pub struct Time {
    /// Seconds since the epoch of the clock (Unix epoch for system time).
    pub sec: i32,
    /// Nanoseconds within the second, `0..1_000_000_000`.
    pub nanosec: u32,
}
ros_message!(Time, "builtin_interfaces", "Time");

/// `builtin_interfaces/msg/Duration`: a signed span of time.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize,
)]
pub struct Duration {
    /// Whole seconds (floor; negative for negative durations).
    pub sec: i32,
    /// Nanoseconds added to `sec`, `0..1_000_000_000`.
    pub nanosec: u32,
}
ros_message!(Duration, "builtin_interfaces", "Duration");

/// Splits nanoseconds into (floor seconds, nanoseconds), saturating at the `i32` range.
fn split_nanos(nanos: i64) -> (i32, u32) {
    let sec = nanos.div_euclid(NANOS_PER_SEC);
    let nanosec = nanos.rem_euclid(NANOS_PER_SEC);
    match i32::try_from(sec) {
        // `rem_euclid` of a positive modulus lies in `0..1e9`, so the cast is exact.
        Ok(sec) => (sec, nanosec as u32),
        Err(_) if sec < 0 => (i32::MIN, 0),
        Err(_) => (i32::MAX, (NANOS_PER_SEC - 1) as u32),
    }
}

impl Time {
    /// From nanoseconds since the epoch (saturating outside the `i32` seconds range).
    pub fn from_nanos(nanos: i64) -> Self {
        let (sec, nanosec) = split_nanos(nanos);
        Self { sec, nanosec }
    }

    /// Nanoseconds since the epoch.
    pub fn to_nanos(self) -> i64 {
        i64::from(self.sec) * NANOS_PER_SEC + i64::from(self.nanosec)
    }

    /// Seconds since the epoch as a float.
    pub fn as_secs_f64(self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }

    /// The current system (wall-clock) time.
    pub fn now_system() -> Self {
        Self::from(std::time::SystemTime::now())
    }

    /// Whether this is the zero time, which ROS uses for "unset" stamps.
    pub fn is_zero(self) -> bool {
        self.sec == 0 && self.nanosec == 0
    }

    /// `self - earlier` in seconds (negative when `earlier` is later).
    pub fn seconds_since(self, earlier: Time) -> f64 {
        (self.to_nanos() - earlier.to_nanos()) as f64 * 1e-9
    }
}

impl From<std::time::SystemTime> for Time {
    fn from(t: std::time::SystemTime) -> Self {
        let nanos = match t.duration_since(std::time::UNIX_EPOCH) {
            Ok(d) => i64::try_from(d.as_nanos()).unwrap_or(i64::MAX),
            Err(e) => -i64::try_from(e.duration().as_nanos()).unwrap_or(i64::MAX),
        };
        Self::from_nanos(nanos)
    }
}

impl Duration {
    /// From nanoseconds (saturating outside the `i32` seconds range).
    pub fn from_nanos(nanos: i64) -> Self {
        let (sec, nanosec) = split_nanos(nanos);
        Self { sec, nanosec }
    }

    /// From seconds as a float (rounded to the nanosecond).
    pub fn from_secs_f64(secs: f64) -> Self {
        Self::from_nanos((secs * 1e9).round() as i64)
    }

    /// Nanoseconds, negative for negative durations.
    pub fn to_nanos(self) -> i64 {
        i64::from(self.sec) * NANOS_PER_SEC + i64::from(self.nanosec)
    }

    /// Seconds as a float.
    pub fn as_secs_f64(self) -> f64 {
        self.to_nanos() as f64 * 1e-9
    }
}

impl From<std::time::Duration> for Duration {
    fn from(d: std::time::Duration) -> Self {
        Self::from_nanos(i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_nanos_round_trip_and_negative_floor() {
        let t = Time::from_nanos(1_700_000_123_456_789_012);
        assert_eq!((t.sec, t.nanosec), (1_700_000_123, 456_789_012));
        assert_eq!(t.to_nanos(), 1_700_000_123_456_789_012);
        let d = Duration::from_nanos(-1);
        assert_eq!((d.sec, d.nanosec), (-1, 999_999_999));
        assert_eq!(d.to_nanos(), -1);
        assert_eq!(Duration::from_secs_f64(-1.5).to_nanos(), -1_500_000_000);
    }

    #[test]
    fn time_saturates_outside_i32_seconds() {
        assert_eq!(Time::from_nanos(i64::MAX).sec, i32::MAX);
        assert_eq!(
            Time::from_nanos(i64::MIN),
            Time {
                sec: i32::MIN,
                nanosec: 0
            }
        );
    }

    #[test]
    fn system_time_converts_from_the_unix_epoch() {
        let t = Time::from(std::time::UNIX_EPOCH + std::time::Duration::new(5, 7));
        assert_eq!(t, Time { sec: 5, nanosec: 7 });
        assert!((Time::now_system().as_secs_f64() - 1.7e9).abs() < 1e9);
        assert!((t.seconds_since(Time { sec: 4, nanosec: 7 }) - 1.0).abs() < 1e-12);
    }
}
