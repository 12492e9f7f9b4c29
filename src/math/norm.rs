//! Euclidean norms that neither underflow nor overflow: [`norm`] and the
//! decomposition behind it, [`Scaled`].
//!
//! `|v|² = Σ v_i²` overflows for entries above `√MAX` (`≈ 1.8·10¹⁹` in
//! `f32`) and underflows for entries below `√MIN_POSITIVE` (`≈ 10⁻¹⁹`),
//! although `|v|` itself is representable. Dividing by `m = max_i |v_i|`
//! first brings the squares into `[0, D]`, and `|v| = m · |v / m|`.

use nalgebra::SVector;

use super::{Real, sqrt};

/// `v` as `scale · unit`, with `scale = max_i |v_i|` (nalgebra's `amax`),
/// `unit = v / scale` and `len = |unit|`, so that `|v| = len · scale`
/// without squaring an entry of `v`.
///
/// For `v = 0`, or non-finite `v`, `unit` and `len` are NaN (callers test
/// `scale` first where that matters).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Scaled<T, const D: usize> {
    /// `v / scale`: every entry in `[−1, 1]`, one of them `±1`.
    pub unit: SVector<T, D>,
    /// `|unit|`, in `[1, √D]`.
    pub len: T,
    /// `max_i |v_i|`.
    pub scale: T,
}

impl<T: Real, const D: usize> Scaled<T, D> {
    /// Decomposes `v`.
    #[inline]
    pub fn of(v: &SVector<T, D>) -> Self {
        let scale = v.amax();
        let unit = v / scale;
        let len = sqrt(unit.norm_squared());
        Self { unit, len, scale }
    }

    /// `|v| = len · scale` (`+∞` when it exceeds the type's range).
    #[inline]
    pub fn norm(&self) -> T {
        self.len * self.scale
    }

    /// `v` rescaled to length `l`, its direction kept: `unit · (l / len)`
    /// (no intermediate overflows or underflows for a finite `l`).
    #[inline]
    pub fn with_norm(&self, l: T) -> SVector<T, D> {
        self.unit * (l / self.len)
    }
}

/// Euclidean norm `|v|` without underflow or overflow of the squares: the
/// plain `√(Σ v_i²)` when `Σ v_i²` is normal and finite, else
/// [`Scaled::norm`] (so a vector of `10⁻³⁰`-sized entries in `f32` keeps its
/// length instead of giving 0). NaN for NaN entries, `+∞` for infinite
/// ones, 0 for the zero vector.
pub(crate) fn norm<T: Real, const D: usize>(v: &SVector<T, D>) -> T {
    let n = sqrt(v.norm_squared());
    if n.finite() && n * n >= T::MIN_POSITIVE {
        return n;
    }
    let m = v.amax();
    if m == T::zero() || !m.finite() {
        return n;
    }
    Scaled::of(v).norm()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn no_underflow_or_overflow<T: Real>() {
        let tiny = T::MIN_POSITIVE;
        let v = Vector3::new(tiny * T::of_f64(3.0), tiny * T::of_f64(4.0), T::zero());
        let n = norm(&v) / tiny;
        assert!((n.as_f64() - 5.0).abs() < 1e-5, "{n}");
        let big = T::max_value().unwrap() * T::of_f64(0.25);
        let v = Vector3::new(big, big, T::zero());
        let n = norm(&v) / big;
        assert!((n.as_f64() - 2f64.sqrt()).abs() < 1e-5, "{n}");
        let s = Scaled::of(&v);
        let w = s.with_norm(T::one());
        assert!((w.norm().as_f64() - 1.0).abs() < 1e-6, "{w}");
        assert_eq!(norm(&Vector3::<T>::zeros()), T::zero());
        assert!(!norm(&Vector3::new(T::one(), T::of_f64(f64::NAN), T::zero())).finite());
        let inf = T::of_f64(f64::INFINITY);
        assert_eq!(norm(&Vector3::new(T::one(), inf, T::zero())), inf);
    }

    #[test]
    fn no_underflow_or_overflow_f32() {
        no_underflow_or_overflow::<f32>();
    }

    #[test]
    fn no_underflow_or_overflow_f64() {
        no_underflow_or_overflow::<f64>();
    }
}
