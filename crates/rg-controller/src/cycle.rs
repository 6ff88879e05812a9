//! The control cycle's mathematics, apart from any transport: one call per cycle, given the
//! newest setpoint and joint state (if any arrived), returns the joint reference to publish.
//! It allocates nothing, takes no lock and does not panic (tested in `tests/alloc_free.rs`).
//!
//! Per cycle, with `p^k` the target the current reference answers:
//! 1. A new setpoint is checked (layout version, `task_dim = 2`, finite target); a bad one is
//!    refused with `SETPOINT_REJECTED` and the previous target kept. Its target is `p^{k+1}`;
//!    without one, `p^{k+1} = p^k` (the arm holds its end effector while RG/PG keep climbing H).
//! 2. `q^k` is the controller's own reference (open loop, triggered), or the newest measured
//!    state if it is fresh (closed loop; else the own reference and `PLANT_LOST`).
//! 3. Before the first accepted setpoint the posture is held: `dq = 0`, `NO_SETPOINT`.
//! 4. One resolver step `q^{k+1} = q^k + dq^k` (eq 4) toward `p^{k+1}`.
//! 5. A last guard: a non-finite result keeps the previous reference (`GUARD_TRIPPED`).
use rg_core::kinematics::Kinematics;
use rg_core::objective::Objective;
use rg_core::planar::Planar;
use rg_core::resolver::{
    ProjectedGradient, PseudoInverse, ReducedGradient, Resolver, ResolverConfig, StepInput, StepStatus,
};
use rg_core::Vector;
use rg_ipc::messages::status;
use rg_ipc::{JointReference, JointState, Setpoint, LAYOUT_VERSION, MAX_JOINTS};

use crate::config::Mode;
use crate::scenario::{objective, resolver_config, Method, Scenario, ScenarioObjective};

/// One of the three resolvers, chosen at start-up.
#[derive(Debug, Clone)]
pub enum AnyResolver<const N: usize, const R: usize> {
    /// Reduced Gradient.
    Rg(ReducedGradient<N, 2, R>),
    /// Projected Gradient.
    Pg(ProjectedGradient<N, 2>),
    /// Pseudo-inverse.
    Ps(PseudoInverse<N, 2>),
}

/// The controller state of an `N`-joint planar arm (`R = N − 2`).
#[derive(Debug, Clone)]
pub struct Controller<const N: usize, const R: usize> {
    arm: Planar<N>,
    objective: ScenarioObjective<N>,
    resolver: AnyResolver<N, R>,
    mode: Mode,
    alpha: f64,
    state_timeout_ns: u64,
    /// Own reference `q^k` (the paper's absolute angles).
    q: Vector<N>,
    /// The target the reference answers, `p^k`.
    p: Vector<2>,
    setpoint_seq: u64,
    setpoint_stamp_ns: u64,
    have_setpoint: bool,
    q_measured: Vector<N>,
    measured_ns: Option<u64>,
    seq: u64,
    guard_trips: u64,
}

/// What one cycle produced besides the reference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleReport {
    /// Status bits of the reference.
    pub status: u32,
    /// Whether a new setpoint was accepted this cycle.
    pub new_setpoint: bool,
}

impl<const N: usize, const R: usize> Controller<N, R> {
    const SIZES_OK: () = assert!(N == R + 2 && N <= MAX_JOINTS, "R must be N − 2 and N ≤ MAX_JOINTS");

