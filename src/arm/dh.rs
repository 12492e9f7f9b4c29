//! General Denavit–Hartenberg chains of three joints.
//!
//! # Conventions
//!
//! A chain follows one convention for all its joints, chosen when it is
//! built ([`DhChain::try_new`]).
//!
//! *Standard* (distal) DH, the joint-`i` link transform is
//!
//! ```text
//! A_i = Rz(θ_i) · Tz(d_i) · Tx(a_i) · Rx(α_i)
//! ```
//!
//! and joint `i` moves about / along the `z` axis of frame `i-1`.
//!
//! *Modified* (proximal, Craig) DH, the transform is
//!
//! ```text
//! A_i = Rx(α_i) · Tx(a_i) · Rz(θ_i) · Tz(d_i)
//! ```
//!
//! (here `a_i`, `α_i` are the parameters of the link *before* joint `i`,
//! Craig's `a_{i-1}`, `α_{i-1}`) and joint `i` moves about / along the `z`
//! axis of frame `i`.
//!
//! Each joint names its constant parameters and an `offset` added to the
//! joint value `q_i`, as the Robotics Toolbox does: a revolute joint has
//! `θ_i = q_i + offset` and a constant `d`; a prismatic joint has
//! `d_i = q_i + offset` and a constant `theta`. Lengths in m, angles in rad,
//! joint values in rad (revolute) or m (prismatic). Rotations are
//! right-handed, positive counter-clockwise about the axis.
//!
//! The end-effector point is the tool point `t` expressed in the last frame:
//! `p = o_3 + R_3 t`, with `(R_3, o_3)` the pose of frame 3 in the base
//! frame `0`.
//!
//! ```
//! use core::f64::consts::FRAC_PI_2;
//! use hitl_formation::arm::{DhChain, DhConvention, DhJoint};
//! use hitl_formation::nalgebra::Vector3;
//!
//! // The elbow arm of the presets, in standard DH, tool 5 cm past the wrist.
//! let chain = DhChain::try_new(
//!     DhConvention::Standard,
//!     [
//!         DhJoint::Revolute { a: 0.0, alpha: FRAC_PI_2, d: 0.3, offset: 0.0 },
//!         DhJoint::Revolute { a: 0.4, alpha: 0.0, d: 0.0, offset: 0.0 },
//!         DhJoint::Revolute { a: 0.35, alpha: 0.0, d: 0.0, offset: 0.0 },
//!     ],
//!     Vector3::new(0.05, 0.0, 0.0),
//! )
//! .unwrap();
//! let (p, _j) = chain.fk_jacobian(&Vector3::zeros());
//! assert!((p - Vector3::new(0.8, 0.0, 0.3)).norm() < 1e-12);
//! ```

use nalgebra::{Matrix3, Vector3};

use super::{ArmError, col};
use crate::Real;
use crate::math::{FiniteCheck, sin_cos};

/// Whether a joint rotates (`q` in rad) or slides (`q` in m).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum JointKind {
    /// Rotation about the joint axis: `θ = q + offset`.
    Revolute,
    /// Translation along the joint axis: `d = q + offset`.
    Prismatic,
}

/// Which DH convention a chain's parameters follow (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum DhConvention {
    /// Standard (distal) DH: `A = Rz(θ) Tz(d) Tx(a) Rx(α)`.
    Standard,
    /// Modified (proximal, Craig) DH: `A = Rx(α) Tx(a) Rz(θ) Tz(d)`.
    Modified,
}

