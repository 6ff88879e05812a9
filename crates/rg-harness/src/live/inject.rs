//! Fault injection for `rg-harness run --inject SPEC`: bad setpoints, pauses of the stream and
//! reset commands at given times of the streaming phase.
//!
//! `SPEC` is a comma-separated list of `KIND@START[+LENGTH]`, times in seconds from the start
//! of streaming; without `+LENGTH` an injection lasts [`ONE_SHOT_S`] (20 ms: 20 setpoints at
//! 1 kHz), so a controller that skips a few periods after an overrun still sees it. Kinds:
//!
//! | kind | what is sent instead of the path sample |
//! |---|---|
//! | `nan` | target `x = NaN` |
//! | `inf` | target `x = +∞, y = −∞` |
//! | `huge` | target `x = y = 1e300` (finite, unreachable) |
//! | `unreachable` | the position twice the arm's reach from its reach centre |
//! | `wrong_version` | a setpoint with `layout_version = 0` |
//! | `wrong_dim` | a setpoint with `task_dim = 3` (2 for a position task) |
//! | `jump` | the path sample's position pulled 15 % toward the reach centre (reachable, far) |
//! | `pause` | nothing: the stream stops (and resumes further along the path) |
//! | `reset` | the path sample with `FLAG_RESET` |
//! | `replay` | the path sample as an old message: `seq = 1`, stamped long ago |
//! | `second_source` | the path sample, and from a second publisher the same sample moved 5 % toward the reach centre |
//! | `late_burst` | nothing during the window; at its end every held-back setpoint at once, in order, with its own stamp |
use anyhow::{bail, Context as _};
use rg_core::kinematics::Reach;
use rg_ipc::Setpoint;

/// What an injection does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// NaN target.
    Nan,
    /// Infinite target.
    Inf,
    /// 1e300 target.
    Huge,
    /// Beyond the reach.
    Unreachable,
    /// `layout_version = 0`.
    WrongVersion,
    /// `task_dim = 3`.
    WrongDim,
    /// A reachable target far from the path.
    Jump,
    /// No setpoints.
    Pause,
    /// `FLAG_RESET`.
    Reset,
    /// An old `seq`.
    Replay,
    /// A second publisher.
    SecondSource,
    /// Held back, then sent at once.
    LateBurst,
}

impl Kind {
    /// Each kind with its name in `SPEC`.
    const NAMES: [(Self, &'static str); 12] = [
        (Self::Nan, "nan"),
        (Self::Inf, "inf"),
        (Self::Huge, "huge"),
        (Self::Unreachable, "unreachable"),
        (Self::WrongVersion, "wrong_version"),
        (Self::WrongDim, "wrong_dim"),
        (Self::Jump, "jump"),
        (Self::Pause, "pause"),
        (Self::Reset, "reset"),
        (Self::Replay, "replay"),
        (Self::SecondSource, "second_source"),
        (Self::LateBurst, "late_burst"),
    ];

    fn parse(s: &str) -> Option<Self> {
        Self::NAMES.iter().find(|&&(_, name)| name == s).map(|&(kind, _)| kind)
    }

    /// Its name in `SPEC` (and in the report's `injected`).
    pub fn name(self) -> &'static str {
        Self::NAMES.iter().find(|&&(kind, _)| kind == self).map_or("", |&(_, name)| name)
    }
}

/// One scheduled injection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Injection {
    /// What.
    pub kind: Kind,
    /// From, s after streaming began.
    pub start_s: f64,
    /// For how long, s.
    pub length_s: f64,
}

/// How long an injection given without `+LENGTH` lasts, s.
pub const ONE_SHOT_S: f64 = 0.02;

/// A parsed `--inject` schedule.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Schedule {
    items: Vec<Injection>,
}

/// What to send at one setpoint deadline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// This setpoint.
    Send(Setpoint),
    /// Nothing (a pause).
    Skip,
    /// This setpoint, and another one from a second publisher.
    SendAlso(Setpoint, Setpoint),
    /// Hold this setpoint back until the window ends.
    Defer(Setpoint),
}

