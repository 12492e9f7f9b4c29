//! Closed forms for the usual 3-DOF positioners.
//!
//! Each preset is built from named dimensions, has hand-written straight-line
//! `p(q)`, `J(q)` and `J̇q̇` (one [`sin_cos`](crate::math::sin_cos) per revolute joint,
//! sum angles by the angle-addition identities — except the elbow's, which
//! takes `sin_cos(q2 + q3)` directly since `q3` alone never appears),
//! and an equivalent standard
//! DH table ([`ElbowDims::dh`] and siblings) which the tests compare against
//! the general DH product. All positions are in the arm's base frame, before
//! the base isometry.

use nalgebra::{Matrix3, Vector3};

use super::base::{Base, BaseClass};
use super::dh::{DhChain, DhConvention, DhJoint};
use super::error::{finite, positive};
use super::{ArmError, col};
use crate::Real;
use crate::math::{c, sin_cos, sin_cos3};

/// A revolute standard-DH joint without offset.
fn rev<T: Real>(a: T, alpha: T, d: T) -> DhJoint<T> {
    DhJoint::Revolute {
        a,
        alpha,
        d,
        offset: T::zero(),
    }
}

/// The standard-DH chain of three joints with the tool at the origin of
/// frame 3, as every preset's table is.
fn standard<T: Real>(joints: [DhJoint<T>; 3]) -> DhChain<T> {
    DhChain::new_unchecked(DhConvention::Standard, joints, Vector3::zeros())
}

/// A prismatic standard-DH joint.
fn pri<T: Real>(a: T, alpha: T, theta: T, offset: T) -> DhJoint<T> {
    DhJoint::Prismatic {
        a,
        alpha,
        theta,
        offset,
    }
}

/// Anthropomorphic (elbow) RRR arm, Siciliano et al., *Robotics: Modelling,
/// Planning and Control* (2009), §2.9.4, Table 2.3 (with a shoulder height
/// `d1` added).
///
/// Standard DH: `(a, α, d, θ) = (0, π/2, d1, q1)`, `(a2, 0, 0, q2)`,
/// `(a3, 0, 0, q3)`. `q1` turns about the vertical base axis `z0`
/// (counter-clockwise seen from above), `q2` is the shoulder elevation above
/// the horizontal, `q3` the elbow angle relative to the upper arm
/// (`q3 = 0`: stretched). With `r = a2 c2 + a3 c23`:
///
/// ```text
/// p = ( c1 r,  s1 r,  d1 + a2 s2 + a3 s23 )
/// ```
///
/// Singular where `s3 = 0` (stretched or folded elbow, boundary of the
/// workspace) and where `r = 0` (wrist over the base axis, `q1` free).
/// `|det J| = a2 a3 |s3| |r|`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(bound(serialize = "T: crate::Real + serde::Serialize", deserialize = "T: crate::Real + serde::Deserialize<'de>"))
)]
pub struct ElbowDims<T> {
    /// Shoulder height above the base origin along `z0` (m).
    pub d1: T,
    /// Upper-arm length (m), `> 0`.
    pub a2: T,
    /// Forearm length to the tool point (m), `> 0`.
    pub a3: T,
}

/// SCARA-type RRP arm: two parallel vertical revolute joints and a vertical
/// quill.
///
/// Standard DH: `(a1, 0, d1, q1)`, `(a2, π, 0, q2)`, prismatic `(0, 0, q3, 0)`.
/// The twist `α2 = π` points `z2` down, so `q3 > 0` lowers the tool:
///
/// ```text
/// p = ( a1 c1 + a2 c12,  a1 s1 + a2 s12,  d1 − q3 )
/// ```
///
/// Singular where `s2 = 0` (stretched or folded in the plane);
/// `|det J| = a1 a2 |s2|`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(bound(serialize = "T: crate::Real + serde::Serialize", deserialize = "T: crate::Real + serde::Deserialize<'de>"))
)]
pub struct ScaraDims<T> {
    /// Height of the arm plane above the base origin (m).
    pub d1: T,
    /// Inner link length (m), `> 0`.
    pub a1: T,
    /// Outer link length (m), `> 0`.
    pub a2: T,
}

