//! The partition `q = (q_a, q_b)`: which `M` joints are *basic* (solved for through `J_a`) and
//! which `N − M` are *free* (moved along the reduced gradient).
//!
//! The paper explores "the whole set of joint variables at each iteration" and takes the basis
//! with the best-conditioned `J_a`, measured by `|det J_a|` (section 3). [`BasisPolicy::Exhaustive`]
//! does that over all `C(N, M)` partitions, with a hysteresis factor: exact ties do occur (in the
//! disc and self-motion scenarios several partitions have the same `|det J_a|`), and switching
//! between equals only adds kinks to the joint path.
//!
//! **Ties.** Rounding breaks an exact tie at random, so every comparison asks the challenger to
//! beat the current basis by more than [`TIE`] (relative) on top of the hysteresis: with
//! hysteresis 1 — the scheme as printed, the best basis at every step — equals keep the current
//! basis.
use core::fmt;

use crate::{linalg, Matrix};

/// Relative margin within which two `|det J_a|` count as equal (rounding, not conditioning).
pub const TIE: f64 = 1e-9;

/// The factor a challenger's `|det J_a|` must exceed the current one's by: the hysteresis (at
/// least 1) and the tie margin.
#[inline]
fn switch_factor(hysteresis: f64) -> f64 {
    hysteresis.max(1.0) * (1.0 + TIE)
}

/// A partition of `N` joints: the first `M` entries of [`Basis::order`] are the basic joints
/// `q_a`, the remaining `N − M` the free joints `q_b`; each group ascending, 0-based.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Basis<const N: usize, const M: usize> {
    order: [usize; N],
}

impl<const N: usize, const M: usize> Basis<N, M> {
    /// The basis whose basic joints are `basic` (0-based); `None` unless they are `M` distinct
    /// indices below `N`.
    pub fn try_from_basic(basic: &[usize]) -> Option<Self> {
        if basic.len() != M || M > N {
            return None;
        }
        let mut is_basic = [false; N];
        for &i in basic {
            if i >= N || is_basic[i] {
                return None;
            }
            is_basic[i] = true;
        }
        let mut order = [0usize; N];
        let (mut a, mut b) = (0, M);
        for (i, &flag) in is_basic.iter().enumerate() {
            if flag {
                order[a] = i;
                a += 1;
            } else {
                order[b] = i;
                b += 1;
            }
        }
        Some(Self { order })
    }

    /// The first basis in lexicographic order: basic joints `0..M`.
    pub fn first() -> Self {
        let mut order = [0usize; N];
        for (i, o) in order.iter_mut().enumerate() {
            *o = i;
        }
        Self { order }
    }

    /// Basic joints then free joints.
    pub fn order(&self) -> &[usize; N] {
        &self.order
    }

    /// The basic joints `q_a` (0-based, ascending).
    pub fn basic(&self) -> &[usize] {
        &self.order[..M]
    }

    /// The free joints `q_b` (0-based, ascending).
    pub fn free(&self) -> &[usize] {
        &self.order[M..]
    }

    /// `J_a`: the columns of `j` of the basic joints.
    #[inline]
    pub fn j_a(&self, j: &Matrix<M, N>) -> Matrix<M, M> {
        linalg::columns(j, &core::array::from_fn(|c| self.order[c]))
    }

    /// `J_b`: the columns of `j` of the free joints (`R = N − M` of them).
    #[inline]
    pub fn j_b<const R: usize>(&self, j: &Matrix<M, N>) -> Matrix<M, R> {
        linalg::columns(j, &core::array::from_fn(|c| self.order[M + c]))
    }

    /// The next basis in lexicographic order of the basic set, `None` after the last.
    fn next(&self) -> Option<Self> {
        let mut a = [0usize; M];
        a.copy_from_slice(&self.order[..M]);
        next_combination::<N, M>(&mut a).then(|| Self::from_sorted_basic(&a))
    }

