//! The bounded RG step (issue 36): joints at their limits leave the basis, held at the face of
//! the limiter's box, and the task keeps the resolver's accuracy whenever a step within the box
//! reaches the target; a step the box does not bind is the unbounded step, bit for bit.
use proptest::prelude::*;
use rg_core::chain::panda;
use rg_core::kinematics::Kinematics;
use rg_core::limits::{JointLimiter, Motion, StepBox};
use rg_core::objective::{JointCoordinates, JointRange};
use rg_core::planar::Planar;
use rg_core::resolver::{ReducedGradient, Resolver, ResolverConfig, StepInput, StepStatus};
use rg_core::task::{PoseTask, PositionTask};
use rg_core::Vector;

mod common;

/// The Panda's limiter at 1 kHz with no acceleration bound to speak of: the box is the position
/// limits (a joint at rest can stop at once).
fn panda_limiter() -> JointLimiter<7> {
    JointLimiter::new(&panda().limits, 1e-3).with_accelerations(&[1e9; 7], 1e-3).with_jerks(&[1e15; 7], 1e-3)
}

/// A posture inside the Panda's limits from fractions of each range, with the joints of
/// `at_limit` (bit `i`, `upper` bit `i`: which end) exactly at a limit.
fn panda_posture(fraction: [f64; 7], at_limit: u8, upper: u8) -> Vector<7> {
    let l = panda().limits;
    Vector::<7>::from_fn(|i, _| {
        if at_limit & (1 << i) != 0 {
            if upper & (1 << i) != 0 {
                l[i].upper
            } else {
                l[i].lower
            }
        } else {
            l[i].lower + (l[i].upper - l[i].lower) * (0.05 + 0.9 * fraction[i])
        }
    })
}

/// A step inside `bx` from fractions in [−1, 1] of 2 mrad: the target it reaches is reachable
/// within the bounds by construction.
fn feasible_step(bx: &StepBox<7>, f: [f64; 7]) -> Vector<7> {
    bx.clamp(&Vector::<7>::from_fn(|i, _| 2e-3 * f[i]))
}

/// The resolver's own accuracy for a step `dq`: the error a linear step leaves is second order
/// in it (arms of about a metre: `|d²f| ≲ 1 m/rad²`), and the correction (eq 14) makes it
/// smaller still.
fn second_order<const N: usize>(dq: &Vector<N>) -> f64 {
    dq.norm_squared()
}

