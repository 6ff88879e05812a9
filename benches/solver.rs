//! Solver benches: the full step (FK + Jacobian + gradient + basis + update + correction) of RG,
//! PG (closed-form and SVD pseudo-inverse) and PS on the paper's 4R arm, and the raw M×M solves.
//! Compare ratios within one run; absolute times on a shared VM move from run to run.
//!
//! Every bench keeps its step's data ([`Kinematics::Data`]) outside the timed loop, as the
//! controller does; for the planar arm that data is `()`.
#![allow(clippy::let_unit_value)]
use std::hint::black_box;

mod cases;

use criterion::{criterion_group, criterion_main, Criterion};
use rg_core::kinematics::Kinematics;
use rg_core::linalg::{closed_form, Factor, SmallLu};
use rg_core::objective::{JointRange, Objective};
use rg_core::resolver::{PinvMethod, ProjectedGradient, PseudoInverse, ReducedGradient, Resolver, ResolverConfig};
use rg_core::{Matrix, Vector};

fn full_step(c: &mut Criterion) {
    let cases::Planar4 { arm, h, input, cfg } = cases::planar4();
    let mut g = c.benchmark_group("step_planar4");
    let mut rg = ReducedGradient::<4, 2, 2>::new(cfg);
    g.bench_function("rg", |b| {
        let mut data = Default::default();
        b.iter(|| rg.step(&arm, &mut data, &h, black_box(&input)))
    });
    let mut pg = ProjectedGradient::<4, 2>::new(cfg);
    g.bench_function("pg_closed_form", |b| {
        let mut data = Default::default();
        b.iter(|| pg.step(&arm, &mut data, &h, black_box(&input)))
    });
    let mut pg_svd = ProjectedGradient::<4, 2> { pinv: PinvMethod::svd(), ..ProjectedGradient::new(cfg) };
    g.bench_function("pg_svd", |b| {
        let mut data = Default::default();
        b.iter(|| pg_svd.step(&arm, &mut data, &h, black_box(&input)))
    });
    let mut ps = PseudoInverse::<4, 2>::new(cfg);
    g.bench_function("ps", |b| {
        let mut data = Default::default();
        b.iter(|| ps.step(&arm, &mut data, &h, black_box(&input)))
    });
    g.finish();
}

/// The arm linearised at one configuration, `f(q) = p0 + J0 (q − q0)`: no trigonometry, so a
/// step costs only its linear algebra and basis search (what the paper's comparison is about).
struct Affine {
    q0: Vector<4>,
    p0: Vector<2>,
    j0: Matrix<2, 4>,
}

impl Kinematics<4, 2> for Affine {
    rg_core::vector_space_target!(4, 2);
    type Data = ();
    fn forward(&self, _q: &Vector<4>, _data: &mut ()) {}
    fn task(&self, q: &Vector<4>) -> Vector<2> {
        self.p0 + self.j0 * (q - self.q0)
    }
    fn task_jacobian(&self, q: &Vector<4>) -> (Vector<2>, Matrix<2, 4>) {
        (self.task(q), self.j0)
    }
}

fn algebra(c: &mut Criterion) {
    let cases::Planar4 { arm, h, input, cfg } = cases::planar4();
    let (p0, j0) = arm.task_jacobian(&input.q);
    let lin = Affine { q0: input.q, p0, j0 };
    let mut g = c.benchmark_group("algebra_planar4");
    let mut rg = ReducedGradient::<4, 2, 2>::new(cfg);
    g.bench_function("rg", |b| {
        let mut data = Default::default();
        b.iter(|| rg.step(&lin, &mut data, &h, black_box(&input)))
    });
    let mut rg_fixed =
        ReducedGradient::<4, 2, 2>::new(ResolverConfig { basis: rg_core::basis::BasisPolicy::Fixed, ..cfg });
    g.bench_function("rg_fixed_basis", |b| {
        let mut data = Default::default();
        b.iter(|| rg_fixed.step(&lin, &mut data, &h, black_box(&input)))
    });
    let zero = rg_core::objective::Zero;
    let mut rg0 = ReducedGradient::<4, 2, 2>::new(cfg);
    g.bench_function("rg_zero_objective", |b| {
        let mut data = Default::default();
        b.iter(|| rg0.step(&lin, &mut data, &zero, black_box(&input)))
    });
    let mut pg = ProjectedGradient::<4, 2>::new(cfg);
    g.bench_function("pg_closed_form", |b| {
        let mut data = Default::default();
        b.iter(|| pg.step(&lin, &mut data, &h, black_box(&input)))
    });
    let mut ps = PseudoInverse::<4, 2>::new(cfg);
    g.bench_function("ps", |b| {
        let mut data = Default::default();
        b.iter(|| ps.step(&lin, &mut data, &h, black_box(&input)))
    });
    g.finish();
}

