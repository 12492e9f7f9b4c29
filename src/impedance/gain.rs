//! Validation of symmetric positive semi-definite 3×3 gain matrices.

use nalgebra::Matrix3;

use super::ImpedanceError;
use crate::Real;
use crate::math::{all_finite, c, cholesky3};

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
    let scale = a.amax();
    let tol = T::RANK_TOL * scale;
    // The entries above the diagonal and their mirrors, by name.
    let mirrored = [(a.m12, a.m21), (a.m13, a.m31), (a.m23, a.m32)];
    if mirrored.iter().any(|&(u, l)| (u - l).abs() > tol) {
        return Err(ImpedanceError::Asymmetric(name));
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
    use nalgebra::Vector3;

    /// An indefinite symmetric matrix (eigenvalues −1, 3, 5) is refused.
    fn refuses_indefinite<T: Real>() {
        let sym = |a: f64, b: f64, d: f64| Matrix3::new(a, b, 0.0, b, a, 0.0, 0.0, 0.0, d);
        let b = sym(1.0, 2.0, 5.0).map(c::<T>);
        assert_eq!(
            validate_psd(&b, "stiffness"),
            Err(ImpedanceError::NotPositiveSemidefinite("stiffness"))
        );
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
    fn refuses_indefinite_f32() {
        refuses_indefinite::<f32>();
    }

    #[test]
    fn refuses_indefinite_f64() {
        refuses_indefinite::<f64>();
    }
}
