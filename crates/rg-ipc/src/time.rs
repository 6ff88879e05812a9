//! Monotonic time, typed, after embassy-time's `Instant` and `Duration`: every time in the
//! contract is CLOCK_MONOTONIC nanoseconds of this machine (one machine: shared memory), and
//! these types say which numbers are instants and which are spans. A wire field carries
//! [`Instant::as_ns`]; the controller's cycle works in the types.
use core::ops::Sub;

/// A CLOCK_MONOTONIC instant, in nanoseconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Instant(u64);

/// A span of time, in nanoseconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Duration(u64);

impl Instant {
    /// The instant `ns` nanoseconds after the clock's zero.
    pub const fn from_ns(ns: u64) -> Self {
        Self(ns)
    }

    /// Nanoseconds after the clock's zero, as the wire carries it.
    pub const fn as_ns(self) -> u64 {
        self.0
    }

    /// The time from `earlier` to `self`; zero when `earlier` is later (a stamp may be, the
    /// clock is not).
    pub const fn saturating_since(self, earlier: Instant) -> Duration {
        Duration(self.0.saturating_sub(earlier.0))
    }

    /// `self − d`, the clock's zero at the least.
    pub const fn saturating_sub(self, d: Duration) -> Instant {
        Instant(self.0.saturating_sub(d.0))
    }

    /// `self + d`, the last instant at the most.
    pub const fn saturating_add(self, d: Duration) -> Instant {
        Instant(self.0.saturating_add(d.0))
    }
}

impl Duration {
    /// No time.
    pub const ZERO: Duration = Duration(0);

    /// `ns` nanoseconds.
    pub const fn from_ns(ns: u64) -> Self {
        Self(ns)
    }

    /// `ms` milliseconds (a configuration's unit), truncated to whole nanoseconds.
    pub fn from_ms(ms: f64) -> Self {
        Self((ms * 1e6) as u64)
    }

    /// Nanoseconds.
    pub const fn as_ns(self) -> u64 {
        self.0
    }

    /// Seconds, as `ns × 1e-9` (the cycle's arithmetic on times).
    pub fn as_secs_f64(self) -> f64 {
        self.0 as f64 * 1e-9
    }
}

/// `later − earlier`; `earlier` must not be later (as with `u64` subtraction).
impl Sub for Instant {
    type Output = Duration;
    fn sub(self, earlier: Instant) -> Duration {
        Duration(self.0 - earlier.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn instants_and_spans() {
        let (a, b) = (Instant::from_ns(1_000), Instant::from_ns(4_500));
        assert_eq!((b - a).as_ns(), 3_500);
        assert_eq!(a.saturating_since(b), Duration::ZERO);
        assert_eq!(a.saturating_add(Duration::from_ns(3_500)), b);
        assert_eq!(a.saturating_sub(Duration::from_ns(5_000)), Instant::from_ns(0));
        assert_eq!(Duration::from_ms(2.5).as_ns(), 2_500_000);
        assert_eq!(Duration::from_ns(1_500_000).as_secs_f64(), 1_500_000.0 * 1e-9);
    }
}
