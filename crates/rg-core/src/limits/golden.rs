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
use crate::golden::Draw;

/// The snapshot, one line per episode: the limiter's kind, the episode, the digest.
const GOLDEN: &str = include_str!("limiter.golden");
/// Episodes per limiter and periods per episode.
const EPISODES: usize = 24;
const PERIODS: usize = 240;

/// Three draws in `[lo, hi)`.
fn vector(draw: &mut Draw, lo: f64, hi: f64) -> Vector<3> {
    Vector::<3>::from_fn(|_, _| draw.uniform(lo, hi))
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
                1 => Goal::Continue(vector(&mut draw, -1.3, 1.3)),
                _ => Goal::Moving(m.q + vector(&mut draw, -0.05, 0.05), vector(&mut draw, -0.01, 0.01)),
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
        let mut self_motion = vector(&mut draw, -1.0, 1.0) * size;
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

#[test]
fn the_limiter_does_what_it_did() {
    let now: std::vec::Vec<_> = digests().into_iter().map(|(kind, e, d)| (kind, e, d.to_vec())).collect();
    crate::golden::check("limits::golden", "src/limits/limiter.golden", GOLDEN, &now);
}
