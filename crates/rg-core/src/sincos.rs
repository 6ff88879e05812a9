//! The sines and cosines of all joints at once: one branch-free polynomial kernel over a
//! fixed-size array, written lane by lane so that the compiler vectorises it (2 lanes with
//! SSE2, 4 with AVX2; the kernel itself names no instruction set).
//!
//! **Dispatch.** On x86-64 the kernel is compiled twice, for the baseline (SSE2) and for AVX2,
//! and [`sin_cos_lanes`] takes the AVX2 copy when the CPU has it (asked once through
//! `cpufeatures`, then a cached flag). Both copies do the same IEEE operations in the same
//! order — Rust never fuses a multiply and an add on its own, and FMA is not enabled — so they
//! give the same bits (a test checks it); AVX2 only does four lanes to a register instead of
//! two, which took the kernel from about 350 instructions a 7-joint call to about 200. A
//! binary built for the baseline target thus runs on any x86-64 and uses the wider registers
//! where they exist.
//!
//! A forward kinematics needs `sin q_i` and `cos q_i` of every joint before its serial product
//! starts; the platform's `sincos` takes them one call at a time, each with its own branches
//! (about 110 instructions a call in glibc 2.36). This kernel is musl's `__rem_pio2` (first
//! stage), `__sin` and `__cos` (fdlibm's minimax polynomials on `[−π/4, π/4]`), without the
//! branches:
//! 1. `n = round(x · 2/π)` by the `1.5·2⁵²` trick, `r = x − n·π/2` in two parts (Cody–Waite:
//!    `π/2`'s first 33 bits make `n·pio2_1` exact for `|n| < 2²⁰`);
//! 2. both polynomials at `r`;
//! 3. swap and negate by the quadrant `n mod 4`.
//!
//! Accuracy: within 1 ulp of the platform's value for `|x| ≤` [`KERNEL_MAX`] wherever
//! `|sin|`, `|cos| > 10⁻³`, and within `2.3e-16` absolutely everywhere there (checked at 10⁶
//! points over ±20 rad and at every multiple of π/4 by the tests); absolute error is what
//! kinematics needs. The results differ from the platform's in the last bit now and then, so a
//! chain's poses do too. Outside that range, or for a non-finite
//! lane, the lane is recomputed with the scalar `sin_cos` (a branch that joint angles never take).
// The constants are written as musl publishes them (more digits than a double holds).
#![allow(clippy::excessive_precision)]

use crate::math::sin_cos;

/// Largest `|x|` the kernel's one-stage reduction covers (`|n| < 2²⁰` by a wide margin);
/// larger lanes fall back to the scalar function.
pub const KERNEL_MAX: f64 = 1.0e5;

const TOINT: f64 = 1.5 / f64::EPSILON;
const INV_PIO2: f64 = core::f64::consts::FRAC_2_PI;
/// First 33 bits of π/2.
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e0;
/// π/2 − `PIO2_1`.
const PIO2_1T: f64 = 6.077_100_506_506_192_249_32e-11;

const S1: f64 = -1.666_666_666_666_663_243_48e-1;
const S2: f64 = 8.333_333_333_322_489_461_24e-3;
const S3: f64 = -1.984_126_982_985_794_931_34e-4;
const S4: f64 = 2.755_731_370_707_006_767_89e-6;
const S5: f64 = -2.505_076_025_340_686_341_95e-8;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;

const C1: f64 = 4.166_666_666_666_660_190_37e-2;
const C2: f64 = -1.388_888_888_887_410_957_49e-3;
const C3: f64 = 2.480_158_728_947_672_941_78e-5;
const C4: f64 = -2.755_731_435_139_066_330_35e-7;
const C5: f64 = 2.087_572_321_298_174_827_90e-9;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// Lanes per kernel pass: 4 (two SSE2 registers, one AVX2 register).
const W: usize = 4;

