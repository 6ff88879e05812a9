//! The steps the benches time, built in one place so that `solver` (criterion) and `steps`
//! (interleaved rounds in one process) time the same inputs.

use rg_core::basis::BasisPolicy;
use rg_core::kinematics::Kinematics;
use rg_core::objective::{JointCoordinates, JointRange};
use rg_core::planar::Planar;
use rg_core::resolver::{ResolverConfig, StepInput};
use rg_core::task::{PoseTask, PositionTask};
use rg_core::Vector;

/// The paper's 4R arm (unit links, ±90° ranges) at `(15°, −15°, 0°, 90°)`, one step of the
/// Fig. 2 path's size, with the default configuration (exhaustive basis search, error after).
pub struct Planar4 {
    pub arm: Planar<4>,
    pub h: JointRange<4>,
    pub input: StepInput<4, 2>,
    pub cfg: ResolverConfig,
}

pub fn planar4() -> Planar4 {
    let arm = Planar::<4>::unit();
    let h = JointRange::<4>::symmetric([90f64.to_radians(); 4], JointCoordinates::PlanarRelative);
    let q = Vector::<4>::new(15f64, -15.0, 0.0, 90.0).map(f64::to_radians);
    let p = arm.task(&q);
    let input = StepInput { q, p_current: p, p_next: p + Vector::<2>::new(-0.002, -0.0015), alpha: 0.1, bounds: None };
    Planar4 { arm, h, input, cfg: ResolverConfig::default() }
}

/// The posture every Panda and iiwa bench starts from.
pub const ARM_Q: [f64; 7] = [0.1, -0.4, 0.3, -1.8, 0.2, 1.5, 0.7];

/// The Panda's pose task (M = 6, R = 1) and position task (M = 3, R = 4) at [`ARM_Q`], H1 on its
/// joint ranges, max-volume basis. `measure_error_after` is off (issue 3's definition of a step:
/// FK + Jacobian, objective, basis, update, correction; the error after costs one more forward
/// kinematics).
pub struct Panda {
    pub pose: PoseTask<7>,
    pub pose_input: StepInput<7, 6>,
    pub position: PositionTask<7>,
    pub position_input: StepInput<7, 3>,
    pub h: JointRange<7>,
    pub cfg: ResolverConfig,
}

pub fn panda() -> Panda {
    let chain = rg_core::chain::panda();
    let h = JointRange::<7> {
        lower: core::array::from_fn(|i| chain.limits[i].lower),
        upper: core::array::from_fn(|i| chain.limits[i].upper),
        coordinates: JointCoordinates::Direct,
    };
    let q = Vector::<7>::from_column_slice(&ARM_Q);
    let pose = PoseTask { chain };
    let p = pose.task(&q);
    let mut dp = Vector::<6>::zeros();
    dp[0] = 1e-4;
    dp[4] = 1e-4;
    let pose_input = StepInput { q, p_current: p, p_next: p + dp, alpha: 0.01, bounds: None };
    let position = PositionTask { chain };
    let position_input = position_input(&position);
    Panda { pose, pose_input, position, position_input, h, cfg: arm_config() }
}

/// The 7-DOF arms' step configuration: max-volume basis, no error after.
pub fn arm_config() -> ResolverConfig {
    ResolverConfig {
        basis: BasisPolicy::MaxVolume { hysteresis: 1.05 },
        measure_error_after: false,
        ..ResolverConfig::default()
    }
}

/// A position task's step at [`ARM_Q`]: 0.1 mm along x.
pub fn position_input(task: &PositionTask<7>) -> StepInput<7, 3> {
    let q = Vector::<7>::from_column_slice(&ARM_Q);
    let p = task.task(&q);
    StepInput { q, p_current: p, p_next: p + Vector::<3>::new(1e-4, 0.0, 0.0), alpha: 0.01, bounds: None }
}

/// `input` with the limiter's box at rest at `input.q`, which its step does not leave.
pub fn not_binding<const N: usize, const M: usize>(
    input: &StepInput<N, M>,
    limits: &[rg_core::chain::JointLimits; N],
) -> StepInput<N, M> {
    let limiter = rg_core::limits::JointLimiter::new(limits, 1e-3);
    StepInput { bounds: Some(limiter.step_box(&rg_core::limits::Motion::at_rest(input.q), &input.q)), ..*input }
}
