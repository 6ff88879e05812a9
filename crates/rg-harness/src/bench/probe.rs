//! The OS floor: a thread that does nothing but sleep on the controller's absolute-deadline
//! clock ([`rg_rt::clock::PeriodicClock`]) at the same rate, with the same pinning, priority,
//! memory locking and timer slack, and records its wake-up lateness. Run alongside the
//! controller, it shows what the OS gives any periodic thread at that moment.
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use rg_rt::clock::PeriodicClock;
use rg_rt::stats::LatencyHistogram;

/// What the probe recorded.
#[derive(Debug)]
pub struct ProbeResult {
    /// Wake-up lateness.
    pub wakeup: LatencyHistogram,
    /// `(wake time, lateness)` of every cycle, ns.
    pub series: Vec<(u64, i64)>,
    /// Periods skipped.
    pub overruns: u64,
}

/// A running probe.
pub struct Probe {
    stop: Arc<AtomicBool>,
    handle: JoinHandle<ProbeResult>,
}

impl Probe {
    /// Start a probe at `rate_hz` with the controller's rules: pinned to `cpu`, SCHED_FIFO
    /// `fifo_priority` (0: normal), memory locked if `lock_memory` (each silently skipped when
    /// refused, as the controller warns and continues).
    pub fn start(rate_hz: f64, cpu: Option<usize>, fifo_priority: i32, lock_memory: bool, expected_s: f64) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let handle = std::thread::spawn(move || {
            let _ = rg_rt::sched::set_timer_slack_ns(1);
            if let Some(c) = cpu {
                let _ = rg_rt::sched::pin_to_core(c);
            }
            if fifo_priority > 0 {
                let _ = rg_rt::sched::set_fifo(fifo_priority);
            }
            if lock_memory {
                let _ = rg_rt::sched::lock_memory();
            }
            let mut wakeup = LatencyHistogram::new();
            let mut series = Vec::with_capacity((rate_hz * (expected_s + 5.0)) as usize);
            let mut clock = PeriodicClock::new(Duration::from_secs_f64(1.0 / rate_hz));
            while !flag.load(Ordering::Relaxed) {
                let tick = clock.wait();
                let late = tick.lateness_ns();
                wakeup.record_signed(late);
                series.push((tick.woke_ns, late));
            }
            ProbeResult { wakeup, series, overruns: clock.overruns() }
        });
        Self { stop, handle }
    }

    /// Stop it and collect what it recorded.
    pub fn finish(self) -> ProbeResult {
        self.stop.store(true, Ordering::Relaxed);
        self.handle.join().unwrap_or_else(|_| ProbeResult {
            wakeup: LatencyHistogram::new(),
            series: Vec::new(),
            overruns: 0,
        })
    }
}
