//! The resolvers on the 7-DOF arms (issue 3): eq 22 for the Panda's 6-D pose task (R = 1),
//! 100 000 RG steps on it without an allocation, the 6-D circle where RG with H1 stays inside
//! the joint limits and PS leaves them, and bounded steps at singular postures.
use proptest::prelude::*;
use rg_core::basis::BasisPolicy;
use rg_core::chain::panda;
use rg_core::kinematics::Kinematics;
use rg_core::objective::{JointCoordinates, JointRange, Objective};
use rg_core::resolver::{ProjectedGradient, ReducedGradient, Resolver, ResolverConfig, StepInput, StepStatus};
use rg_core::task::PoseTask;
use rg_core::Vector;
use rg_rt::alloc_counter::{thread_allocations, CountingAllocator};

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

/// H1 on the Panda's own joint coordinates, its datasheet limits.
fn h1() -> JointRange<7> {
    let c = panda();
    JointRange {
        lower: core::array::from_fn(|i| c.limits[i].lower),
        upper: core::array::from_fn(|i| c.limits[i].upper),
        coordinates: JointCoordinates::Direct,
    }
}

fn raw() -> ResolverConfig {
    ResolverConfig { correction: false, max_joint_step: f64::INFINITY, ..ResolverConfig::default() }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Eq 22 with the pose task: self-motion (`dp = 0`), no correction, `dq_PG = β dq_RG`,
    /// `β = det²J_a / det(J Jᵀ)` (eq 23).
    #[test]
    fn eq22_holds_for_the_panda_pose_task(q in proptest::array::uniform7(-2.5f64..2.5)) {
        let task = PoseTask { chain: panda() };
        let q = Vector::<7>::from_column_slice(&q);
        let (p, j) = task.task_jacobian(&q);
        let h = h1();
        prop_assume!(h.gradient(&q).norm() > 1e-6);
        let input = StepInput { q, p_current: p, p_next: p, alpha: 0.05, bounds: None };
        let a = ReducedGradient::<7, 6, 1>::new(raw()).step(&task, &mut Default::default(), &h, &input);
        let b = ProjectedGradient::<7, 6>::new(raw()).step(&task, &mut Default::default(), &h, &input);
        prop_assume!(a.status == StepStatus::Ok && b.status == StepStatus::Ok);
        let det_ja = a.basis.expect("basis").j_a(&j).determinant();
        let beta = det_ja * det_ja / (j * j.transpose()).determinant();
        prop_assert!(beta > 0.0 && beta <= 1.0 + 1e-9, "β = {}", beta);
        let scale = a.dq.norm().max(1e-12);
        prop_assert!((b.dq - a.dq * beta).norm() <= 1e-7 * scale, "PG {:?} RG {:?} β {}", b.dq, a.dq, beta);
    }
}

#[test]
fn hundred_thousand_rg_steps_on_the_panda_pose_task_allocate_nothing() {
    let task = PoseTask { chain: panda() };
    let h = h1();
    let mut rg = ReducedGradient::<7, 6, 1>::new(ResolverConfig {
        basis: BasisPolicy::MaxVolume { hysteresis: 1.05 },
        ..ResolverConfig::default()
    });
    let mut q = Vector::<7>::from_column_slice(&[0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8]);
    let p0 = task.task(&q);
    // A small circle of the flange in the base xy plane, orientation held.
    let target = |k: usize| {
        let a = k as f64 * 2.0 * core::f64::consts::PI / 2000.0;
        let mut p = p0;
        p[0] += 0.05 * (a.cos() - 1.0);
        p[1] += 0.05 * a.sin();
        p
    };
    let before = thread_allocations();
    let mut worst: f64 = 0.0;
    for k in 0..100_000 {
        let input = StepInput { q, p_current: target(k), p_next: target(k + 1), alpha: 0.01, bounds: None };
        let out = std::hint::black_box(rg.step(&task, &mut Default::default(), &h, &input));
        q = out.q_next;
        worst = worst.max(out.task_error_after);
    }
    assert_eq!(thread_allocations() - before, 0, "RG allocated on the Panda");
    assert!(q.iter().all(|v| v.is_finite()));
    assert!(worst < 1e-4, "largest task error {worst}");
}

