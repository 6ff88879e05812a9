//! Properties of the resolvers that hold at every configuration, checked at random ones.
use proptest::prelude::*;
use rg_core::basis::{Basis, BasisPolicy};
use rg_core::kinematics::Kinematics;
use rg_core::objective::{JointCoordinates, JointRange, Objective};
use rg_core::planar::Planar;
use rg_core::resolver::{
    ProjectedGradient, PseudoInverse, ReducedGradient, Resolver, ResolverConfig, StepInput, StepStatus,
};
use rg_core::task::{PoseTask, PositionTask};
use rg_core::{Matrix, Vector};

/// `H = cᵀ q`: a constant, arbitrary gradient.
struct Linear<const N: usize>(Vector<N>);
impl<const N: usize, D> Objective<N, D> for Linear<N> {
    fn value_gradient(&self, q: &Vector<N>, _data: &D) -> (f64, Vector<N>) {
        (self.0.dot(q), self.0)
    }
}

fn raw() -> ResolverConfig {
    ResolverConfig { correction: false, max_joint_step: f64::INFINITY, ..ResolverConfig::default() }
}

fn angles<const N: usize>() -> impl Strategy<Value = Vector<N>> {
    proptest::array::uniform::<_, N>(-3.1f64..3.1).prop_map(|a| Vector::<N>::from_fn(|i, _| a[i]))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// No redundancy (N = M: the UR5e's pose, three of its joints for a position): RG's basis is
    /// every joint, so eq 13 is `dq = J⁻¹ dp` and the objective moves nothing. RG, PG and PS take
    /// the same step, the exact inverse (`J dq = dp`), whatever the gradient.
    #[test]
    fn without_redundancy_every_method_is_the_exact_inverse(
        q in angles::<6>(), c in angles::<6>(), dp in proptest::array::uniform6(-0.01f64..0.01)
    ) {
        let ur5e = rg_core::chain::ur5e();
        let pose = PoseTask { chain: ur5e };
        let dp = Vector::<6>::from_fn(|i, _| dp[i]);
        let (p, j) = pose.task_jacobian(&q);
        prop_assume!(j.determinant().abs() > 1e-3);
        let input = StepInput { q, p_current: p, p_next: pose.task_step(&p, &dp), alpha: 0.1, bounds: None };
        let h = Linear(c);
        let rg = ReducedGradient::<6, 6, 0>::new(raw()).step(&pose, &mut Default::default(), &h, &input);
        let pg = ProjectedGradient::<6, 6>::new(raw()).step(&pose, &mut Default::default(), &h, &input);
        let ps = PseudoInverse::<6, 6>::new(raw()).step(&pose, &mut Default::default(), &h, &input);
        prop_assume!(rg.status == StepStatus::Ok && pg.status == StepStatus::Ok && ps.status == StepStatus::Ok);
        let exact = j.try_inverse().expect("|det J| > 0") * pose.task_delta(&p, &input.p_next);
        let scale = exact.norm().max(1e-9);
        for (name, out) in [("rg", rg), ("pg", pg), ("ps", ps)] {
            prop_assert!((out.dq - exact).norm() <= 1e-8 * scale, "{name}: {:?} against {:?}", out.dq, exact);
        }

        // The arm up to the wrist: its first three joints, the tool at the fourth's origin.
        let shoulder = rg_core::chain::Chain::<3>::new(
            core::array::from_fn(|i| *ur5e.origin(i).expect("joint")),
            *ur5e.origin(3).expect("joint 4"),
            core::array::from_fn(|i| ur5e.limits[i]),
        );
        let position = PositionTask { chain: shoulder };
        let q3 = Vector::<3>::from_fn(|i, _| q[i]);
        let (p3, j3) = position.task_jacobian(&q3);
        prop_assume!(j3.determinant().abs() > 1e-3);
        let dp3 = Vector::<3>::from_fn(|i, _| dp[i]);
        let input = StepInput { q: q3, p_current: p3, p_next: p3 + dp3, alpha: 0.1, bounds: None };
        let h = Linear(Vector::<3>::from_fn(|i, _| c[i]));
        let rg = ReducedGradient::<3, 3, 0>::new(raw()).step(&position, &mut Default::default(), &h, &input);
        prop_assume!(rg.status == StepStatus::Ok);
        let exact = j3.try_inverse().expect("|det J| > 0") * dp3;
        prop_assert!((rg.dq - exact).norm() <= 1e-8 * exact.norm().max(1e-9), "{:?} against {:?}", rg.dq, exact);
    }

    /// Eq 22: for one degree of redundancy (the 3R arm of Example 1, self-motion), PG and RG
    /// move along the same direction, `dq_PG = β dq_RG` with `β = det²J_a / det(J Jᵀ)` (eq 23).
    #[test]
    fn eq22_pg_is_beta_times_rg_for_one_degree_of_redundancy(
        q in angles::<3>(), c in angles::<3>(), l in proptest::array::uniform3(0.3f64..2.0)
    ) {
        let arm = Planar::new(l);
        let (p, j) = arm.task_jacobian(&q);
        let mut rg = ReducedGradient::<3, 2, 1>::new(raw());
        let mut pg = ProjectedGradient::<3, 2>::new(raw());
        let h = Linear(c);
        let input = StepInput { q, p_current: p, p_next: p, alpha: 0.1, bounds: None };
        let a = rg.step(&arm, &mut Default::default(), &h, &input);
        let b = pg.step(&arm, &mut Default::default(), &h, &input);
        prop_assume!(a.status == rg_core::resolver::StepStatus::Ok && b.status == a.status);
        let basis = a.basis.expect("RG reports its basis");
        let det_ja = basis.j_a(&j).determinant();
        let beta = det_ja * det_ja / (j * j.transpose()).determinant();
        prop_assert!(beta <= 1.0 + 1e-12);
        let scale = a.dq.norm().max(1e-12);
        prop_assert!((b.dq - a.dq * beta).norm() <= 1e-9 * scale, "PG {:?} RG {:?} beta {}", b.dq, a.dq, beta);
    }

    /// Eq 13: the RG step (α = 1, no correction) is `[J_a⁻¹; 0] dp + [[J_R J_Rᵀ, −J_R],
    /// [−J_Rᵀ, I]] ∇H` in basis order, with `J_R = J_a⁻¹ J_b` formed here by a general inverse.
    #[test]
    fn eq13_the_compact_rg_update(q in angles::<4>(), c in angles::<4>(), dp in proptest::array::uniform2(-0.05f64..0.05)) {
        let arm = Planar::<4>::unit();
        let (p, j) = arm.task_jacobian(&q);
        let dp = Vector::<2>::new(dp[0], dp[1]);
        let mut rg = ReducedGradient::<4, 2, 2>::new(raw());
        let out = rg.step(&arm, &mut Default::default(), &Linear(c), &StepInput { q, p_current: p, p_next: p + dp, alpha: 1.0, bounds: None });
        prop_assume!(out.status == rg_core::resolver::StepStatus::Ok);
        let b = out.basis.expect("basis");
        let ja_inv = b.j_a(&j).try_inverse().expect("J_a invertible");
        let j_r = ja_inv * b.j_b::<2>(&j);
        let order = b.order();
        let grad = Vector::<4>::from_fn(|i, _| c[order[i]]);
        // The 4×4 matrix of eq 13 in basis order.
        let mut g = Matrix::<4, 4>::zeros();
        g.fixed_view_mut::<2, 2>(0, 0).copy_from(&(j_r * j_r.transpose()));
        g.fixed_view_mut::<2, 2>(0, 2).copy_from(&(-j_r));
        g.fixed_view_mut::<2, 2>(2, 0).copy_from(&(-j_r.transpose()));
        g.fixed_view_mut::<2, 2>(2, 2).copy_from(&Matrix::<2, 2>::identity());
        let mut first = Vector::<4>::zeros();
        first.fixed_rows_mut::<2>(0).copy_from(&(ja_inv * dp));
        let dq_basis = first + g * grad;
        let dq = Vector::<4>::from_fn(|i, _| dq_basis[order.iter().position(|&o| o == i).expect("in order")]);
        prop_assert!((out.dq - dq).norm() <= 1e-9 * (1.0 + dq.norm()), "RG {:?} eq 13 {:?}", out.dq, dq);
    }

    /// Eq 21 (and 23): for one degree of redundancy the projector `I − J⁺J` equals
    /// `β [[(J_a⁻¹ j_b)(J_a⁻¹ j_b)ᵀ, −J_a⁻¹ j_b], [−(J_a⁻¹ j_b)ᵀ, 1]]` in basis order, with
    /// `β = 1/(1 + j_bᵀ (J_a J_aᵀ)⁻¹ j_b) = det²J_a / det(J Jᵀ)`.
    #[test]
    fn eq21_and_eq23_the_projector_for_one_degree_of_redundancy(q in angles::<3>(), l in proptest::array::uniform3(0.3f64..2.0)) {
        let arm = Planar::new(l);
        let j = arm.jacobian(&q);
        let b = Basis::<3, 2>::first();
        let j_a = b.j_a(&j);
        prop_assume!(j_a.determinant().abs() > 1e-3 && (j * j.transpose()).determinant() > 1e-6);
        let j_b = b.j_b::<1>(&j);
        let x = j_a.try_inverse().expect("J_a") * j_b; // J_a⁻¹ j_b
        let beta = 1.0 / (1.0 + (j_b.transpose() * (j_a * j_a.transpose()).try_inverse().expect("JaJaT") * j_b)[(0, 0)]);
        let mut p21 = Matrix::<3, 3>::zeros();
        p21.fixed_view_mut::<2, 2>(0, 0).copy_from(&(x * x.transpose()));
        p21.fixed_view_mut::<2, 1>(0, 2).copy_from(&(-x));
        p21.fixed_view_mut::<1, 2>(2, 0).copy_from(&(-x.transpose()));
        p21[(2, 2)] = 1.0;
        let p21 = p21 * beta;
        let pinv = j.transpose() * (j * j.transpose()).try_inverse().expect("JJT");
        let projector = Matrix::<3, 3>::identity() - pinv * j;
        prop_assert!((projector - p21).norm() <= 1e-9, "I − J⁺J {projector} vs eq 21 {p21}");
        let beta23 = j_a.determinant().powi(2) / (j * j.transpose()).determinant();
        prop_assert!((beta - beta23).abs() <= 1e-9 * beta.max(1e-3), "eq 23: {beta} vs {beta23}");
    }

    /// First-order feasibility (eq 7): before the correction, `J dq = dp` for RG, PG and PS.
    #[test]
    fn first_order_feasibility(q in angles::<4>(), c in angles::<4>(), dp in proptest::array::uniform2(-0.05f64..0.05)) {
        let arm = Planar::<4>::unit();
        let (p, j) = arm.task_jacobian(&q);
        let dp = Vector::<2>::new(dp[0], dp[1]);
        let input = StepInput { q, p_current: p, p_next: p + dp, alpha: 0.1, bounds: None };
        let h = Linear(c);
        let outs = [
            ReducedGradient::<4, 2, 2>::new(raw()).step(&arm, &mut Default::default(), &h, &input),
            ProjectedGradient::<4, 2>::new(raw()).step(&arm, &mut Default::default(), &h, &input),
            PseudoInverse::<4, 2>::new(raw()).step(&arm, &mut Default::default(), &h, &input),
        ];
        for o in outs {
            prop_assume!(o.status == rg_core::resolver::StepStatus::Ok);
            prop_assert!((j * o.dq - dp).norm() < 1e-9, "{:?}", o);
        }
    }

    /// The gradient term is not silently dead: with a nonzero gradient RG's step differs from PS's
    /// while producing the same task motion.
    #[test]
    fn gradient_term_applies(q in angles::<4>(), c in angles::<4>()) {
        let arm = Planar::<4>::unit();
        let (p, _) = arm.task_jacobian(&q);
        let dp = Vector::<2>::new(0.01, -0.02);
        let input = StepInput { q, p_current: p, p_next: p + dp, alpha: 0.1, bounds: None };
        let h = Linear(c);
        let rg = ReducedGradient::<4, 2, 2>::new(raw()).step(&arm, &mut Default::default(), &h, &input);
        let ps = PseudoInverse::<4, 2>::new(raw()).step(&arm, &mut Default::default(), &h, &input);
        prop_assume!(rg.status == rg_core::resolver::StepStatus::Ok && ps.status == rg.status);
        let (_, j) = arm.task_jacobian(&q);
        // The null-space part of the gradient is what RG adds; skip gradients with none.
        let free_part = c - j.transpose() * (j * j.transpose()).try_inverse().expect("regular") * (j * c);
        prop_assume!(free_part.norm() > 1e-3);
        prop_assert!((rg.dq - ps.dq).norm() > 1e-6);
        prop_assert!((j * rg.dq - j * ps.dq).norm() < 1e-9);
    }

    /// Every step is finite and bounded, whatever the configuration (singular ones included).
    #[test]
    fn steps_are_finite_and_bounded(q in angles::<4>(), dp in proptest::array::uniform2(-5.0f64..5.0)) {
        let arm = Planar::<4>::unit();
        let p = arm.task(&q);
        let input = StepInput { q, p_current: p, p_next: p + Vector::<2>::new(dp[0], dp[1]), alpha: 0.1, bounds: None };
        let h = JointRange::<4>::symmetric([1.5; 4], JointCoordinates::PlanarRelative);
        let cfg = ResolverConfig::default();
        let outs = [
            ReducedGradient::<4, 2, 2>::new(cfg).step(&arm, &mut Default::default(), &h, &input),
            ProjectedGradient::<4, 2>::new(cfg).step(&arm, &mut Default::default(), &h, &input),
            PseudoInverse::<4, 2>::new(cfg).step(&arm, &mut Default::default(), &h, &input),
        ];
        for o in outs {
            prop_assert!(o.dq.iter().all(|v| v.is_finite() && v.abs() <= cfg.max_joint_step + 1e-12));
        }
    }
}

