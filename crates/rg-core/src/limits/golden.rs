//! The limiter's golden output (a regression snapshot, as RTIC's golden-output tests): a fixed
//! set of drawn episodes run through [`JointLimiter::limit`], [`JointLimiter::limit_task_first`]
//! and [`JointLimiter::guard`] on five limiters, each episode summed into a short digest that
//! `limiter.golden` holds.
//!
//! The property tests in `super::tests` say what is *right* (what passes can stop, a safe step
//! is followed, the task is kept); they cannot say that a limited step is the *largest* the
//! bounds allow, and cargo-mutants found dozens of mutants that hold back more than needed and
//! pass them. This test pins what the limiter does where it must limit: any change of a limited
//! step beyond rounding changes a digest. A deliberate change of the limiter re-blesses the
//! file, after the property tests pass:
//!
//! ```sh
//! RG_BLESS=1 cargo test -p rg-core --lib limits::golden
//! ```
//!
//! and the commit says why the output changed.
use super::*;

/// The snapshot, one line per episode: the limiter's kind, the episode, the digest.
const GOLDEN: &str = include_str!("limiter.golden");
/// Episodes per limiter and periods per episode.
const EPISODES: usize = 24;
const PERIODS: usize = 240;
/// Agreement asked of each digest value: relative, with an absolute floor (rounding only).
const TOLERANCE: f64 = 1e-10;

/// SplitMix64: the draws are the same on every machine and build.
struct Draw(u64);