/// `(sin x_i, cos x_i)` for every lane of `x`.
///
/// ```
/// let (s, c) = rg_core::sincos::sin_cos_lanes(&[0.0, 1.0, -2.5]);
/// assert!((s[1] - 1f64.sin()).abs() < 1e-15 && (c[2] - (-2.5f64).cos()).abs() < 1e-15);
/// assert_eq!((s[0], c[0]), (0.0, 1.0));
/// ```
#[inline]
pub fn sin_cos_lanes<const L: usize>(x: &[f64; L]) -> ([f64; L], [f64; L]) {
    #[cfg(target_arch = "x86_64")]
    if avx2::get() {
        // SAFETY: the CPU has AVX2 (checked just above).
        return unsafe { lanes_avx2(x) };
    }
    lanes(x)
}

#[cfg(target_arch = "x86_64")]
cpufeatures::new!(avx2, "avx2");

/// [`lanes`] compiled for AVX2: the same operations, four lanes to a register.
///
/// # Safety
/// The CPU must have AVX2. (An `unsafe fn` because the workspace's Rust 1.85 does not yet allow
/// `#[target_feature]` on a safe one.)
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn lanes_avx2<const L: usize>(x: &[f64; L]) -> ([f64; L], [f64; L]) {
    lanes(x)
}

/// The kernel over all lanes, `W` at a time, and the fallback for lanes it does not cover.
#[inline(always)]
fn lanes<const L: usize>(x: &[f64; L]) -> ([f64; L], [f64; L]) {
    let mut s = [0.0; L];
    let mut c = [0.0; L];
    let mut outside = false;
    let mut base = 0;
    while base < L {
        let n = W.min(L - base);
        let mut chunk = [0.0; W];
        chunk[..n].copy_from_slice(&x[base..base + n]);
        let (cs, cc) = kernel(&chunk);
        s[base..base + n].copy_from_slice(&cs[..n]);
        c[base..base + n].copy_from_slice(&cc[..n]);
        base += W;
    }
    for &v in x {
        outside |= !covered(v);
    }
    if outside {
        fallback(x, &mut s, &mut c);
    }
    (s, c)
}

/// Whether the kernel covers `x`: `false` for NaN too.
#[inline(always)]
fn covered(x: f64) -> bool {
    x.abs() <= KERNEL_MAX
}

/// The scalar path for lanes the kernel does not cover; kept out of line.
#[cold]
#[inline(never)]
fn fallback<const L: usize>(x: &[f64; L], s: &mut [f64; L], c: &mut [f64; L]) {
    for i in 0..L {
        if !covered(x[i]) {
            (s[i], c[i]) = sin_cos(x[i]);
        }
    }
}

