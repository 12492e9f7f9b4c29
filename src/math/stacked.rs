//! Vector operations on stacked vectors: a slice `[x_0, …, x_{n−1}]` of
//! `SVector<T, D>` read as one vector of `R^{D n}` (the agents' positions,
//! velocities or inputs), for iterative solvers such as conjugate
//! gradients.
//!
//! Every operation pairs entries by `zip`, so slices of different lengths
//! are cut to the shorter one (no length-mismatch panic). Each is out of
//! line: a solver loop calls it several times, and one copy serves them all.

use nalgebra::SVector;

use super::Real;

/// `Σ_i a_iᵀ b_i`, in agent order.
#[inline(never)]
pub(crate) fn dot<T: Real, const D: usize>(a: &[SVector<T, D>], b: &[SVector<T, D>]) -> T {
    a.iter().zip(b).fold(T::zero(), |s, (x, y)| s + x.dot(y))
}

/// `y_i += x_i · a`.
#[inline(never)]
pub(crate) fn axpy<T: Real, const D: usize>(y: &mut [SVector<T, D>], x: &[SVector<T, D>], a: T) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += xi * a;
    }
}

/// `y_i = x_i + y_i · a`.
#[inline(never)]
pub(crate) fn aypx<T: Real, const D: usize>(y: &mut [SVector<T, D>], x: &[SVector<T, D>], a: T) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi = xi + *yi * a;
    }
}

/// `max_i |x_i|_∞` (0 for no entries; NaN entries are passed over).
#[inline(never)]
pub(crate) fn amax<T: Real, const D: usize>(x: &[SVector<T, D>]) -> T {
    x.iter().fold(T::zero(), |m, xi| {
        // A comparison, not `max` (for `f32` without std, libm's `fmaxf`).
        let a = xi.amax();
        if a > m { a } else { m }
    })
}

/// `x_i /= a`, for a subnormal `a` (whose reciprocal overflows).
#[cold]
#[inline(never)]
pub(crate) fn div<T: Real, const D: usize>(x: &mut [SVector<T, D>], a: T) {
    for xi in x.iter_mut() {
        *xi /= a;
    }
}

/// `x_i *= a`.
#[inline(never)]
pub(crate) fn scal<T: Real, const D: usize>(x: &mut [SVector<T, D>], a: T) {
    for xi in x.iter_mut() {
        *xi *= a;
    }
}

/// `to_i = from_i`.
#[inline(never)]
pub(crate) fn copy<T: Real, const D: usize>(to: &mut [SVector<T, D>], from: &[SVector<T, D>]) {
    for (t, f) in to.iter_mut().zip(from) {
        *t = *f;
    }
}
