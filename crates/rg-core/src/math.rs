//! Scalar functions that work with and without `std` (simba picks std or the `libm` crate).
use nalgebra::ComplexField;

#[inline(always)]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    <f64 as ComplexField>::sin_cos(x)
}

#[inline(always)]
pub(crate) fn sqrt(x: f64) -> f64 {
    <f64 as ComplexField>::sqrt(x)
}

#[inline(always)]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    <f64 as nalgebra::RealField>::atan2(y, x)
}

/// `⌊x⌋`, inline: through an integer conversion where that is exact (`|x| < 2^52`: the brakes'
/// period counts), else libm's (a call, a sixth of the limiter's time when it was used alone).
#[inline(always)]
pub(crate) fn floor(x: f64) -> f64 {
    const EXACT: f64 = 4_503_599_627_370_496.0; // 2^52
    if x.abs() < EXACT {
        let t = x as i64 as f64;
        if t > x {
            t - 1.0
        } else {
            t
        }
    } else {
        <f64 as ComplexField>::floor(x)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn floor_is_libms() {
        use nalgebra::ComplexField;
        for x in [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            2.999_999,
            -2.000_001,
            1e15 + 0.5,
            -1e15 - 0.5,
            1e300,
            -1e300,
            4.5e15,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            assert_eq!(super::floor(x), <f64 as ComplexField>::floor(x), "{x}");
        }
        assert!(super::floor(f64::NAN).is_nan());
    }
}
