//! The solver benches' steps timed in interleaved rounds, in one process, for RG / PG ratios that
//! a shared VM's drift does not bias: `cargo bench --bench steps -- [--rounds N] [--steps N]
//! [--cpu K] [--method NAME …] [SHAPE …]` (shapes: `step_planar4`, `panda_pose`,
//! `panda_position`; `--method` keeps only the named methods, e.g. for counting one step's
//! instructions under valgrind).
//!
//! Each round runs every step `--steps` times in a row and takes its mean time a step; the
//! order of the steps reverses from one round to the next. The report gives, for each step, the
//! min and the median over the rounds, and RG's time over this step's, by min and by median.
//! Criterion's `solver` bench times the same inputs ([`cases`]) one step after another, so on a
//! noisy host its ratios compare minutes apart; these compare within a round.
//!
//! `rg_box_free` is RG given the limiter's box (`StepInput::bounds`) that its step stays in,
//! the cost of the check (issue 36: within 3 % of `rg`); `rg_box_held` a box that holds its
//! basic joint that moves most, at half its step, from the basis that has it basic: the step,
//! the hold and the step again in a basis without it.
//!
//! It also prints the Panda's end pose at the benches' posture, for checking another library's
//! model of the arm against ours (`benches/README.md`, "The step and the cycle in a loop").
use std::hint::black_box;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use rg_core::kinematics::Kinematics;
use rg_core::objective::Objective;
use rg_core::resolver::{ProjectedGradient, PseudoInverse, ReducedGradient, Resolver, StepInput};

mod args;
mod cases;

/// One timed step: its shape, its method, and a loop of `n` steps returning a sink.
struct Entry<'a> {
    shape: &'static str,
    method: &'static str,
    run: Box<dyn FnMut(usize) -> f64 + 'a>,
}

/// A loop of `n` steps of `resolver` on `kin`, `objective`, `input`, as criterion's `b.iter`
/// runs it: the input through `black_box`, the output into it.
fn entry<'a, R, K, O, const N: usize, const M: usize>(
    shape: &'static str,
    method: &'static str,
    mut resolver: R,
    kin: &'a K,
    objective: &'a O,
    input: &'a StepInput<N, M>,
) -> Entry<'a>
where
    R: Resolver<N, M> + 'a,
    K: Kinematics<N, M>,
    O: Objective<N, K::Data>,
{
    let mut data = K::Data::default();
    let run = move |n: usize| {
        let mut sink = 0.0;
        for _ in 0..n {
            sink += black_box(resolver.step(kin, &mut data, objective, black_box(input))).dq[0];
        }
        sink
    };
    Entry { shape, method, run: Box::new(run) }
}

/// A box that binds `input`'s RG step: the limiter's box at rest at `input.q` with the basic
/// joint that moves most held at half its step (so the step holds it and changes the basis).
/// `rg` is the step's resolver, run once here.
pub fn binding<K, O, R, const N: usize, const M: usize>(
    mut rg: R,
    kin: &K,
    objective: &O,
    input: &StepInput<N, M>,
    limits: &[rg_core::chain::JointLimits; N],
) -> StepInput<N, M>
where
    R: Resolver<N, M>,
    K: Kinematics<N, M>,
    O: Objective<N, K::Data>,
{
    let limiter = rg_core::limits::JointLimiter::new(limits, 1e-3);
    let mut bx = limiter.step_box(&rg_core::limits::Motion::at_rest(input.q), &input.q);
    let out = rg.step(kin, &mut Default::default(), objective, input);
    let basic = out.basis.expect("RG's basis");
    let k = *basic.basic().iter().max_by(|a, b| out.dq[**a].abs().total_cmp(&out.dq[**b].abs())).expect("M > 0");
    if out.dq[k] > 0.0 {
        bx.upper[k] = 0.5 * out.dq[k];
    } else {
        bx.lower[k] = 0.5 * out.dq[k];
    }
    StepInput { bounds: Some(bx), ..*input }
}

