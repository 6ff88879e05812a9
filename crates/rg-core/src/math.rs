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

#[inline(always)]
pub(crate) fn floor(x: f64) -> f64 {
    <f64 as ComplexField>::floor(x)
}