/// One joint of a DH chain: its kind, its constant parameters and the
/// offset added to its joint value (the module docs give the transform).
///
/// ```
/// use core::f64::consts::FRAC_PI_2;
/// use hitl_formation::arm::{DhJoint, JointKind};
///
/// // A slider along z, turned a quarter turn about it, travel from 0.5 m.
/// let slider = DhJoint::Prismatic { a: 0.0, alpha: 0.0, theta: FRAC_PI_2, offset: 0.5 };
/// assert_eq!(slider.kind(), JointKind::Prismatic);
/// assert_eq!(slider.theta_d(0.25), (FRAC_PI_2, 0.75)); // (θ, d = q + offset)
/// let hinge = DhJoint::Revolute { a: 0.4, alpha: 0.0, d: 0.1, offset: 0.5 };
/// assert_eq!(hinge.theta_d(0.25), (0.75, 0.1)); // (θ = q + offset, d)
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(bound(serialize = "T: crate::Real + serde::Serialize", deserialize = "T: crate::Real + serde::Deserialize<'de>"))
)]
pub enum DhJoint<T> {
    /// A revolute joint: `θ = q + offset`.
    Revolute {
        /// Link length `a` along `x` (m).
        a: T,
        /// Link twist `α` about `x` (rad).
        alpha: T,
        /// Link offset `d` along `z` (m).
        d: T,
        /// Joint-angle offset (rad): `θ = q + offset`.
        offset: T,
    },
    /// A prismatic joint: `d = q + offset`.
    Prismatic {
        /// Link length `a` along `x` (m).
        a: T,
        /// Link twist `α` about `x` (rad).
        alpha: T,
        /// Joint angle `θ` about `z` (rad).
        theta: T,
        /// Joint-travel offset (m): `d = q + offset`.
        offset: T,
    },
}

impl<T: Real> DhJoint<T> {
    /// Revolute or prismatic.
    pub fn kind(&self) -> JointKind {
        match self {
            Self::Revolute { .. } => JointKind::Revolute,
            Self::Prismatic { .. } => JointKind::Prismatic,
        }
    }

    /// The link length `a` (m).
    pub fn a(&self) -> T {
        match *self {
            Self::Revolute { a, .. } | Self::Prismatic { a, .. } => a,
        }
    }

    /// The link twist `α` (rad).
    pub fn alpha(&self) -> T {
        match *self {
            Self::Revolute { alpha, .. } | Self::Prismatic { alpha, .. } => alpha,
        }
    }

    /// `(θ, d)` at joint value `q` (rad, m).
    #[inline(always)]
    pub fn theta_d(&self, q: T) -> (T, T) {
        match *self {
            Self::Revolute { d, offset, .. } => (q + offset, d),
            Self::Prismatic { theta, offset, .. } => (theta, q + offset),
        }
    }

    /// The name of the first non-finite parameter of joint `i`, if any.
    fn non_finite(&self, i: usize) -> Option<&'static str> {
        const NAMES: [[&str; 5]; 3] = [
            [
                "joints[0].a",
                "joints[0].alpha",
                "joints[0].d",
                "joints[0].theta",
                "joints[0].offset",
            ],
            [
                "joints[1].a",
                "joints[1].alpha",
                "joints[1].d",
                "joints[1].theta",
                "joints[1].offset",
            ],
            [
                "joints[2].a",
                "joints[2].alpha",
                "joints[2].d",
                "joints[2].theta",
                "joints[2].offset",
            ],
        ];
        let names = NAMES.get(i)?;
        let (third, k) = match *self {
            Self::Revolute { d, .. } => (d, 2),
            Self::Prismatic { theta, .. } => (theta, 3),
        };
        let offset = match *self {
            Self::Revolute { offset, .. } | Self::Prismatic { offset, .. } => offset,
        };
        [(self.a(), 0), (self.alpha(), 1), (third, k), (offset, 4)]
            .into_iter()
            .find(|(x, _)| !x.finite())
            .and_then(|(_, k)| names.get(k).copied())
    }
}

