//! The hops of one triggered round trip, and the same hops of the echo floor.
//!
//! A round trip is `harness sends → controller wakes → inputs taken in → step done →
//! reference published → harness has it`, read off the stamps the messages carry
//! (`Setpoint::stamp_ns` and the harness's own send time;
//! `JointReference::{cycle_start_ns, inputs_ns, step_done_ns, publish_ns}`; the harness's
//! receive time), all CLOCK_MONOTONIC on one machine:
//! * `send_lateness`: the setpoint's nominal stamp → really sent (the harness's own timer
//!   lateness; the floor stamps when it sends, so 0 there). Not part of the round trip;
//! * `wake`: sent → the controller's cycle starts (notify, the kernel's wake-up, the wait's
//!   return);
//! * `take`: cycle start → inputs taken in (every setpoint that arrived, received through
//!   iceoryx2 and offered to the stream, which checks it; the newest joint state received);
//! * `step`: inputs taken in → step done (the stream, the step, limits, checks);
//! * `publish`: step done → `publish_ns` (the reference filled in and stamped);
//! * `return`: `publish_ns` → the harness has it (the send, the notify, the harness's wake);
//! * `round_trip`: sent → the harness has it, the sum; what the floor's ping-pong measures.
//!
//! The echo (`rg-harness echo`) stamps `cycle_start_ns` when it wakes and
//! `inputs_ns = step_done_ns = publish_ns` once it took the setpoint, so its `take` is its
//! receive (one setpoint, no state) and its `step` and `publish` are 0. A peer that leaves
//! `inputs_ns` at 0 (it was a reserved word) has its receive counted in `step` and `take` 0.
use std::collections::BTreeMap;

use rg_ipc::JointReference;
use rg_rt::stats::{LatencyHistogram, Percentiles};
use serde::Serialize;

use crate::live::{self, MessageLog};

/// One answered setpoint: `(stamp_ns, sent_ns, reference, received_ns)`.
pub type Trip = (u64, u64, JointReference, u64);

/// A run's first answers to each setpoint ([`live::first_answers`]) as trips, each setpoint's
/// send time looked up by its stamp in [`MessageLog::sent`].
pub fn trips_of_run(rec: &MessageLog) -> Vec<Trip> {
    let sent: BTreeMap<u64, u64> = rec.sent.iter().map(|s| (s.stamp_ns, s.sent_ns)).collect();
    live::first_answers(rec)
        .filter_map(|(r, received)| sent.get(&r.setpoint_stamp_ns).map(|&s| (r.setpoint_stamp_ns, s, *r, *received)))
        .collect()
}

/// The trips of `a` that no trip of `b` comes within `guard_ns` of: `a`'s `[sent, received]`
/// widened by `guard_ns` on both sides overlaps no `[sent, received]` of `b`. For two streams
/// of round trips interleaved on one machine, each measured only where the other was not
/// running (`apart(a, b, g)` and `apart(b, a, g)` drop the same pairs).
pub fn apart<'a>(a: &'a [Trip], b: &[Trip], guard_ns: u64) -> Vec<&'a Trip> {
    let mut spans: Vec<(u64, u64)> = b.iter().map(|t| (t.1, t.3)).collect();
    spans.sort_unstable();
    // reach[i]: the latest end among the first i + 1 spans by start.
    let reach: Vec<u64> = spans
        .iter()
        .scan(0, |r, &(_, end)| {
            *r = end.max(*r);
            Some(*r)
        })
        .collect();
    a.iter()
        .filter(|t| {
            let (from, to) = (t.1.saturating_sub(guard_ns), t.3.saturating_add(guard_ns));
            match spans.partition_point(|&(start, _)| start <= to) {
                0 => true,
                n => reach[n - 1] < from,
            }
        })
        .collect()
}

/// Per-hop histograms of the answered setpoints.
#[derive(Debug, Default)]
pub struct Hops {
    /// Nominal stamp → sent.
    pub send_lateness: LatencyHistogram,
    /// Sent → cycle start.
    pub wake: LatencyHistogram,
    /// Cycle start → inputs taken in.
    pub take: LatencyHistogram,
    /// Inputs taken in → step done.
    pub step: LatencyHistogram,
    /// Step done → published.
    pub publish: LatencyHistogram,
    /// Published → received.
    pub return_: LatencyHistogram,
    /// Sent → received.
    pub round_trip: LatencyHistogram,
}

/// [`Hops`] as percentiles, for the report.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct HopPercentiles {
    /// Nominal stamp → sent (the harness's lateness; not in the round trip).
    pub send_lateness: Percentiles,
    /// Sent → cycle start.
    pub wake: Percentiles,
    /// Cycle start → inputs taken in.
    pub take: Percentiles,
    /// Inputs taken in → step done.
    pub step: Percentiles,
    /// Step done → published.
    pub publish: Percentiles,
    /// Published → received.
    pub r#return: Percentiles,
    /// Sent → received.
    pub round_trip: Percentiles,
}

