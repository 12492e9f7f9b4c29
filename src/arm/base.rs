//! The pose of an arm's base frame `0` in the world, from an isometry or a
//! homogeneous matrix, and the rotation classes that make world-frame
//! kinematics cheap.

use nalgebra::{Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion, Vector3};

use core::cmp::Ordering;

use super::{ArmError, col};
use crate::Real;
use crate::math::{FiniteCheck, c};

/// Largest admissible `max |(RᵀR − I)_ij|` of a base rotation given as a
/// matrix (dimensionless): loose enough for a matrix printed with seven
/// significant digits or stored in `f32`, tight enough to reject a scaled or
/// sheared matrix.
pub const BASE_ORTHONORMAL_TOL: f64 = 1e-6;

/// The isometry `(R, t)` of a homogeneous matrix
///
/// ```text
///     | R  t |
/// H = |      |,   x_world = R x_base + t   (t in m)
///     | 0  1 |
/// ```
///
/// validated: every entry finite, last row exactly `0 0 0 1`, `R`
/// orthonormal (`max |(RᵀR − I)_ij| ≤` [`BASE_ORTHONORMAL_TOL`]) and
/// right-handed (`det R > 0`). `R` is stored as its unit quaternion,
/// normalised, so a slightly non-orthonormal input gives the nearby
/// rotation.
///
/// # Errors
/// [`ArmError::NonFinite`] naming the first non-finite entry
/// (`"base[(r, c)]"`); [`ArmError::InvalidParameter`] naming
/// `"base last row"` (not `0 0 0 1`), `"base rotation"` (not orthonormal
/// within the tolerance) or `"base rotation det"` (a reflection).
///
/// ```
/// use hitl_formation::arm::isometry_from_homogeneous;
/// use hitl_formation::nalgebra::Matrix4;
///
/// #[rustfmt::skip]
/// let h = Matrix4::new(
///     0.0, -1.0, 0.0, 1.0,
///     1.0,  0.0, 0.0, 0.5,
///     0.0,  0.0, 1.0, 0.0,
///     0.0,  0.0, 0.0, 1.0,
/// );
/// let iso = isometry_from_homogeneous(&h).unwrap();
/// assert!((iso.rotation.angle() - core::f64::consts::FRAC_PI_2).abs() < 1e-12);
/// assert!(isometry_from_homogeneous(&(h * 2.0)).is_err());
/// ```
pub fn isometry_from_homogeneous<T: Real>(h: &Matrix4<T>) -> Result<Isometry3<T>, ArmError> {
    let mut check = FiniteCheck::new();
    check.add_all(h);
    if !check.all_finite() {
        return Err(ArmError::NonFinite(non_finite_entry(h)));
    }
    let (z, o) = (T::zero(), T::one());
    if !(h[(3, 0)] == z && h[(3, 1)] == z && h[(3, 2)] == z && h[(3, 3)] == o) {
        return Err(ArmError::InvalidParameter {
            name: "base last row",
            limit: "0 0 0 1",
        });
    }
    let r: Matrix3<T> = h.fixed_view::<3, 3>(0, 0).into_owned();
    let off = (r.transpose() * r - Matrix3::identity()).amax();
    let orthonormal = matches!(
        off.partial_cmp(&c(BASE_ORTHONORMAL_TOL)),
        Some(Ordering::Less | Ordering::Equal)
    );
    if !orthonormal {
        return Err(ArmError::InvalidParameter {
            name: "base rotation",
            limit: "max |RᵀR − I| <= BASE_ORTHONORMAL_TOL",
        });
    }
    // det R as the triple product of the columns.
    let det = col::<T, 0>(&r).dot(&col::<T, 1>(&r).cross(&col::<T, 2>(&r)));
    if det.partial_cmp(&z) != Some(Ordering::Greater) {
        return Err(ArmError::InvalidParameter {
            name: "base rotation det",
            limit: "> 0",
        });
    }
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    let q = UnitQuaternion::new_normalize(q.into_inner());
    let t = Translation3::new(h[(0, 3)], h[(1, 3)], h[(2, 3)]);
    Ok(Isometry3::from_parts(t, q))
}

/// The name of the first non-finite entry of `h`, row by row.
fn non_finite_entry<T: Real>(h: &Matrix4<T>) -> &'static str {
    const NAMES: [&str; 16] = [
        "base[(0, 0)]",
        "base[(0, 1)]",
        "base[(0, 2)]",
        "base[(0, 3)]",
        "base[(1, 0)]",
        "base[(1, 1)]",
        "base[(1, 2)]",
        "base[(1, 3)]",
        "base[(2, 0)]",
        "base[(2, 1)]",
        "base[(2, 2)]",
        "base[(2, 3)]",
        "base[(3, 0)]",
        "base[(3, 1)]",
        "base[(3, 2)]",
        "base[(3, 3)]",
    ];
    (0..16)
        .find(|&k| !h[(k / 4, k % 4)].finite())
        .and_then(|k| NAMES.get(k).copied())
        .unwrap_or("base")
}