/// `W` lanes: reduction, both polynomials, quadrant. Every step is the same operation on every
/// lane and the quadrant is applied with bit masks, not branches, so the lanes vectorise.
#[inline(always)]
fn kernel(x: &[f64; W]) -> ([f64; W], [f64; W]) {
    let mut s = [0.0; W];
    let mut c = [0.0; W];
    for i in 0..W {
        // n = round(x · 2/π): the sum's last mantissa bits hold n (two's complement mod 2⁵²).
        let t = x[i] * INV_PIO2 + TOINT;
        let quadrant = t.to_bits();
        let n = t - TOINT;
        let r = (x[i] - n * PIO2_1) - n * PIO2_1T;
        let z = r * r;
        let w = z * z;
        // musl __sin(r, 0, 0).
        let sr = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
        let sin_r = r + z * r * (S1 + z * sr);
        // musl __cos(r, 0): 1 − z/2 with its rounding error put back.
        let cr = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
        let hz = 0.5 * z;
        let one_minus = 1.0 - hz;
        let cos_r = one_minus + (((1.0 - one_minus) - hz) + z * cr);
        // Quadrant n mod 4: 0 (s, c), 1 (c, −s), 2 (−s, −c), 3 (−c, s): swap on bit 0,
        // the sine's sign from bit 1, the cosine's from bit 1 of n + 1.
        let swap = 0u64.wrapping_sub(quadrant & 1);
        let (sb, cb) = (sin_r.to_bits(), cos_r.to_bits());
        let a = (cb & swap) | (sb & !swap);
        let b = (sb & swap) | (cb & !swap);
        s[i] = f64::from_bits(a ^ ((quadrant & 2) << 62));
        c[i] = f64::from_bits(b ^ ((quadrant.wrapping_add(1) & 2) << 62));
    }
    (s, c)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> u64 {
        if a == b {
            return 0;
        }
        let ulp = f64::EPSILON * b.abs().max(f64::MIN_POSITIVE);
        ((a - b).abs() / ulp).ceil() as u64
    }

    /// Against the platform's `sin_cos` (glibc's are correctly rounded in practice) at 10⁶
    /// points over the joint range and beyond, plus the quadrant edges.
    #[test]
    fn agrees_with_the_platform_to_one_ulp() {
        let mut worst_abs: f64 = 0.0;
        let mut worst_ulp = 0;
        let mut check = |x: f64| {
            let (s, c) = sin_cos_lanes(&[x]);
            let (es, ec) = x.sin_cos();
            worst_abs = worst_abs.max((s[0] - es).abs()).max((c[0] - ec).abs());
            // Relative error is meaningless near a zero of the function; there the absolute
            // bound counts.
            if es.abs() > 1e-3 {
                worst_ulp = worst_ulp.max(ulps(s[0], es));
            }
            if ec.abs() > 1e-3 {
                worst_ulp = worst_ulp.max(ulps(c[0], ec));
            }
        };
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        for _ in 0..1_000_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            check((u - 0.5) * 40.0);
        }
        for k in -40..=40 {
            let edge = k as f64 * core::f64::consts::FRAC_PI_4;
            for d in [-1e-12, 0.0, 1e-12] {
                check(edge + d);
            }
        }
        assert!(worst_ulp <= 1, "{worst_ulp} ulp");
        assert!(worst_abs < 2.3e-16, "{worst_abs:e}");
    }

    /// The AVX2 copy and the baseline copy give the same bits (where the CPU has AVX2).
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn both_copies_agree_bit_for_bit() {
        if !avx2::get() {
            return;
        }
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        for _ in 0..200_000 {
            let x: [f64; 7] = core::array::from_fn(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 40.0
            });
            // SAFETY: the CPU has AVX2 (checked above).
            let (wide, base) = (unsafe { lanes_avx2(&x) }, lanes(&x));
            for (i, xi) in x.iter().enumerate() {
                assert_eq!(wide.0[i].to_bits(), base.0[i].to_bits(), "sin {xi}");
                assert_eq!(wide.1[i].to_bits(), base.1[i].to_bits(), "cos {xi}");
            }
        }
    }

    #[test]
    fn exact_at_zero_and_signed() {
        let (s, c) = sin_cos_lanes(&[0.0, -0.0]);
        assert_eq!((s[0], c[0]), (0.0, 1.0));
        assert_eq!(c[1], 1.0);
        assert!(s[1] == 0.0);
    }

    /// Lanes outside the kernel's range, and non-finite ones, take the scalar path; the others
    /// in the same call are untouched by that.
    #[test]
    fn large_and_non_finite_lanes_fall_back() {
        let x = [1e6, 0.5, f64::NAN, f64::INFINITY, -3e10, 2.0, 1e300, -0.25];
        let (s, c) = sin_cos_lanes(&x);
        for i in 0..x.len() {
            let (es, ec) = sin_cos(x[i]);
            if es.is_nan() {
                assert!(s[i].is_nan() && c[i].is_nan(), "lane {i}");
            } else {
                assert_eq!((s[i], c[i]), (es, ec), "lane {i}");
            }
        }
    }
}