impl Draw {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[lo, hi)`.
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next() >> 11) as f64 / (1u64 << 53) as f64)
    }

    fn vector(&mut self, lo: f64, hi: f64) -> Vector<3> {
        Vector::<3>::from_fn(|_, _| self.uniform(lo, hi))
    }

    /// `true` with probability `p`.
    fn chance(&mut self, p: f64) -> bool {
        self.uniform(0.0, 1.0) < p
    }
}

/// The five limiters: 0–2 the property tests' (jerk-bounded on direct limits, the same bounds
/// on a planar arm's relative angles, acceleration only); 3 relative angles with stops longer
/// than the [`RELATIVE_PERIODS`] followed exactly (the enclosure), its episodes starting in
/// motion; 4 velocity only.
fn limiter(kind: usize) -> JointLimiter<3> {
    match kind {
        0..=2 => super::tests::properties::lim(kind as u8),
        3 => JointLimiter {
            coordinates: JointCoordinates::PlanarRelative,
            lower: [-3.0; 3],
            upper: [3.0; 3],
            max_step: [0.01, 0.008, 0.009],
            max_step_change: [2e-5; 3],
            max_step_jerk: [2.5e-6; 3],
        },
        _ => super::tests::limiter(),
    }
}

/// What the goal does for a while.
enum Goal {
    /// A fixed target, often beyond the limits.
    Far(Vector<3>),
    /// Keep the step and change and add a drawn jerk, these shares of the bound (some above 1).
    Continue(Vector<3>),
    /// A target moving by this step a period.
    Moving(Vector<3>, Vector<3>),
}

/// One episode's digest: the sums of both limiters' outputs over the periods, their flags'
/// counts, the guard's verdicts, and the final motion.
fn episode(kind: usize, index: usize) -> [f64; 16] {
    let lim = limiter(kind);
    let mut draw = Draw(0x5EED_0000 + (kind as u64) * 1000 + index as u64);
    let q0 = Vector::<3>::from_fn(|i, _| lim.lower[i] + (lim.upper[i] - lim.lower[i]) * draw.uniform(0.05, 0.95));
    let mut m = Motion::at_rest(lim.coordinates.joints(&q0));
    if kind == 3 {
        // Moving from the start, up to the velocity bound: stops of up to 500 periods.
        m.step = Vector::<3>::from_fn(|i, _| draw.uniform(-1.0, 1.0) * lim.max_step[i]);
    }
    let mut goal = Goal::Far(m.q);
    let mut digest = [0.0; 16];
    for k in 0..PERIODS {
        if k == 0 || draw.chance(1.0 / 40.0) {
            goal = match draw.next() % 3 {
                0 => Goal::Far(
                    lim.coordinates.joints(&Vector::<3>::from_fn(|i, _| draw.uniform(-1.5, 1.5) * lim.upper[i])),
                ),
                1 => Goal::Continue(draw.vector(-1.3, 1.3)),
                _ => Goal::Moving(m.q + draw.vector(-0.05, 0.05), draw.vector(-0.01, 0.01)),
            };
        }
        let (candidate, goal_step) = match &mut goal {
            Goal::Far(target) => (*target, Vector::<3>::zeros()),
            Goal::Continue(jerk) => {
                let j = Vector::<3>::from_fn(|i, _| jerk[i] * lim.max_step_jerk[i].min(1e-3));
                (m.q + m.step + m.change + j, m.step + m.change)
            }
            Goal::Moving(target, step) => {
                *target += *step;
                (*target, *step)
            }
        };
        let size = [0.0, 1e-4, 1e-3, 1e-2][(draw.next() % 4) as usize];
        let mut self_motion = draw.vector(-1.0, 1.0) * size;
        if draw.chance(0.25) {
            // A joint the self-motion leaves alone: its task step alone must fit.
            self_motion[(draw.next() % 3) as usize] = 0.0;
        }
        let whole = lim.limit(&m, &candidate, &goal_step);
        let first = lim.limit_task_first(&m, &candidate, &self_motion, &goal_step);
        for i in 0..3 {
            digest[i] += whole.q_next[i];
            digest[3 + i] += first.q_next[i];
        }
        digest[6] += whole.scale;
        digest[7] += first.self_motion_scale;
        digest[8] += f64::from(u8::from(whole.accelerating)) + 2.0 * f64::from(u8::from(whole.jerk_limited));
        digest[9] += f64::from(whole.clamped) + f64::from(first.clamped);
        let verdicts = [lim.guard(&m, &whole.q_next), lim.guard(&m, &first.q_next), lim.guard(&m, &candidate)];
        digest[10] +=
            verdicts.iter().enumerate().map(|(b, v)| f64::from(u8::from(*v)) * f64::from(1u8 << b)).sum::<f64>();
        m = m.then(if index % 2 == 0 { whole.q_next } else { first.q_next });
    }
    for i in 0..3 {
        digest[11 + i] = m.q[i];
    }
    digest[14] = m.step.amax();
    digest[15] = m.change.amax();
    digest
}

fn digests() -> std::vec::Vec<(usize, usize, [f64; 16])> {
    // Limiter 3 follows its stops for 400 periods each look: fewer of its episodes.
    let episodes = |kind: usize| if kind == 3 { EPISODES / 3 } else { EPISODES };
    (0..5).flat_map(|kind| (0..episodes(kind)).map(move |e| (kind, e, episode(kind, e)))).collect()
}

fn format(digests: &[(usize, usize, [f64; 16])]) -> std::string::String {
    use core::fmt::Write;
    let mut out = std::string::String::from(
        "# rg-core limits::golden: kind episode, then 16 digest values (see golden.rs). Re-bless:\n\
         # RG_BLESS=1 cargo test -p rg-core --lib limits::golden\n",
    );
    for (kind, e, d) in digests {
        let _ = write!(out, "{kind} {e}");
        for v in d {
            let _ = write!(out, " {v:.17e}");
        }
        out.push('\n');
    }
    out
}

#[test]
fn the_limiter_does_what_it_did() {
    let now = digests();
    if std::env::var_os("RG_BLESS").is_some() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/src/limits/limiter.golden");
        std::fs::write(path, format(&now)).expect("write the golden file");
        return;
    }
    let golden: std::vec::Vec<std::vec::Vec<f64>> = GOLDEN
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
        .map(|l| l.split_whitespace().map(|v| v.parse().expect("a number")).collect())
        .collect();
    assert_eq!(golden.len(), now.len(), "episodes in limiter.golden");
    for ((kind, e, d), g) in now.iter().zip(&golden) {
        assert_eq!((g[0], g[1]), (*kind as f64, *e as f64), "episode order");
        for (j, (v, w)) in d.iter().zip(&g[2..]).enumerate() {
            assert!(
                (v - w).abs() <= TOLERANCE * w.abs().max(1.0),
                "limiter {kind}, episode {e}, digest value {j}: {v:e}, golden {w:e} (see golden.rs to re-bless)"
            );
        }
    }
}
