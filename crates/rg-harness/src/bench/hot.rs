//! The job's work in a hot loop, in the bench's own process: its resolver step and its whole
//! cycle, timed back to back with nothing between them, so the caches stay warm. The live
//! compute time of the same job (woken by the clock every period, caches cold) is judged
//! against these (`ratio.compute_p50_over_hot_step`). `benches/cycle.rs` times the same
//! [`HotCycle`] under criterion.
//!
//! Each figure is the min and the median over `rounds` of the mean time of `steps` in a row.
use std::hint::black_box;

use rg_config::model::ModelVisitor;
use rg_config::SystemConfig;
use rg_core::kinematics::Kinematics;
use rg_core::objective::Objective;
use rg_core::resolver::{Resolver, ResolverConfig, StepInput};
use rg_cycle::cycle::{Controller, CycleReport};
use rg_ipc::{JointReference, JointState, Setpoint};
use rg_model::{AnyResolver, Method, Model, Settings};
use rg_rt::clock::monotonic_ns;
use rg_rt::stats::{LatencyHistogram, Percentiles};
use serde::Serialize;

/// The joint state a [`HotCycle`] feeds its controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HotPlant {
    /// None: open loop.
    None,
    /// The ideal plant's: the last reference.
    Ideal,
    /// The reference before the last one: a servo a cycle behind.
    Lagging,
}

/// The controller's whole cycle without the IPC around it: one fresh setpoint a period along
/// the scenario's path (forth and back), the joint state of `plant`.
pub struct HotCycle<K, O, const N: usize, const M: usize, const R: usize>
where
    K: Kinematics<N, M>,
{
    controller: Controller<K, O, N, M, R>,
    path: Vec<Vec<f64>>,
    plant: HotPlant,
    period_ns: u64,
    reference: JointReference,
    previous: JointReference,
    state: JointState,
    now: u64,
    k: u64,
}

impl<K, O, const N: usize, const M: usize, const R: usize> HotCycle<K, O, N, M, R>
where
    K: Kinematics<N, M>,
    O: Objective<N, K::Data>,
{
    /// RG's cycle on `model` with `settings`, fed by `plant`.
    pub fn new(model: Model<K, O, N, M>, settings: Settings, plant: HotPlant) -> Self {
        let p0 = model.p0();
        let path = (0..model.samples).map(|k| model.target(&p0, k).as_slice().to_vec()).collect();
        let period_ns = (settings.period_s * 1e9).round() as u64;
        Self {
            controller: Controller::new(model, Method::Rg, settings, None),
            path,
            plant,
            period_ns,
            reference: JointReference::default(),
            previous: JointReference::default(),
            state: JointState { joint_count: N as u32, ..JointState::default() },
            now: period_ns,
            k: 0,
        }
    }

    /// One period: the next setpoint offered, one cycle.
    pub fn once(&mut self) -> CycleReport {
        self.now += self.period_ns;
        self.k += 1;
        let leg = self.path.len().max(2) as u64 - 1;
        let i = self.k % (2 * leg);
        let sample = &self.path[(if i <= leg { i } else { 2 * leg - i }) as usize];
        let at = rg_ipc::time::Instant::from_ns(self.now);
        self.controller.offer(&Setpoint::new(self.k, self.now - self.period_ns, sample), 1, at);
        let measured = if self.plant == HotPlant::Lagging { &self.previous } else { &self.reference };
        self.state.seq = self.k;
        self.state.stamp_ns = self.now;
        self.state.reference_seq = measured.seq;
        self.state.q[..N].copy_from_slice(&measured.q_ref[..N]);
        let state = (self.plant != HotPlant::None).then_some(&self.state);
        self.previous = self.reference;
        self.controller.cycle(at, 0, None, state, &mut self.reference)
    }

    /// The last reference.
    pub fn reference(&self) -> &JointReference {
        &self.reference
    }

    /// Stamp the cycle's own phases with `clock` ([`Controller::with_clock`]).
    pub fn with_clock(mut self, clock: fn() -> u64) -> Self {
        self.controller = self.controller.with_clock(clock);
        self
    }
}

