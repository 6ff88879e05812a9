//! Which of a cycle's allocations are a connection's and which are steady-state ones.
//!
//! iceoryx2 allocates a few dozen times, once, in the first send or receive that meets a
//! (re)connected peer. A cycle's allocations count as *connection* allocations when a
//! connection event (reported by the caller) happened within [`CONNECTION_WINDOW`] cycles
//! before or after it, and as *steady-state* allocations otherwise; the look-back is why steady
//! ones are judged `CONNECTION_WINDOW` cycles late. Fixed-size state, no allocation.

/// Cycles before and after a connection event whose allocations are connection allocations:
/// 256 ms at 1 kHz. A peer restarted after `kill -9` can swap its predecessor's ports for its
/// own with no change in the counts; the event is then its first sample, which can come well
/// after the ports that made iceoryx2 allocate: 16 cycles were too few under a loaded VM (one
/// steady-state allocation in the harness-kill test, at 4 test threads beside cargo-mutants).
pub const CONNECTION_WINDOW: usize = 256;

/// The running judgement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AllocationJudge {
    /// Cycles left in the forward window of the last event (open at start-up).
    window: usize,
    /// Allocations of the last cycles not yet judged, a ring.
    unjudged: [u64; CONNECTION_WINDOW],
    slot: usize,
    steady: u64,
    connection: u64,
    first_steady_cycle: Option<u64>,
}

impl Default for AllocationJudge {
    fn default() -> Self {
        Self::new()
    }
}

impl AllocationJudge {
    /// Nothing judged yet; the first cycles count as the start-up connections'.
    pub const fn new() -> Self {
        Self {
            window: CONNECTION_WINDOW,
            unjudged: [0; CONNECTION_WINDOW],
            slot: 0,
            steady: 0,
            connection: 0,
            first_steady_cycle: None,
        }
    }

    /// Cycle `cycle` allocated `allocated` times; `event`: a connection event happened in it.
    pub fn record(&mut self, cycle: u64, allocated: u64, event: bool) {
        if event {
            self.connection += self.unjudged.iter().sum::<u64>();
            self.unjudged = [0; CONNECTION_WINDOW];
            self.window = CONNECTION_WINDOW;
        }
        let mut judge_later = 0;
        if self.window > 0 {
            self.connection += allocated;
            self.window -= 1;
        } else {
            judge_later = allocated;
        }
        let evicted = core::mem::replace(&mut self.unjudged[self.slot], judge_later);
        self.slot = (self.slot + 1) % CONNECTION_WINDOW;
        if evicted > 0 && self.first_steady_cycle.is_none() {
            self.first_steady_cycle = Some(cycle.saturating_sub(CONNECTION_WINDOW as u64));
        }
        self.steady += evicted;
    }

    /// At the end: what is still unjudged counts as steady-state.
    pub fn finish(&mut self) {
        self.steady += self.unjudged.iter().sum::<u64>();
        self.unjudged = [0; CONNECTION_WINDOW];
    }

    /// Steady-state allocations judged so far (must stay 0).
    pub fn steady(&self) -> u64 {
        self.steady
    }

    /// Connection allocations so far.
    pub fn connection(&self) -> u64 {
        self.connection
    }

    /// About where the first steady-state allocation happened (cycle number).
    pub fn first_steady_cycle(&self) -> Option<u64> {
        self.first_steady_cycle
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn allocations_near_an_event_are_the_connections_and_others_steady() {
        let mut j = AllocationJudge::new();
        let mut cycle = 0;
        let mut run = |j: &mut AllocationJudge, n: usize, alloc_at: Option<usize>, event_at: Option<usize>| {
            for k in 0..n {
                cycle += 1;
                j.record(cycle, u64::from(alloc_at == Some(k)), event_at == Some(k));
            }
        };
        const W: usize = CONNECTION_WINDOW;
        run(&mut j, 5, Some(0), None); // start-up window
        run(&mut j, 2 * W, None, None);
        assert_eq!((j.connection(), j.steady()), (1, 0));
        // An allocation W - 1 cycles before an event: looked back at, a connection's.
        run(&mut j, W + 1, Some(0), Some(W - 1));
        run(&mut j, 2 * W, None, None);
        assert_eq!((j.connection(), j.steady()), (2, 0));
        // Far from any event: steady, judged late.
        run(&mut j, 5, Some(0), None);
        assert_eq!(j.steady(), 0, "not judged yet");
        run(&mut j, CONNECTION_WINDOW, None, None);
        assert_eq!(j.steady(), 1);
        assert!(j.first_steady_cycle().is_some());
        run(&mut j, 3, Some(2), None);
        j.finish();
        assert_eq!((j.connection(), j.steady()), (2, 2));
    }
}
