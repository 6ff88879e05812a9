//! The smooth target against the `rsruckig` crate's tracking generator (`Trackig`, a Rust port
//! of Ruckig), one period at a time on the same 6-coordinate goal stream, in one process:
//! `cargo bench --bench smooth_target -- [--rounds N] [--cpu K]`.
//!
//! The stream is a Panda-sized pose path at 1 kHz with jumps of 5 cm and 0.05 rad every 3 s,
//! and a hold of 1 s every 5 s; the bounds are Franka's Cartesian limits. Ours runs on the pose
//! task, its exponential and log maps included (`rg_core::smooth_target`); `Trackig` runs on the
//! six coordinates as numbers (position and rotation vector), with each coordinate bounded by
//! the norm's bound, with no synchronisation (its recommended setting for tracking) and with
//! phase synchronisation (the straight line and the geodesic on rest-to-rest moves, as ours).
//! Each round runs every generator over the whole stream, in an order that reverses from round
//! to round; the report gives per generator the median over the rounds of each round's p50,
//! p99 and p99.9 per period, the allocations inside the timed calls (round 0, a warm-up, not
//! counted), and the ratios to ours.
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use rg_core::kinematics::Kinematics;
use rg_core::smooth_target::{SmoothTarget, TaskBounds};
use rg_core::task::PoseTask;
use rg_core::Vector;
use rsruckig::prelude::*;

mod args;

/// Counts the allocations of the timed periods.
struct Counting;
static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);
/// The allocations made inside the timed calls.
static IN_CALLS: AtomicU64 = AtomicU64::new(0);
// SAFETY: forwards to the system allocator, counting.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: the caller's contract, passed on.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract, passed on.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: the caller's contract, passed on.
        unsafe { System.realloc(ptr, layout, size) }
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

const PERIOD: f64 = 1e-3;
const PERIODS: usize = 20_000;
const LINEAR: [f64; 3] = [1.7, 13.0, 6500.0];
const ANGULAR: [f64; 3] = [2.5, 25.0, 12_500.0];

/// The goal of period `k`: a circle of 10 cm and a rocking rotation, with jumps and holds.
fn goal(k: usize) -> Vector<6> {
    let held = k % 5000 >= 4000;
    let t = if held { (k - k % 5000 + 4000) as f64 * PERIOD } else { k as f64 * PERIOD };
    let jump = if (k / 3000) % 2 == 1 { 1.0 } else { 0.0 };
    let w = std::f64::consts::TAU / 4.0;
    Vector::<6>::new(
        0.45 + 0.1 * (w * t).cos() + 0.05 * jump,
        0.1 * (w * t).sin(),
        0.45,
        std::f64::consts::PI * 0.9 + 0.05 * jump,
        0.2 * (0.5 * w * t).sin(),
        0.1,
    )
}

/// One run over the goal stream, pushing each period's time (ns), returning a sink.
type Run = Box<dyn FnMut(&[Vector<6>], &mut Vec<f64>) -> f64>;

/// One generator: a name and its run.
struct Generator {
    name: &'static str,
    run: Run,
}

fn ours() -> Generator {
    let task = PoseTask { chain: rg_core::chain::panda() };
    let bounds =
        TaskBounds::per_period(PERIOD, [LINEAR[0], ANGULAR[0]], [LINEAR[1], ANGULAR[1]], [LINEAR[2], ANGULAR[2]]);
    let run = move |goals: &[Vector<6>], times: &mut Vec<f64>| {
        let mut target = SmoothTarget::new(bounds, 3);
        let mut p = goals[0];
        let mut prepared = task.target(&p);
        for g in goals {
            let before = ALLOCATIONS.load(Ordering::Relaxed);
            let start = Instant::now();
            let next = target.next(&task, &p, &prepared, std::hint::black_box(g), None);
            times.push(start.elapsed().as_nanos() as f64);
            IN_CALLS.fetch_add(ALLOCATIONS.load(Ordering::Relaxed) - before, Ordering::Relaxed);
            (p, prepared) = (next.p, next.prepared);
        }
        p[0]
    };
    Generator { name: "ours (pose task, SO(3))", run: Box::new(run) }
}

