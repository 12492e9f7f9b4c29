//! Singularity measures of a 3×3 Jacobian, from its singular values.

use nalgebra::{Matrix3, Vector3};

use crate::Real;
#[cfg(test)]
use crate::math::c;
use crate::math::singular_values3;

/// Singular values `σ1 ≥ σ2 ≥ σ3 ≥ 0` of a 3×3 matrix (a Jacobian: m/rad
/// for revolute columns), by one-sided Jacobi on its columns: no
/// allocation, at most 15 rotations.
///
/// Accuracy: each `σ_i` is within `32 ε σ1` of the exact singular value
/// of the given matrix (`ε` of the scalar type), near and at singularities
/// too, where the eigenvalues of `JᵀJ` give only `~√ε σ1`; the tests check
/// this bound. Any finite `J` gives finite values unless `σ1` itself
/// exceeds the type's range (a `J` with entries outside `[1e-9, 1e9]` is
/// scaled first). Non-finite input gives non-finite output. Never panics.
pub fn singular_values<T: Real>(j: &Matrix3<T>) -> Vector3<T> {
    singular_values3(j)
}

/// Singularity measures of a 3×3 position Jacobian.
///
/// Units follow `J`: m/rad for revolute columns, dimensionless for
/// prismatic ones (mixed arms mix units; compare measures of one arm only).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Singularity<T> {
    /// Yoshikawa's manipulability `w = |det J| = σ1 σ2 σ3`.
    pub manipulability: T,
    /// Largest singular value `σ1`.
    pub sigma_max: T,
    /// Smallest singular value `σ3` (0 at a singularity).
    pub sigma_min: T,
    /// Inverse condition number `σ3 / σ1` in `[0, 1]` (0 at a singularity,
    /// 0 also for `J = 0`).
    pub inverse_condition: T,
}

impl<T: Real> Singularity<T> {
    /// Measures of `j` (see [`singular_values`]).
    pub fn of(j: &Matrix3<T>) -> Self {
        let s = singular_values(j);
        let inverse_condition = if s.x > T::zero() {
            s.z / s.x
        } else {
            T::zero()
        };
        Self {
            manipulability: j.determinant().abs(),
            sigma_max: s.x,
            sigma_min: s.z,
            inverse_condition,
        }
    }

    /// Condition number `κ = σ1 / σ3 ≥ 1`; `+∞` at a singularity.
    pub fn condition(&self) -> T {
        if self.inverse_condition > T::zero() {
            T::one() / self.inverse_condition
        } else {
            T::one() / T::zero()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn diag<T: Real>() {
        let j = Matrix3::<T>::from_diagonal(&Vector3::new(c(2.0), c(-3.0), c(0.5)));
        let s = singular_values(&j);
        let tol = c::<T>(1e-5);
        assert!((s.x - c(3.0)).abs() < tol);
        assert!((s.y - c(2.0)).abs() < tol);
        assert!((s.z - c(0.5)).abs() < tol);
        let m = Singularity::of(&j);
        assert!((m.manipulability - c(3.0)).abs() < tol);
        assert!((m.condition() - c(6.0)).abs() < c(1e-4));
        let z = Singularity::of(&Matrix3::<T>::zeros());
        assert_eq!(z.sigma_min, T::zero());
        assert!(z.condition() > c(1e30));
    }

    #[test]
    fn diag_f32() {
        diag::<f32>();
    }

    #[test]
    fn diag_f64() {
        diag::<f64>();
    }

    #[test]
    fn nan_does_not_panic() {
        let s = singular_values(&Matrix3::<f64>::repeat(f64::NAN));
        assert!(s.iter().any(|x| x.is_nan()));
    }
}
