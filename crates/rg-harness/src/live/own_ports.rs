//! The harness's own ports on a run's services: the setpoint publishers, and the subscribers
//! that take in every reference, state and telemetry sample.
use std::time::Duration;

use anyhow::Context as _;
use rg_ipc::ports::{self, Services};
use rg_ipc::{ControllerTelemetry, JointReference, JointState, Setpoint};
use rg_rt::clock::monotonic_ns;

use super::{MessageLog, Sent};

pub(crate) struct Ports {
    pub(crate) services: Services,
    pub(crate) setpoint_pub: iceoryx2::port::publisher::Publisher<ports::Ipc, Setpoint, ()>,
    /// A second commanding source, for `--inject second_source`.
    pub(crate) second_pub: Option<iceoryx2::port::publisher::Publisher<ports::Ipc, Setpoint, ()>>,
    pub(crate) setpoint_ready: iceoryx2::port::notifier::Notifier<ports::Ipc>,
    pub(crate) reference_sub: iceoryx2::port::subscriber::Subscriber<ports::Ipc, JointReference, ()>,
    pub(crate) state_sub: iceoryx2::port::subscriber::Subscriber<ports::Ipc, JointState, ()>,
    pub(crate) telemetry_sub: iceoryx2::port::subscriber::Subscriber<ports::Ipc, ControllerTelemetry, ()>,
    pub(crate) reference_ready: iceoryx2::port::listener::Listener<ports::Ipc>,
}

impl Ports {
    /// The run's services on `node` with room for `capacity`, and the harness's ports on them (`second_source`: a
    /// second setpoint publisher, for `--inject second_source`).
    pub(crate) fn open(
        node: &iceoryx2::node::Node<ports::Ipc>,
        names: &rg_ipc::ServiceNames,
        capacity: ports::Capacity,
        second_source: bool,
    ) -> anyhow::Result<Self> {
        let services = Services::open_with(node, names, capacity).context("opening the services")?;
        Ok(Self {
            setpoint_pub: ports::publisher(&services.setpoint)?,
            second_pub: if second_source { Some(ports::publisher(&services.setpoint)?) } else { None },
            setpoint_ready: ports::notifier(&services.setpoint_ready)?,
            reference_sub: ports::subscriber(&services.reference, Services::RECORD_BUFFER)?,
            state_sub: ports::subscriber(&services.state, Services::RECORD_BUFFER)?,
            telemetry_sub: ports::subscriber(&services.telemetry, Services::RECORD_BUFFER)?,
            reference_ready: ports::listener(&services.reference_ready)?,
            services,
        })
    }

    /// Wait up to `timeout` for a reference event, then take everything that arrived.
    pub(crate) fn drain(&self, rec: &mut MessageLog, timeout: Duration) {
        // Precise to µs (iceoryx2 0.9.3's `timed_wait_all` overslept by milliseconds here, which
        // delayed every setpoint of a triggered run, where no reference comes between two).
        ports::wait_for_event(&self.reference_ready, timeout);
        while let Ok(Some(s)) = self.reference_sub.receive() {
            rec.references.push((*s, monotonic_ns()));
        }
        while let Ok(Some(s)) = self.state_sub.receive() {
            rec.states.push(*s);
        }
        while let Ok(Some(s)) = self.telemetry_sub.receive() {
            rec.telemetry.push(*s);
        }
    }

    pub(crate) fn send_setpoint(&self, rec: &mut MessageLog, seq: u64, target: &[f64]) -> anyhow::Result<()> {
        self.send_raw(rec, Setpoint::new(seq, monotonic_ns(), target))
    }

    pub(crate) fn send_second(&self, sp: Setpoint) -> anyhow::Result<()> {
        if let Some(p) = &self.second_pub {
            ports::send(p, sp).context("publishing a second source's setpoint")?;
            let _ = self.setpoint_ready.notify();
        }
        Ok(())
    }

    pub(crate) fn send_raw(&self, rec: &mut MessageLog, sp: Setpoint) -> anyhow::Result<()> {
        if rec.first_setpoint_ns == 0 {
            rec.first_setpoint_ns = sp.stamp_ns;
        }
        rec.setpoints_sent += 1;
        let sent_ns = monotonic_ns();
        ports::send(&self.setpoint_pub, sp).context("publishing a setpoint")?;
        rec.sent.push(Sent { stamp_ns: sp.stamp_ns, sent_ns, visible_ns: monotonic_ns() });
        let _ = self.setpoint_ready.notify();
        Ok(())
    }
}
