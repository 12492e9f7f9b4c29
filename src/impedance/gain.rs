//! Validation of symmetric positive semi-definite 3×3 gain matrices and
//! their eigenvalues (fixed-iteration cyclic Jacobi, no allocation).

use nalgebra::{Matrix3, Vector3};

use super::ImpedanceError;
use crate::Real;
use crate::arm::cholesky3;
use crate::math::{all_finite, c};

/// Number of cyclic Jacobi sweeps. Jacobi converges quadratically; for a
/// 3×3 matrix scaled to unit max-norm, five sweeps reach machine precision
/// in `f64` from any start, so eight leave a wide margin.
const JACOBI_SWEEPS: usize = 8;

/// Largest absolute entry of `a` (0 for the zero matrix).
pub(crate) fn max_abs<T: Real>(a: &Matrix3<T>) -> T {
    a.iter().fold(T::zero(), |m, x| {
        let ax = x.abs();
        if ax > m { ax } else { m }
    })
}

/// Eigenvalues of the symmetric matrix `a` in ascending order.
///
/// Cyclic Jacobi with a fixed number of sweeps on `a` scaled to unit
/// max-norm (so no square overflows); accurate to a few ulps of
/// `max |a_ij|` whatever the eigenvalue multiplicities, unlike the
/// trigonometric closed form, which loses half the digits near a double
/// eigenvalue. Only the symmetric part of `a` is used. Finite input gives
/// finite output.
pub(crate) fn sym_eigenvalues<T: Real>(a: &Matrix3<T>) -> Vector3<T> {
    let scale = max_abs(a);
    if scale == T::zero() || !scale.finite() {
        return Vector3::repeat(scale * T::zero());
    }
    let b = a / scale;
    let mut m = (b + b.transpose()) * c::<T>(0.5);
    for _ in 0..JACOBI_SWEEPS {
        jacobi_rotate(&mut m, 0, 1);
        jacobi_rotate(&mut m, 0, 2);
        jacobi_rotate(&mut m, 1, 2);
    }
    let mut d = [m[(0, 0)], m[(1, 1)], m[(2, 2)]];
    // Three-element sort network.
    for (i, j) in [(0usize, 1usize), (1, 2), (0, 1)] {
        if d[j] < d[i] {
            d.swap(i, j);
        }
    }
    Vector3::new(d[0], d[1], d[2]) * scale
}

/// One Jacobi rotation annihilating `m[(p, q)]` (classic stable rotation,
/// Golub & Van Loan §8.5.2); skipped when it is already negligible. Not
/// inlined (one copy for the three pairs: this is construction-time code,
/// where size matters more than the call); the indices are clamped to the
/// matrix (a no-op for the callers' pairs), so no bounds-check panic path.
#[inline(never)]
fn jacobi_rotate<T: Real>(m: &mut Matrix3<T>, p: usize, q: usize) {
    let (p, q) = (p.min(2), q.min(2));
    let apq = m[(p, q)];
    let app = m[(p, p)];
    let aqq = m[(q, q)];
    if apq.abs() <= T::EPSILON * c::<T>(0.25) * (app.abs() + aqq.abs() + T::EPSILON) {
        m[(p, q)] = T::zero();
        m[(q, p)] = T::zero();
        return;
    }
    let theta = (aqq - app) / (c::<T>(2.0) * apq);
    let sign = if theta >= T::zero() {
        T::one()
    } else {
        -T::one()
    };
    let t = sign / (theta.abs() + (theta * theta + T::one()).sqrt_fast());
    let cs = T::one() / (t * t + T::one()).sqrt_fast();
    let sn = t * cs;
    // m ← Gᵀ m G with G = I except G_pp = G_qq = c, G_pq = s, G_qp = −s:
    // columns p, q of m G, then rows p, q of Gᵀ (m G), both as
    // (x_p, x_q) ← (c x_p − s x_q, s x_p + c x_q).
    for k in 0..3 {
        let (xp, xq) = (m[(k, p)], m[(k, q)]);
        m[(k, p)] = cs * xp - sn * xq;
        m[(k, q)] = sn * xp + cs * xq;
    }
    for k in 0..3 {
        let (xp, xq) = (m[(p, k)], m[(q, k)]);
        m[(p, k)] = cs * xp - sn * xq;
        m[(q, k)] = sn * xp + cs * xq;
    }
    m[(p, q)] = T::zero();
    m[(q, p)] = T::zero();
}