impl Schedule {
    /// Parse `KIND@START[+LENGTH],…`.
    pub fn parse(spec: &str) -> anyhow::Result<Self> {
        let mut items = Vec::new();
        for part in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let (kind, when) =
                part.split_once('@').with_context(|| format!("--inject {part:?}: expected KIND@START"))?;
            let kind = Kind::parse(kind).with_context(|| {
                format!("--inject {part:?}: unknown kind {kind:?} (nan, inf, huge, unreachable, wrong_version, wrong_dim, jump, pause, reset, replay, second_source, late_burst)")
            })?;
            let (start, length) = match when.split_once('+') {
                Some((a, b)) => (a, Some(b)),
                None => (when, None),
            };
            let num = |s: &str| -> anyhow::Result<f64> {
                let v: f64 =
                    s.parse().with_context(|| format!("--inject {part:?}: {s:?} is not a number of seconds"))?;
                if !(v.is_finite() && v >= 0.0) {
                    bail!("--inject {part:?}: times must be ≥ 0");
                }
                Ok(v)
            };
            let length_s = length.map(num).transpose()?.unwrap_or(ONE_SHOT_S);
            items.push(Injection { kind, start_s: num(start)?, length_s });
        }
        Ok(Self { items })
    }

    /// Whether `kind` is scheduled.
    pub fn has(&self, kind: Kind) -> bool {
        self.items.iter().any(|i| i.kind == kind)
    }

    /// Whether nothing is scheduled.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// The end of the last injection, s.
    pub fn end_s(&self) -> f64 {
        self.items.iter().map(|i| i.start_s + i.length_s).fold(0.0, f64::max)
    }

    /// The injection [`Schedule::apply`] makes at `t_s`, if any (the first scheduled one of
    /// those whose window holds `t_s`).
    pub fn active(&self, t_s: f64) -> Option<Kind> {
        self.items.iter().find(|i| t_s >= i.start_s && t_s < i.start_s + i.length_s).map(|i| i.kind)
    }

    /// What to send at `t_s` into the stream, given the regular setpoint and the arm's reach.
    pub fn apply(&self, t_s: f64, regular: Setpoint, reach: &Reach) -> Action {
        // The position rows: the first three of a pose, all of a position task.
        let position = (regular.task_dim as usize).min(3);
        let Some(kind) = self.active(t_s) else {
            return Action::Send(regular);
        };
        let mut sp = regular;
        match kind {
            Kind::Nan => sp.target[0] = f64::NAN,
            Kind::Inf => {
                sp.target[0] = f64::INFINITY;
                sp.target[1] = f64::NEG_INFINITY;
            }
            Kind::Huge => {
                sp.target[0] = 1e300;
                sp.target[1] = 1e300;
            }
            Kind::Unreachable => {
                for i in 0..position {
                    sp.target[i] = reach.centre[i];
                }
                sp.target[0] += 2.0 * reach.r_max;
            }
            Kind::WrongVersion => sp.layout_version = 0,
            Kind::WrongDim => sp.task_dim = if sp.task_dim == 3 { 2 } else { 3 },
            Kind::Jump => {
                for i in 0..position {
                    sp.target[i] = reach.centre[i] + (sp.target[i] - reach.centre[i]) * 0.85;
                }
            }
            Kind::Pause => return Action::Skip,
            Kind::Reset => sp.flags |= Setpoint::FLAG_RESET,
            Kind::Replay => {
                // An old message again: the stream's first `seq`, stamped long ago.
                sp.seq = 1;
                sp.stamp_ns = 1;
            }
            Kind::SecondSource => {
                let mut other = regular;
                for i in 0..position {
                    other.target[i] = reach.centre[i] + (other.target[i] - reach.centre[i]) * 0.95;
                }
                return Action::SendAlso(regular, other);
            }
            Kind::LateBurst => return Action::Defer(regular),
        }
        Action::Send(sp)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const REACH: Reach = Reach { centre: [0.0; 3], r_min: 0.0, r_max: 4.0 };

    #[test]
    fn parses_and_applies_a_schedule() {
        let s = Schedule::parse("nan@0.5, pause@1+0.2,jump@2+0.01").expect("spec");
        assert_eq!(s.active(0.51), Some(Kind::Nan));
        assert_eq!(s.active(1.1).map(Kind::name), Some("pause"));
        assert_eq!(s.active(1.5), None);
        assert!(Kind::NAMES.iter().all(|&(kind, name)| Kind::parse(name) == Some(kind) && kind.name() == name));
        assert!((s.end_s() - 2.01).abs() < 1e-12);
        let regular = Setpoint::new(1, 0, &[2.0, 1.0]);
        assert_eq!(s.apply(0.1, regular, &REACH), Action::Send(regular));
        for t in [0.5, 0.51, 0.519] {
            let Action::Send(bad) = s.apply(t, regular, &REACH) else { panic!("sent") };
            assert!(bad.target[0].is_nan(), "a one-shot injection lasts 20 ms: {t}");
        }
        assert_eq!(s.apply(0.521, regular, &REACH), Action::Send(regular), "over after 20 ms");
        assert_eq!(s.apply(1.1, regular, &REACH), Action::Skip);
        assert_eq!(s.apply(1.3, regular, &REACH), Action::Send(regular));
        let Action::Send(j) = s.apply(2.005, regular, &REACH) else { panic!("sent") };
        assert!((j.target[0] - 1.7).abs() < 1e-12);
        for bad in ["nan", "x@1", "nan@-1", "nan@1+x"] {
            assert!(Schedule::parse(bad).is_err(), "{bad}");
        }
    }
}