/// The 6-D circle on which RG with H1 keeps the Panda strictly inside its limits while PS leaves
/// them (issue 3).
///
/// Why this scenario: the start `(0, −0.8, 0, −2.6, 0, 0.4, 0.8)` has the wrist joint 6 at 0.40
/// rad, 0.42 rad above its lower limit (−0.0175), and joint 4 at −2.6, 0.47 rad above its lower
/// limit. The flange then runs a 0.2 m circle in the base yz plane (vertical, through the base),
/// orientation held, 16 s per lap at 1 kHz (slow enough that no joint ever needs more than its
/// datasheet velocity: the limiter's scale stays 1). That circle flexes the wrist: PS, the
/// minimum-norm velocity with no regard for the limits, takes joint 6 through its lower limit in
/// the first lap, and since PS is not cyclic its drift adds up lap after lap (joints 2 and 7 end
/// about 2 rad outside). RG spends the one redundant degree of freedom on H1, pulls the joints
/// toward mid-range and settles on a repeatable path with every joint ≥ 0.1 rad inside.
#[test]
fn rg_with_h1_stays_inside_the_limits_on_a_6d_circle_where_ps_leaves_them() {
    use rg_core::limits::{JointLimiter, Motion};
    use rg_core::objective::Zero;
    use rg_core::resolver::PseudoInverse;
    let chain = panda();
    let task = PoseTask { chain };
    let h = JointRange::of_chain(&chain);
    let q0 = Vector::<7>::from_column_slice(&[0.0, -0.8, 0.0, -2.6, 0.0, 0.4, 0.8]);
    let p0 = task.task(&q0);
    let lap = 16_000;
    let target = |k: usize| {
        let a = k as f64 * 2.0 * core::f64::consts::PI / lap as f64;
        let mut p = p0;
        p[1] += 0.2 * (a.cos() - 1.0);
        p[2] += 0.2 * a.sin();
        p
    };
    let margin = |q: &Vector<7>| {
        (0..7).map(|i| (q[i] - chain.limits[i].lower).min(chain.limits[i].upper - q[i])).fold(f64::INFINITY, f64::min)
    };
    let cfg = ResolverConfig { basis: BasisPolicy::MaxVolume { hysteresis: 1.05 }, ..ResolverConfig::default() };
    let mut rg = ReducedGradient::<7, 6, 1>::new(cfg);
    let mut ps = PseudoInverse::<7, 6>::new(cfg);
    let limiter = JointLimiter::new(&chain.limits, 1e-3);
    let (mut q_rg, mut q_ps) = (q0, q0);
    let mut motion = Motion::at_rest(q0);
    let mut candidate = q0;
    let (mut rg_margin, mut ps_margin, mut worst_error, mut min_scale, mut clamps) =
        (f64::INFINITY, f64::INFINITY, 0f64, 1f64, 0);
    let mut lap_ends = vec![];
    for k in 0..3 * lap {
        let input = StepInput { q: q_rg, p_current: target(k), p_next: target(k + 1), alpha: 0.1, bounds: None };
        let out = rg.step(&task, &mut Default::default(), &h, &input);
        assert_eq!(out.status, StepStatus::Ok);
        let limited = limiter.limit(&motion, &out.q_next, &(out.q_next - candidate));
        candidate = out.q_next;
        motion = motion.then(limited.q_next);
        clamps += (limited.clamped != 0) as usize;
        min_scale = min_scale.min(out.scale * limited.scale);
        q_rg = limited.q_next;
        rg_margin = rg_margin.min(margin(&q_rg));
        worst_error = worst_error.max(task.task_delta(&target(k + 1), &task.task(&q_rg)).norm());
        q_ps = ps.step(&task, &mut Default::default(), &Zero, &StepInput { q: q_ps, ..input }).q_next;
        ps_margin = ps_margin.min(margin(&q_ps));
        if (k + 1) % lap == 0 {
            lap_ends.push(q_rg);
        }
    }
    assert!(rg_margin > 0.1, "RG came within {rg_margin} rad of a limit");
    assert!(ps_margin < -1.0, "PS stayed inside (margin {ps_margin})");
    assert!(worst_error < 1e-7, "RG task error {worst_error}");
    assert_eq!((clamps, min_scale), (0, 1.0), "the limiter acted on RG");
    assert!((lap_ends[2] - lap_ends[1]).amax() < 1e-4, "RG's path is not cyclic: {:?}", lap_ends[2] - lap_ends[1]);
}

