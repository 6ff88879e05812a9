//! An absolute-deadline periodic clock.
//!
//! Deadlines are `start + k·T` exactly: each is computed from the previous *deadline*, not from
//! when the thread woke, so lateness never accumulates into drift. The only drift is
//! CLOCK_MONOTONIC's own (it is slewed by NTP, never stepped). Waiting is
//! `clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)`, optionally followed by a busy spin for the
//! last `spin` nanoseconds (0 by default: on a shared machine a spinner steals the other core).
//!
//! **Overruns.** If, when [`PeriodicClock::wait`] is called, the next deadline has already
//! passed (the previous cycle overran it), the clock skips to the first deadline still in the
//! future and counts the skipped periods, as ros2_control does. It never runs a burst of late
//! cycles to catch up.
use core::time::Duration;

/// CLOCK_MONOTONIC now, in nanoseconds.
#[inline]
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// What one [`monotonic_ns`] costs on this machine, ns: the least mean of 16 runs of 1000
/// calls (about 0.5 ms; for start-up, to say what a cycle's phase stamps cost).
pub fn stamp_cost_ns() -> f64 {
    const CALLS: u64 = 1000;
    (0..16)
        .map(|_| {
            let start = monotonic_ns();
            let mut sink = 0u64;
            for _ in 0..CALLS {
                sink = sink.wrapping_add(core::hint::black_box(monotonic_ns()));
            }
            core::hint::black_box(sink);
            (monotonic_ns() - start) as f64 / CALLS as f64
        })
        .fold(f64::INFINITY, f64::min)
}

/// Sleep until CLOCK_MONOTONIC reaches `deadline_ns` (absolute), resuming after signals.
#[inline]
pub fn sleep_until_ns(deadline_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: `ts` is a valid timespec; the remaining-time pointer may be null with TIMER_ABSTIME.
        let rc =
            unsafe { libc::clock_nanosleep(libc::CLOCK_MONOTONIC, libc::TIMER_ABSTIME, &ts, core::ptr::null_mut()) };
        if rc != libc::EINTR {
            return;
        }
    }
}

/// One wake-up of the clock.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tick {
    /// Cycle number, from 1.
    pub cycle: u64,
    /// The programmed deadline.
    pub deadline_ns: u64,
    /// When the thread actually woke.
    pub woke_ns: u64,
    /// Periods skipped just before this tick because the previous cycle overran.
    pub skipped: u64,
}

impl Tick {
    /// Wake-up lateness `woke − deadline` (what cyclictest measures), ≥ 0 but for clock noise.
    pub fn lateness_ns(&self) -> i64 {
        self.woke_ns as i64 - self.deadline_ns as i64
    }
}

/// The next deadline not in the past: from `candidate` (the previous deadline + `period`), skip
/// whole periods while `now ≥` it. Returns the deadline and the number of periods skipped.
#[inline]
pub fn advance(candidate_ns: u64, now_ns: u64, period_ns: u64) -> (u64, u64) {
    if now_ns < candidate_ns || period_ns == 0 {
        return (candidate_ns, 0);
    }
    let skipped = (now_ns - candidate_ns) / period_ns + 1;
    (candidate_ns + skipped * period_ns, skipped)
}

/// A period in nanoseconds, at least 1.
fn period_ns(period: Duration) -> u64 {
    period.as_nanos().max(1) as u64
}

/// A fixed-rate clock with absolute deadlines.
#[derive(Debug, Clone)]
pub struct PeriodicClock {
    period_ns: u64,
    spin_ns: u64,
    next_ns: u64,
    cycle: u64,
    overruns: u64,
    longest_skip: u64,
}

impl PeriodicClock {
    /// A clock whose first deadline is one period from now.
    pub fn new(period: Duration) -> Self {
        Self::starting_at(period, monotonic_ns() + period_ns(period))
    }

    /// A clock whose first deadline is `first_deadline_ns`.
    pub fn starting_at(period: Duration, first_deadline_ns: u64) -> Self {
        Self {
            period_ns: period_ns(period),
            spin_ns: 0,
            next_ns: first_deadline_ns,
            cycle: 0,
            overruns: 0,
            longest_skip: 0,
        }
    }

    /// Busy-wait the last `spin` before each deadline (after sleeping until `deadline − spin`).
    pub fn with_spin(mut self, spin: Duration) -> Self {
        self.spin_ns = (spin.as_nanos() as u64).min(self.period_ns);
        self
    }

    /// The period.
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }

    /// Periods skipped so far.
    pub fn overruns(&self) -> u64 {
        self.overruns
    }

    /// The longest run of periods skipped at once.
    pub fn longest_skip(&self) -> u64 {
        self.longest_skip
    }

    /// Wait for the next deadline (skipping those already past) and return the tick.
    pub fn wait(&mut self) -> Tick {
        self.wait_warming(|_| {})
    }

    /// [`PeriodicClock::wait`], calling `warm(deadline_ns)` when the spin starts (with a spin
    /// set; else never): work that readies the caches for the deadline.
    pub fn wait_warming(&mut self, warm: impl FnOnce(u64)) -> Tick {
        let (deadline, skipped) = advance(self.next_ns, monotonic_ns(), self.period_ns);
        self.overruns += skipped;
        self.longest_skip = self.longest_skip.max(skipped);
        if self.spin_ns > 0 {
            sleep_until_ns(deadline.saturating_sub(self.spin_ns));
            warm(deadline);
            while monotonic_ns() < deadline {
                core::hint::spin_loop();
            }
        } else {
            sleep_until_ns(deadline);
        }
        let woke_ns = monotonic_ns();
        self.next_ns = deadline + self.period_ns;
        self.cycle += 1;
        Tick { cycle: self.cycle, deadline_ns: deadline, woke_ns, skipped }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn advance_skips_whole_periods() {
        assert_eq!(advance(1000, 999, 100), (1000, 0));
        assert_eq!(advance(1000, 1000, 100), (1100, 1));
        assert_eq!(advance(1000, 1099, 100), (1100, 1));
        assert_eq!(advance(1000, 1350, 100), (1400, 4));
    }

    #[test]
    fn deadlines_are_exact_multiples_of_the_period() {
        // No timing is asserted: only that deadlines are start + k·T (plus skips) and that the
        // thread never woke before its deadline.
        let period = Duration::from_micros(500);
        let start = monotonic_ns() + 1_000_000;
        let mut clock = PeriodicClock::starting_at(period, start);
        let mut k = 0;
        for _ in 0..40 {
            let t = clock.wait();
            k += t.skipped;
            assert_eq!(t.deadline_ns, start + k * 500_000, "cycle {}", t.cycle);
            assert!(t.woke_ns >= t.deadline_ns);
            k += 1;
        }
        assert_eq!(clock.overruns(), k - 40);
    }

    #[test]
    fn an_overrun_is_skipped_not_burst() {
        let period = Duration::from_millis(1);
        let mut clock = PeriodicClock::new(period);
        let first = clock.wait();
        std::thread::sleep(Duration::from_millis(5)); // overrun by ≥ 4 periods
        let second = clock.wait();
        assert!(second.skipped >= 4, "{second:?}");
        assert!(second.deadline_ns > first.deadline_ns + 4 * 1_000_000);
        assert_eq!(clock.overruns(), second.skipped);
    }
}