/// A three-joint DH chain in one convention, with a tool point in the last
/// frame. Built by [`DhChain::try_new`], which checks every parameter once.
///
/// A SCARA-like chain in modified (Craig) DH: two vertical hinges 0.3 m
/// apart, then a vertical slider 0.2 m further out.
///
/// ```
/// use core::f64::consts::FRAC_PI_2;
/// use hitl_formation::arm::{DhChain, DhConvention, DhJoint, JointKind};
/// use hitl_formation::nalgebra::Vector3;
///
/// let chain = DhChain::try_new(
///     DhConvention::Modified, // a, α of the link before each joint
///     [
///         DhJoint::Revolute { a: 0.0, alpha: 0.0, d: 0.0, offset: 0.0 },
///         DhJoint::Revolute { a: 0.3, alpha: 0.0, d: 0.0, offset: 0.0 },
///         DhJoint::Prismatic { a: 0.2, alpha: 0.0, theta: 0.0, offset: 0.0 },
///     ],
///     Vector3::zeros(), // tool at the origin of frame 3
/// )?;
/// assert_eq!(chain.kinds(), [JointKind::Revolute, JointKind::Revolute, JointKind::Prismatic]);
/// let (p, j) = chain.fk_jacobian(&Vector3::new(FRAC_PI_2, 0.0, 0.1));
/// assert!((p - Vector3::new(0.0, 0.5, 0.1)).norm() < 1e-12); // the arm along y, 0.1 m up
/// assert!((j.column(2) - Vector3::z()).norm() < 1e-12); // the slider moves along z
///
/// // Every parameter is checked once, by name.
/// let bad = DhJoint::Revolute { a: f64::NAN, alpha: 0.0, d: 0.0, offset: 0.0 };
/// let joints = [DhJoint::Revolute { a: 0.0, alpha: 0.0, d: 0.0, offset: 0.0 }, bad, bad];
/// let err = DhChain::try_new(DhConvention::Modified, joints, Vector3::zeros());
/// assert_eq!(err, Err(hitl_formation::arm::ArmError::NonFinite("joints[1].a")));
/// # Ok::<(), hitl_formation::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(bound(serialize = "T: crate::Real + serde::Serialize", deserialize = "T: crate::Real + serde::Deserialize<'de>")),
    serde(try_from = "crate::config::RawDhChain<T>", into = "crate::config::RawDhChain<T>")
)]
pub struct DhChain<T> {
    convention: DhConvention,
    joints: [DhJoint<T>; 3],
    tool: Vector3<T>,
}

/// Poses along a chain, all in one reference frame (the frame the chain was
/// started in).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Frames<T: Real> {
    /// Unit axis of joint `i` (rotation axis or sliding direction).
    pub axis: [Vector3<T>; 3],
    /// Origin of the frame holding joint `i`'s axis (a point on the axis).
    pub axis_origin: [Vector3<T>; 3],
    /// Rotation of link frame `i` (the frame after joint `i`).
    pub link_rot: [Matrix3<T>; 3],
    /// Origin of link frame `i`.
    pub link_origin: [Vector3<T>; 3],
    /// Tool point.
    pub tip: Vector3<T>,
}

/// `R · Rz(θ)` from `(sin θ, cos θ)`: a column rotation, no matrix product.
#[inline]
fn post_rz<T: Real>(r: &Matrix3<T>, s: T, c: T) -> Matrix3<T> {
    let x = col::<T, 0>(r);
    let y = col::<T, 1>(r);
    let z = col::<T, 2>(r);
    Matrix3::from_columns(&[x * c + y * s, y * c - x * s, z])
}

/// `R · Rx(α)` from `(sin α, cos α)`.
#[inline]
fn post_rx<T: Real>(r: &Matrix3<T>, s: T, c: T) -> Matrix3<T> {
    let x = col::<T, 0>(r);
    let y = col::<T, 1>(r);
    let z = col::<T, 2>(r);
    Matrix3::from_columns(&[x, y * c + z * s, z * c - y * s])
}

impl<T: Real> DhChain<T> {
    /// A chain of `joints` (base outwards) in `convention`, with the tool
    /// point `tool` in frame 3 (m).
    ///
    /// # Errors
    /// [`ArmError::NonFinite`] naming the first non-finite parameter
    /// (`"joints[1].alpha"`, `"joints[2].offset"`, `"tool"`).
    pub fn try_new(
        convention: DhConvention,
        joints: [DhJoint<T>; 3],
        tool: Vector3<T>,
    ) -> Result<Self, ArmError> {
        let chain = Self::new_unchecked(convention, joints, tool);
        chain.validate()?;
        Ok(chain)
    }

    /// A chain whose parameters the caller checks (the presets' tables,
    /// validated with their dimensions).
    pub(crate) fn new_unchecked(
        convention: DhConvention,
        joints: [DhJoint<T>; 3],
        tool: Vector3<T>,
    ) -> Self {
        Self {
            convention,
            joints,
            tool,
        }
    }

    /// Checks every parameter is finite; the payload names the first that is
    /// not.
    pub(crate) fn validate(&self) -> Result<(), ArmError> {
        for (i, j) in self.joints.iter().enumerate() {
            if let Some(name) = j.non_finite(i) {
                return Err(ArmError::NonFinite(name));
            }
        }
        let mut check = FiniteCheck::new();
        check.add_all(&self.tool);
        if !check.all_finite() {
            return Err(ArmError::NonFinite("tool"));
        }
        Ok(())
    }

