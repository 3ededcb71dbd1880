//! Value ranges and the one out-of-range error: how every layer states the valid values of a
//! configuration field and reports a value outside them (the nav core's fields, the
//! lookahead's, the action space's, a ROS parameter's).
//!
//! Below every other layer (it imports nothing of the crate), so that a range written once —
//! e.g. [`crate::nav::NavConfig::MAX_SPEED`] — can be checked by the layer that owns the
//! field and shown or checked by the layers that carry it (the node's parameter table, its
//! README table) without a second copy that could disagree.

use std::fmt;

/// An interval of valid `f64` values; each end open or closed, `±∞` allowed. NaN is never
/// inside.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Lower bound.
    pub min: f64,
    /// Upper bound.
    pub max: f64,
    /// Whether `min` itself is excluded.
    pub min_open: bool,
    /// Whether `max` itself is excluded.
    pub max_open: bool,
}

impl Range {
    /// `(0, ∞)`: a positive finite quantity.
    pub const POSITIVE: Range = Range::open(0.0, f64::INFINITY);
    /// `[0, ∞)`: a non-negative finite quantity.
    pub const NON_NEGATIVE: Range = Range::closed_open(0.0, f64::INFINITY);

    /// `[min, max]`.
    pub const fn closed(min: f64, max: f64) -> Self {
        Range {
            min,
            max,
            min_open: false,
            max_open: false,
        }
    }

    /// `(min, max]`: e.g. a strictly positive quantity with a ceiling.
    pub const fn open_closed(min: f64, max: f64) -> Self {
        Range {
            min,
            max,
            min_open: true,
            max_open: false,
        }
    }

    /// `[min, max)`: e.g. a finite quantity with a floor, `[1, ∞)`.
    pub const fn closed_open(min: f64, max: f64) -> Self {
        Range {
            min,
            max,
            min_open: false,
            max_open: true,
        }
    }

    /// `(min, max)`: e.g. a positive finite quantity, `(0, ∞)`.
    pub const fn open(min: f64, max: f64) -> Self {
        Range {
            min,
            max,
            min_open: true,
            max_open: true,
        }
    }

    /// Whether `value` is inside (NaN is not).
    pub fn contains(&self, value: f64) -> bool {
        let above = if self.min_open {
            value > self.min
        } else {
            value >= self.min
        };
        let below = if self.max_open {
            value < self.max
        } else {
            value <= self.max
        };
        above && below
    }

    /// Whether the interval holds any value at all (`min ≤ max`, `<` with an open end).
    pub fn is_valid(&self) -> bool {
        if self.min.is_nan() || self.max.is_nan() {
            return false;
        }
        if self.min_open || self.max_open {
            self.min < self.max
        } else {
            self.min <= self.max
        }
    }

    /// `Ok` when `value` is inside, else the [`RangeError`] naming `name`.
    pub fn check(&self, name: &'static str, value: f64) -> Result<(), RangeError> {
        if self.contains(value) {
            Ok(())
        } else {
            Err(RangeError {
                name,
                value,
                range: *self,
            })
        }
    }
}

/// A bound as documentation writes it: integers without a fraction, `∞` for infinity.
fn fmt_bound(v: f64) -> String {
    if v.is_infinite() {
        if v > 0.0 { "∞" } else { "-∞" }.to_string()
    } else if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{v:.0}")
    } else {
        format!("{v}")
    }
}

impl fmt::Display for Range {
    /// `[0.01, 10]`, `(0, 10]`, `(0, ∞]`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}{}, {}{}",
            if self.min_open { '(' } else { '[' },
            fmt_bound(self.min),
            fmt_bound(self.max),
            if self.max_open { ')' } else { ']' }
        )
    }
}

/// A value outside its field's range (NaN included).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("`{name}` = {value} is out of range {range}")]
pub struct RangeError {
    /// The field or parameter.
    pub name: &'static str,
    /// The offending value.
    pub value: f64,
    /// Its valid range.
    pub range: Range,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn open_and_closed_ends_and_nan() {
        let r = Range::open_closed(0.0, 10.0);
        assert!(!r.contains(0.0) && r.contains(1e-9) && r.contains(10.0) && !r.contains(10.5));
        assert!(!r.contains(f64::NAN));
        let c = Range::closed(0.01, 10.0);
        assert!(c.contains(0.01) && !c.contains(0.0));
        let inf = Range::open_closed(0.0, f64::INFINITY);
        assert!(inf.contains(f64::INFINITY));
        assert_eq!(
            (r.to_string(), c.to_string(), inf.to_string()),
            ("(0, 10]".into(), "[0.01, 10]".into(), "(0, ∞]".into())
        );
        assert!(r.is_valid() && !Range::open_closed(1.0, 1.0).is_valid());
        assert!(Range::closed(1.0, 1.0).is_valid() && !Range::closed(f64::NAN, 1.0).is_valid());
    }

    #[test]
    fn the_error_names_the_field_value_and_range() {
        let e = Range::open_closed(0.0, 10.0)
            .check("max_speed", -1.0)
            .unwrap_err();
        assert_eq!(e.to_string(), "`max_speed` = -1 is out of range (0, 10]");
        assert_eq!(Range::closed(0.0, 1.0).check("x", 0.5), Ok(()));
    }
}