    /// The basis of an ascending, in-range basic set (not checked).
    fn from_sorted_basic(a: &[usize; M]) -> Self {
        let mut order = [0usize; N];
        let (mut ia, mut ib) = (0, M);
        for i in 0..N {
            if ia < M && a[ia] == i {
                order[ia] = i;
                ia += 1;
            } else {
                order[ib] = i;
                ib += 1;
            }
        }
        Self { order }
    }

    /// Every partition, basic sets in lexicographic order (`C(N, M)` of them).
    pub fn all() -> impl Iterator<Item = Self> {
        core::iter::successors(Some(Self::first()), Self::next)
    }
}

impl<const N: usize, const M: usize> fmt::Display for Basis<N, M> {
    /// 1-based basic joints joined by `-`, e.g. `3-4`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (k, i) in self.basic().iter().enumerate() {
            if k > 0 {
                f.write_str("-")?;
            }
            write!(f, "{}", i + 1)?;
        }
        Ok(())
    }
}

impl<const N: usize, const M: usize> fmt::Debug for Basis<N, M> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Basis({self})")
    }
}

/// How the basis is chosen at each step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BasisPolicy {
    /// Search all `C(N, M)` partitions for the largest `|det J_a|`; leave the current basis only
    /// when the best beats it by the factor `hysteresis` (≥ 1), or when the current one has fallen
    /// below the degeneracy threshold.
    ///
    /// From a current basis the search needs no determinant of `J`: it factors the current
    /// `J_a`, which the step needs anyway, and reads every other partition's
    /// `|det J_a'| / |det J_a|` off the minors of `J_R` ([`best_exchange`]): for the planar
    /// 4R arm four entries and one 2×2 minor instead of six determinants, for a position task
    /// of 7 joints 34 minors of sizes 1 to 3 instead of 35 determinants. Ties go to the first
    /// partition in lexicographic order at the first step (every `|det J_a|` computed), and
    /// to the first exchange searched after it.
    Exhaustive {
        /// Factor the best `|det J_a|` must exceed the current one by to switch.
        hysteresis: f64,
    },
    /// Never change the basis (the initial one, or the first one chosen). Falls back to the
    /// exhaustive search only when the fixed basis becomes degenerate.
    Fixed,
    /// Max-volume pivoting: one `M×M` solve instead of `C(N, M)` determinants. With
    /// `X = J_a⁻¹ J`, `|X[i, f]|` for a free joint `f` is `|J_R[i, j]| = |det J_a'| / |det J_a|`
    /// for the basis `J_a'` that swaps basic joint `i` for `f` (Cramer's rule; tested in
    /// `tests/swap_ratio.rs`). The largest entry is taken when it exceeds `hysteresis` (≥ 1):
    /// one swap per step, each raising `|det J_a|` by that factor, so over steps the basis climbs
    /// to a local maximum of the volume (for `R = 1` every basis is one swap away: the global
    /// one). The first step and a degenerate basis use the exhaustive search.
    MaxVolume {
        /// Factor a swap must raise `|det J_a|` by.
        hysteresis: f64,
    },
}

impl BasisPolicy {
    /// The largest exchange a step considers from a current basis: none (`Fixed`), one
    /// basic joint for one free one (`MaxVolume`), or any number (`Exhaustive`: every
    /// partition).
    #[inline]
    pub fn exchange_size<const N: usize, const M: usize>(self) -> usize {
        match self {
            BasisPolicy::Fixed => 0,
            BasisPolicy::MaxVolume { .. } => 1,
            BasisPolicy::Exhaustive { .. } => M.min(N - M),
        }
    }

    /// The factor a challenger must beat the current basis by (1 for `Fixed`, which only
    /// leaves a degenerate basis).
    #[inline]
    pub fn hysteresis(self) -> f64 {
        match self {
            BasisPolicy::Fixed => 1.0,
            BasisPolicy::Exhaustive { hysteresis } | BasisPolicy::MaxVolume { hysteresis } => hysteresis,
        }
    }
}