fn config() -> ResolverConfig {
    ResolverConfig { basis: rg_core::basis::BasisPolicy::MaxVolume { hysteresis: 1.05 }, ..ResolverConfig::default() }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, max_global_rejects: 100_000, ..ProptestConfig::default() })]

    /// Position task (four free joints): one to three joints at a limit, a target that a step
    /// inside the box reaches. Whenever the unbounded step leaves the box, the bounded one stays
    /// in it, is not infeasible, and reaches the target to the resolver's accuracy.
    #[test]
    fn a_position_task_keeps_its_accuracy_at_the_limits(
        fraction in proptest::array::uniform7(0.0f64..1.0),
        at_limit in 1u8..128, upper in 0u8..128,
        f in proptest::array::uniform7(-1.0f64..1.0),
    ) {
        prop_assume!(at_limit.count_ones() <= 3);
        let task = PositionTask { chain: panda() };
        let h = JointRange::of_chain(&panda());
        let q = panda_posture(fraction, at_limit, upper);
        let lim = panda_limiter();
        let bx = lim.step_box(&Motion::at_rest(q), &q);
        let p = task.task(&q);
        let p_next = task.task(&(q + feasible_step(&bx, f)));
        let input = StepInput { q, p_current: p, p_next, alpha: 0.0, bounds: Some(bx) };
        let free = ReducedGradient::<7, 3, 4>::new(config()).step(&task, &mut Default::default(), &h, &StepInput { bounds: None, ..input });
        // The joints off their limits can keep the task: a regular `J_a` among them (RG's own
        // assumption, section 3, for the joints that may move).
        let j = task.task_jacobian(&q).1;
        let best = rg_core::basis::Basis::<7, 3>::all()
            .filter(|b| b.basic().iter().all(|i| at_limit & (1 << i) == 0))
            .map(|b| b.j_a(&j).determinant().abs())
            .fold(0.0, f64::max);
        prop_assume!(!bx.contains(&free.dq) && best > 1e-3);
        let out = ReducedGradient::<7, 3, 4>::new(config()).step(&task, &mut Default::default(), &h, &input);
        prop_assert_eq!(out.status, StepStatus::Ok);
        prop_assert!(out.held != 0);
        prop_assert!(bx.contains(&out.dq), "{} outside [{}, {}]", out.dq, bx.lower, bx.upper);
        prop_assert!(out.task_error_after <= second_order(&out.dq), "error {:e} (unbounded {:e}), |dq| {:e}", out.task_error_after, free.task_error_after, out.dq.norm());
    }

    /// Pose task (one free joint): one joint at a limit; the same, with the six others.
    #[test]
    fn a_pose_task_keeps_its_accuracy_with_one_joint_at_a_limit(
        fraction in proptest::array::uniform7(0.0f64..1.0),
        joint in 0usize..7, upper in 0u8..2,
        f in proptest::array::uniform7(-1.0f64..1.0),
    ) {
        let task = PoseTask { chain: panda() };
        let h = JointRange::of_chain(&panda());
        let q = panda_posture(fraction, 1 << joint, upper << joint);
        let lim = panda_limiter();
        let bx = lim.step_box(&Motion::at_rest(q), &q);
        let p = task.task(&q);
        let p_next = task.task(&(q + feasible_step(&bx, f)));
        let input = StepInput { q, p_current: p, p_next, alpha: 0.0, bounds: Some(bx) };
        let free = ReducedGradient::<7, 6, 1>::new(config()).step(&task, &mut Default::default(), &h, &StepInput { bounds: None, ..input });
        // The six other joints can keep the task: their `J_a` is regular.
        let j = task.task_jacobian(&q).1;
        let others: [usize; 6] = core::array::from_fn(|k| if k < joint { k } else { k + 1 });
        let j_a = rg_core::Matrix::<6, 6>::from_fn(|r, c| j[(r, others[c])]);
        prop_assume!(!bx.contains(&free.dq) && free.abs_det > 1e-2 && j_a.determinant().abs() > 1e-2);
        let mut rg = ReducedGradient::<7, 6, 1>::new(config());
        let out = rg.step(&task, &mut Default::default(), &h, &input);
        prop_assert_eq!(out.status, StepStatus::Ok);
        prop_assert_eq!(out.held, 1 << joint);
        prop_assert!(!rg.basis().expect("a basis").basic().contains(&joint), "the held joint left the basis");
        prop_assert!(bx.contains(&out.dq), "{} outside [{}, {}]", out.dq, bx.lower, bx.upper);
        prop_assert!(out.task_error_after <= second_order(&out.dq), "error {:e} (unbounded {:e}), |dq| {:e}", out.task_error_after, free.task_error_after, out.dq.norm());
    }

    /// A box that does not bind changes nothing: the step is the unbounded one, bit for bit
    /// (the paper's scheme while no bound is active).
    #[test]
    fn a_box_that_does_not_bind_changes_nothing(
        fraction in proptest::array::uniform7(0.0f64..1.0),
        d in proptest::array::uniform6(-5e-3f64..5e-3),
        alpha in 0.0f64..0.2,
    ) {
        let task = PoseTask { chain: panda() };
        let h = JointRange::of_chain(&panda());
        let q = panda_posture(fraction, 0, 0);
        let p = task.task(&q);
        let p_next = p + Vector::<6>::from_row_slice(&d);
        let input = StepInput { q, p_current: p, p_next, alpha, bounds: None };
        let free = ReducedGradient::<7, 6, 1>::new(config()).step(&task, &mut Default::default(), &h, &input);
        // Around the step before the resolver's own `max_joint_step` scaled it.
        let dq = free.dq / free.scale;
        let wide = StepBox { lower: dq.add_scalar(-1e-3), upper: dq.add_scalar(1e-3), ..StepBox::unbounded(JointCoordinates::Direct) };
        for bounds in [Some(wide), Some(StepBox::unbounded(JointCoordinates::Direct))] {
            let out = ReducedGradient::<7, 6, 1>::new(config()).step(&task, &mut Default::default(), &h, &StepInput { bounds, ..input });
            prop_assert_eq!(out, free);
        }
    }

    /// The planar arm's relative angles (the paper's limits): fig 2's arm with a relative angle at
    /// ±90°, a target a step within the box reaches; held by its relative angle, the task is kept.
    #[test]
    fn the_planar_arm_holds_a_relative_angle(
        theta in proptest::array::uniform4(-1.4f64..1.4),
        joint in 1usize..4, upper in proptest::bool::ANY,
        f in proptest::array::uniform4(-1.0f64..1.0),
    ) {
        let r = 90f64.to_radians();
        let arm = Planar::<4>::unit();
        let h = JointRange::<4>::symmetric([r; 4], JointCoordinates::PlanarRelative);
        let lim = common::planar_limiter();
        let mut th = Vector::<4>::from_row_slice(&theta);
        th[joint] = if upper { r } else { -r };
        let q = JointCoordinates::PlanarRelative.joints(&th);
        let bx = lim.step_box(&Motion::at_rest(q), &q);
        // A step of the relative angles inside their box, as joint steps.
        let dth = Vector::<4>::from_fn(|i, _| (0.02 * f[i]).max(bx.relative_lower[i]).min(bx.relative_upper[i]));
        let p_next = arm.task(&(q + JointCoordinates::PlanarRelative.joints(&dth)));
        let input = StepInput { q, p_current: arm.task(&q), p_next, alpha: 0.0, bounds: Some(bx) };
        let free = ReducedGradient::<4, 2, 2>::new(ResolverConfig::default()).step(&arm, &mut Default::default(), &h, &StepInput { bounds: None, ..input });
        // The arm with that angle held (joint `joint` moving with the one before) can keep the
        // task: a regular `J_a` among its columns (RG's own assumption, for the joints that move).
        let j = arm.task_jacobian(&q).1;
        let mut folded = j;
        folded.set_column(joint - 1, &(j.column(joint - 1) + j.column(joint)));
        let others: Vec<usize> = (0..4).filter(|&i| i != joint).collect();
        let best = (0..3)
            .flat_map(|a| (a + 1..3).map(move |b| (a, b)))
            .map(|(a, b)| rg_core::Matrix::<2, 2>::from_columns(&[folded.column(others[a]), folded.column(others[b])]).determinant().abs())
            .fold(0.0, f64::max);
        prop_assume!(!bx.contains(&free.dq) && free.abs_det > 1e-2 && best > 0.1);
        let out = ReducedGradient::<4, 2, 2>::new(ResolverConfig::default()).step(&arm, &mut Default::default(), &h, &input);
        prop_assert_eq!(out.status, StepStatus::Ok);
        prop_assert!(bx.contains(&out.dq), "{} outside the relative box", out.dq);
        prop_assert!(out.task_error_after <= second_order(&out.dq), "error {:e} (unbounded {:e}), |dq| {:e}", out.task_error_after, free.task_error_after, out.dq.norm());
    }
}