/// Spherical (Stanford-type) RRP arm, Siciliano et al. (2009), §2.9.3,
/// Table 2.4 (with a shoulder height `d1` added).
///
/// Standard DH: `(0, −π/2, d1, q1)`, `(0, π/2, d2, q2)`, prismatic
/// `(0, 0, q3, 0)`. `q2` is measured from the vertical, `q3` is the radial
/// extension, `d2` the lateral shoulder offset. With `ρ = s2 q3`:
///
/// ```text
/// p = ( c1 ρ − s1 d2,  s1 ρ + c1 d2,  d1 + c2 q3 )
/// ```
///
/// Singular where `q3 = 0` (tool at the shoulder) and where `ρ = 0` (tool on
/// the vertical through the shoulder, `q1` moves it only if `d2 ≠ 0`);
/// `|det J| = q3² |s2|`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(bound(serialize = "T: crate::Real + serde::Serialize", deserialize = "T: crate::Real + serde::Deserialize<'de>"))
)]
pub struct SphericalDims<T> {
    /// Shoulder height above the base origin (m).
    pub d1: T,
    /// Lateral shoulder offset along `z1` (m), any sign.
    pub d2: T,
}

/// Cylindrical RPP arm, Spong, Hutchinson, Vidyasagar, *Robot Modeling and
/// Control* (2006), §3.3, cylindrical manipulator table.
///
/// Standard DH: `(0, 0, d1, q1)`, prismatic `(0, −π/2, q2, 0)`, prismatic
/// `(0, 0, q3, 0)`. `q2` is the lift above `d1`, `q3` the radial extension in
/// the direction `(−s1, c1, 0)`:
///
/// ```text
/// p = ( −s1 q3,  c1 q3,  d1 + q2 )
/// ```
///
/// Singular where `q3 = 0` (tool on the column axis); `|det J| = |q3|`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(bound(serialize = "T: crate::Real + serde::Serialize", deserialize = "T: crate::Real + serde::Deserialize<'de>"))
)]
pub struct CylindricalDims<T> {
    /// Height of the column base above the base origin (m).
    pub d1: T,
}

/// Cartesian PPP arm (gantry), Spong, Hutchinson, Vidyasagar (2006), §3.3,
/// Cartesian manipulator table.
///
/// Standard DH: prismatic `(0, −π/2, q1 + oz, 0)`, `(0, −π/2, q2 + oy, −π/2)`,
/// `(0, 0, q3 + ox, 0)`. `q1` lifts along `z0`, `q2` moves along `y0`, `q3`
/// along `x0`:
///
/// ```text
/// p = ( ox + q3,  oy + q2,  oz + q1 )
/// ```
///
/// Never singular: `J` is a constant permutation, `|det J| = 1`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(bound(serialize = "T: crate::Real + serde::Serialize", deserialize = "T: crate::Real + serde::Deserialize<'de>"))
)]
pub struct CartesianDims<T> {
    /// Position `(ox, oy, oz)` of the tool at `q = 0` (m).
    pub offset: Vector3<T>,
}

impl<T: Real> ElbowDims<T> {
    pub(crate) fn validate(&self) -> Result<(), ArmError> {
        finite(self.d1, "d1")?;
        finite(self.a2, "a2")?;
        finite(self.a3, "a3")?;
        positive(self.a2, "a2")?;
        positive(self.a3, "a3")
    }

    /// The equivalent standard DH chain (tool at the origin of frame 3).
    pub fn dh(&self) -> DhChain<T> {
        let z = T::zero();
        standard([
            rev(z, T::frac_pi_2(), self.d1),
            rev(self.a2, z, z),
            rev(self.a3, z, z),
        ])
    }

    /// `(p, J)` in the base frame, sharing the trigonometry:
    ///
    /// ```text
    ///     | −s1 r   −c1 h    −c1 a3 s23 |
    /// J = |  c1 r   −s1 h    −s1 a3 s23 |,  h = a2 s2 + a3 s23
    ///     |   0       r         a3 c23  |
    /// ```
    #[inline]
    pub fn fk_jacobian(&self, q: &Vector3<T>) -> (Vector3<T>, Matrix3<T>) {
        let [s1, c1, s2, c2, s23, c23] = Self::trig(q);
        self.assemble(s1, c1, [s2, c2, s23, c23], None)
    }

    /// `(sin, cos)` of `q1`, `q2`, `q2 + q3`, flat.
    #[inline(always)]
    fn trig(q: &Vector3<T>) -> [T; 6] {
        let [(s1, c1), (s2, c2), (s23, c23)] = sin_cos3([q.x, q.y, q.y + q.z]);
        [s1, c1, s2, c2, s23, c23]
    }

