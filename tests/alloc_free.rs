//! The resolvers allocate nothing: a counting global allocator around 100 000 steps reads 0.
//! The count is the test thread's own (`thread_allocations`): libtest's main thread allocates
//! lazily at scheduling-dependent times, which a process-wide count would pick up.
use rg_core::kinematics::Kinematics;
use rg_core::objective::{JointCoordinates, JointRange};
use rg_core::planar::Planar;
use rg_core::resolver::{ProjectedGradient, PseudoInverse, ReducedGradient, Resolver, ResolverConfig, StepInput};
use rg_core::Vector;
use rg_rt::alloc_counter::{allocations, thread_allocations, CountingAllocator};

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

fn steps<Rv: Resolver<4, 2>>(mut resolver: Rv, count: usize) -> (u64, Vector<4>) {
    // The fig2 arm and objective, walking the fig2 line back and forth.
    let arm = Planar::<4>::unit();
    let h = JointRange::<4>::symmetric([90f64.to_radians(); 4], JointCoordinates::PlanarRelative);
    let mut q = Vector::<4>::new(15f64, -15.0, 0.0, 90.0).map(f64::to_radians);
    let a = arm.task(&q);
    let b = Vector::<2>::new(2.5, 0.7);
    let before = thread_allocations();
    for k in 0..count {
        let s = |k: usize| {
            let t = (k % 400) as f64 / 199.0;
            if t <= 1.0 {
                t
            } else {
                2.0 - t
            }
        };
        let input = StepInput { q, p_current: a + (b - a) * s(k), p_next: a + (b - a) * s(k + 1), alpha: 0.1 };
        q = std::hint::black_box(resolver.step(&arm, &h, &input)).q_next;
    }
    (thread_allocations() - before, q)
}

#[test]
fn hundred_thousand_steps_allocate_nothing() {
    // The counter works: it sees an allocation made on purpose.
    let (before, before_thread) = (allocations(), thread_allocations());
    let v = std::hint::black_box(vec![1u8; 64]);
    assert!(allocations() > before, "the counting allocator is not installed");
    assert_eq!(thread_allocations(), before_thread + 1, "the thread counter missed the allocation");
    drop(v);

    let cfg = ResolverConfig::default();
    let (rg, q) = steps(ReducedGradient::<4, 2, 2>::new(cfg), 100_000);
    assert_eq!(rg, 0, "RG allocated");
    assert!(q.iter().all(|v| v.is_finite()));
    let (pg, _) = steps(ProjectedGradient::<4, 2>::new(cfg), 100_000);
    assert_eq!(pg, 0, "PG allocated");
    let (ps, _) = steps(PseudoInverse::<4, 2>::new(cfg), 100_000);
    assert_eq!(ps, 0, "PS allocated");
}