/// Example 1 worked out: with `q_a = (q1, q2)`, `J_R = [s_{2−3}, s_{3−1}]ᵀ / s_{2−1}` (eq 19) and the
/// RG step is `[J_a⁻¹; 0] dp + n nᵀ ∇H` with `n = [−s_{2−3}, −s_{3−1}, s_{2−1}]ᵀ / s_{2−1}`, so the
/// scalar in front of the dyad is `1/s²_{2−1}`. **The paper prints `1/s_{2−1}`: a misprint**
/// (`n nᵀ` carries the factor twice); this test pins the correct one.
#[test]
fn example1_closed_form_and_the_misprinted_factor() {
    let arm = Planar::<3>::unit();
    let q = Vector::<3>::new(0.3, 1.4, -0.8);
    let (p, j) = arm.task_jacobian(&q);
    let s = |a: usize, b: usize| (q[a] - q[b]).sin();
    let basis = Basis::<3, 2>::try_from_basic(&[0, 1]).expect("valid");
    let mut rg = ReducedGradient::<3, 2, 1>::new(ResolverConfig { basis: BasisPolicy::Fixed, ..raw() })
        .with_initial_basis(basis);
    let c = Vector::<3>::new(0.7, -0.2, 0.4);
    let dp = Vector::<2>::new(0.01, 0.02);
    let out = rg.step(
        &arm,
        &mut Default::default(),
        &Linear(c),
        &StepInput { q, p_current: p, p_next: p + dp, alpha: 1.0, bounds: None },
    );

    let j_a = Matrix::<2, 2>::new(j[(0, 0)], j[(0, 1)], j[(1, 0)], j[(1, 1)]);
    let j_r = j_a.try_inverse().expect("regular") * Vector::<2>::new(j[(0, 2)], j[(1, 2)]);
    assert!((j_r - Vector::<2>::new(s(1, 2), s(2, 0)) / s(1, 0)).norm() < 1e-12, "eq 19");

    let n = Vector::<3>::new(-s(1, 2), -s(2, 0), s(1, 0));
    let task = j_a.try_inverse().expect("regular") * dp;
    let expected = Vector::<3>::new(task[0], task[1], 0.0) + n * n.dot(&c) / (s(1, 0) * s(1, 0));
    assert!((out.dq - expected).norm() < 1e-12, "RG {:?} vs closed form {:?}", out.dq, expected);
    let misprinted = Vector::<3>::new(task[0], task[1], 0.0) + n * n.dot(&c) / s(1, 0);
    assert!((out.dq - misprinted).norm() > 1e-3);
}