    /// `(p, J)` in the world for a base `(R_b, t_b)` of the given class.
    /// The trigonometry is shared by the classes; only the assembly
    /// differs:
    /// - identity: `(p + t_b, J)`;
    /// - `R_z(θ)`, `(c, s) = (cos θ, sin θ)`: a base turned about `z_0` by
    ///   `θ` is the same arm at `q1 + θ`, so the turn is folded into
    ///   `(cos q1, sin q1)` by the angle-addition identities (4 products
    ///   instead of turning `p` and `J`);
    /// - general: with `u = R_b (c1, s1, 0)`, `u⊥ = R_b (−s1, c1, 0)`,
    ///   `z = R_b e_z`, `p = t_b + r u + (d1 + h) z`,
    ///   `J = [r u⊥, −h u + r z, −a3 s23 u + a3 c23 z]` (fewer operations
    ///   than `R_b · J`).
    #[inline(always)]
    pub(crate) fn fk_jacobian_world(
        &self,
        q: &Vector3<T>,
        base: &Base<T>,
    ) -> (Vector3<T>, Matrix3<T>) {
        let [s1, c1, s2, c2, s23, c23] = Self::trig(q);
        let rest = [s2, c2, s23, c23];
        let tb = base.t();
        match base.class {
            BaseClass::Identity => self.assemble(s1, c1, rest, Some(tb)),
            BaseClass::AboutZ { c, s } => {
                self.assemble(s * c1 + c * s1, c * c1 - s * s1, rest, Some(tb))
            }
            BaseClass::General => self.assemble_general(s1, c1, rest, &base.rot, tb),
        }
    }

    /// `(p + t_b, J)` from the trigonometry (`t_b = 0` for `None`).
    #[inline(always)]
    fn assemble(
        &self,
        s1: T,
        c1: T,
        [s2, c2, s23, c23]: [T; 4],
        tb: Option<&Vector3<T>>,
    ) -> (Vector3<T>, Matrix3<T>) {
        let e = self.a3 * c23;
        let f = self.a3 * s23;
        let r = self.a2 * c2 + e;
        let h = self.a2 * s2 + f;
        let p = match tb {
            None => Vector3::new(c1 * r, s1 * r, self.d1 + h),
            Some(t) => Vector3::new(c1 * r + t.x, s1 * r + t.y, (self.d1 + h) + t.z),
        };
        #[rustfmt::skip]
        let j = Matrix3::new(
            -s1 * r, -c1 * h, -c1 * f,
             c1 * r, -s1 * h, -s1 * f,
             T::zero(), r, e,
        );
        (p, j)
    }

    /// `(R_b p + t_b, R_b J)` from the trigonometry, any rotation.
    #[inline(always)]
    fn assemble_general(
        &self,
        s1: T,
        c1: T,
        [s2, c2, s23, c23]: [T; 4],
        rb: &Matrix3<T>,
        tb: &Vector3<T>,
    ) -> (Vector3<T>, Matrix3<T>) {
        let e = self.a3 * c23;
        let f = self.a3 * s23;
        let r = self.a2 * c2 + e;
        let h = self.a2 * s2 + f;
        let bx = col::<T, 0>(rb);
        let by = col::<T, 1>(rb);
        let z = col::<T, 2>(rb);
        let u = bx * c1 + by * s1;
        let up = by * c1 - bx * s1;
        let p = tb + u * r + z * (self.d1 + h);
        let j = Matrix3::from_columns(&[up * r, z * r - u * h, z * e - u * f]);
        (p, j)
    }

    /// `J̇ q̇` in the base frame (m/s²). With `ṙ`, `r̈ = −(a2 c2 q̇2² + a3 c23
    /// ω²)` and `ḧ = −(a2 s2 q̇2² + a3 s23 ω²)`, `ω = q̇2 + q̇3`:
    /// `(c1 (r̈ − r q̇1²) − 2 s1 q̇1 ṙ, s1 (r̈ − r q̇1²) + 2 c1 q̇1 ṙ, ḧ)`.
    #[inline]
    pub fn jdot_qdot(&self, q: &Vector3<T>, qd: &Vector3<T>) -> Vector3<T> {
        let (s1, c1) = sin_cos(q.x);
        let (s2, c2) = sin_cos(q.y);
        let (s23, c23) = sin_cos(q.y + q.z);
        let r = self.a2 * c2 + self.a3 * c23;
        let w = qd.y + qd.z;
        let rd = -(self.a2 * s2 * qd.y + self.a3 * s23 * w);
        let rdd = -(self.a2 * c2 * qd.y * qd.y + self.a3 * c23 * w * w);
        let hdd = -(self.a2 * s2 * qd.y * qd.y + self.a3 * s23 * w * w);
        let radial = rdd - r * qd.x * qd.x;
        let cor = c::<T>(2.0) * qd.x * rd;
        Vector3::new(c1 * radial - s1 * cor, s1 * radial + c1 * cor, hdd)
    }
}

