//! `tracking.joints`: how closely the robot's joints followed their references, judged from the
//! joint states alone, so it means the same for every plant and for a real servo driver.
//!
//! Each joint state names the reference it was measured under (`reference_seq`, the newest the
//! plant had applied); its error is `q − q_ref` of that reference, per joint. The states judged
//! are those stamped from the first regular reference that answers a setpoint to the last regular
//! reference (the window of `tracking.measured_path`), and whose reference is a regular one in
//! the log. The servo model's error is its lag; MuJoCo's adds gravity, the links' coupling and
//! the motors' torque limits (issue 33).
use std::collections::HashMap;

use rg_ipc::{JointReference, JointState};
use serde::Serialize;

use super::MessageLog;

/// Points kept in [`JointTracking::series`].
const SERIES_POINTS: usize = 400;

/// `tracking.joints`.
#[derive(Debug, Clone, Default, Serialize)]
pub struct JointTracking {
    /// Joint states judged.
    pub states: u64,
    /// Per joint, the largest `|q − q_ref|`, in the joint's unit (`joint_units`).
    pub max: Vec<f64>,
    /// Per joint, the root mean square of `q − q_ref`.
    pub rms: Vec<f64>,
    /// The joint with the largest `max`, from 1.
    pub worst: usize,
    /// That joint, `(t_s, q_ref, q)` at about 400 evenly spaced states; `t_s` on the path's
    /// clock (`tracking.path.series`'s), or from the first state judged in lock step.
    pub series: Vec<(f64, f64, f64)>,
}

/// The joint states of `n` joints stamped from the first regular reference that answers a
/// setpoint to the last regular reference (`None`: no such reference): the window that
/// `tracking.joints` and `tracking.measured_path` judge.
pub(super) fn measured_states<'a>(
    n: usize,
    rec: &'a MessageLog,
    regular: &[(JointReference, u64)],
) -> Option<impl Iterator<Item = &'a JointState>> {
    let first = regular.iter().find(|(r, _)| r.setpoint_seq > 0)?.0.cycle_start_ns;
    let last = regular.last()?.0.cycle_start_ns;
    Some(rec.states.iter().filter(move |s| s.joint_count as usize == n && (first..=last).contains(&s.stamp_ns)))
}

/// [`JointTracking`] of `rec`'s states against its `regular` references (`None`: no state
/// judged).
pub fn joint_tracking(n: usize, rec: &MessageLog, regular: &[(JointReference, u64)]) -> Option<JointTracking> {
    let by_seq: HashMap<u64, &JointReference> = regular.iter().map(|(r, _)| (r.seq, r)).collect();
    let judged: Vec<(u64, &[f64], &[f64])> = measured_states(n, rec, regular)?
        .filter_map(|s| by_seq.get(&s.reference_seq).map(|r| (s.stamp_ns, &r.q_ref[..n], &s.q[..n])))
        .collect();
    let t0 = rec.path_clock.map_or(judged.first()?.0, |c| c.t0_ns);
    let (mut max, mut sum_sq) = (vec![0.0f64; n], vec![0.0f64; n]);
    for (_, q_ref, q) in &judged {
        for i in 0..n {
            let e = q[i] - q_ref[i];
            max[i] = max[i].max(e.abs());
            sum_sq[i] += e * e;
        }
    }
    let worst = (0..n).fold(0, |w, i| if max[i] > max[w] { i } else { w });
    let every = (judged.len() / SERIES_POINTS).max(1);
    let series = judged
        .iter()
        .step_by(every)
        .map(|&(at, q_ref, q)| (at.saturating_sub(t0) as f64 * 1e-9, q_ref[worst], q[worst]))
        .collect();
    let count = judged.len() as f64;
    Some(JointTracking {
        states: judged.len() as u64,
        rms: sum_sq.iter().map(|s| (s / count).sqrt()).collect(),
        max,
        worst: worst + 1,
        series,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference(seq: u64, at: u64, q: [f64; 2]) -> (JointReference, u64) {
        let mut r = JointReference { seq, setpoint_seq: seq, cycle_start_ns: at, ..JointReference::default() };
        r.q_ref[..2].copy_from_slice(&q);
        (r, at)
    }

    fn state(stamp_ns: u64, reference_seq: u64, q: [f64; 2]) -> JointState {
        let mut s = JointState { joint_count: 2, stamp_ns, reference_seq, ..JointState::default() };
        s.q[..2].copy_from_slice(&q);
        s
    }

    /// Each state is judged against the reference it names, not the newest one, and states
    /// outside the window or naming an unknown reference are left out.
    #[test]
    fn each_state_is_judged_against_the_reference_it_names() {
        let regular = [reference(1, 100, [0.0, 0.0]), reference(2, 200, [1.0, 0.0]), reference(3, 300, [2.0, 0.0])];
        let rec = MessageLog {
            states: vec![
                state(50, 1, [9.0, 9.0]),   // before the window
                state(150, 1, [0.0, 0.1]),  // e = (0, 0.1)
                state(250, 1, [0.5, 0.0]),  // still under reference 1: e = (0.5, 0)
                state(260, 7, [9.0, 9.0]),  // an unknown reference
                state(300, 3, [2.0, -0.3]), // e = (0, -0.3)
                state(400, 3, [9.0, 9.0]),  // after the window
            ],
            ..MessageLog::default()
        };
        let t = joint_tracking(2, &rec, &regular).expect("judged");
        assert_eq!(t.states, 3);
        assert_eq!(t.max, vec![0.5, 0.3]);
        let rms = |v: [f64; 3]| (v.iter().map(|e| e * e).sum::<f64>() / 3.0).sqrt();
        assert!((t.rms[0] - rms([0.0, 0.5, 0.0])).abs() < 1e-15 && (t.rms[1] - rms([0.1, 0.0, 0.3])).abs() < 1e-15);
        assert_eq!(t.worst, 1);
        let (at, q_ref, q) = t.series[1];
        assert!((at - 100e-9).abs() < 1e-20 && (q_ref, q) == (0.0, 0.5), "{:?}", t.series);
    }

    #[test]
    fn no_state_no_figure() {
        let regular = [reference(1, 100, [0.0, 0.0])];
        assert!(joint_tracking(2, &MessageLog::default(), &regular).is_none());
    }
}