impl Hops {
    /// Record the hops of reference `r`, received at `received_ns`, answering a setpoint sent
    /// at `sent_ns` with stamp `stamp_ns`.
    pub fn record(&mut self, stamp_ns: u64, sent_ns: u64, r: &JointReference, received_ns: u64) {
        self.send_lateness.record(sent_ns.saturating_sub(stamp_ns));
        self.wake.record(r.cycle_start_ns.saturating_sub(sent_ns));
        // Not stamped (0): the receive is counted in `step`.
        let inputs_ns = if r.inputs_ns == 0 { r.cycle_start_ns } else { r.inputs_ns };
        self.take.record(inputs_ns.saturating_sub(r.cycle_start_ns));
        self.step.record(r.step_done_ns.saturating_sub(inputs_ns));
        self.publish.record(r.publish_ns.saturating_sub(r.step_done_ns));
        self.return_.record(received_ns.saturating_sub(r.publish_ns));
        self.round_trip.record(received_ns.saturating_sub(sent_ns));
    }

    /// The hops of `trips`.
    pub fn of_trips<'a>(trips: impl IntoIterator<Item = &'a Trip>) -> Self {
        let mut hops = Self::default();
        for (stamp_ns, sent_ns, r, received_ns) in trips {
            hops.record(*stamp_ns, *sent_ns, r, *received_ns);
        }
        hops
    }

    /// The percentiles of every hop.
    pub fn percentiles(&self) -> HopPercentiles {
        HopPercentiles {
            send_lateness: self.send_lateness.percentiles(),
            wake: self.wake.percentiles(),
            take: self.take.percentiles(),
            step: self.step.percentiles(),
            publish: self.publish.percentiles(),
            r#return: self.return_.percentiles(),
            round_trip: self.round_trip.percentiles(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each hop is the difference of consecutive stamps; only a setpoint's first answer counts;
    /// a reference without `inputs_ns` counts its receive in `step`.
    #[test]
    fn hops_split_the_round_trip() {
        let r = |seq, stamp, inputs_ns| JointReference {
            seq,
            setpoint_seq: 1,
            setpoint_stamp_ns: stamp,
            cycle_start_ns: 1_300,
            inputs_ns,
            step_done_ns: 1_800,
            publish_ns: 1_900,
            ..JointReference::default()
        };
        let p50s = |inputs_ns| {
            let rec = MessageLog {
                sent: vec![live::Sent { stamp_ns: 1_000, sent_ns: 1_100, visible_ns: 1_150 }],
                references: vec![(r(1, 1_000, inputs_ns), 2_400), (r(2, 1_000, inputs_ns), 9_999)],
                first_setpoint_ns: 1_000,
                ..MessageLog::default()
            };
            let p = Hops::of_trips(&trips_of_run(&rec)).percentiles();
            assert_eq!(p.round_trip.count, 1);
            [p.send_lateness, p.wake, p.take, p.step, p.publish, p.r#return, p.round_trip].map(|x| x.p50)
        };
        assert_eq!(p50s(1_450), [100, 200, 150, 350, 100, 500, 1_300]);
        assert_eq!(p50s(0), [100, 200, 1, 500, 100, 500, 1_300]); // 0, recorded as the histogram's 1 ns
    }

    /// A trip is kept only if no trip of the other stream comes within the guard of it, on
    /// either side, whatever order the other stream's trips come in.
    #[test]
    fn apart_keeps_the_trips_the_other_stream_stays_clear_of() {
        let t = |sent, received| (sent, sent, JointReference::default(), received);
        let a = [t(1_000, 1_100), t(2_000, 2_100), t(3_000, 3_100), t(4_000, 4_100), t(5_000, 5_100)];
        // Overlaps the 2nd; ends 40 before the 3rd; starts 40 after the 4th; a long one
        // listed first that covers the 5th.
        let b = [t(4_900, 5_300), t(2_050, 2_060), t(2_900, 2_960), t(4_140, 4_200)];
        let sent = |v: Vec<&Trip>| v.iter().map(|t| t.1).collect::<Vec<_>>();
        assert_eq!(sent(apart(&a, &b, 0)), [1_000, 3_000, 4_000]);
        assert_eq!(sent(apart(&a, &b, 50)), [1_000]);
        assert_eq!(sent(apart(&b, &a, 50)), Vec::<u64>::new());
        assert_eq!(sent(apart(&a, &[], 50)), [1_000, 2_000, 3_000, 4_000, 5_000]);
    }
}