impl Default for BasisPolicy {
    fn default() -> Self {
        BasisPolicy::Exhaustive { hysteresis: 1.02 }
    }
}

/// The outcome of a basis selection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Selection<const N: usize, const M: usize> {
    /// The basis to use.
    pub basis: Basis<N, M>,
    /// Its `|det J_a|`.
    pub abs_det: f64,
    /// Whether it differs from the previous basis.
    pub changed: bool,
}

/// Advance an ascending `M`-subset of `0..N` to the next in lexicographic order.
fn next_combination<const N: usize, const M: usize>(a: &mut [usize; M]) -> bool {
    next_subset(a, N)
}

/// Advance an ascending subset of `0..n` (of `a.len()` elements) to the next in lexicographic
/// order; `false` after the last.
fn next_subset(a: &mut [usize], n: usize) -> bool {
    let m = a.len();
    let mut i = m;
    while i > 0 {
        i -= 1;
        if a[i] < n - m + i {
            a[i] += 1;
            for k in i + 1..m {
                a[k] = a[k - 1] + 1;
            }
            return true;
        }
    }
    false
}

/// One pass over all partitions: the best basic set and its `|det J_a|` (ties: the first).
#[inline]
fn scan<const N: usize, const M: usize>(j: &Matrix<M, N>) -> ([usize; M], f64) {
    let mut a: [usize; M] = core::array::from_fn(|i| i);
    let (mut best_a, mut best_d) = (a, -1.0);
    loop {
        let d = linalg::abs_det(&linalg::columns(j, &a));
        // `>` keeps the first of equals; a NaN never wins.
        if d > best_d {
            best_a = a;
            best_d = d;
        }
        if !next_combination::<N, M>(&mut a) {
            break;
        }
    }
    (best_a, best_d.max(0.0))
}

/// The partition with the largest `|det J_a|` (ties: first in lexicographic order).
pub fn best<const N: usize, const M: usize>(j: &Matrix<M, N>) -> (Basis<N, M>, f64) {
    let (a, d) = scan(j);
    (Basis::from_sorted_basic(&a), d)
}

/// The best exchange from the factored `current` basis: every other partition's
/// `|det J_a'| / |det J_a|` is a minor of `J_R = J_a⁻¹ J_b` (Cramer's rule, generalised:
/// trading the basic joints at positions `I` for the free joints at positions `K`, `|I| = |K|`,
/// gives `|det J_R[I, K]|`; tested in `tests/swap_ratio.rs`). Over the exchanges of at most
/// `max_size` joints (1: max-volume's single swaps; `min(M, N − M)`: all `C(N, M) − 1` other
/// partitions, the exhaustive search), the basis with the largest ratio and that ratio, when it
/// exceeds `hysteresis` (at least 1) and the tie margin; `None` to keep `current`.
///
/// `j_r(i, k)` is `J_R[i, k]`, basic position `i`, free position `k`. Equal ratios go to the
/// first exchange in the order searched: smaller exchanges first, then basic positions, then
/// free ones. A NaN ratio never wins.
#[inline(always)]
pub fn best_exchange<const N: usize, const M: usize>(
    current: &Basis<N, M>,
    hysteresis: f64,
    max_size: usize,
    j_r: impl Fn(usize, usize) -> f64,
) -> Option<(Basis<N, M>, f64)> {
    let mut best = switch_factor(hysteresis);
    // One basic joint for one free one: `|J_R[i, k]|`.
    let mut single = None;
    if max_size >= 1 {
        for i in 0..M {
            for k in 0..N - M {
                let v = j_r(i, k).abs();
                if v > best {
                    (best, single) = (v, Some((i, k)));
                }
            }
        }
    }
    let larger = if max_size >= 2 { larger_exchange::<N, M>(max_size, &j_r, &mut best) } else { None };
    let mut basic: [usize; M] = core::array::from_fn(|a| current.basic()[a]);
    match (larger, single) {
        (Some(e), _) => {
            for t in 0..e.size {
                basic[e.rows[t]] = current.free()[e.cols[t]];
            }
        }
        (None, Some((i, k))) => basic[i] = current.free()[k],
        (None, None) => return None,
    }
    Basis::try_from_basic(&basic).map(|b| (b, best))
}