    /// The DH convention of every joint.
    pub fn convention(&self) -> DhConvention {
        self.convention
    }

    /// Joints 1, 2, 3 from the base outwards.
    pub fn joints(&self) -> &[DhJoint<T>; 3] {
        &self.joints
    }

    /// The tool point `t` in frame 3 (m): `p = o_3 + R_3 t`.
    pub fn tool(&self) -> &Vector3<T> {
        &self.tool
    }

    /// Joint kinds, base outwards.
    pub fn kinds(&self) -> [JointKind; 3] {
        self.joints.map(|j| j.kind())
    }

    /// All frames of the chain at `q`, starting from pose `(r0, o0)` of
    /// frame 0. Straight product of the DH transforms (one sine-cosine pair
    /// per joint angle and per twist).
    pub(crate) fn frames(&self, q: &Vector3<T>, r0: &Matrix3<T>, o0: &Vector3<T>) -> Frames<T> {
        let zero = Vector3::zeros();
        let mut f = Frames {
            axis: [zero; 3],
            axis_origin: [zero; 3],
            link_rot: [Matrix3::identity(); 3],
            link_origin: [zero; 3],
            tip: zero,
        };
        let mut r = *r0;
        let mut o = *o0;
        let qs = [q.x, q.y, q.z];
        for (i, (j, &qi)) in self.joints.iter().zip(qs.iter()).enumerate() {
            let (theta, d) = j.theta_d(qi);
            let (st, ct) = sin_cos(theta);
            let (sa, ca) = sin_cos(j.alpha());
            let a = j.a();
            match self.convention {
                DhConvention::Standard => {
                    f.axis[i] = col::<T, 2>(&r);
                    f.axis_origin[i] = o;
                    r = post_rz(&r, st, ct);
                    o += col::<T, 2>(&r) * d + col::<T, 0>(&r) * a;
                    r = post_rx(&r, sa, ca);
                }
                DhConvention::Modified => {
                    o += col::<T, 0>(&r) * a;
                    r = post_rx(&r, sa, ca);
                    f.axis[i] = col::<T, 2>(&r);
                    f.axis_origin[i] = o;
                    r = post_rz(&r, st, ct);
                    o += col::<T, 2>(&r) * d;
                }
            }
            f.link_rot[i] = r;
            f.link_origin[i] = o;
        }
        f.tip = o + r * self.tool;
        f
    }

    /// Position and position Jacobian in frame 0 (the base frame).
    ///
    /// Column `i` of `J = ∂p/∂q`: `z_i × (p − o_i)` for a revolute joint,
    /// `z_i` for a prismatic joint, with `z_i`, `o_i` the axis and a point on
    /// it (standard DH: frame `i-1`; modified DH: frame `i`).
    pub fn fk_jacobian(&self, q: &Vector3<T>) -> (Vector3<T>, Matrix3<T>) {
        let f = self.frames(q, &Matrix3::identity(), &Vector3::zeros());
        let p = f.tip;
        let kinds = self.kinds();
        let col = |i: usize| match kinds[i] {
            JointKind::Revolute => f.axis[i].cross(&(p - f.axis_origin[i])),
            JointKind::Prismatic => f.axis[i],
        };
        (p, Matrix3::from_columns(&[col(0), col(1), col(2)]))
    }