fn matrix<const M: usize>() -> Matrix<M, M> {
    Matrix::<M, M>::from_fn(|i, j| ((i * 7 + j * 3) as f64 + 0.3).sin() + if i == j { 2.0 } else { 0.0 })
}

fn solves(c: &mut Criterion) {
    let mut g = c.benchmark_group("solve");
    let a2 = matrix::<2>();
    let b2 = Matrix::<2, 3>::from_fn(|i, j| (i + j) as f64);
    g.bench_function("2x2_closed_form", |b| {
        b.iter(|| closed_form::try_inverse(black_box(&a2)).map(|(inv, _)| inv * b2))
    });
    g.bench_function("2x2_factor", |b| b.iter(|| Factor::try_new(black_box(&a2), 0.0).map(|f| f.solve(&b2))));
    g.bench_function("2x2_nalgebra_lu", |b| b.iter(|| black_box(a2).lu().solve(&b2)));
    let a3 = matrix::<3>();
    let b3 = Matrix::<3, 4>::from_fn(|i, j| (i + j) as f64);
    g.bench_function("3x3_closed_form", |b| {
        b.iter(|| closed_form::try_inverse(black_box(&a3)).map(|(inv, _)| inv * b3))
    });
    g.bench_function("3x3_nalgebra_lu", |b| b.iter(|| black_box(a3).lu().solve(&b3)));
    let a6 = matrix::<6>();
    let b6 = Matrix::<6, 3>::from_fn(|i, j| (i + j) as f64);
    g.bench_function("6x6_small_lu", |b| b.iter(|| SmallLu::try_new(black_box(&a6)).map(|lu| lu.solve(&b6))));
    let order = *SmallLu::try_new(&a6).expect("regular").order();
    g.bench_function("6x6_small_lu_ordered", |b| {
        b.iter(|| SmallLu::try_new_ordered(black_box(&a6), &order).map(|lu| lu.solve(&b6)))
    });
    g.bench_function("6x6_cholesky_gram", |b| {
        let gram = a6 * a6.transpose();
        b.iter(|| rg_core::linalg::SmallCholesky::try_new(black_box(&gram)).map(|c| c.solve(&b6)))
    });
    g.bench_function("6x6_nalgebra_lu", |b| b.iter(|| black_box(a6).lu().solve(&b6)));
    g.finish();
}

/// FK + geometric Jacobian of the 7-DOF arms (issue 3's anchors: Pinocchio's FK + frame
/// Jacobian ≈ 0.45 µs, KDL's JntToJac ≈ 1.4 µs on this machine kind).
fn chains(c: &mut Criterion) {
    let q = rg_core::Vector::<7>::from_column_slice(&cases::ARM_Q);
    for (name, chain) in [("panda", rg_core::chain::panda()), ("iiwa", rg_core::chain::iiwa14())] {
        c.bench_function(&format!("chain/{name}/fk_jacobian"), |b| {
            b.iter(|| chain.kinematics(std::hint::black_box(&q)))
        });
    }
}

/// The sines and cosines of seven joints: the platform's `sin_cos` one at a time (what each
/// forward kinematics paid before) against [`rg_core::sincos::sin_cos_lanes`] on all seven.
fn sincos(c: &mut Criterion) {
    let q = cases::ARM_Q;
    let mut g = c.benchmark_group("sincos7");
    g.bench_function("platform", |b| {
        b.iter(|| {
            let q = black_box(&q);
            let mut s = [0.0; 7];
            let mut c = [0.0; 7];
            for i in 0..7 {
                (s[i], c[i]) = q[i].sin_cos();
            }
            (s, c)
        })
    });
    g.bench_function("lanes", |b| b.iter(|| rg_core::sincos::sin_cos_lanes(black_box(&q))));
    g.finish();
}

