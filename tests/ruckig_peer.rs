//! The smooth target (`rg_core::smooth_target`) against Ruckig, the reference for time-optimal
//! jerk-limited motion: on rest-to-rest moves its arrival is within 5 % of Ruckig's duration
//! for the same bounds (measured: 0.94–1.0013 of it; the short moves gain up to 2.3 periods on
//! the continuous optimum, as finite differences allow), a translation on the straight line and
//! a rotation on the geodesic, the bounds on their norms.
//!
//! Ruckig is the PyPI `ruckig` package, in a virtual environment the test makes under
//! `target/` on first use (as `tests/python_peer.rs` does).
use std::process::Command;

use rg_core::kinematics::Kinematics;
use rg_core::limits::brake::StepBounds;
use rg_core::planar::Planar;
use rg_core::smooth_target::{SmoothTarget, TaskBounds};
use rg_core::task::PoseTask;
use rg_core::Vector;

mod common;

/// The Ruckig wheel (the PyPI release of 2026-07).
const RUCKIG: &str = "ruckig==0.19.4";

const PERIOD: f64 = 1e-3;

/// One rest-to-rest move: distance (m or rad) and the velocity, acceleration and jerk bounds.
#[derive(Debug, Clone, Copy)]
struct Move {
    distance: f64,
    bounds: [f64; 3],
    angular: bool,
}

const FRANKA_LINEAR: [f64; 3] = [1.7, 13.0, 6500.0];
const FRANKA_ANGULAR: [f64; 3] = [2.5, 25.0, 12_500.0];

fn moves() -> Vec<Move> {
    let linear = |distance, bounds| Move { distance, bounds, angular: false };
    let angular = |distance, bounds| Move { distance, bounds, angular: true };
    vec![
        linear(0.005, FRANKA_LINEAR),
        linear(0.02, FRANKA_LINEAR),
        linear(0.1, FRANKA_LINEAR),
        linear(0.5, FRANKA_LINEAR),
        // config/panda.toml's speed: long cruise
        linear(0.3, [0.5, 13.0, 6500.0]),
        // a gentle arm: the jerk phases dominate
        linear(0.05, [0.2, 1.0, 10.0]),
        angular(0.05, FRANKA_ANGULAR),
        angular(0.5, FRANKA_ANGULAR),
        angular(2.0, FRANKA_ANGULAR),
        angular(1.0, [1.0, 25.0, 12_500.0]),
    ]
}

/// Ruckig's durations of the moves, s.
fn ruckig_durations(moves: &[Move]) -> Vec<f64> {
    let python = common::venv("python-ruckig-0.19.4", &[RUCKIG]);
    let cases: Vec<[f64; 4]> = moves.iter().map(|m| [m.distance, m.bounds[0], m.bounds[1], m.bounds[2]]).collect();
    let script = r#"
import json, sys
from ruckig import InputParameter, Ruckig, Trajectory, Result
out = []
for distance, v, a, j in json.loads(sys.argv[1]):
    inp = InputParameter(1)
    inp.current_position, inp.target_position = [0.0], [distance]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v], [a], [j]
    trajectory = Trajectory(1)
    assert Ruckig(1).calculate(inp, trajectory) == Result.Working
    out.append(trajectory.duration)
print(json.dumps(out))
"#;
    let out = Command::new(python)
        .args(["-c", script, &serde_json::to_string(&cases).expect("JSON")])
        .output()
        .expect("python");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("durations")
}

fn per_period(b: [f64; 3]) -> StepBounds {
    StepBounds { step: b[0] * PERIOD, change: b[1] * PERIOD * PERIOD, jerk: b[2] * PERIOD.powi(3) }
}