/// Validates a gain matrix and returns its symmetrised copy.
///
/// Checks, in order, naming `name` in the error:
/// 1. every entry finite — [`ImpedanceError::NonFinite`];
/// 2. `|a_ij − a_ji| ≤ tol · max|a|` — [`ImpedanceError::Asymmetric`];
/// 3. every diagonal entry `≥ 0` — [`ImpedanceError::Negative`];
/// 4. smallest eigenvalue `≥ −tol · max|a|` —
///    [`ImpedanceError::NotPositiveSemidefinite`];
///
/// with `tol = T::RANK_TOL` (`1e-4` for `f32`, `1e-9` for `f64`).
///
/// Check 4 needs no eigenvalues: `λ_min(S) ≥ −tol · max|a|` for the
/// symmetrised `S` is `B = S / max|a| + tol · I ⪰ 0`, tested as `B` having
/// a Cholesky factor (the one the damped least-squares solves use). That
/// is the same condition up to rounding at its boundary: the factorisation
/// is backward stable, and whenever `S ⪰ 0` the smallest eigenvalue of `B`
/// is at least `tol` (condition number at most `3/tol + 1`), so a semidefinite
/// `S` (rank-deficient included) always has the factor (Higham, *Accuracy
/// and Stability of Numerical Algorithms*, Thm. 10.7).
pub(crate) fn validate_psd<T: Real>(
    a: &Matrix3<T>,
    name: &'static str,
) -> Result<Matrix3<T>, ImpedanceError> {
    if !all_finite(a.as_slice()) {
        return Err(ImpedanceError::NonFinite(name));
    }
    let scale = max_abs(a);
    let tol = T::RANK_TOL * scale;
    for (i, j) in [(0usize, 1usize), (0, 2), (1, 2)] {
        if (a[(i, j)] - a[(j, i)]).abs() > tol {
            return Err(ImpedanceError::Asymmetric(name));
        }
    }
    if a.diagonal().iter().any(|&x| x < T::zero()) {
        return Err(ImpedanceError::Negative(name));
    }
    // Halve before adding: (a + aᵀ)/2 would overflow for entries near the
    // type's maximum.
    let sym = a * c::<T>(0.5) + a.transpose() * c::<T>(0.5);
    // The zero matrix (`scale = 0`) is semidefinite.
    if scale > T::zero() {
        let b = sym / scale + Matrix3::from_diagonal_element(T::RANK_TOL);
        if cholesky3(&b).is_none() {
            return Err(ImpedanceError::NotPositiveSemidefinite(name));
        }
    }
    Ok(sym)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eig_known<T: Real>(tol: f64) {
        // Rotated diag(3, 1, 1): a double eigenvalue, the hard case for
        // the trigonometric closed form.
        let r = nalgebra::Rotation3::from_euler_angles(c::<T>(0.3), c::<T>(-0.7), c::<T>(1.1));
        let d = Matrix3::from_diagonal(&Vector3::new(c::<T>(3.0), c::<T>(1.0), c::<T>(1.0)));
        let a = r.matrix() * d * r.matrix().transpose();
        let e = sym_eigenvalues(&a);
        assert!((e.x.as_f64() - 1.0).abs() < tol, "{e}");
        assert!((e.y.as_f64() - 1.0).abs() < tol, "{e}");
        assert!((e.z.as_f64() - 3.0).abs() < tol, "{e}");
        // Indefinite.
        let b = Matrix3::new(
            c::<T>(1.0),
            c::<T>(2.0),
            c::<T>(0.0),
            c::<T>(2.0),
            c::<T>(1.0),
            c::<T>(0.0),
            c::<T>(0.0),
            c::<T>(0.0),
            c::<T>(5.0),
        );
        let e = sym_eigenvalues(&b);
        assert!((e.x.as_f64() + 1.0).abs() < tol, "{e}");
        assert!((e.y.as_f64() - 3.0).abs() < tol, "{e}");
        assert!((e.z.as_f64() - 5.0).abs() < tol, "{e}");
        assert_eq!(
            validate_psd(&b, "stiffness"),
            Err(ImpedanceError::NotPositiveSemidefinite("stiffness"))
        );
        assert_eq!(sym_eigenvalues(&Matrix3::<T>::zeros()), Vector3::zeros());
    }

    /// Against nalgebra's symmetric eigensolver (an independent method) on
    /// random symmetric matrices, graded and with repeated eigenvalues.
    fn eig_vs_nalgebra<T: Real>(tol: f64) {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for k in 0..2000 {
            let r = nalgebra::Rotation3::from_euler_angles(3.0 * rnd(), 3.0 * rnd(), 3.0 * rnd());
            let mut d = [rnd(), rnd(), rnd()];
            if k % 3 == 0 {
                d[1] = d[0];
            }
            if k % 5 == 0 {
                d[2] *= 1e-6;
            }
            let a64 =
                r.matrix() * Matrix3::from_diagonal(&Vector3::from(d)) * r.matrix().transpose();
            let a = a64.map(T::of_f64);
            let got = sym_eigenvalues(&a);
            let mut want: [f64; 3] = a.map(|x| x.as_f64()).symmetric_eigen().eigenvalues.into();
            want.sort_by(|x, y| x.partial_cmp(y).unwrap());
            for (g, w) in got.iter().zip(want) {
                assert!((g.as_f64() - w).abs() <= tol, "{a}: {got} vs {want:?}");
            }
        }
    }

    /// The Cholesky test of check 4 against the eigenvalues it stands for,
    /// on random rotated spectra: semidefinite of every rank (and slightly
    /// indefinite within the tolerance) accepted, clearly beyond it refused.
    fn psd_test_vs_eigenvalues<T: Real>() {
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let tol = T::RANK_TOL.as_f64();
        for k in 0..6000 {
            let r = nalgebra::Rotation3::from_euler_angles(6.0 * rnd(), 6.0 * rnd(), 6.0 * rnd());
            // Rank 3, 2, 1 and 0 (the zero matrix).
            let rank = 3 - k % 4;
            let mut d = [0.0f64; 3];
            for x in d.iter_mut().take(rank) {
                *x = rnd() + 0.01;
            }
            // The smallest eigenvalue d[2] moved below zero, against the
            // spectral norm m of the rest: max|a_ij| is in [m/3, m], so
            // −0.3 tol m is within the tolerance and −3 tol m beyond it.
            let m = d[0].max(d[1]);
            let (shift, ok) = match (k / 4) % 3 {
                _ if rank == 0 => (0.0, true),
                0 => (d[2], true),
                1 => (-0.3 * tol * m, true),
                _ => (-3.0 * tol * m, false),
            };
            d[2] = shift;
            let scale = 10f64.powi((k % 7) as i32 - 3);
            let a64 = r.matrix()
                * Matrix3::from_diagonal(&Vector3::from(d))
                * r.matrix().transpose()
                * scale;
            let a = a64.map(T::of_f64);
            let got = validate_psd(&a, "k");
            // A slightly indefinite matrix may have a slightly negative
            // diagonal entry: check 3 refuses it first.
            if a.diagonal().iter().any(|&x| x < T::zero()) {
                assert_eq!(got, Err(ImpedanceError::Negative("k")), "{k}: {d:?}");
            } else if ok {
                assert!(got.is_ok(), "{k}: {d:?} {got:?}");
            } else {
                assert_eq!(
                    got,
                    Err(ImpedanceError::NotPositiveSemidefinite("k")),
                    "{k}: {d:?}"
                );
            }
        }
    }

    #[test]
    fn psd_test_matches_eigenvalues_f32() {
        psd_test_vs_eigenvalues::<f32>();
    }

    #[test]
    fn psd_test_matches_eigenvalues_f64() {
        psd_test_vs_eigenvalues::<f64>();
    }

    #[test]
    fn eigenvalues_match_nalgebra_f32() {
        eig_vs_nalgebra::<f32>(2e-6);
    }

    #[test]
    fn eigenvalues_match_nalgebra_f64() {
        eig_vs_nalgebra::<f64>(1e-14);
    }

    #[test]
    fn eigenvalues_f32() {
        eig_known::<f32>(1e-5);
    }

    #[test]
    fn eigenvalues_f64() {
        eig_known::<f64>(1e-13);
    }
}