/// A validated base pose: the isometry, its rotation matrix `R_b` and the
/// class of `R_b` (see [`BaseClass`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Base<T: Real> {
    pub(crate) iso: Isometry3<T>,
    pub(crate) rot: Matrix3<T>,
    pub(crate) class: BaseClass<T>,
}

impl<T: Real> Base<T> {
    /// Checks a base isometry: finite, with a unit quaternion (within
    /// `16 √ε`).
    pub(crate) fn try_new(iso: Isometry3<T>) -> Result<Self, ArmError> {
        let qv = iso.rotation.quaternion().coords;
        let mut check = FiniteCheck::new();
        check.add_all(&iso.translation.vector);
        check.add_all(&qv);
        if !check.all_finite() {
            return Err(ArmError::NonFinite("base"));
        }
        let tol = T::EPSILON.sqrt_fast() * c(16.0);
        if (qv.norm_squared().sqrt_fast() - T::one()).abs() > tol {
            return Err(ArmError::InvalidParameter {
                name: "base rotation",
                limit: "a unit quaternion",
            });
        }
        let rot = iso.rotation.to_rotation_matrix().into_inner();
        Ok(Self {
            iso,
            rot,
            class: BaseClass::of(&rot),
        })
    }

    /// The base translation `t_b` (m).
    #[inline(always)]
    pub(crate) fn t(&self) -> &Vector3<T> {
        &self.iso.translation.vector
    }

    /// `(R_b p + t_b, R_b J)`: base-frame kinematics in the world.
    #[inline(always)]
    pub(crate) fn apply(&self, (p, j): (Vector3<T>, Matrix3<T>)) -> (Vector3<T>, Matrix3<T>) {
        (self.rotate(&p) + self.t(), self.rotate_mat(&j))
    }

    /// `R_b v`.
    #[inline(always)]
    pub(crate) fn rotate(&self, v: &Vector3<T>) -> Vector3<T> {
        match self.class {
            BaseClass::Identity => *v,
            BaseClass::AboutZ { c, s } => Vector3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z),
            BaseClass::General => self.rot * v,
        }
    }

    /// `R_b M`.
    #[inline(always)]
    fn rotate_mat(&self, m: &Matrix3<T>) -> Matrix3<T> {
        match self.class {
            BaseClass::Identity => *m,
            BaseClass::AboutZ { c, s } => {
                let r = |x: T, y: T| (c * x - s * y, s * x + c * y);
                let (a11, a21) = r(m.m11, m.m21);
                let (a12, a22) = r(m.m12, m.m22);
                let (a13, a23) = r(m.m13, m.m23);
                #[rustfmt::skip]
                let out = Matrix3::new(
                    a11, a12, a13,
                    a21, a22, a23,
                    m.m31, m.m32, m.m33,
                );
                out
            }
            BaseClass::General => self.rot * m,
        }
    }

    /// A world point in the base frame: `R_bᵀ (x − t_b)`.
    #[inline]
    pub(crate) fn world_to_base(&self, x: &Vector3<T>) -> Vector3<T> {
        let v = x - self.t();
        match self.class {
            BaseClass::Identity => v,
            _ => self.rot.transpose() * v,
        }
    }
}

/// The class of an arm's base rotation `R_b`, decided once at construction
/// so that the world-frame outputs cost little more than the base-frame
/// ones. The classes give the same results as the full product up to
/// rounding (they drop multiplications by entries that are 0, or 1 to
/// within `4ε`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum BaseClass<T> {
    /// `R_b = I` (every entry within `4ε` of the identity's): only `t_b` is
    /// added.
    Identity,
    /// `R_b = R_z(θ)`, a rotation about `z_0` (the off-diagonal blocks
    /// exactly zero, `R_zz` within `4ε` of 1), `(c, s) = (cos θ, sin θ)`:
    /// the `x`, `y` rows turn by `θ`.
    AboutZ {
        /// `cos θ`.
        c: T,
        /// `sin θ`.
        s: T,
    },
    /// Any other rotation: the full product by `R_b`.
    General,
}