/// Run the target from `p` to `goal` on `kin`: the periods until it is the goal, checking each
/// period's step, change and jerk norms (`rows` of the group that moves) and that the target
/// stays on `on_path`.
fn arrive<K, const N: usize, const M: usize>(
    kin: &K,
    bounds: TaskBounds,
    rotation_rows: usize,
    p0: Vector<M>,
    goal: Vector<M>,
    b: &StepBounds,
    on_path: impl Fn(&Vector<M>) -> f64,
) -> usize
where
    K: Kinematics<N, M>,
{
    let mut target = SmoothTarget::<K::Target, M>::new(bounds, rotation_rows);
    let mut p = p0;
    let mut prepared = kin.target(&p);
    let (mut d, mut c) = (Vector::<M>::zeros(), Vector::<M>::zeros());
    for k in 0..100_000 {
        let next = target.next(kin, &p, &prepared, &goal, None);
        let step = kin.target_delta(&prepared, &next.prepared);
        let change = step - d;
        assert!(step.norm() <= b.step * (1.0 + 1e-9), "period {k}: velocity {} > {}", step.norm(), b.step);
        assert!(change.norm() <= b.change * (1.0 + 1e-9), "period {k}: acceleration");
        assert!(
            (change - c).norm() <= b.jerk * (1.0 + 1e-6),
            "period {k}: jerk {:e} > {:e}, step {:e}, change {:e}, limited {}",
            (change - c).norm(),
            b.jerk,
            step.norm(),
            change.norm(),
            next.limited
        );
        assert!(on_path(&next.p) < 1e-9, "period {k}: {} off the path", on_path(&next.p));
        (p, prepared, d, c) = (next.p, next.prepared, step, change);
        if !next.limited {
            assert_eq!(p, goal, "period {k}: a target that passes through is the goal");
            return k + 1;
        }
    }
    panic!("not arrived: {p}");
}

/// Our arrival, s, for one move: a translation along a diagonal of the plane, or a rotation
/// about a skew axis of a pose.
fn our_duration(m: &Move) -> f64 {
    let b = per_period(m.bounds);
    let unbounded = StepBounds { step: f64::INFINITY, change: f64::INFINITY, jerk: f64::INFINITY };
    let periods = if m.angular {
        let task = PoseTask { chain: rg_core::chain::panda() };
        let axis = Vector::<3>::new(1.0, -2.0, 2.0) / 3.0;
        let p0 = Vector::<6>::new(0.4, 0.1, 0.5, 0.0, 0.0, 0.0);
        let mut goal = p0;
        goal.fixed_rows_mut::<3>(3).copy_from(&(axis * m.distance));
        // The rotation from the identity on the geodesic is about `axis` all along.
        let off_geodesic = |p: &Vector<6>| {
            let r = p.fixed_rows::<3>(3).into_owned();
            (r - axis * r.dot(&axis)).norm() + (p.fixed_rows::<3>(0) - p0.fixed_rows::<3>(0)).norm()
        };
        arrive::<_, 7, 6>(&task, TaskBounds { linear: unbounded, angular: b }, 3, p0, goal, &b, off_geodesic)
    } else {
        let arm = Planar::<2>::unit();
        let u = Vector::<2>::new(0.6, 0.8);
        let p0 = Vector::<2>::new(1.2, 0.3);
        let off_line = |p: &Vector<2>| {
            let x = p - p0;
            (x - u * x.dot(&u)).norm()
        };
        arrive::<_, 2, 2>(&arm, TaskBounds { linear: b, angular: unbounded }, 0, p0, p0 + u * m.distance, &b, off_line)
    };
    periods as f64 * PERIOD
}

#[test]
fn rest_to_rest_moves_arrive_within_5_percent_of_ruckigs_duration() {
    let moves = moves();
    let ruckig = ruckig_durations(&moves);
    let mut worst: f64 = 0.0;
    for (m, &optimal) in moves.iter().zip(&ruckig) {
        let ours = our_duration(m);
        eprintln!("{m:?}: ours {ours:.4} s, Ruckig {optimal:.4} s, ratio {:.4}", ours / optimal);
        assert!(ours <= 1.05 * optimal, "{m:?}: {ours} s against Ruckig's {optimal} s");
        // Bounds on finite differences (what a driver checks) are a little looser than Ruckig's
        // continuous ones: the short moves arrive up to 2.3 periods sooner. More would be a bug.
        assert!(ours >= optimal - 3.0 * PERIOD, "{m:?}: {ours} s, faster than Ruckig's optimum {optimal} s");
        worst = worst.max(ours / optimal);
    }
    eprintln!("worst ratio {worst:.4}");
}