/// The min and the median over the rounds of a step's mean time, ns.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Timed {
    /// Fastest round.
    pub min_ns: f64,
    /// Median round.
    pub median_ns: f64,
}

/// What [`measure`] timed.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Hot {
    /// The job's RG step at its start posture, toward its path's first sample (FK and
    /// Jacobian, gradient, basis, eqs 10–15; `benches/steps.rs`'s definition of a step).
    pub step: Timed,
    /// The job's whole cycle open loop ([`HotCycle`]): stream, target, step, limiter, guard,
    /// the error and objective at the new reference.
    pub cycle: Timed,
    /// The hot cycle's own phases, stamped as the live controller stamps them, ns:
    /// `[target, step, limits]` (`rg_ipc::messages::phase`; `target` includes the setpoint's
    /// offer, which the live loop counts in `setpoints`). Their tails are the work's own.
    pub cycle_phases: [Percentiles; 3],
}

/// Time `f` (`steps` calls a round, `rounds` rounds after one untimed).
fn timed(rounds: usize, steps: usize, mut f: impl FnMut()) -> Timed {
    for _ in 0..steps {
        f();
    }
    let mut means: Vec<f64> = (0..rounds.max(1))
        .map(|_| {
            let start = std::time::Instant::now();
            for _ in 0..steps {
                f();
            }
            start.elapsed().as_secs_f64() * 1e9 / steps.max(1) as f64
        })
        .collect();
    means.sort_by(f64::total_cmp);
    Timed { min_ns: means[0], median_ns: means[means.len() / 2] }
}

/// The job of `cfg` hot: its step and its cycle, `rounds` rounds of `steps` each.
pub fn measure(cfg: &SystemConfig, rounds: usize, steps: usize) -> anyhow::Result<Hot> {
    let settings = rg_config::system::ControllerConfig { mode: rg_config::Mode::OpenLoop, ..cfg.controller.clone() }
        .settings(cfg.alpha());
    Ok(cfg.scenario.visit(Measure { settings, rounds, steps })?)
}

struct Measure {
    settings: Settings,
    rounds: usize,
    steps: usize,
}

impl ModelVisitor for Measure {
    type Output = Hot;
    fn visit<K, O, const N: usize, const M: usize, const R: usize>(self, model: Model<K, O, N, M>) -> Hot
    where
        K: Kinematics<N, M> + Copy + std::fmt::Debug + Send + 'static,
        O: Objective<N, K::Data> + Copy + std::fmt::Debug + Send + 'static,
    {
        let config = ResolverConfig { measure_error_after: false, ..model.resolver_config(Method::Rg) };
        let mut resolver = AnyResolver::<N, M, R>::new(Method::Rg, config, model.initial_basis);
        let p0 = model.p0();
        let input = StepInput {
            q: model.start,
            p_current: p0,
            p_next: model.target(&p0, 1),
            alpha: self.settings.alpha,
            bounds: None,
        };
        let (kin, objective) = (model.kinematics, model.objective);
        let mut data = K::Data::default();
        let step = timed(self.rounds, self.steps, || {
            black_box(resolver.step(&kin, &mut data, &objective, black_box(&input)));
        });
        let mut hot = HotCycle::<K, O, N, M, R>::new(model.clone(), self.settings, HotPlant::None);
        let cycle = timed(self.rounds, self.steps, || {
            black_box(hot.once());
        });
        // The phases apart, as many cycles again, stamped.
        let mut stamped = HotCycle::<K, O, N, M, R>::new(model, self.settings, HotPlant::None).with_clock(monotonic_ns);
        let mut phases: [LatencyHistogram; 3] = core::array::from_fn(|_| LatencyHistogram::new());
        for _ in 0..self.rounds.max(1) * self.steps.max(1) {
            let start = monotonic_ns();
            let report = stamped.once();
            let end = monotonic_ns();
            let s = report.stamps;
            if s.target_ns != 0 {
                for (h, (a, b)) in
                    phases.iter_mut().zip([(start, s.target_ns), (s.target_ns, s.step_ns), (s.step_ns, end)])
                {
                    h.record(b.saturating_sub(a));
                }
            }
        }
        Hot { step, cycle, cycle_phases: phases.map(|h| h.percentiles()) }
    }
}