    /// A controller for `scenario`'s arm and objective, starting at its start posture.
    pub fn new(scenario: &Scenario, method: Method, mode: Mode, alpha: f64, state_timeout_ns: u64) -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::SIZES_OK;
        let config: ResolverConfig = resolver_config(scenario, method);
        let resolver = match method {
            Method::Rg => {
                let mut rg = ReducedGradient::<N, 2, R>::new(config);
                if let Some(b) = scenario.initial_basis::<N>() {
                    rg = rg.with_initial_basis(b);
                }
                AnyResolver::Rg(rg)
            }
            Method::Pg => AnyResolver::Pg(ProjectedGradient::new(config)),
            Method::Ps => AnyResolver::Ps(PseudoInverse::new(config)),
        };
        let arm = scenario.arm::<N>();
        let q = scenario.start::<N>();
        Self {
            p: arm.task(&q),
            arm,
            objective: objective::<N>(scenario),
            resolver,
            mode,
            alpha,
            state_timeout_ns,
            q,
            setpoint_seq: 0,
            setpoint_stamp_ns: 0,
            have_setpoint: false,
            q_measured: q,
            measured_ns: None,
            seq: 0,
            guard_trips: 0,
        }
    }

    /// The current reference `q^k`.
    pub fn q(&self) -> &Vector<N> {
        &self.q
    }

    /// Output-guard trips so far.
    pub fn guard_trips(&self) -> u64 {
        self.guard_trips
    }

    /// Stamp of the setpoint the reference answers (0: none).
    pub fn setpoint_stamp_ns(&self) -> u64 {
        self.setpoint_stamp_ns
    }

    /// The last reference before exit: the current posture held, a new `seq`, `SHUTDOWN` set.
    pub fn shutdown_reference(&mut self, now_ns: u64) -> JointReference {
        self.seq += 1;
        let mut r = JointReference::default();
        self.fill(&mut r, now_ns, status::SHUTDOWN | if self.have_setpoint { 0 } else { status::NO_SETPOINT }, 0);
        r
    }

    fn fill(&self, r: &mut JointReference, now_ns: u64, status_bits: u32, basis_mask: u32) {
        r.joint_count = N as u32;
        r.seq = self.seq;
        r.setpoint_seq = self.setpoint_seq;
        r.setpoint_stamp_ns = self.setpoint_stamp_ns;
        r.cycle_start_ns = now_ns;
        r.status = status_bits;
        r.basis_mask = basis_mask;
        r.objective = self.objective.value(&self.q);
        r.task_error = (self.arm.task(&self.q) - self.p).norm();
        for i in 0..N {
            r.q_ref[i] = self.q[i];
        }
    }

    fn accept(setpoint: &Setpoint) -> Option<Vector<2>> {
        let ok = setpoint.layout_version == LAYOUT_VERSION
            && setpoint.task_dim == 2
            && setpoint.target[0].is_finite()
            && setpoint.target[1].is_finite();
        ok.then(|| Vector::<2>::new(setpoint.target[0], setpoint.target[1]))
    }

    fn take_state(&mut self, state: &JointState, now_ns: u64) {
        if state.layout_version != LAYOUT_VERSION || state.joint_count as usize != N {
            return;
        }
        let q = Vector::<N>::from_fn(|i, _| state.q[i]);
        if q.iter().all(|v| v.is_finite()) {
            self.q_measured = q;
            self.measured_ns = Some(now_ns);
        }
    }

    /// Run one cycle at `now_ns` and write the reference into `out` (its `publish_ns` is left
    /// for the caller to stamp).
    pub fn cycle(
        &mut self,
        now_ns: u64,
        setpoint: Option<&Setpoint>,
        state: Option<&JointState>,
        out: &mut JointReference,
    ) -> CycleReport {
        let mut bits = 0;
        let mut new_setpoint = false;
        let mut p_next = self.p;
        if let Some(sp) = setpoint {
            match Self::accept(sp) {
                Some(p) => {
                    p_next = p;
                    new_setpoint = true;
                    self.have_setpoint = true;
                    self.setpoint_seq = sp.seq;
                    self.setpoint_stamp_ns = sp.stamp_ns;
                }
                None => bits |= status::SETPOINT_REJECTED,
            }
        }
        if let Some(st) = state {
            self.take_state(st, now_ns);
        }
        let mut q_k = self.q;
        if self.mode == Mode::ClosedLoop {
            match self.measured_ns {
                Some(t) if now_ns.saturating_sub(t) <= self.state_timeout_ns => q_k = self.q_measured,
                _ => bits |= status::PLANT_LOST,
            }
        }
        self.seq += 1;
        let mut basis_mask = 0;
        if !self.have_setpoint {
            bits |= status::NO_SETPOINT;
            self.q = q_k;
        } else {
            let input = StepInput { q: q_k, p_current: self.p, p_next, alpha: self.alpha };
            let out_step = match &mut self.resolver {
                AnyResolver::Rg(r) => r.step(&self.arm, &self.objective, &input),
                AnyResolver::Pg(r) => r.step(&self.arm, &self.objective, &input),
                AnyResolver::Ps(r) => r.step(&self.arm, &self.objective, &input),
            };
            match out_step.status {
                StepStatus::Ok => {}
                StepStatus::Degenerate => bits |= status::DEGENERATE,
                StepStatus::InvalidInput => bits |= status::FAULT,
            }
            if out_step.scale < 1.0 {
                bits |= status::VELOCITY_LIMITED;
            }
            if let Some(b) = out_step.basis {
                for &i in b.basic() {
                    basis_mask |= 1 << i;
                }
            }
            if out_step.q_next.iter().all(|v| v.is_finite()) {
                self.q = out_step.q_next;
                self.p = p_next;
            } else {
                bits |= status::GUARD_TRIPPED;
                self.guard_trips += 1;
            }
        }
        self.fill(out, now_ns, bits, basis_mask);
        CycleReport { status: bits, new_setpoint }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn fig2() -> Scenario {
        Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/paper/fig2.toml")).expect("fig2")
    }

    #[test]
    fn holds_before_the_first_setpoint_and_refuses_bad_ones() {
        let sc = fig2();
        let mut c = Controller::<4, 2>::new(&sc, Method::Rg, Mode::OpenLoop, sc.alpha, 1_000_000);
        let q0 = *c.q();
        let mut r = JointReference::default();
        let rep = c.cycle(1, None, None, &mut r);
        assert_eq!(rep.status, status::NO_SETPOINT);
        assert_eq!(*c.q(), q0);
        assert_eq!(r.seq, 1);
        let bad = Setpoint::new(1, 1, &[f64::NAN, 0.0]);
        let rep = c.cycle(2, Some(&bad), None, &mut r);
        assert_eq!(rep.status, status::NO_SETPOINT | status::SETPOINT_REJECTED);
        assert_eq!(*c.q(), q0);
        let mut wrong = Setpoint::new(2, 1, &[1.0, 1.0]);
        wrong.task_dim = 3;
        assert_ne!(c.cycle(3, Some(&wrong), None, &mut r).status & status::SETPOINT_REJECTED, 0);
        assert!(r.q_ref.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn matches_the_offline_step() {
        let sc = fig2();
        let mut c = Controller::<4, 2>::new(&sc, Method::Rg, Mode::OpenLoop, sc.alpha, 1_000_000);
        let p0 = sc.p0::<4>();
        let target = sc.target(&p0, 1);
        let mut r = JointReference::default();
        let rep = c.cycle(10, Some(&Setpoint::new(1, 5, &[target[0], target[1]])), None, &mut r);
        assert!(rep.new_setpoint);
        assert_eq!(r.setpoint_seq, 1);
        assert_eq!(r.setpoint_stamp_ns, 5);
        assert!(r.task_error < 1e-4, "{}", r.task_error);
        assert_ne!(r.basis_mask, 0);
    }

    #[test]
    fn closed_loop_without_state_reports_plant_lost() {
        let sc = fig2();
        let mut c = Controller::<4, 2>::new(&sc, Method::Rg, Mode::ClosedLoop, sc.alpha, 1_000);
        let mut r = JointReference::default();
        assert_ne!(c.cycle(10, None, None, &mut r).status & status::PLANT_LOST, 0);
        let mut st = JointState { joint_count: 4, ..JointState::default() };
        st.q[..4].copy_from_slice(c.q().as_slice());
        assert_eq!(c.cycle(20, None, Some(&st), &mut r).status & status::PLANT_LOST, 0);
        assert_ne!(c.cycle(5_000, None, None, &mut r).status & status::PLANT_LOST, 0);
    }
}