/// [`entry`] for a step that holds a joint every time: the resolver returns to `basis` (which
/// holds it as basic) before each step, as it would stand before the step that reaches a limit.
fn held_entry<'a, K, O, const N: usize, const M: usize, const R: usize>(
    shape: &'static str,
    resolver: ReducedGradient<N, M, R>,
    kin: &'a K,
    objective: &'a O,
    input: &'a StepInput<N, M>,
) -> Vec<Entry<'a>>
where
    K: Kinematics<N, M>,
    O: Objective<N, K::Data>,
{
    let first =
        resolver.clone().step(kin, &mut Default::default(), objective, &StepInput { bounds: None, ..*input }).basis;
    let mut resolver = match first {
        Some(b) => resolver.with_initial_basis(b),
        None => resolver,
    };
    assert_ne!(
        resolver.clone().step(kin, &mut Default::default(), objective, input).held,
        0,
        "{shape}: the box holds no joint"
    );
    let mut data = K::Data::default();
    let run = move |n: usize| {
        let mut sink = 0.0;
        for _ in 0..n {
            resolver.reset();
            sink += black_box(resolver.step(kin, &mut data, objective, black_box(input))).dq[0];
        }
        sink
    };
    vec![Entry { shape, method: "rg_box_held", run: Box::new(run) }]
}

/// One shape's entries: its kinematics, objective and input, and each `method => resolver`.
macro_rules! shape {
    ($shape:expr, $kin:expr, $objective:expr, $input:expr, $($method:expr => $resolver:expr),+ $(,)?) => {
        vec![$(entry($shape, $method, $resolver, $kin, $objective, $input)),+]
    };
}

struct Args {
    rounds: usize,
    steps: usize,
    cpu: Option<usize>,
    shapes: Vec<String>,
    methods: Vec<String>,
}

fn parse_args() -> Result<Args> {
    let mut args = Args { rounds: 21, steps: 10_000, cpu: None, shapes: Vec::new(), methods: Vec::new() };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut value = |name: &str| args::count(&mut it, name);
        match a.as_str() {
            // `cargo bench` passes `--bench` to every bench binary.
            "--bench" => {}
            "--rounds" => args.rounds = value("--rounds")?.max(1),
            "--steps" => args.steps = value("--steps")?.max(1),
            "--cpu" => args.cpu = Some(value("--cpu")?),
            "--method" => args.methods.push(it.next().context("--method needs a name")?),
            s if s.starts_with("--") => bail!("unknown option {s} (--rounds N, --steps N, --cpu K, --method NAME)"),
            s => args.shapes.push(s.to_owned()),
        }
    }
    Ok(args)
}

