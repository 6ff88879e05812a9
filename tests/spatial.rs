//! The resolvers on the 7-DOF arms (issue 3, first part): eq 22 for the Panda's 6-D pose task
//! (R = 1), and 100 000 RG steps on it without an allocation.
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
        let input = StepInput { q, p_current: p, p_next: p, alpha: 0.05 };
        let a = ReducedGradient::<7, 6, 1>::new(raw()).step(&task, &h, &input);
        let b = ProjectedGradient::<7, 6>::new(raw()).step(&task, &h, &input);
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
        let input = StepInput { q, p_current: target(k), p_next: target(k + 1), alpha: 0.01 };
        let out = std::hint::black_box(rg.step(&task, &h, &input));
        q = out.q_next;
        worst = worst.max(out.task_error_after);
    }
    assert_eq!(thread_allocations() - before, 0, "RG allocated on the Panda");
    assert!(q.iter().all(|v| v.is_finite()));
    assert!(worst < 1e-4, "largest task error {worst}");
}
