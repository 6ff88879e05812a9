//! The identity behind max-volume basis selection (issue 3): for the current basis, with
//! `J_R = J_a⁻¹ J_b`, `|J_R[i, j]| = |det J_a'| / |det J_a|` where `J_a'` swaps basic joint `i`
//! for free joint `j`. (Cramer's rule: replacing column i of J_a by column j of J_b gives the
//! matrix whose determinant over det J_a is the i-th entry of J_a⁻¹ b_j.) So the best single
//! swap can be read off the J_R that the RG step computes anyway.
use proptest::prelude::*;
use rg_core::basis::Basis;
use rg_core::linalg::{det, Factor};
use rg_core::resolver::j_r;
use rg_core::{Matrix, Vector};

fn check<const N: usize, const M: usize, const R: usize>(
    j: &Matrix<M, N>,
    basic: &[usize],
) -> Result<(), TestCaseError> {
    let b = Basis::<N, M>::try_from_basic(basic).expect("basis");
    let j_a = b.j_a(j);
    let d = det(&j_a);
    prop_assume!(d.abs() > 1e-3);
    let f = Factor::try_new(&j_a, 0.0).expect("invertible");
    let jr: Matrix<M, R> = j_r(&f, &b.j_b::<R>(j));
    for (i, _) in b.basic().iter().enumerate() {
        for (k, &free) in b.free().iter().enumerate() {
            let mut swapped: Vec<usize> = b.basic().to_vec();
            swapped[i] = free;
            let b2 = Basis::<N, M>::try_from_basic(&swapped).expect("swapped basis");
            // try_from_basic may order the basic joints differently: |det| does not care.
            let ratio = det(&b2.j_a(j)).abs() / d.abs();
            prop_assert!(
                (jr[(i, k)].abs() - ratio).abs() <= 1e-9 * (1.0 + ratio),
                "i {i} j {k}: |J_R| {} vs ratio {ratio}",
                jr[(i, k)].abs()
            );
        }
    }
    Ok(())
}

proptest! {
    #[test]
    fn holds_for_the_panda_position_task(q in proptest::array::uniform7(-2.8f64..2.8), pick in 0usize..35) {
        let k = rg_core::chain::panda().kinematics(&Vector::<7>::from_column_slice(&q));
        let j: Matrix<3, 7> = k.jacobian.fixed_rows::<3>(0).into_owned();
        let basic: Vec<usize> = Basis::<7, 3>::all().nth(pick).expect("35 bases").basic().to_vec();
        check::<7, 3, 4>(&j, &basic)?;
    }

    #[test]
    fn holds_for_the_panda_pose_task(q in proptest::array::uniform7(-2.8f64..2.8), pick in 0usize..7) {
        let k = rg_core::chain::panda().kinematics(&Vector::<7>::from_column_slice(&q));
        let basic: Vec<usize> = Basis::<7, 6>::all().nth(pick).expect("7 bases").basic().to_vec();
        check::<7, 6, 1>(&k.jacobian, &basic)?;
    }
}

fn max_volume_walk<const N: usize, const M: usize>(j: &Matrix<M, N>, start: Basis<N, M>) -> (Basis<N, M>, f64, usize) {
    use rg_core::basis::{select, BasisPolicy};
    let policy = BasisPolicy::MaxVolume { hysteresis: 1.0 + 1e-9 };
    let mut cur = start;
    let mut d = det(&cur.j_a(j)).abs();
    for swaps in 0..100 {
        let s = select(j, Some(cur), policy, 1e-9);
        if !s.changed {
            return (cur, d, swaps);
        }
        // Each swap raises |det J_a| by the |J_R| entry it took, as the identity says.
        let now = det(&s.basis.j_a(j)).abs();
        assert!((now - s.abs_det).abs() <= 1e-9 * now.max(1.0), "reported {} vs {now}", s.abs_det);
        assert!(now > d, "a swap raised the volume");
        cur = s.basis;
        d = now;
    }
    panic!("no local maximum after 100 swaps");
}

proptest! {
    /// R = 1: every basis is one swap from every other, so one max-volume swap finds the best.
    #[test]
    fn max_volume_finds_the_exhaustive_best_for_the_pose_task(q in proptest::array::uniform7(-2.8f64..2.8), pick in 0usize..7) {
        let k = rg_core::chain::panda().kinematics(&Vector::<7>::from_column_slice(&q));
        let start = Basis::<7, 6>::all().nth(pick).expect("basis");
        prop_assume!(det(&start.j_a(&k.jacobian)).abs() > 1e-6);
        let (_, d, swaps) = max_volume_walk(&k.jacobian, start);
        let (_, best) = rg_core::basis::best(&k.jacobian);
        prop_assert!(swaps <= 1);
        prop_assert!((d - best).abs() <= 1e-9 * best, "{d} vs {best}");
    }

    /// R = 4: a local maximum (no single swap gains), within M^{M/2} of the global best.
    #[test]
    fn max_volume_reaches_a_local_maximum_for_the_position_task(q in proptest::array::uniform7(-2.8f64..2.8), pick in 0usize..35) {
        let k = rg_core::chain::panda().kinematics(&Vector::<7>::from_column_slice(&q));
        let j: Matrix<3, 7> = k.jacobian.fixed_rows::<3>(0).into_owned();
        let start = Basis::<7, 3>::all().nth(pick).expect("basis");
        prop_assume!(det(&start.j_a(&j)).abs() > 1e-6);
        let (end, d, _) = max_volume_walk(&j, start);
        let f = Factor::try_new(&end.j_a(&j), 0.0).expect("invertible");
        let x = f.solve(&j);
        for i in 0..3 {
            for &free in end.free() {
                prop_assert!(x[(i, free)].abs() <= 1.0 + 1e-6);
            }
        }
        // With every |X| entry ≤ 1, det(J_a_best) / det(J_a_end) = det of the best basis's columns
        // of X, at most M^{M/2} by Hadamard's inequality.
        let (_, best) = rg_core::basis::best(&j);
        prop_assert!(d >= best / 3f64.powf(1.5) - 1e-12, "{d} vs best {best}");
    }
}

