//! The IPC floor: a raw iceoryx2 ping-pong over the project's own services and payloads.
//!
//! `rg-harness echo --instance I` is a trivial process in the controller's place: it blocks on
//! `setpoint_ready`, takes the newest `Setpoint` and answers at once with a `JointReference`
//! carrying its `seq` — no kinematics, no checks, no joint state. It stamps `cycle_start_ns`
//! when it wakes and the other three once the setpoint is in, so its wake-up and its receive
//! are the same hops as the controller's. The pinger ([`ping_until`]) runs in the harness during
//! the triggered phase, beside the live stream: once a period a little longer than the
//! setpoints' (so that the two streams' phases sweep through each other), publish a setpoint,
//! notify, block on `reference_ready`, receive the answer; [`super::hops::apart`] then keeps
//! each stream's round trips that the other stayed clear of.
//! Same payload sizes (136 B out, 168 B back), same service settings, same wake-up path (both
//! sides wait with `ports::wait_for_event`, the `ppoll` and drain the controller's and the
//! harness's waits use), same machine, same moments, same neighbouring processes (the
//! controller's plant runs through both): triggered round trip minus this is what the
//! controller adds.
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context as _;
use rg_ipc::ports::{self, Services};
use rg_ipc::{JointReference, ServiceNames, Setpoint};
use rg_rt::clock::monotonic_ns;

use super::hops::Trip;

/// Run the echo side until SIGINT/SIGTERM, pinned to `cpu` if given (the controller's rule).
pub fn echo(instance: &str, cpu: Option<usize>) -> anyhow::Result<()> {
    let names = ServiceNames::new(instance)?;
    if let Some(c) = cpu {
        let _ = rg_rt::sched::pin_to_core(c);
    }
    rg_rt::signal::install_termination_handler().context("installing the signal handler")?;
    ports::quiet_logs();
    let _ = rg_rt::sched::set_timer_slack_ns(1);
    let node = ports::open_node(&format!("rg-echo.{instance}")).context("creating the node")?;
    let services = Services::open(&node, &names).context("opening the services")?;
    let setpoint_sub = ports::subscriber(&services.setpoint, Services::SETPOINT_BUFFER)?;
    let setpoint_ready = ports::listener(&services.setpoint_ready)?;
    let reference_pub = ports::publisher(&services.reference)?;
    let reference_ready = ports::notifier(&services.reference_ready)?;
    let mut r = JointReference::default();
    while !rg_rt::signal::termination_requested() {
        ports::wait_for_event(&setpoint_ready, Duration::from_millis(10));
        let woke = monotonic_ns();
        if let Some(sp) = ports::newest(&setpoint_sub) {
            r.seq += 1;
            r.setpoint_seq = sp.seq;
            r.setpoint_stamp_ns = sp.stamp_ns;
            r.cycle_start_ns = woke;
            r.inputs_ns = monotonic_ns();
            r.step_done_ns = r.inputs_ns;
            r.publish_ns = r.inputs_ns;
            let _ = ports::send(&reference_pub, r);
            let _ = reference_ready.notify();
        }
    }
    Ok(())
}

/// Ping the echo on `instance` once a `period` (on an absolute-deadline clock, so both sides
/// are asleep when a ping arrives, as in the triggered phase) until `stop` is set: each
/// answered ping as a trip, setpoint published → answer received (its stamp is its send time).
pub fn ping_until(instance: &str, period: Duration, stop: &AtomicBool) -> anyhow::Result<Vec<Trip>> {
    let names = ServiceNames::new(instance)?;
    let node = ports::open_node(&format!("rg-ping.{instance}")).context("creating the node")?;
    let services = Services::open(&node, &names).context("opening the services")?;
    let setpoint_pub = ports::publisher(&services.setpoint)?;
    let setpoint_ready = ports::notifier(&services.setpoint_ready)?;
    let reference_sub = ports::subscriber(&services.reference, Services::RECORD_BUFFER)?;
    let reference_ready = ports::listener(&services.reference_ready)?;
    let up_by = Instant::now() + Duration::from_secs(20);
    {
        use iceoryx2::prelude::PortFactory as _;
        while services.reference.dynamic_config().number_of_publishers() == 0
            || services.setpoint.dynamic_config().number_of_subscribers() == 0
        {
            anyhow::ensure!(Instant::now() < up_by, "the echo process did not come up within 20 s");
            std::thread::sleep(Duration::from_millis(2));
        }
    }
    let mut trips = Vec::new();
    let mut seq = 0u64;
    // A few unmeasured pings first: the first exchanges map the peers' segments.
    let warm_up = 20;
    let mut clock = rg_rt::clock::PeriodicClock::new(period);
    while !stop.load(Ordering::Relaxed) {
        clock.wait();
        seq += 1;
        let sent = monotonic_ns();
        ports::send(&setpoint_pub, Setpoint::new(seq, sent, &[0.0, 0.0])).context("ping")?;
        let _ = setpoint_ready.notify();
        let by = Instant::now() + Duration::from_secs(5);
        'answer: loop {
            ports::wait_for_event(&reference_ready, Duration::from_millis(5));
            while let Ok(Some(r)) = reference_sub.receive() {
                if r.setpoint_seq == seq {
                    let got = monotonic_ns();
                    if seq > warm_up {
                        trips.push((sent, sent, *r, got));
                    }
                    break 'answer;
                }
            }
            anyhow::ensure!(Instant::now() < by, "no answer to ping {seq} within 5 s");
        }
    }
    Ok(trips)
}