/// Non-finite input never reaches the output.
#[test]
fn non_finite_input_is_refused() {
    let arm = Planar::<4>::unit();
    let q = Vector::<4>::new(0.1, 0.2, 0.3, 0.4);
    let p = arm.task(&q);
    let h = Linear(Vector::<4>::new(1.0, 0.0, 0.0, 0.0));
    let mut rg = ReducedGradient::<4, 2, 2>::new(ResolverConfig::default());
    let out = rg.step(
        &arm,
        &mut Default::default(),
        &h,
        &StepInput { q, p_current: p, p_next: Vector::<2>::new(f64::NAN, 0.0), alpha: 0.1, bounds: None },
    );
    assert_eq!(out.status, rg_core::resolver::StepStatus::InvalidInput);
    assert_eq!(out.q_next, q);
    assert_eq!(out.dq, Vector::<4>::zeros());
}

/// At a singular configuration (stretched arm) RG reports `Degenerate` and moves boundedly.
#[test]
fn degenerate_configuration_gives_a_bounded_step() {
    let arm = Planar::<4>::unit();
    let q = Vector::<4>::zeros();
    let p = arm.task(&q);
    let h = JointRange::<4>::symmetric([1.5; 4], JointCoordinates::PlanarRelative);
    let cfg = ResolverConfig::default();
    let input = StepInput { q, p_current: p, p_next: p + Vector::<2>::new(0.5, 0.0), alpha: 0.1, bounds: None };
    for out in [
        ReducedGradient::<4, 2, 2>::new(cfg).step(&arm, &mut Default::default(), &h, &input),
        ProjectedGradient::<4, 2>::new(cfg).step(&arm, &mut Default::default(), &h, &input),
        PseudoInverse::<4, 2>::new(cfg).step(&arm, &mut Default::default(), &h, &input),
    ] {
        assert_eq!(out.status, rg_core::resolver::StepStatus::Degenerate);
        assert!(out.dq.iter().all(|v| v.is_finite() && v.abs() <= cfg.max_joint_step));
    }
}