/// The basis without the basic joint at position `i`, which must leave it (a joint held at a
/// bound, [`crate::resolver::ReducedGradient`]): swapped for the free joint, among those `may_enter`
/// admits (by free position), whose `|J_R[i, k]| = |det J_a'| / |det J_a|` is largest (the
/// max-volume rule's single swap, forced). `None` when every admitted ratio is zero or NaN: no
/// such swap keeps `J_a` regular.
pub fn leave<const N: usize, const M: usize>(
    current: &Basis<N, M>,
    i: usize,
    may_enter: impl Fn(usize) -> bool,
    j_r: impl Fn(usize, usize) -> f64,
) -> Option<Basis<N, M>> {
    let mut best: Option<(usize, f64)> = None;
    for k in (0..N - M).filter(|&k| may_enter(k)) {
        let v = j_r(i, k).abs();
        if v > best.map_or(0.0, |(_, b)| b) {
            best = Some((k, v));
        }
    }
    let (k, _) = best?;
    let mut basic: [usize; M] = core::array::from_fn(|a| current.basic()[a]);
    basic[i] = current.free()[k];
    Basis::try_from_basic(&basic)
}

/// An exchange of `size ≥ 2` joints: the basic positions `rows[..size]` for the free
/// positions `cols[..size]`.
#[derive(Clone, Copy)]
struct Exchange<const M: usize> {
    size: usize,
    rows: [usize; M],
    cols: [usize; M],
}

