//! Singularity measures of a 3×3 Jacobian, closed form, no iteration.

use nalgebra::{Matrix3, Vector3};

use crate::Real;
use crate::scalar::c;

/// Singular values `σ1 ≥ σ2 ≥ σ3 ≥ 0` of a 3×3 matrix, closed form.
///
/// The eigenvalues of the symmetric `JᵀJ` come from the trigonometric
/// solution of its characteristic cubic (Smith, *Comm. ACM* 4(4), 1961):
/// `q = tr/3`, `p = √(‖JᵀJ − qI‖²_F / 6)`, `φ = acos(det((JᵀJ − qI)/p)/2)/3`,
/// `λ1 = q + 2p cos φ`, `λ3 = q + 2p cos(φ + 2π/3)`, `λ2 = 3q − λ1 − λ3`;
/// `σ_i = √max(λ_i, 0)`. The smallest value is then refined as
/// `σ3 = |det J| / (σ1 σ2)`, which keeps its accuracy near a singularity
/// (the eigenvalue route alone loses half the digits there). Accuracy:
/// `σ3` and the products `σ1 σ2`, `σ1 σ2 σ3` to a few ε·σ1; `σ1` and `σ2`
/// individually to ~√ε·σ1 when they nearly coincide (the `acos` of the
/// cubic is ill-conditioned there), to a few ε·σ1 otherwise.
///
/// `J` is first divided by its largest absolute entry `m` (and the values
/// multiplied back), so `JᵀJ` neither overflows for huge entries nor
/// underflows for tiny ones: any finite `J` gives finite values (unless
/// `σ1 ≤ 3m` itself exceeds the type's range), and the values come out
/// sorted. Non-finite input gives non-finite output; never panics.
pub fn singular_values<T: Real>(j: &Matrix3<T>) -> Vector3<T> {
    let m = j.amax();
    if !(m > T::zero() && m.finite()) || j.iter().any(|x| !x.finite()) {
        // Zero, or non-finite (NaN flows through).
        return singular_values_unscaled(j);
    }
    let s = singular_values_unscaled(&(j / m));
    let (mut a, mut b, mut c3) = (s.x, s.y, s.z);
    // Three-element sort, descending (the closed form can swap nearly
    // equal values by an ulp).
    if b > a {
        core::mem::swap(&mut a, &mut b);
    }
    if c3 > b {
        core::mem::swap(&mut b, &mut c3);
    }
    if b > a {
        core::mem::swap(&mut a, &mut b);
    }
    Vector3::new(a, b, c3) * m
}

fn singular_values_unscaled<T: Real>(j: &Matrix3<T>) -> Vector3<T> {
    let a = j.transpose() * j;
    let zero = T::zero();
    let (a00, a11, a22) = (a[(0, 0)], a[(1, 1)], a[(2, 2)]);
    let (a01, a02, a12) = (a[(0, 1)], a[(0, 2)], a[(1, 2)]);
    let p1 = a01 * a01 + a02 * a02 + a12 * a12;
    let q = (a00 + a11 + a22) / c(3.0);
    let (d0, d1, d2) = (a00 - q, a11 - q, a22 - q);
    let p2 = d0 * d0 + d1 * d1 + d2 * d2 + c::<T>(2.0) * p1;
    let p = (p2 / c(6.0)).sqrt();
    let (l1, l2, l3) = if p > zero {
        let inv = T::one() / p;
        let b = Matrix3::new(
            d0 * inv,
            a01 * inv,
            a02 * inv,
            a01 * inv,
            d1 * inv,
            a12 * inv,
            a02 * inv,
            a12 * inv,
            d2 * inv,
        );
        let mut r = b.determinant() / c(2.0);
        if r < -T::one() {
            r = -T::one();
        } else if r > T::one() {
            r = T::one();
        }
        let phi = r.acos() / c(3.0);
        let (s, co) = phi.sin_cos_fast();
        let l1 = q + c::<T>(2.0) * p * co;
        // cos(φ + 2π/3) = −cos φ / 2 − (√3/2) sin φ
        let l3 = q + c::<T>(2.0) * p * (-co * c(0.5) - s * c(0.866_025_403_784_438_6));
        (l1, c::<T>(3.0) * q - l1 - l3, l3)
    } else {
        // Multiple of the identity (or NaN, which flows through).
        (q, q, q)
    };
    let sq = |l: T| {
        if l > zero {
            l.sqrt()
        } else if l.finite() {
            zero
        } else {
            l
        }
    };
    let (s1, s2) = (sq(l1), sq(l2));
    let mut s3 = sq(l3);
    let s12 = s1 * s2;
    if s12 > zero {
        let refined = j.determinant().abs() / s12;
        if refined <= s2 {
            s3 = refined;
        }
    }
    Vector3::new(s1, s2, s3)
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
    /// Measures of `j` (closed form, see [`singular_values`]).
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