/// Full steps on the Panda (issue 3's anchors on this machine kind: KDL's
/// ChainIkSolverVel_pinv_nso::CartToJnt ≈ 7.8 µs, nalgebra's 6×7 SVD pseudo-inverse ≈ 3.8 µs).
///
/// Every method runs the same step: FK + Jacobian, objective, basis (RG), update, correction.
/// `measure_error_after` is off for all of them (the definition of a step; it costs one
/// more forward kinematics); `rg_with_error_after` shows that cost.
fn panda_steps(c: &mut Criterion) {
    let cases::Panda { pose, pose_input: input, position, position_input, h, cfg } = cases::panda();
    let mut g = c.benchmark_group("panda_pose");
    let mut rg = ReducedGradient::<7, 6, 1>::new(cfg);
    g.bench_function("rg", |b| {
        let mut data = Default::default();
        b.iter(|| rg.step(&pose, &mut data, &h, black_box(&input)))
    });
    // Given the limiter's box, which the step does not leave: the check's cost (issue 36: ≤ 3 %).
    let limits = rg_core::chain::panda().limits;
    let boxed = cases::not_binding(&input, &limits);
    let mut rg_box = ReducedGradient::<7, 6, 1>::new(cfg);
    g.bench_function("rg_box_free", |b| {
        let mut data = Default::default();
        b.iter(|| rg_box.step(&pose, &mut data, &h, black_box(&boxed)))
    });
    let mut rg_after = ReducedGradient::<7, 6, 1>::new(ResolverConfig { measure_error_after: true, ..cfg });
    g.bench_function("rg_with_error_after", |b| {
        let mut data = Default::default();
        b.iter(|| rg_after.step(&pose, &mut data, &h, black_box(&input)))
    });
    let mut pg = ProjectedGradient::<7, 6>::new(cfg);
    g.bench_function("pg_cholesky", |b| {
        let mut data = Default::default();
        b.iter(|| pg.step(&pose, &mut data, &h, black_box(&input)))
    });
    let mut pg_svd = ProjectedGradient::<7, 6> { pinv: PinvMethod::svd(), ..ProjectedGradient::new(cfg) };
    g.bench_function("pg_svd", |b| {
        let mut data = Default::default();
        b.iter(|| pg_svd.step(&pose, &mut data, &h, black_box(&input)))
    });
    let mut ps = PseudoInverse::<7, 6>::new(cfg);
    g.bench_function("ps", |b| {
        let mut data = Default::default();
        b.iter(|| ps.step(&pose, &mut data, &h, black_box(&input)))
    });
    g.finish();
    let input = position_input;
    let mut g = c.benchmark_group("panda_position");
    let mut rg = ReducedGradient::<7, 3, 4>::new(cfg);
    g.bench_function("rg", |b| {
        let mut data = Default::default();
        b.iter(|| rg.step(&position, &mut data, &h, black_box(&input)))
    });
    let boxed = cases::not_binding(&input, &limits);
    let mut rg_box = ReducedGradient::<7, 3, 4>::new(cfg);
    g.bench_function("rg_box_free", |b| {
        let mut data = Default::default();
        b.iter(|| rg_box.step(&position, &mut data, &h, black_box(&boxed)))
    });
    let mut pg = ProjectedGradient::<7, 3>::new(cfg);
    g.bench_function("pg_closed_form", |b| {
        let mut data = Default::default();
        b.iter(|| pg.step(&position, &mut data, &h, black_box(&input)))
    });
    let mut pg_svd = ProjectedGradient::<7, 3> { pinv: PinvMethod::svd(), ..ProjectedGradient::new(cfg) };
    g.bench_function("pg_svd", |b| {
        let mut data = Default::default();
        b.iter(|| pg_svd.step(&position, &mut data, &h, black_box(&input)))
    });
    let mut ps = PseudoInverse::<7, 3>::new(cfg);
    g.bench_function("ps", |b| {
        let mut data = Default::default();
        b.iter(|| ps.step(&position, &mut data, &h, black_box(&input)))
    });
    g.finish();
}

/// The iiwa's position task with H1 + manipulability (`config/iiwa14.toml`'s objective): the
/// manipulability term reads the step's data, the frames of its one forward kinematics.
fn shared_frames(c: &mut Criterion) {
    use rg_core::chain::Frames;
    use rg_core::objective::{Manipulability, WeightedSum};
    use rg_core::task::PositionTask;
    let chain = rg_core::chain::iiwa14();
    let h1 = JointRange::of_chain(&chain);
    let w = Manipulability::<7, 3>::new();
    let terms: [(f64, &dyn Objective<7, Frames<7>>); 2] = [(1.0, &h1), (1.0, &w)];
    let sum = WeightedSum { terms: &terms };
    let position = PositionTask { chain };
    let input = cases::position_input(&position);
    let cfg = cases::arm_config();
    let mut g = c.benchmark_group("iiwa_position_h1_manip");
    let mut rg = ReducedGradient::<7, 3, 4>::new(cfg);
    g.bench_function("rg_shared_frames", |b| {
        let mut data = Default::default();
        b.iter(|| rg.step(&position, &mut data, &sum, black_box(&input)))
    });
    let mut pg = ProjectedGradient::<7, 3>::new(cfg);
    g.bench_function("pg_shared_frames", |b| {
        let mut data = Default::default();
        b.iter(|| pg.step(&position, &mut data, &sum, black_box(&input)))
    });
    g.finish();
}

criterion_group!(benches, full_step, algebra, solves, sincos, chains, panda_steps, shared_frames);
criterion_main!(benches);