    /// `J̇(q, q̇) q̇` in frame 0 (m/s²): the velocity-product part of the
    /// tool-point acceleration, `p̈ = J q̈ + J̇ q̇`.
    ///
    /// Analytic, by the serial-chain recursion: with `ω_i = Σ_{j<i, revolute}
    /// q̇_j z_j` the angular velocity of the body holding axis `i` and
    /// `v_i = Σ_{j<i} J_j(o_i) q̇_j` the velocity of `o_i`,
    /// `J̇_i = (ω_i × z_i) × (p − o_i) + z_i × (ṗ − v_i)` (revolute) or
    /// `ω_i × z_i` (prismatic), and `J̇ q̇ = Σ_i q̇_i J̇_i`.
    pub fn jdot_qdot(&self, q: &Vector3<T>, qd: &Vector3<T>) -> Vector3<T> {
        let f = self.frames(q, &Matrix3::identity(), &Vector3::zeros());
        let kinds = self.kinds();
        let qds = [qd.x, qd.y, qd.z];
        let p = f.tip;
        // Velocity of a point `x` carried by link `i` (after joint `i`) due to
        // joints `0..=i`.
        let point_vel = |x: &Vector3<T>, upto: usize| {
            let mut v = Vector3::zeros();
            for j in 0..upto {
                v += match kinds[j] {
                    JointKind::Revolute => f.axis[j].cross(&(x - f.axis_origin[j])) * qds[j],
                    JointKind::Prismatic => f.axis[j] * qds[j],
                };
            }
            v
        };
        let pd = point_vel(&p, 3);
        let mut w = Vector3::zeros();
        let mut acc = Vector3::zeros();
        for i in 0..3 {
            let z = f.axis[i];
            let zd = w.cross(&z);
            let jd = match kinds[i] {
                JointKind::Revolute => {
                    let vo = point_vel(&f.axis_origin[i], i);
                    zd.cross(&(p - f.axis_origin[i])) + z.cross(&(pd - vo))
                }
                JointKind::Prismatic => zd,
            };
            acc += jd * qds[i];
            if kinds[i] == JointKind::Revolute {
                w += z * qds[i];
            }
        }
        acc
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::c;

    fn rev<T: Real>(a: T, alpha: T, d: T, offset: T) -> DhJoint<T> {
        DhJoint::Revolute {
            a,
            alpha,
            d,
            offset,
        }
    }

    /// One link `(a, α, d, θ)` places the next origin at
    /// `(a cθ, a sθ, d)` in standard DH and at `(a, −d sα, d cα)` in
    /// modified DH (translation along the new `z` after `Rx(α)`).
    fn single_link<T: Real>() {
        let (a, al, d, th) = (c::<T>(0.3), c::<T>(0.5), c::<T>(0.2), c::<T>(0.7));
        let z = T::zero();
        let joints = [rev(a, al, d, th), rev(z, z, z, z), rev(z, z, z, z)];
        let std_chain = DhChain::try_new(DhConvention::Standard, joints, Vector3::zeros()).unwrap();
        let p = std_chain.fk_jacobian(&Vector3::zeros()).0;
        let tol = c::<T>(1e-6);
        assert!((p - Vector3::new(a * th.cos(), a * th.sin(), d)).amax() < tol);
        let mod_chain = DhChain::try_new(DhConvention::Modified, joints, Vector3::zeros()).unwrap();
        let p = mod_chain.fk_jacobian(&Vector3::zeros()).0;
        assert!((p - Vector3::new(a, -d * al.sin(), d * al.cos())).amax() < tol);
    }

    /// The offset is added to the joint value for both kinds, and a bad
    /// parameter is named with its joint.
    fn offsets_and_names<T: Real>() {
        let z = T::zero();
        let o = c::<T>(0.25);
        let slide = DhJoint::Prismatic {
            a: z,
            alpha: z,
            theta: z,
            offset: o,
        };
        assert_eq!(slide.theta_d(c(0.5)), (z, c(0.75)));
        assert_eq!(rev(z, z, c(0.1), o).theta_d(c(0.5)), (c(0.75), c(0.1)));
        let nan = c::<T>(f64::NAN);
        let joints = [rev(z, z, z, z), slide, rev(z, z, z, z)];
        let mut bad = joints;
        bad[1] = DhJoint::Prismatic {
            a: z,
            alpha: z,
            theta: nan,
            offset: o,
        };
        let std = DhConvention::Standard;
        assert_eq!(
            DhChain::try_new(std, bad, Vector3::zeros()),
            Err(ArmError::NonFinite("joints[1].theta"))
        );
        let mut bad = joints;
        bad[2] = rev(z, z, z, nan);
        assert_eq!(
            DhChain::try_new(std, bad, Vector3::zeros()),
            Err(ArmError::NonFinite("joints[2].offset"))
        );
        assert_eq!(
            DhChain::try_new(std, joints, Vector3::new(z, nan, z)),
            Err(ArmError::NonFinite("tool"))
        );
    }

    #[test]
    fn single_link_f32() {
        single_link::<f32>();
    }

    #[test]
    fn single_link_f64() {
        single_link::<f64>();
    }

    #[test]
    fn offsets_and_names_f32() {
        offsets_and_names::<f32>();
    }

    #[test]
    fn offsets_and_names_f64() {
        offsets_and_names::<f64>();
    }
}
