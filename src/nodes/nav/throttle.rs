//! [`LogThrottle`]: how `camrl_nav` logs a repeated failure (a bad message every tick, a
//! full queue) at most once per period per kind, with a count of what it suppressed.

use std::time::{Duration, Instant};

/// How often a repeated failure is logged.
pub(super) const LOG_PERIOD: Duration = Duration::from_secs(5);

/// Logs at most once per period per key, counting what it suppressed.
#[derive(Debug)]
pub(super) struct LogThrottle {
    period: Duration,
    last: Vec<(&'static str, Instant, u64)>,
}

impl LogThrottle {
    /// A throttle letting one message per key through every `period`.
    pub fn new(period: Duration) -> Self {
        Self {
            period,
            last: Vec::new(),
        }
    }

    /// `Some(suppressed since the last one)` when a message of `key` may be logged now.
    pub fn allow(&mut self, key: &'static str) -> Option<u64> {
        let now = Instant::now();
        match self.last.iter_mut().find(|(k, _, _)| *k == key) {
            None => {
                self.last.push((key, now, 0));
                Some(0)
            }
            Some((_, at, suppressed)) if now.duration_since(*at) >= self.period => {
                let n = *suppressed;
                *at = now;
                *suppressed = 0;
                Some(n)
            }
            Some((_, _, suppressed)) => {
                *suppressed += 1;
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_throttle_lets_one_message_per_period_through_and_counts_the_rest() {
        let mut t = LogThrottle::new(Duration::from_secs(3600));
        assert_eq!(t.allow("a"), Some(0));
        assert_eq!(t.allow("a"), None);
        assert_eq!(t.allow("a"), None);
        assert_eq!(t.allow("b"), Some(0));
        let mut t = LogThrottle::new(Duration::ZERO);
        assert_eq!(t.allow("a"), Some(0));
        assert_eq!(t.allow("a"), Some(0));
    }
}