impl<T: Real> ScaraDims<T> {
    pub(crate) fn validate(&self) -> Result<(), ArmError> {
        finite(self.d1, "d1")?;
        finite(self.a1, "a1")?;
        finite(self.a2, "a2")?;
        positive(self.a1, "a1")?;
        positive(self.a2, "a2")
    }

    /// The equivalent standard DH chain.
    pub fn dh(&self) -> DhChain<T> {
        let z = T::zero();
        standard([
            rev(self.a1, z, self.d1),
            rev(self.a2, T::pi(), z),
            pri(z, z, z, z),
        ])
    }

    /// `(p, J)` in the base frame:
    ///
    /// ```text
    ///     | −a1 s1 − a2 s12   −a2 s12    0 |
    /// J = |  a1 c1 + a2 c12    a2 c12    0 |
    ///     |        0              0     −1 |
    /// ```
    #[inline]
    pub fn fk_jacobian(&self, q: &Vector3<T>) -> (Vector3<T>, Matrix3<T>) {
        let (s1, c1) = sin_cos(q.x);
        let (s2, c2) = sin_cos(q.y);
        let s12 = s1 * c2 + c1 * s2;
        let c12 = c1 * c2 - s1 * s2;
        let x2 = self.a2 * c12;
        let y2 = self.a2 * s12;
        let x = self.a1 * c1 + x2;
        let y = self.a1 * s1 + y2;
        let z = T::zero();
        let p = Vector3::new(x, y, self.d1 - q.z);
        #[rustfmt::skip]
        let j = Matrix3::new(
            -y, -y2, z,
             x,  x2, z,
             z,   z, -T::one(),
        );
        (p, j)
    }

    /// `J̇ q̇` (m/s²): `(−a1 c1 q̇1² − a2 c12 ω², −a1 s1 q̇1² − a2 s12 ω², 0)`,
    /// `ω = q̇1 + q̇2`.
    #[inline]
    pub fn jdot_qdot(&self, q: &Vector3<T>, qd: &Vector3<T>) -> Vector3<T> {
        let (s1, c1) = sin_cos(q.x);
        let (s2, c2) = sin_cos(q.y);
        let s12 = s1 * c2 + c1 * s2;
        let c12 = c1 * c2 - s1 * s2;
        let w1 = qd.x * qd.x;
        let w = (qd.x + qd.y) * (qd.x + qd.y);
        Vector3::new(
            -(self.a1 * c1 * w1 + self.a2 * c12 * w),
            -(self.a1 * s1 * w1 + self.a2 * s12 * w),
            T::zero(),
        )
    }
}

impl<T: Real> SphericalDims<T> {
    pub(crate) fn validate(&self) -> Result<(), ArmError> {
        finite(self.d1, "d1")?;
        finite(self.d2, "d2")
    }

    /// The equivalent standard DH chain.
    pub fn dh(&self) -> DhChain<T> {
        let z = T::zero();
        standard([
            rev(z, -T::frac_pi_2(), self.d1),
            rev(z, T::frac_pi_2(), self.d2),
            pri(z, z, z, z),
        ])
    }

    /// `(p, J)` in the base frame, `ρ = s2 q3`:
    ///
    /// ```text
    ///     | −s1 ρ − c1 d2    c1 c2 q3    c1 s2 |
    /// J = |  c1 ρ − s1 d2    s1 c2 q3    s1 s2 |
    ///     |       0           −s2 q3       c2  |
    /// ```
    #[inline]
    pub fn fk_jacobian(&self, q: &Vector3<T>) -> (Vector3<T>, Matrix3<T>) {
        let (s1, c1) = sin_cos(q.x);
        let (s2, c2) = sin_cos(q.y);
        let rho = s2 * q.z;
        let h = c2 * q.z;
        let x = c1 * rho - s1 * self.d2;
        let y = s1 * rho + c1 * self.d2;
        let p = Vector3::new(x, y, self.d1 + h);
        #[rustfmt::skip]
        let j = Matrix3::new(
            -y, c1 * h, c1 * s2,
             x, s1 * h, s1 * s2,
             T::zero(), -rho, c2,
        );
        (p, j)
    }