/// Degeneracy at the Panda's singular postures: every resolver reports
/// [`StepStatus::Degenerate`] and takes a bounded, finite damped least-squares step, step after
/// step, toward a target that keeps moving out of reach.
///
/// * Pose task: all joints 0 (arm straight up; axes 1, 3 and 5 collinear, rank 5).
/// * Position task: the stretched arm, `q4 = −0.46700242`, `q6 = 2.6649506`, the rest 0 (found by
///   minimising the smallest singular value of the position Jacobian: the flange at full reach,
///   the lost direction radial from the shoulder, `(0.2526, 0, 0.9676)`). Both inside the limits.
#[test]
fn the_stretched_panda_gives_a_status_and_a_bounded_finite_step() {
    use rg_core::resolver::PseudoInverse;
    use rg_core::task::PositionTask;
    let chain = panda();
    let h = h1();
    let cfg = ResolverConfig { basis: BasisPolicy::MaxVolume { hysteresis: 1.05 }, ..ResolverConfig::default() };
    let q0 = Vector::<7>::zeros();
    fn run<R: Resolver<7, M>, K: Kinematics<7, M>, const M: usize>(
        mut r: R,
        kin: &K,
        h: &JointRange<7>,
        q0: Vector<7>,
        beyond: Vector<M>,
        max_step: f64,
    ) {
        // Along `beyond`, further each step.
        let p0 = kin.task(&q0);
        let mut q = q0;
        for k in 0..200 {
            let input = StepInput {
                q,
                p_current: p0 + beyond * (k as f64),
                p_next: p0 + beyond * (k as f64 + 1.0),
                alpha: 0.05,
                bounds: None,
            };
            let out = r.step(kin, &mut Default::default(), h, &input);
            assert!(out.dq.iter().all(|v| v.is_finite()) && out.q_next.iter().all(|v| v.is_finite()), "{}", r.name());
            assert!(out.dq.amax() <= max_step + 1e-12, "{} step {}", r.name(), out.dq.amax());
            if k == 0 {
                assert_eq!(out.status, StepStatus::Degenerate, "{} at the singularity", r.name());
            }
            q = out.q_next;
        }
    }
    let up6 = Vector::<6>::new(0.0, 0.0, 0.01, 0.0, 0.0, 0.0);
    let stretched = Vector::<7>::from_column_slice(&[0.0, 0.0, 0.0, -0.46700242, 0.0, 2.6649506, 0.0]);
    let radial = Vector::<3>::new(0.2526, 0.0, 0.9676) * 0.01;
    let pose = PoseTask { chain };
    let position = PositionTask { chain };
    let m = cfg.max_joint_step;
    run(ReducedGradient::<7, 6, 1>::new(cfg), &pose, &h, q0, up6, m);
    run(ProjectedGradient::<7, 6>::new(cfg), &pose, &h, q0, up6, m);
    run(PseudoInverse::<7, 6>::new(cfg), &pose, &h, q0, up6, m);
    run(ReducedGradient::<7, 3, 4>::new(cfg), &position, &h, stretched, radial, m);
    run(ReducedGradient::<7, 3, 4>::new(ResolverConfig::default()), &position, &h, stretched, radial, m);
    run(ProjectedGradient::<7, 3>::new(cfg), &position, &h, stretched, radial, m);
    run(PseudoInverse::<7, 3>::new(cfg), &position, &h, stretched, radial, m);
}

