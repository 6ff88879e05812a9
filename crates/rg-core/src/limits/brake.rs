//! One joint's jerk-limited brake in the discrete time of the control period: the stop that
//! [`super::JointLimiter`] always keeps room for, and the one every hold runs.
//!
//! A joint's motion at a reference is its last step `d = q_k − q_{k−1}` and the change of that
//! step `c = d_k − d_{k−1}`. One period later `c' = c + u`, `d' = d + c'`, `q' = q + d'`, with
//! the bounds of [`StepBounds`]: `|u| ≤ j` (jerk · T³), `|c'| ≤ a` (acceleration · T²),
//! `|d'| ≤ v` (velocity · T).
//!
//! - **Release** ([`release`]). Bringing `c` to 0 as fast as the jerk bound allows (`|c|`
//!   shrinks by `j` a period) changes the step by `sgn(c)·(n r + j n(n−1)/2)`, where
//!   `|c| = n j + r`, `0 ≤ r < j`. The *release step* `e = d + release(c)` is the step the joint
//!   reaches whatever it does; `|e| ≤ v` is the jerk-aware velocity margin (libfranka's
//!   `limitRate` keeps the same one).
//! - **The brake** ([`brake_change`]) picks each period the hardest deceleration against `e`'s
//!   direction that still lets the step come to 0 without reversing: the smallest `c'` in
//!   `[c − j, c + j] ∩ [−a, a]` with `d' + release(c') ≥ 0` (signs taken along `e`). That is the
//!   jerk at its bound, then the acceleration at its bound, then the jerk back to rest exactly:
//!   the discrete form of the time-optimal jerk-limited stop (Ruckig's brake profile).
//! - **Where it goes** ([`stop_range`]): the offsets of every position the brake visits, in
//!   closed form phase by phase (no loop over the periods), so the limiter can ask it many
//!   times per cycle.
//!
//! Invariant: from a state whose `|d| ≤ v`, `|c| ≤ a` and `|e| ≤ v`, every state the brake
//! passes through keeps all three, and its later positions lie within the first state's
//! [`stop_range`] (they are a suffix of the same motion). Property-tested against a
//! period-by-period simulation below.
use crate::math::{floor, sqrt};

/// One joint's bounds per period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepBounds {
    /// Largest `|d|`: velocity · T.
    pub step: f64,
    /// Largest `|c|`: acceleration · T² (`+∞`: none, the joint may stop at once).
    pub change: f64,
    /// Largest `|c' − c|`: jerk · T³ (`+∞`: none).
    pub jerk: f64,
}

/// A step this small beside the jerk bound is rounding: the brake puts the joint at rest.
const SNAP: f64 = 1e-9;
/// Phases the brake can pass through before its last one (jerk, onto the acceleration bound,
/// along it), with room for rounding to add one or two.
const PHASES: usize = 6;

/// `|x| = n j + r` with `0 ≤ r < j`, as `(n, r)`.
fn split(ax: f64, j: f64) -> (f64, f64) {
    let mut n = floor(ax / j).max(0.0);
    let mut r = ax - n * j;
    if r < 0.0 {
        n = (n - 1.0).max(0.0);
        r += j;
    } else if r >= j {
        n += 1.0;
        r -= j;
    }
    (n, r.max(0.0))
}

/// The change of step while the change `c` is brought to 0 as fast as the jerk bound `j`
/// allows: `sgn(c)·(n r + j n(n−1)/2)`, `|c| = n j + r` (0 when `j` is unbounded).
pub fn release(c: f64, j: f64) -> f64 {
    if j == f64::INFINITY || c == 0.0 {
        return 0.0;
    }
    let (n, r) = split(c.abs(), j);
    let m = n * r + j * n * (n - 1.0) * 0.5;
    if c < 0.0 {
        -m
    } else {
        m
    }
}

/// The travel of a release that ends at rest (`d = −release(c)`): the sum of its steps,
/// `−sgn(c)·(r n(n−1)/2 + j n(n−1)(n−2)/6)`.
fn release_travel(c: f64, j: f64) -> f64 {
    if j == f64::INFINITY || c == 0.0 {
        return 0.0;
    }
    let (n, r) = split(c.abs(), j);
    let t = r * n * (n - 1.0) * 0.5 + j * n * (n - 1.0) * (n - 2.0) / 6.0;
    if c < 0.0 {
        t
    } else {
        -t
    }
}

/// `x + release(x)`: odd and strictly increasing.
fn after_release(x: f64, j: f64) -> f64 {
    x + release(x, j)
}

