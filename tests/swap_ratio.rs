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