/// Issue 16, then issue 30: the objectives that need the chain read the step's data, the
/// frames of its one forward kinematics. Along the circle of the pose task, with H1 +
/// manipulability + clearance, every RG, PG and PS step is the same bit for bit whether it
/// runs its forward kinematics at `q` ([`Resolver::step`]) or is handed data filled there
/// ([`Resolver::step_from`], as the controller hands it that of its last measurement).
#[test]
fn objectives_on_the_steps_frames_give_the_same_steps() {
    use rg_core::chain::Frames;
    use rg_core::objective::{CapsuleClearance, Manipulability, Sphere, WeightedSum};
    use rg_core::resolver::{PseudoInverse, Targets};
    use rg_core::task::PositionTask;
    let chain = panda();
    let (range, w6, w3) = (h1(), Manipulability::<7, 6>::new(), Manipulability::<7, 3>::new());
    let clear =
        CapsuleClearance { link_radii: [0.06; 7], obstacles: [Sphere { centre: [0.45, 0.2, 0.5], radius: 0.1 }] };
    let pose_terms: [(f64, &dyn Objective<7, Frames<7>>); 3] = [(1.0, &range), (0.5, &w6), (2.0, &clear)];
    let position_terms: [(f64, &dyn Objective<7, Frames<7>>); 3] = [(1.0, &range), (0.5, &w3), (2.0, &clear)];
    let (pose_sum, position_sum) = (WeightedSum { terms: &pose_terms }, WeightedSum { terms: &position_terms });
    let (pose, position) = (PoseTask { chain }, PositionTask { chain });
    let cfg = ResolverConfig::default();
    let q0 = Vector::<7>::from_column_slice(&[0.1, -0.4, 0.3, -1.8, 0.2, 1.5, 0.7]);
    let (p0, x0) = (pose.task(&q0), position.task(&q0));
    let mut runs = 0;
    macro_rules! same {
        ($kin:expr, $sum:expr, $p0:expr, $make:expr) => {{
            let (mut own, mut handed) = ($make, $make);
            let (mut qa, mut qc) = (q0, q0);
            let mut data = Frames::default();
            for k in 0..200 {
                let t = k as f64 * 0.02;
                let mut p_next = $p0;
                p_next[0] += 0.05 * (t.cos() - 1.0);
                p_next[1] += 0.05 * t.sin();
                let mut p_now = $p0;
                let t0 = (k as f64 - 1.0).max(0.0) * 0.02;
                p_now[0] += 0.05 * (t0.cos() - 1.0);
                p_now[1] += 0.05 * t0.sin();
                let a = own.step(
                    &$kin,
                    &mut data,
                    &$sum,
                    &StepInput { q: qa, p_current: p_now, p_next, alpha: 0.05, bounds: None },
                );
                let targets = Targets { current: $kin.target(&p_now), next: $kin.target(&p_next) };
                let input = StepInput { q: qc, p_current: p_now, p_next, alpha: 0.05, bounds: None };
                let c = handed.step_from(&$kin, &chain.frames(&qc), &$sum, &input, &targets);
                assert_eq!(a, c, "step {k}, the frames at q handed in");
                (qa, qc) = (a.q_next, c.q_next);
                runs += 1;
            }
        }};
    }
    same!(pose, pose_sum, p0, ReducedGradient::<7, 6, 1>::new(cfg));
    same!(pose, pose_sum, p0, ProjectedGradient::<7, 6>::new(cfg));
    same!(pose, pose_sum, p0, PseudoInverse::<7, 6>::new(cfg));
    same!(position, position_sum, x0, ReducedGradient::<7, 3, 4>::new(cfg));
    same!(position, position_sum, x0, ProjectedGradient::<7, 3>::new(cfg));
    assert_eq!(runs, 1000);
}