/// The inverse of [`after_release`]: `|x| = n j + r` solves `(n + 1) r + j n(n + 1)/2 = |y|`.
pub(crate) fn release_inverse(y: f64, j: f64) -> f64 {
    if j == f64::INFINITY {
        return y;
    }
    let yy = y.abs();
    let tri = |n: f64| j * n * (n + 1.0) * 0.5;
    let mut n = ramp_guess(yy, j);
    if tri(n) > yy {
        n = (n - 1.0).max(0.0);
    } else if tri(n + 1.0) <= yy {
        n += 1.0;
    }
    let r = ((yy - tri(n)) / (n + 1.0)).max(0.0).min(j);
    let x = n * j + r;
    if y < 0.0 {
        -x
    } else {
        x
    }
}

/// The first guess of [`release_inverse`]'s `n` for `|y| = yy`, the root of `j n(n + 1)/2 = yy`
/// rounded down: exact but for the rounding of the square root, which one step either way
/// corrects.
fn ramp_guess(yy: f64, j: f64) -> f64 {
    floor((sqrt(1.0 + 8.0 * yy / j) - 1.0) * 0.5).max(0.0)
}

/// The step the joint reaches whatever it does: `d + release(c)`.
pub fn release_step(d: f64, c: f64, b: &StepBounds) -> f64 {
    d + release(c, b.jerk)
}

/// A quick bound on how far the brake goes from `(d, c)` either way (at least what
/// [`stop_range`] gives, for a state within `b`): never faster than `w`, the larger of `|d|`
/// and the release step's size, for at most `w/a` periods along the acceleration bound,
/// `3 a/j + 2` on the jerk ramps, and the step onto the bound and the last one. The limiter's
/// room-to-stop check takes the exact range only when a joint is within this of a limit.
pub fn reach_bound(d: f64, c: f64, b: &StepBounds) -> f64 {
    reach(d.abs().max(release_step(d, c, b).abs()), b)
}

/// How far a brake that is never faster than `w` goes at most: `w/a` periods along the
/// acceleration bound, `3 a/j + 2` on the ramps, the step onto the bound and the last one.
/// [`reach_bound`]'s, and the step box's quick bound over the steps a joint can reach.
pub fn reach(w: f64, b: &StepBounds) -> f64 {
    w * (w / b.change + 3.0 * b.change / b.jerk + 4.0)
}

/// `c` one jerk bound nearer 0 (0 once within it).
fn toward_zero(c: f64, j: f64) -> f64 {
    if c > 0.0 {
        (c - j).max(0.0)
    } else {
        (c + j).min(0.0)
    }
}

/// `e`'s direction, as the sign that makes it positive (`+1` for `e = 0`).
fn direction(e: f64) -> f64 {
    if e < 0.0 {
        -1.0
    } else {
        1.0
    }
}

/// The brake's next change of step `c'` for a joint at step `d` and change `c` (see the module
/// docs); the next step is `d + c'`. Without an acceleration bound the joint stops at once.
pub fn brake_change(d: f64, c: f64, b: &StepBounds) -> f64 {
    let (a, j) = (b.change, b.jerk);
    if a == f64::INFINITY {
        return -d;
    }
    let e = release_step(d, c, b);
    if e == 0.0 {
        return toward_zero(c, j);
    }
    let s = direction(e);
    let (d, c) = (s * d, s * c);
    let lower = (c - j).max(-a);
    let upper = (c + j).min(a);
    let mut x = release_inverse(-d, j).max(lower).min(upper);
    // The last period of a stop: rounding leaves a step of a few ulps, taken out at once when
    // the bounds allow it (the change −d, then 0, are both within them).
    if (d + x).abs() <= SNAP * j.min(a) && d.abs() <= a && d.abs() <= j && (d + c).abs() <= j {
        x = -d;
    }
    s * x
}

/// The largest integer `k` in `[lo, hi]` with `ok(k)`, given `ok(lo)` and that `ok` holds on
/// a prefix.
fn last_true(mut lo: f64, mut hi: f64, ok: impl Fn(f64) -> bool) -> f64 {
    for _ in 0..64 {
        if lo >= hi {
            break;
        }
        let mid = floor((lo + hi + 1.0) * 0.5);
        if ok(mid) {
            lo = mid;
        } else {
            hi = mid - 1.0;
        }
    }
    lo
}

