//! Small dense linear algebra in 3×3: the adjugate and the solves built on
//! it, the Cholesky factorisation and its solve, damped least squares.
//!
//! Fixed size, no allocation, no pivoting search, never a panic: a solve
//! that cannot be done to working precision returns `None` (or, for damped
//! least squares, zero), and the caller decides.

use nalgebra::{Matrix3, Vector3};

use super::{Real, sqrt};

/// `(adj A, det A)`: the adjugate by cofactors (`adj(A)_rc` is the
/// cofactor of `A_cr`) and the determinant expanded along the first row,
/// so `A⁻¹ = adj A / det A`: the undamped solves go through it (no
/// factorisation, no branch).
#[inline]
pub(crate) fn adjugate<T: Real>(a: &Matrix3<T>) -> (Matrix3<T>, T) {
    let m = |r: usize, c: usize| a[(r, c)];
    let cof =
        |r0: usize, r1: usize, c0: usize, c1: usize| m(r0, c0) * m(r1, c1) - m(r0, c1) * m(r1, c0);
    // Cofactors C_rc = (−1)^(r+c) M_rc, with the sign folded into the
    // order of the rows.
    let c00 = cof(1, 2, 1, 2);
    let c01 = cof(1, 2, 2, 0);
    let c02 = cof(1, 2, 0, 1);
    let c10 = cof(2, 0, 1, 2);
    let c11 = cof(2, 0, 2, 0);
    let c12 = cof(2, 0, 0, 1);
    let c20 = cof(0, 1, 1, 2);
    let c21 = cof(0, 1, 2, 0);
    let c22 = cof(0, 1, 0, 1);
    let det = m(0, 0) * c00 + m(0, 1) * c01 + m(0, 2) * c02;
    #[rustfmt::skip]
    let adj = Matrix3::new(
        c00, c10, c20,
        c01, c11, c21,
        c02, c12, c22,
    );
    (adj, det)
}

/// `A⁻¹ b` by [`adjugate`] of `A/m`, `m = max |A_ij|` (so that the
/// determinant of a well-conditioned but tiny or huge `A` neither
/// underflows nor overflows); `None` when `det(A/m)` is zero or not finite.
pub(crate) fn solve_scaled<T: Real>(a: &Matrix3<T>, b: &Vector3<T>) -> Option<Vector3<T>> {
    let m = a.amax();
    if !(m > T::zero() && m.finite()) {
        return None;
    }
    let (adj, det) = adjugate(&(a / m));
    if det == T::zero() || !det.finite() {
        return None;
    }
    // `x = adj (b/m) / det`, never forming `det · m` (which overflows or
    // underflows for an extreme `m`): `b/m` first when `m ≥ 1` (it cannot
    // overflow), last when `m < 1`.
    let big = m >= T::one();
    let x = (adj * if big { b / m } else { *b }) / det;
    Some(if big { x } else { x / m })
}

/// Damped least squares: the `q̇` minimising `|J q̇ − e|² + λ² |q̇|²`,
/// `q̇ = Jᵀ (J Jᵀ + λ² I)⁻¹ e`, by Cholesky (better than the adjugate here:
/// `J Jᵀ + λ² I` is as ill-conditioned as `λ` is small, and in `f32` the
/// adjugate's cancellation shows); zero if the solve fails (only for
/// `λ = 0` and a singular `J`, which callers avoid).
pub(crate) fn dls_solve<T: Real>(j: &Matrix3<T>, e: &Vector3<T>, lambda: T) -> Vector3<T> {
    let m = j * j.transpose() + Matrix3::from_diagonal_element(lambda * lambda);
    match cholesky_solve(&m, e) {
        Some(y) => j.transpose() * y,
        None => Vector3::zeros(),
    }
}

/// `A⁻¹ b` for a symmetric positive definite 3×3 `A` by `A = L Lᵀ`
/// ([`cholesky3`]), forward then back substitution; `None` when the
/// factorisation fails.
fn cholesky_solve<T: Real>(a: &Matrix3<T>, b: &Vector3<T>) -> Option<Vector3<T>> {
    let [l00, l10, l20, l11, l21, l22] = cholesky3(a)?;
    // L y = b.
    let y0 = b.x / l00;
    let y1 = (b.y - l10 * y0) / l11;
    let y2 = (b.z - l20 * y0 - l21 * y1) / l22;
    // Lᵀ x = y.
    let x2 = y2 / l22;
    let x1 = (y1 - l21 * x2) / l11;
    let x0 = (y0 - l10 * x1 - l20 * x2) / l00;
    Some(Vector3::new(x0, x1, x2))
}

/// The Cholesky factor of a symmetric 3×3 `A = L Lᵀ` (lower triangle of
/// `A` read), as `[l00, l10, l20, l11, l21, l22]`; `None` when a pivot is
/// not positive or not finite (`A` not positive definite to working
/// precision, or NaN). Not inlined: one copy serves the damped
/// least-squares solves and the impedance gains' semidefiniteness test.
#[inline(never)]
pub(crate) fn cholesky3<T: Real>(a: &Matrix3<T>) -> Option<[T; 6]> {
    let pivot = |d: T| (d > T::zero() && d.finite()).then(|| sqrt(d));
    let l00 = pivot(a[(0, 0)])?;
    let l10 = a[(1, 0)] / l00;
    let l20 = a[(2, 0)] / l00;
    let l11 = pivot(a[(1, 1)] - l10 * l10)?;
    let l21 = (a[(2, 1)] - l20 * l10) / l11;
    let l22 = pivot(a[(2, 2)] - l20 * l20 - l21 * l21)?;
    Some([l00, l10, l20, l11, l21, l22])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::c;

    /// The three solves agree on a well-conditioned symmetric positive
    /// definite system, and refuse what they must.
    fn solves_agree<T: Real>(tol: f64) {
        #[rustfmt::skip]
        let a = Matrix3::new(
            c::<T>(4.0), c(1.0), c(0.5),
            c(1.0), c(3.0), c(-0.25),
            c(0.5), c(-0.25), c(2.0),
        );
        let b = Vector3::new(c::<T>(1.0), c(-2.0), c(0.5));
        let x = solve_scaled(&a, &b).unwrap();
        let y = cholesky_solve(&a, &b).unwrap();
        assert!(((a * x) - b).amax().as_f64() < tol, "{x}");
        assert!((x - y).amax().as_f64() < tol, "{x} {y}");
        let tiny = a * c::<T>(1e-30);
        let z = solve_scaled(&tiny, &(b * c::<T>(1e-30))).unwrap();
        assert!((x - z).amax().as_f64() < tol, "{z}");
        // J Jᵀ = a for J its Cholesky factor: undamped DLS is the solve.
        let [l00, l10, l20, l11, l21, l22] = cholesky3(&a).unwrap();
        let z = T::zero();
        let j = Matrix3::new(l00, z, z, l10, l11, z, l20, l21, l22);
        let d = dls_solve(&j, &b, T::zero());
        assert!(((j * d) - b).amax().as_f64() < tol, "{d}");
        assert!(solve_scaled(&Matrix3::<T>::zeros(), &b).is_none());
        assert!(cholesky3(&-a).is_none());
        assert!(cholesky3(&Matrix3::repeat(T::of_f64(f64::NAN))).is_none());
    }

    #[test]
    fn solves_agree_f32() {
        solves_agree::<f32>(1e-5);
    }

    #[test]
    fn solves_agree_f64() {
        solves_agree::<f64>(1e-13);
    }
}