impl<T: Real> BaseClass<T> {
    pub(crate) fn of(r: &Matrix3<T>) -> Self {
        let z = T::zero();
        let tol = T::EPSILON * c(4.0);
        let near_one = |x: T| (x - T::one()).abs() <= tol;
        let about_z = r[(0, 2)] == z
            && r[(1, 2)] == z
            && r[(2, 0)] == z
            && r[(2, 1)] == z
            && near_one(r[(2, 2)])
            && r[(1, 1)] == r[(0, 0)]
            && r[(0, 1)] == -r[(1, 0)];
        if !about_z {
            Self::General
        } else if r[(1, 0)] == z && near_one(r[(0, 0)]) {
            Self::Identity
        } else {
            Self::AboutZ {
                c: r[(0, 0)],
                s: r[(1, 0)],
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bases the benches and the firmware use land in the cheap
    /// classes; the rest stays general.
    fn base_classes<T: Real>() {
        let class = |axis: [f64; 3], a: f64| {
            let axis = Vector3::new(c::<T>(axis[0]), c(axis[1]), c(axis[2]));
            let iso = Isometry3::new(Vector3::new(c(1.0), c(0.5), c(0.0)), axis * c::<T>(a));
            BaseClass::of(&iso.rotation.to_rotation_matrix().into_inner())
        };
        let ident = Isometry3::<T>::from_parts(
            Translation3::new(c(0.45), c(-0.25), c(0.0)),
            UnitQuaternion::identity(),
        );
        let r = ident.rotation.to_rotation_matrix().into_inner();
        assert_eq!(BaseClass::of(&r), BaseClass::Identity);
        assert_eq!(class([0.0, 0.0, 1.0], 0.0), BaseClass::Identity);
        for a in [0.3, -0.3, 1.0, 2.5, core::f64::consts::PI, -3.0] {
            for axis in [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]] {
                match class(axis, a) {
                    BaseClass::AboutZ { c: ct, s: st } => {
                        let sign = axis[2];
                        assert!((ct.as_f64() - a.cos()).abs() < 1e-6, "{a}");
                        assert!((st.as_f64() - sign * a.sin()).abs() < 1e-6, "{a}");
                    }
                    other => panic!("angle {a} about {axis:?}: {other:?}"),
                }
            }
        }
        assert_eq!(class([1.0, 0.0, 0.0], 0.3), BaseClass::General);
        assert_eq!(class([0.0, 1.0, 0.0], 1e-3), BaseClass::General);
        assert_eq!(class([0.3, -0.5, 0.8], 0.7), BaseClass::General);
    }

    /// A homogeneous matrix gives the isometry it holds; each kind of bad
    /// matrix is named.
    fn from_homogeneous<T: Real>() {
        let iso = Isometry3::<T>::new(
            Vector3::new(c(0.5), c(-0.3), c(0.1)),
            Vector3::new(c(0.2), c(-0.4), c(0.7)),
        );
        let h = iso.to_homogeneous();
        let back = isometry_from_homogeneous(&h).unwrap();
        let tol = c::<T>(if T::EPSILON > c(1e-10) { 1e-6 } else { 1e-14 });
        assert!((back.to_homogeneous() - h).amax() < tol);
        let id = isometry_from_homogeneous(&Matrix4::<T>::identity()).unwrap();
        assert_eq!(Base::try_new(id).unwrap().class, BaseClass::Identity);

        let mut bad = h;
        bad[(1, 2)] = c(f64::NAN);
        assert_eq!(
            isometry_from_homogeneous(&bad),
            Err(ArmError::NonFinite("base[(1, 2)]"))
        );
        let mut bad = h;
        bad[(3, 0)] = c(1e-3);
        assert_eq!(
            isometry_from_homogeneous(&bad),
            Err(ArmError::InvalidParameter {
                name: "base last row",
                limit: "0 0 0 1"
            })
        );
        let mut bad = h;
        bad[(0, 0)] += c(1e-3);
        assert!(matches!(
            isometry_from_homogeneous(&bad),
            Err(ArmError::InvalidParameter {
                name: "base rotation",
                ..
            })
        ));
        let mut mirror = Matrix4::<T>::identity();
        mirror[(2, 2)] = -T::one();
        assert!(matches!(
            isometry_from_homogeneous(&mirror),
            Err(ArmError::InvalidParameter {
                name: "base rotation det",
                ..
            })
        ));
    }

    #[test]
    fn base_classes_f32() {
        base_classes::<f32>();
    }

    #[test]
    fn base_classes_f64() {
        base_classes::<f64>();
    }

    #[test]
    fn from_homogeneous_f32() {
        from_homogeneous::<f32>();
    }

    #[test]
    fn from_homogeneous_f64() {
        from_homogeneous::<f64>();
    }
}