/// The offsets `(lo, hi)`, `lo ≤ 0 ≤ hi`, that bound every position the brake visits from a
/// joint at step `d` and change `c` (offsets from the current position), in closed form.
pub fn stop_range(d: f64, c: f64, b: &StepBounds) -> (f64, f64) {
    let (a, j) = (b.change, b.jerk);
    if a == f64::INFINITY {
        return (0.0, 0.0);
    }
    let e = release_step(d, c, b);
    if e == 0.0 {
        let t = release_travel(c, j);
        return (t.min(0.0), t.max(0.0));
    }
    let s = direction(e);
    let (mut d, mut c) = (s * d, s * c);
    let (mut pos, mut lo, mut hi) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..PHASES {
        let lower = (c - j).max(-a);
        if d + after_release(lower, j) < 0.0 {
            break; // the stop's last phase comes next
        }
        if c - j >= -a {
            // The jerk at its bound: step k has change c − k j and step d_k.
            let step = |k: f64| d + k * c - j * k * (k + 1.0) * 0.5;
            let travel = |k: f64| k * d + c * k * (k + 1.0) * 0.5 - j * k * (k + 1.0) * (k + 2.0) / 6.0;
            let k_max = floor((c + a) / j).max(1.0);
            let k = last_true(1.0, k_max, |k| step(k - 1.0) + after_release(c - k * j, j) >= 0.0);
            if d < 0.0 && step(1.0) < 0.0 {
                // Moving against e at first: the farthest point back is after the last
                // backward step.
                lo = lo.min(pos + travel(last_true(1.0, k, |k| step(k) < 0.0)));
            }
            pos += travel(k);
            d = step(k);
            c -= k * j;
        } else if c > -a {
            c = -a;
            d += c;
            pos += d;
        } else {
            // Along the acceleration bound while the release from −a still ends at rest.
            let hold = a - release(-a, j);
            let k = (floor((d - hold) / a) + 1.0).max(1.0);
            pos += k * d - a * k * (k + 1.0) * 0.5;
            d -= k * a;
        }
        lo = lo.min(pos);
        hi = hi.max(pos);
    }
    let x = release_inverse(-d, j).max((c - j).max(-a)).min((c + j).min(a));
    d += x;
    pos += d;
    lo = lo.min(pos);
    hi = hi.max(pos);
    pos += release_travel(x, j);
    lo = lo.min(pos);
    hi = hi.max(pos);
    if s < 0.0 {
        (-hi, -lo)
    } else {
        (lo, hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn release_is_the_sum_of_the_ramp() {
        let j = 1.0;
        for c in [0.0, 0.3, 1.0, 2.0, 2.5, 7.25, -2.5, -0.7] {
            let (mut x, mut sum) = (c, 0.0);
            while x != 0.0 {
                x = toward_zero(x, j);
                sum += x;
            }
            assert!((release(c, j) - sum).abs() < 1e-12, "{c}: {} vs {sum}", release(c, j));
            assert!((after_release(release_inverse(c, j), j) - c).abs() < 1e-12, "{c}");
        }
        assert_eq!(release(3.0, f64::INFINITY), 0.0);
    }

    /// Run the brake period by period: every state within the bounds, and the positions within
    /// the closed-form range; returns the final offset and the periods taken.
    fn simulate(d0: f64, c0: f64, b: &StepBounds) -> Result<(f64, f64, f64, usize), TestCaseError> {
        let (mut d, mut c, mut pos) = (d0, c0, 0.0f64);
        let (mut lo, mut hi) = (0.0f64, 0.0f64);
        let slack = 1e-9;
        for k in 0..200_000 {
            if d == 0.0 && c == 0.0 {
                return Ok((lo, hi, pos, k));
            }
            let c_next = brake_change(d, c, b);
            prop_assert!((c_next - c).abs() <= b.jerk * (1.0 + slack), "jerk {} at {k}", c_next - c);
            prop_assert!(c_next.abs() <= b.change * (1.0 + slack), "acceleration {c_next} at {k}");
            d += c_next;
            c = c_next;
            prop_assert!(d.abs() <= b.step * (1.0 + slack), "velocity {d} at {k}");
            pos += d;
            lo = lo.min(pos);
            hi = hi.max(pos);
        }
        Err(TestCaseError::fail(format!("no rest from ({d0}, {c0})")))
    }

    /// `|x| = n j + r` with `0 ≤ r < j` where `⌊x/j⌋` rounds: one step past a multiple of j
    /// whose quotient rounds up (27.7 / 0.1), one whose remainder rounds to j, and every
    /// multiple and its two neighbours on three bounds (mutations: the corrections' `-`, `+=`
    /// and `-=` swapped, and `r < 0` made `<=`).
    #[test]
    fn split_keeps_its_remainder_below_the_bound() {
        let check = |x: f64, j: f64| {
            let (n, r) = split(x, j);
            assert!(n >= 0.0 && n == floor(n) && (0.0..j).contains(&r), "{x} = {n}·{j} + {r}");
            assert!((n * j + r - x).abs() <= 4.0 * f64::EPSILON * x, "{x} = {n}·{j} + {r}");
        };
        check(27.7, 0.1);
        check(0.1395007259253625, 0.0003842995204555441);
        for j in [0.1, 2.5e-5, 3.75e-6] {
            for k in 1..400 {
                let x = k as f64 * j;
                for x in [x, x.next_down(), x.next_up()] {
                    check(x, j);
                }
            }
        }
    }

    /// A release that ends at rest travels what `release_travel` says, either sign: the sum
    /// of the steps, the change one jerk bound nearer 0 each period, at rest within 10 periods
    /// here (mutation: its `−t` made `t`).
    #[test]
    fn release_travel_is_the_sum_of_the_steps_to_rest() {
        let j = 2.5e-5;
        for c in [3.0 * j, 7.3 * j, 0.4 * j, -3.0 * j, -7.3 * j] {
            let (mut d, mut change, mut travel) = (-release(c, j), c, 0.0);
            for _ in 0..10 {
                change = toward_zero(change, j);
                d += change;
                travel += d;
            }
            assert!(
                d.abs() < 1e-18 && (travel - release_travel(c, j)).abs() < 1e-15,
                "{c}: {travel} vs {}",
                release_travel(c, j)
            );
        }
    }

    /// `release_inverse` undoes `after_release` on every ramp: at each multiple of `j`, its two
    /// neighbours and the middle between multiples, on four bounds, where the first guess of `n`
    /// is a square root that rounds (mutations: the corrections' `n − 1` made `n + 1`, `n + 1`
    /// made `n − 1` or `n·1`).
    #[test]
    fn release_inverse_undoes_the_release_on_every_ramp() {
        for j in [0.1, 2.5e-5, 3.75e-6, 1e-7] {
            for k in 0..400 {
                let x = k as f64 * j;
                for x in [x, x.next_down().max(0.0), x.next_up(), x + 0.5 * j] {
                    for x in [x, -x] {
                        let back = release_inverse(after_release(x, j), j);
                        assert!((back - x).abs() <= 1e-9 * j, "{x} → {back} (j = {j})");
                    }
                }
            }
            // The ramps' ends y = j n(n+1)/2 = after_release(n j), where the square root's
            // guess of n comes out one too high or too low (both seen).
            for n in 0..2000 {
                let y = j * n as f64 * (n as f64 + 1.0) * 0.5;
                for y in [y, y.next_down().max(0.0), y.next_up()] {
                    let back = release_inverse(y, j);
                    assert!((back - n as f64 * j).abs() <= 1e-9 * j, "{y} → {back}, not {n}·{j}");
                }
            }
        }
    }

    /// Without a jerk bound a change is released at once: no travel, and a joint whose step is
    /// 0 stops where it is, whatever its change (mutation: `release_travel`'s `j == ∞ || c ==
    /// 0` made `&&`, which is ∞·0 = NaN there; `stop_range`'s min and max happen to drop it).
    #[test]
    fn without_a_jerk_bound_a_change_is_released_at_once() {
        for c in [5e-5, -5e-5] {
            assert_eq!((release(c, f64::INFINITY), release_travel(c, f64::INFINITY)), (0.0, 0.0));
            let b = StepBounds { step: 0.01, change: 1e-4, jerk: f64::INFINITY };
            assert_eq!(stop_range(0.0, c, &b), (0.0, 0.0));
        }
    }

    /// The brake's last period, where rounding would leave a step of 1e-21 to 5e-20: −d lies
    /// just outside the jerk window `[c − j, c + j]` by rounding though `|d + c| ≤ j`, so the
    /// clamp leaves `d + x` a few ulps from 0 and the snap takes the step out (five states a
    /// search found; mutations: the snap's conditions). Without an acceleration bound the joint
    /// stops at once (mutation: `-d` as `d`).
    #[test]
    fn the_last_period_of_a_stop_takes_out_what_rounding_left() {
        let states = [
            (1.4979730125717517e-4, 4.0258845326238016e-4, 5.523857545195553e-4, 7.189540535815593e-4),
            (-2.0317142124459588e-4, -2.2415162158495965e-4, 4.273230428295555e-4, 1.1884482650300469e-3),
            (2.595196177076249e-6, -2.6298963459267673e-4, 2.603944384156005e-4, 9.364643553455929e-4),
            (1.1297276210010358e-4, -3.000859457400676e-4, 1.87113183639964e-4, 5.297629673065464e-4),
            (-2.781099106919143e-4, 1.0197771555068113e-3, 7.41667244814897e-4, 1.7326871486969884e-3),
        ];
        for (d, c, j, a) in states {
            let b = StepBounds { step: 1.0, change: a, jerk: j };
            assert_eq!(d + brake_change(d, c, &b), 0.0, "({d:e}, {c:e})");
        }
        let b = StepBounds { step: 0.01, change: f64::INFINITY, jerk: f64::INFINITY };
        assert_eq!(brake_change(3e-3, 1e-4, &b), -3e-3);
    }

    #[test]
    fn the_panda_stops_from_full_speed_within_its_bounds() {
        // The Panda's joint 2 at 1 kHz: 2.175 rad/s, 7.5 rad/s², 3750 rad/s³.
        let b = StepBounds { step: 2.175e-3, change: 7.5e-6, jerk: 3.75e-6 };
        let (d, c) = (b.step, 0.0);
        let (lo, hi, end, periods) = simulate(d, c, &b).expect("stops");
        let (plo, phi) = stop_range(d, c, &b);
        assert_eq!(lo, 0.0);
        assert!((hi - end).abs() < 1e-15 && (phi - hi).abs() < 1e-12 && plo == 0.0, "{end} vs {phi}");
        // 2.175 rad/s at 7.5 rad/s², plus the jerk ramps: 0.29 s + 2 ms, about 0.315 rad.
        assert!((290..=294).contains(&periods), "{periods} periods, {end} rad");
        assert!((end - 0.3154).abs() < 1e-3, "{end}");
    }

    fn any_state() -> impl Strategy<Value = (f64, f64, StepBounds)> {
        (1e-4f64..1e-2, 1e-3f64..1.0, 1e-4f64..10.0, -1.0f64..1.0, -1.0f64..1.0).prop_map(|(v, a_rel, j_rel, x, y)| {
            let a = v * a_rel;
            let j = a * j_rel;
            let b = StepBounds { step: v, change: a, jerk: j };
            // A state within the bounds and the velocity margin: c anywhere within a, d where
            // the release step stays within v.
            let c = y * a;
            let r = release(c, j);
            let (lo, hi) = ((-v).max(-v - r), v.min(v - r));
            let d = lo + (hi - lo) * (x + 1.0) * 0.5;
            (d, c, b)
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]

        /// From any state within the bounds the brake comes to rest exactly, within every bound
        /// each period, and the closed-form range is where it went.
        #[test]
        fn the_brake_stops_within_its_bounds_where_the_range_says((d, c, b) in any_state()) {
            prop_assume!(release_step(d, c, &b).abs() <= b.step);
            let (lo, hi, _, _) = simulate(d, c, &b)?;
            let (plo, phi) = stop_range(d, c, &b);
            let tol = 1e-9 * b.step.max(hi - lo);
            prop_assert!((lo - plo).abs() <= tol && (hi - phi).abs() <= tol,
                "simulated [{}, {}], closed form [{}, {}]", lo, hi, plo, phi);
        }

        /// The quick bound holds: the brake never goes further either way.
        #[test]
        fn the_quick_reach_bound_holds((d, c, b) in any_state()) {
            prop_assume!(release_step(d, c, &b).abs() <= b.step);
            let (lo, hi) = stop_range(d, c, &b);
            let r = reach_bound(d, c, &b);
            prop_assert!(-lo <= r && hi <= r, "[{}, {}] beyond ±{}", lo, hi, r);
        }

        /// The range of every later state lies within the first one's (the invariant the
        /// limiter's room to stop rests on).
        #[test]
        fn later_ranges_nest((d, c, b) in any_state(), k in 1usize..50) {
            prop_assume!(release_step(d, c, &b).abs() <= b.step);
            let (lo, hi) = stop_range(d, c, &b);
            let (mut dd, mut cc, mut pos) = (d, c, 0.0);
            for _ in 0..k {
                cc = brake_change(dd, cc, &b);
                dd += cc;
                pos += dd;
            }
            let (l2, h2) = stop_range(dd, cc, &b);
            let tol = 1e-9 * b.step.max(hi - lo);
            prop_assert!(pos + l2 >= lo - tol && pos + h2 <= hi + tol, "[{}, {}] within [{}, {}]", pos + l2, pos + h2, lo, hi);
        }
    }
}