/// The exhaustive search read off `J_R` (every exchange's `|det J_R[I, K]|`) against every
/// partition's `|det J_a|` computed directly: with hysteresis 1 it switches to a basis as good as
/// the best (to rounding), and only when that beats the current one.
fn exchange_matches_the_direct_search<const N: usize, const M: usize, const R: usize>(
    j: &Matrix<M, N>,
    current: Basis<N, M>,
) -> Result<(), TestCaseError> {
    use rg_core::basis::{select, BasisPolicy};
    let cur_d = det(&current.j_a(j)).abs();
    prop_assume!(cur_d > 1e-6);
    let best = Basis::<N, M>::all().map(|b| det(&b.j_a(j)).abs()).fold(0.0, f64::max);
    let s = select(j, Some(current), BasisPolicy::Exhaustive { hysteresis: 1.0 }, 1e-9);
    let got = det(&s.basis.j_a(j)).abs();
    // Read off J_R = J_a⁻¹ J_b of the current basis, the reported determinant carries J_a's
    // rounding, amplified by its condition number κ: 1.4e-7 relative seen (CI, 2026-12-21) from a
    // current basis of |det| 2.5e-6, κ₁ 2.6e6. So 1e-12 κ₁ (the 1-norm condition number) beside 1e-9.
    let j_a = current.j_a(j);
    let inverse = Factor::try_new(&j_a, 0.0).expect("invertible").solve(&Matrix::<M, M>::identity());
    let norm_1 = |m: &Matrix<M, M>| m.column_iter().map(|c| c.abs().sum()).fold(0.0, f64::max);
    let kappa = norm_1(&j_a) * norm_1(&inverse);
    let tolerance = 1e-9 * got.max(1.0) + 1e-12 * kappa * got;
    prop_assert!((got - s.abs_det).abs() <= tolerance, "reported {} vs {got} (κ {kappa})", s.abs_det);
    if best > cur_d * (1.0 + 1e-6) {
        prop_assert!(s.changed && got >= best * (1.0 - 1e-9), "{got} vs best {best}");
    }
    if !s.changed {
        prop_assert!(best <= cur_d * (1.0 + 1e-6), "kept {cur_d} against {best}");
    }
    Ok(())
}

proptest! {
    #[test]
    fn the_exhaustive_search_from_j_r_finds_the_best_partition(
        q in proptest::array::uniform7(-2.8f64..2.8),
        pick in 0usize..35,
        q4 in proptest::array::uniform4(-3.1f64..3.1),
        pick4 in 0usize..6,
    ) {
        let k = rg_core::chain::panda().kinematics(&Vector::<7>::from_column_slice(&q));
        // Position (M = 3, R = 4: exchanges of one, two and three joints) and pose (R = 1).
        let j3: Matrix<3, 7> = k.jacobian.fixed_rows::<3>(0).into_owned();
        exchange_matches_the_direct_search::<7, 3, 4>(&j3, Basis::all().nth(pick).expect("35 bases"))?;
        exchange_matches_the_direct_search::<7, 6, 1>(&k.jacobian, Basis::all().nth(pick % 7).expect("7 bases"))?;
        // The paper's planar 4R arm (M = 2, R = 2).
        use rg_core::kinematics::Kinematics;
        let (_, j2) = rg_core::planar::Planar::<4>::unit().task_jacobian(&Vector::<4>::from_column_slice(&q4));
        exchange_matches_the_direct_search::<4, 2, 2>(&j2, Basis::all().nth(pick4).expect("6 bases"))?;
    }

    /// M = R = 4: exchanges of four joints too (the minors by elimination).
    #[test]
    fn the_exhaustive_search_from_j_r_covers_exchanges_of_four(
        entries in proptest::collection::vec(-1.0f64..1.0, 32),
        pick in 0usize..70,
    ) {
        let j = Matrix::<4, 8>::from_column_slice(&entries);
        exchange_matches_the_direct_search::<8, 4, 4>(&j, Basis::all().nth(pick).expect("70 bases"))?;
    }
}
