//! The scalar abstraction: [`Real`], implemented for `f32` and `f64`.
//!
//! Every type in the crate is generic over `T: Real`. Firmware on a
//! Cortex-M4F uses `f32` (the FPU is single precision); desktop simulation
//! and benchmarks use `f64`.
//!
//! [`Real`] adds to nalgebra's [`RealField`] the few things a control
//! library needs and `RealField` does not give in a `no_std`-friendly form:
//! lossless-enough conversion from `f64` literals, finiteness checks, and a
//! single entry point for the sine/cosine pair that the arm kinematics call
//! ([`Real::sin_cos_fast`]), so the `f32` implementation can be swapped for a
//! single-precision polynomial without touching the callers.

use nalgebra::RealField;

/// A real scalar type usable on the control path: `f32` or `f64`.
///
/// All methods are total: they never panic, whatever the input (NaN and
/// infinities propagate as IEEE 754 says).
pub trait Real: RealField + Copy + Default + core::fmt::Debug + core::fmt::Display {
    /// Machine epsilon of the type (`2^-23` for `f32`, `2^-52` for `f64`).
    const EPSILON: Self;
    /// A default relative tolerance for numerical rank decisions (singular
    /// values below `RANK_TOL · σ_max` count as zero): `1e-4` for `f32`,
    /// `1e-9` for `f64`.
    const RANK_TOL: Self;
    /// The smallest positive normal value (`≈ 1.2·10⁻³⁸` for `f32`,
    /// `≈ 2.2·10⁻³⁰⁸` for `f64`): below it, values are subnormal and lose
    /// relative precision.
    const MIN_POSITIVE: Self;

    /// Converts an `f64` to this type (rounding to nearest for `f32`).
    fn of_f64(x: f64) -> Self;
    /// Converts this value to `f64` (exact for both types).
    fn as_f64(self) -> f64;
    /// `true` when the value is neither NaN nor ±∞.
    fn finite(self) -> bool;
    /// Returns `(sin x, cos x)` for `x` in radians.
    ///
    /// This is the trigonometry the arm kinematics use. For `f64` it is
    /// `libm::sin`/`libm::cos` (correctly rounded to within 1 ulp). For `f32`
    /// it is a single-precision evaluation whose accuracy is documented on
    /// the `f32` implementation; it never calls `f64` code, so it is cheap on
    /// an FPU that only does single precision.
    fn sin_cos_fast(self) -> (Self, Self);
}

impl Real for f64 {
    const EPSILON: Self = f64::EPSILON;
    const RANK_TOL: Self = 1e-9;
    const MIN_POSITIVE: Self = f64::MIN_POSITIVE;

    #[inline]
    fn of_f64(x: f64) -> Self {
        x
    }
    #[inline]
    fn as_f64(self) -> f64 {
        self
    }
    #[inline]
    fn finite(self) -> bool {
        self.is_finite()
    }
    #[inline]
    fn sin_cos_fast(self) -> (Self, Self) {
        libm::sincos(self)
    }
}

impl Real for f32 {
    const EPSILON: Self = f32::EPSILON;
    const RANK_TOL: Self = 1e-4;
    const MIN_POSITIVE: Self = f32::MIN_POSITIVE;

    #[inline]
    fn of_f64(x: f64) -> Self {
        x as f32
    }
    #[inline]
    fn as_f64(self) -> f64 {
        f64::from(self)
    }
    #[inline]
    fn finite(self) -> bool {
        self.is_finite()
    }
    #[inline]
    fn sin_cos_fast(self) -> (Self, Self) {
        libm::sincosf(self)
    }
}

/// Shorthand for [`Real::of_f64`], used for literals in generic code.
#[inline]
pub(crate) fn c<T: Real>(x: f64) -> T {
    T::of_f64(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn roundtrip<T: Real>() {
        assert_eq!(T::of_f64(0.5).as_f64(), 0.5);
        assert!(T::of_f64(1.0).finite());
        assert!(!T::of_f64(f64::NAN).finite());
        assert!(!T::of_f64(f64::INFINITY).finite());
        let (s, co) = T::of_f64(0.3).sin_cos_fast();
        assert!((s.as_f64() - 0.3f64.sin()).abs() < 1e-6);
        assert!((co.as_f64() - 0.3f64.cos()).abs() < 1e-6);
        assert!(T::RANK_TOL > T::EPSILON);
    }

    #[test]
    fn f32_basics() {
        roundtrip::<f32>();
    }

    #[test]
    fn f64_basics() {
        roundtrip::<f64>();
    }
}