/// [`best_exchange`]'s exchanges of two joints and more (up to `max_size`): the best that
/// beats `best` (which it raises), if any.
fn larger_exchange<const N: usize, const M: usize>(
    max_size: usize,
    j_r: &impl Fn(usize, usize) -> f64,
    best: &mut f64,
) -> Option<Exchange<M>> {
    let r = N - M;
    let mut found = None;
    // Two for two: a 2×2 minor.
    for i1 in 0..M {
        for i2 in i1 + 1..M {
            for k1 in 0..r {
                for k2 in k1 + 1..r {
                    let (rows, cols) = ([i1, i2], [k1, k2]);
                    let minor = Matrix::<2, 2>::from_fn(|a, b| j_r(rows[a], cols[b]));
                    let v = linalg::closed_form::det(&minor).abs();
                    if v > *best {
                        *best = v;
                        let mut e = Exchange { size: 2, rows: [0; M], cols: [0; M] };
                        (e.rows[0], e.rows[1], e.cols[0], e.cols[1]) = (i1, i2, k1, k2);
                        found = Some(e);
                    }
                }
            }
        }
    }
    // Three for three: a 3×3 minor, in closed form.
    if max_size >= 3 {
        for i1 in 0..M {
            for i2 in i1 + 1..M {
                for i3 in i2 + 1..M {
                    for k1 in 0..r {
                        for k2 in k1 + 1..r {
                            for k3 in k2 + 1..r {
                                let (rows, cols) = ([i1, i2, i3], [k1, k2, k3]);
                                let minor = Matrix::<3, 3>::from_fn(|a, b| j_r(rows[a], cols[b]));
                                let v = linalg::closed_form::det(&minor).abs();
                                if v > *best {
                                    *best = v;
                                    let mut e = Exchange { size: 3, rows: [0; M], cols: [0; M] };
                                    e.rows[..3].copy_from_slice(&rows);
                                    e.cols[..3].copy_from_slice(&cols);
                                    found = Some(e);
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    // Four or more (`M` and `N − M` both at least 4): the minor as the determinant of
    // `J_a⁻¹ J_a'`, the identity with `J_R`'s columns `K` at positions `I`.
    for size in 4..=max_size.min(M).min(r) {
        let mut e = Exchange { size, rows: core::array::from_fn(|t| t), cols: core::array::from_fn(|t| t) };
        loop {
            e.cols = core::array::from_fn(|t| t);
            loop {
                let mut x = Matrix::<M, M>::identity();
                for (&i, &k) in e.rows[..size].iter().zip(&e.cols[..size]) {
                    for a in 0..M {
                        x[(a, i)] = j_r(a, k);
                    }
                }
                let v = linalg::abs_det(&x);
                if v > *best {
                    *best = v;
                    found = Some(e);
                }
                if !next_subset(&mut e.cols[..size], r) {
                    break;
                }
            }
            if !next_subset(&mut e.rows[..size], M) {
                break;
            }
        }
    }
    found
}

/// Choose the basis for Jacobian `j` given the `current` one (`None` at the first step).
///
/// With a current basis above `min_abs_det`, `Fixed` keeps it, and `MaxVolume` and `Exhaustive`
/// factor it and take [`best_exchange`] (single swaps, or every partition); at the first step,
/// or when the current basis is degenerate, every partition's `|det J_a|` is computed
/// ([`best`]). The RG step makes the same decision from the factor it needs anyway.
pub fn select<const N: usize, const M: usize>(
    j: &Matrix<M, N>,
    current: Option<Basis<N, M>>,
    policy: BasisPolicy,
    min_abs_det: f64,
) -> Selection<N, M> {
    let Some(cur) = current else {
        let (basis, abs_det) = best(j);
        return Selection { basis, abs_det, changed: true };
    };
    let factor = match policy {
        BasisPolicy::Fixed => None,
        _ => linalg::Factor::try_new(&cur.j_a(j), 0.0),
    };
    let cur_d = factor.as_ref().map_or_else(|| linalg::abs_det(&cur.j_a(j)), |f| f.abs_det());
    let cur_d = if cur_d.is_finite() { cur_d } else { 0.0 };
    let keep = Selection { basis: cur, abs_det: cur_d, changed: false };
    if cur_d > min_abs_det {
        let Some(f) = factor else { return keep };
        // J_R column by column: only the free joints' columns of J_a⁻¹ J are read.
        let free = cur.free();
        let j_r: [crate::Vector<M>; N] = core::array::from_fn(|k| {
            if k < free.len() {
                f.solve_vec(&j.column(free[k]).into_owned())
            } else {
                crate::Vector::zeros()
            }
        });
        return match best_exchange(&cur, policy.hysteresis(), policy.exchange_size::<N, M>(), |i, k| j_r[k][i]) {
            Some((basis, ratio)) => Selection { basis, abs_det: cur_d * ratio, changed: true },
            None => keep,
        };
    }
    // Degenerate: the best of all partitions, if it is any better (else stay, and report the
    // small determinant).
    let (best_a, best_d) = scan(j);
    if best_a[..] != *cur.basic() && best_d > cur_d {
        Selection { basis: Basis::from_sorted_basic(&best_a), abs_det: best_d, changed: true }
    } else {
        keep
    }
}

/// A basis saved as its `M` basic joints (the free ones follow).
impl<const N: usize, const M: usize> Basis<N, M> {
    /// Append the basic joints to `w` ([`crate::snapshot`]).
    pub fn save(&self, w: &mut crate::snapshot::Words<'_>) {
        for &i in self.basic() {
            w.put(i as u64);
        }
    }

    /// The basis [`Basis::save`] wrote; [`crate::snapshot::SnapshotError::Invalid`] unless a
    /// partition of `N` joints.
    pub fn take(r: &mut crate::snapshot::Reader<'_>) -> Result<Self, crate::snapshot::SnapshotError> {
        let mut basic = [0usize; M];
        for b in basic.iter_mut() {
            *b = r.take_below(N)?;
        }
        Self::try_from_basic(&basic).ok_or(crate::snapshot::SnapshotError::Invalid)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn enumerates_all_partitions() {
        assert_eq!(Basis::<4, 2>::all().count(), 6);
        assert_eq!(Basis::<7, 3>::all().count(), 35);
        assert_eq!(Basis::<7, 6>::all().count(), 7);
        let all: [Basis<4, 2>; 6] = {
            let mut it = Basis::<4, 2>::all();
            core::array::from_fn(|_| it.next().expect("six"))
        };
        assert_eq!(all[0].basic(), &[0, 1]);
        assert_eq!(all[5].basic(), &[2, 3]);
        assert_eq!(all[2].free(), &[1, 2]);
    }

    #[test]
    fn display_is_one_based() {
        let b = Basis::<4, 2>::try_from_basic(&[3, 2]).expect("valid");
        assert_eq!(format!("{b}"), "3-4");
        assert!(Basis::<4, 2>::try_from_basic(&[1, 1]).is_none());
        assert!(Basis::<4, 2>::try_from_basic(&[1, 4]).is_none());
    }

    #[test]
    fn hysteresis_keeps_ties() {
        // Columns 0 and 2 are equal, so bases {0,1} and {1,2} tie exactly.
        let j = Matrix::<2, 3>::new(1.0, 0.0, 1.0, 0.0, 1.0, 0.0);
        let first = select(&j, None, BasisPolicy::Exhaustive { hysteresis: 1.0 }, 1e-9);
        assert_eq!(first.basis.basic(), &[0, 1]);
        let other = Basis::try_from_basic(&[1, 2]).expect("valid");
        let s = select(&j, Some(other), BasisPolicy::Exhaustive { hysteresis: 1.0 }, 1e-9);
        assert!(!s.changed);
        assert_eq!(s.basis, other);
        // A tie broken by rounding is still a tie.
        let j = Matrix::<2, 3>::new(1.0 + 1e-15, 0.0, 1.0, 0.0, 1.0, 0.0);
        assert!(!select(&j, Some(other), BasisPolicy::Exhaustive { hysteresis: 1.0 }, 1e-9).changed);
        let j = Matrix::<2, 3>::new(1.0 + 1e-6, 0.0, 1.0, 0.0, 1.0, 0.0);
        assert!(select(&j, Some(other), BasisPolicy::Exhaustive { hysteresis: 1.0 }, 1e-9).changed);
    }

    /// A joint that must leave the basis swaps for the admitted free joint of the largest
    /// `|J_R[i, k]|`; with none admitted, or only zero ratios, there is no swap.
    #[test]
    fn a_leaving_joint_swaps_for_the_largest_admitted_ratio() {
        let cur = Basis::<4, 2>::try_from_basic(&[0, 2]).expect("valid");
        let j_r = Matrix::<2, 2>::new(0.5, -2.0, 3.0, 0.0);
        // Basic position 0 (joint 0): free joints 1 and 3, ratios 0.5 and 2.
        let b = leave(&cur, 0, |_| true, |i, k| j_r[(i, k)]).expect("a swap");
        assert_eq!(b.basic(), &[2, 3]);
        let b = leave(&cur, 0, |k| k == 0, |i, k| j_r[(i, k)]).expect("a swap");
        assert_eq!(b.basic(), &[1, 2]);
        // Basic position 1 (joint 2): only free joint 1 has a ratio.
        assert_eq!(leave(&cur, 1, |_| true, |i, k| j_r[(i, k)]).expect("a swap").basic(), &[0, 1]);
        assert_eq!(leave(&cur, 1, |k| k == 1, |i, k| j_r[(i, k)]), None);
    }
}