fn main() -> Result<()> {
    let args = parse_args()?;
    if let Some(cpu) = args.cpu {
        rg_rt::sched::pin_to_core(cpu).context("--cpu")?;
    }
    let planar = cases::planar4();
    let panda = cases::panda();
    let (p, a) = (&planar, &panda);
    // RG given the limiter's box: one its step stays in, and one that holds a basic joint.
    let limits = rg_core::chain::panda().limits;
    let pose_free = cases::not_binding(&a.pose_input, &limits);
    let pose_held = binding(ReducedGradient::<7, 6, 1>::new(a.cfg), &a.pose, &a.h, &a.pose_input, &limits);
    let position_free = cases::not_binding(&a.position_input, &limits);
    let position_held = binding(ReducedGradient::<7, 3, 4>::new(a.cfg), &a.position, &a.h, &a.position_input, &limits);
    let mut entries: Vec<Entry<'_>> = [
        shape!("step_planar4", &p.arm, &p.h, &p.input,
            "rg" => ReducedGradient::<4, 2, 2>::new(p.cfg),
            "pg_closed_form" => ProjectedGradient::<4, 2>::new(p.cfg),
            "ps" => PseudoInverse::<4, 2>::new(p.cfg)),
        shape!("panda_pose", &a.pose, &a.h, &a.pose_input,
            "rg" => ReducedGradient::<7, 6, 1>::new(a.cfg),
            "pg_cholesky" => ProjectedGradient::<7, 6>::new(a.cfg),
            "ps" => PseudoInverse::<7, 6>::new(a.cfg)),
        shape!("panda_pose", &a.pose, &a.h, &pose_free, "rg_box_free" => ReducedGradient::<7, 6, 1>::new(a.cfg)),
        held_entry("panda_pose", ReducedGradient::<7, 6, 1>::new(a.cfg), &a.pose, &a.h, &pose_held),
        shape!("panda_position", &a.position, &a.h, &a.position_input,
            "rg" => ReducedGradient::<7, 3, 4>::new(a.cfg),
            "pg_closed_form" => ProjectedGradient::<7, 3>::new(a.cfg),
            "ps" => PseudoInverse::<7, 3>::new(a.cfg)),
        shape!("panda_position", &a.position, &a.h, &position_free,
            "rg_box_free" => ReducedGradient::<7, 3, 4>::new(a.cfg)),
        held_entry("panda_position", ReducedGradient::<7, 3, 4>::new(a.cfg), &a.position, &a.h, &position_held),
    ]
    .into_iter()
    .flatten()
    .collect();
    entries.retain(|e| args.shapes.is_empty() || args.shapes.iter().any(|s| s == e.shape));
    entries.retain(|e| args.methods.is_empty() || args.methods.iter().any(|m| m == e.method));
    if entries.is_empty() {
        bail!("no such shape among {:?} (step_planar4, panda_pose, panda_position)", args.shapes);
    }

    // Warm-up: one round's worth of each, untimed.
    let mut sink = 0.0;
    for e in &mut entries {
        sink += (e.run)(args.steps);
    }
    let mut times = vec![Vec::with_capacity(args.rounds); entries.len()];
    let mut order: Vec<usize> = (0..entries.len()).collect();
    for _ in 0..args.rounds {
        for &i in &order {
            let start = Instant::now();
            sink += (entries[i].run)(args.steps);
            times[i].push(start.elapsed().as_secs_f64() * 1e9 / args.steps as f64);
        }
        order.reverse();
    }

    report(&args, &entries, &mut times);
    let pose = panda.pose.chain.pose(&panda.pose_input.q);
    println!(
        "panda end pose at {:?}: p = ({:.12}, {:.12}, {:.12}), R00 R10 R22 = {:.9} {:.9} {:.9}",
        cases::ARM_Q,
        pose.p[0],
        pose.p[1],
        pose.p[2],
        pose.r[(0, 0)],
        pose.r[(1, 0)],
        pose.r[(2, 2)]
    );
    // The sink keeps every step's result alive; it is meaningless as a number.
    black_box(sink);
    Ok(())
}

/// Prints min and median a step, and RG's over each step's, by min and by median.
fn report(args: &Args, entries: &[Entry<'_>], times: &mut [Vec<f64>]) {
    let stats: Vec<(f64, f64)> = times
        .iter_mut()
        .map(|t| {
            t.sort_by(f64::total_cmp);
            (t[0], t[t.len() / 2])
        })
        .collect();
    println!(
        "steps: {} rounds × {} steps each{}; ns a step",
        args.rounds,
        args.steps,
        args.cpu.map_or(String::new(), |c| format!(", pinned to cpu {c}"))
    );
    println!(
        "{:<16} {:<16} {:>9} {:>9} {:>12} {:>12}",
        "shape", "method", "min", "median", "rg/this min", "rg/this med"
    );
    for (i, e) in entries.iter().enumerate() {
        let rg = entries.iter().position(|r| r.shape == e.shape && r.method == "rg").map(|r| stats[r]);
        let (min, med) = stats[i];
        let ratio = |rg: f64, this: f64| format!("{:.3}", rg / this);
        let (rmin, rmed) = match rg {
            Some((rg_min, rg_med)) if e.method != "rg" => (ratio(rg_min, min), ratio(rg_med, med)),
            _ => (String::new(), String::new()),
        };
        println!("{:<16} {:<16} {:>9.1} {:>9.1} {:>12} {:>12}", e.shape, e.method, min, med, rmin, rmed);
    }
}