    /// `J̇ q̇` (m/s²). With `ρ̇ = c2 q3 q̇2 + s2 q̇3`,
    /// `ρ̈ = −s2 q3 q̇2² + 2 c2 q̇2 q̇3`, `(x, y)` the horizontal position:
    /// `(−x q̇1² − 2 s1 q̇1 ρ̇ + c1 ρ̈, −y q̇1² + 2 c1 q̇1 ρ̇ + s1 ρ̈,
    /// −c2 q3 q̇2² − 2 s2 q̇2 q̇3)`.
    #[inline]
    pub fn jdot_qdot(&self, q: &Vector3<T>, qd: &Vector3<T>) -> Vector3<T> {
        let (s1, c1) = sin_cos(q.x);
        let (s2, c2) = sin_cos(q.y);
        let two = c::<T>(2.0);
        let rho = s2 * q.z;
        let x = c1 * rho - s1 * self.d2;
        let y = s1 * rho + c1 * self.d2;
        let rhod = c2 * q.z * qd.y + s2 * qd.z;
        let rhodd = -s2 * q.z * qd.y * qd.y + two * c2 * qd.y * qd.z;
        let w2 = qd.x * qd.x;
        let cor = two * qd.x * rhod;
        Vector3::new(
            -x * w2 - s1 * cor + c1 * rhodd,
            -y * w2 + c1 * cor + s1 * rhodd,
            -c2 * q.z * qd.y * qd.y - two * s2 * qd.y * qd.z,
        )
    }
}

impl<T: Real> CylindricalDims<T> {
    pub(crate) fn validate(&self) -> Result<(), ArmError> {
        finite(self.d1, "d1")
    }

    /// The equivalent standard DH chain.
    pub fn dh(&self) -> DhChain<T> {
        let z = T::zero();
        standard([
            rev(z, z, self.d1),
            pri(z, -T::frac_pi_2(), z, z),
            pri(z, z, z, z),
        ])
    }

    /// `(p, J)` in the base frame:
    ///
    /// ```text
    ///     | −c1 q3   0   −s1 |
    /// J = | −s1 q3   0    c1 |
    ///     |    0     1     0 |
    /// ```
    #[inline]
    pub fn fk_jacobian(&self, q: &Vector3<T>) -> (Vector3<T>, Matrix3<T>) {
        let (s1, c1) = sin_cos(q.x);
        let x = -s1 * q.z;
        let y = c1 * q.z;
        let p = Vector3::new(x, y, self.d1 + q.y);
        let z = T::zero();
        #[rustfmt::skip]
        let j = Matrix3::new(
            -y, z, -s1,
             x, z,  c1,
             z, T::one(), z,
        );
        (p, j)
    }

    /// `J̇ q̇` (m/s²): `(s1 q3 q̇1² − 2 c1 q̇1 q̇3, −c1 q3 q̇1² − 2 s1 q̇1 q̇3, 0)`.
    #[inline]
    pub fn jdot_qdot(&self, q: &Vector3<T>, qd: &Vector3<T>) -> Vector3<T> {
        let (s1, c1) = sin_cos(q.x);
        let w2 = qd.x * qd.x;
        let cor = c::<T>(2.0) * qd.x * qd.z;
        Vector3::new(
            s1 * q.z * w2 - c1 * cor,
            -c1 * q.z * w2 - s1 * cor,
            T::zero(),
        )
    }
}

impl<T: Real> CartesianDims<T> {
    pub(crate) fn validate(&self) -> Result<(), ArmError> {
        finite(self.offset.x, "offset.x")?;
        finite(self.offset.y, "offset.y")?;
        finite(self.offset.z, "offset.z")
    }

    /// The equivalent standard DH chain.
    pub fn dh(&self) -> DhChain<T> {
        let z = T::zero();
        let h = T::frac_pi_2();
        standard([
            pri(z, -h, z, self.offset.z),
            pri(z, -h, -h, self.offset.y),
            pri(z, z, z, self.offset.x),
        ])
    }

    /// `(p, J)`, `J` the constant permutation `[[0,0,1],[0,1,0],[1,0,0]]`.
    #[inline]
    pub fn fk_jacobian(&self, q: &Vector3<T>) -> (Vector3<T>, Matrix3<T>) {
        let (z, o) = (T::zero(), T::one());
        #[rustfmt::skip]
        let j = Matrix3::new(
            z, z, o,
            z, o, z,
            o, z, z,
        );
        (self.offset + Vector3::new(q.z, q.y, q.x), j)
    }

    /// `J̇ q̇ = 0`: the Jacobian is constant.
    #[inline]
    pub fn jdot_qdot(&self, _q: &Vector3<T>, _qd: &Vector3<T>) -> Vector3<T> {
        Vector3::zeros()
    }
}
