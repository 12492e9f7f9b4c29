//! The scalar trait [`Real`], sealed: implemented for `f32` and `f64` only.

use nalgebra::RealField;

/// The per-type kernels behind [`sin_cos`](super::sin_cos) and
/// [`sqrt`](super::sqrt). A supertrait of [`Real`] that no other crate can
/// name, so no other crate can implement [`Real`]: the accuracy the crate
/// states holds for every `T: Real`.
pub(super) mod sealed {
    /// See the [module](self) docs.
    pub trait Kernels: Sized {
        /// `(sin x, cos x)`, as [`sin_cos`](crate::math::sin_cos) states.
        fn sin_cos_kernel(self) -> (Self, Self);
        /// `√x`, as [`sqrt`](crate::math::sqrt) states.
        fn sqrt_kernel(self) -> Self;
        /// As [`sin_cos3`](crate::math::sin_cos3) states.
        fn sin_cos3_kernel(x: [Self; 3]) -> [(Self, Self); 3];
    }
}

/// A real scalar type usable on the control path: `f32` or `f64`.
///
/// Every type in the crate is generic over `T: Real`. Firmware on a
/// Cortex-M4F uses `f32` (the FPU is single precision); desktop simulation
/// and benchmarks use `f64`. The trait is sealed (see the [module
/// docs](super)); the crate's trigonometry and square roots are the free
/// functions [`sin_cos`](super::sin_cos) and [`sqrt`](super::sqrt).
///
/// All methods are total: they never panic, whatever the input (NaN and
/// infinities propagate as IEEE 754 says).
pub trait Real:
    sealed::Kernels + RealField + Copy + Default + core::fmt::Debug + core::fmt::Display
{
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
}

impl sealed::Kernels for f64 {
    #[inline(always)]
    fn sin_cos_kernel(self) -> (Self, Self) {
        super::trig::sin_cos_f64(self)
    }
    #[inline]
    fn sqrt_kernel(self) -> Self {
        libm::sqrt(self)
    }
    #[inline(always)]
    fn sin_cos3_kernel(x: [Self; 3]) -> [(Self, Self); 3] {
        super::trig::sin_cos3_f64(x)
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
}

impl sealed::Kernels for f32 {
    #[inline]
    fn sin_cos_kernel(self) -> (Self, Self) {
        super::trig::sin_cos_f32(self)
    }
    #[inline]
    fn sqrt_kernel(self) -> Self {
        super::sqrt::sqrt_f32(self)
    }
    #[inline(always)]
    fn sin_cos3_kernel(x: [Self; 3]) -> [(Self, Self); 3] {
        super::trig::sin_cos3_f32(x)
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
    use crate::math::sin_cos;

    fn roundtrip<T: Real>() {
        assert_eq!(T::of_f64(0.5).as_f64(), 0.5);
        assert!(T::of_f64(1.0).finite());
        assert!(!T::of_f64(f64::NAN).finite());
        assert!(!T::of_f64(f64::INFINITY).finite());
        let (s, co) = sin_cos(T::of_f64(0.3));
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