fn trackig(name: &'static str, synchronization: Synchronization) -> Generator {
    let run = move |goals: &[Vector<6>], times: &mut Vec<f64>| {
        let mut otg = Trackig::<6, IgnoreErrorHandler>::new(None, PERIOD);
        let mut input = InputParameter::new(None);
        let mut output = OutputParameter::new(None);
        input.synchronization = synchronization;
        for (i, &start) in goals[0].iter().enumerate() {
            let b = if i < 3 { LINEAR } else { ANGULAR };
            (input.max_velocity[i], input.max_acceleration[i], input.max_jerk[i]) = (b[0], b[1], b[2]);
            input.current_position[i] = start;
        }
        let mut target = TargetState::new(None);
        for g in goals {
            for (i, &x) in g.iter().enumerate() {
                target.position[i] = x;
            }
            let before = ALLOCATIONS.load(Ordering::Relaxed);
            let start = Instant::now();
            let _ = otg.update(std::hint::black_box(&target), &input, &mut output);
            times.push(start.elapsed().as_nanos() as f64);
            IN_CALLS.fetch_add(ALLOCATIONS.load(Ordering::Relaxed) - before, Ordering::Relaxed);
            output.pass_to_input(&mut input);
        }
        input.current_position[0]
    };
    Generator { name, run: Box::new(run) }
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q) as usize]
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> Result<()> {
    let (mut rounds, mut cpu) = (7usize, None);
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut value = |name: &str| args::count(&mut it, name);
        match a.as_str() {
            "--bench" => {}
            "--rounds" => rounds = value("--rounds")?.max(1),
            "--cpu" => cpu = Some(value("--cpu")?),
            s => bail!("unknown argument {s} (--rounds N, --cpu K)"),
        }
    }
    if let Some(cpu) = cpu {
        rg_rt::sched::pin_to_core(cpu).context("--cpu")?;
    }
    let goals: Vec<Vector<6>> = (0..PERIODS).map(goal).collect();
    let mut generators = [
        ours(),
        trackig("rsruckig Trackig, no synchronisation", Synchronization::None),
        trackig("rsruckig Trackig, phase synchronisation", Synchronization::Phase),
    ];
    // [generator][round] = (p50, p99, p99.9), and the allocations.
    let mut figures = vec![Vec::new(); generators.len()];
    let mut allocations = vec![0u64; generators.len()];
    let mut times = Vec::with_capacity(PERIODS);
    let mut sink = 0.0;
    let mut order: Vec<usize> = (0..generators.len()).collect();
    for round in 0..=rounds {
        for &i in &order {
            times.clear();
            let before = IN_CALLS.load(Ordering::Relaxed);
            sink += (generators[i].run)(&goals, &mut times);
            if round > 0 {
                allocations[i] += IN_CALLS.load(Ordering::Relaxed) - before;
                times.sort_by(f64::total_cmp);
                figures[i].push([percentile(&times, 0.5), percentile(&times, 0.99), percentile(&times, 0.999)]);
            }
        }
        order.reverse();
    }
    println!("{PERIODS} periods a round, {rounds} rounds; ns per period, the median of the rounds' percentiles");
    let of = |i: usize, q: usize| median(figures[i].iter().map(|f| f[q]).collect());
    for (i, g) in generators.iter().enumerate() {
        let (p50, p99, p999) = (of(i, 0), of(i, 1), of(i, 2));
        println!(
            "{:<42} p50 {p50:>7.0}  p99 {p99:>7.0}  p99.9 {p999:>7.0}  ({:.1}x / {:.1}x ours)  allocations {}",
            g.name,
            p50 / of(0, 0),
            p99 / of(0, 1),
            allocations[i]
        );
    }
    std::hint::black_box(sink);
    Ok(())
}
