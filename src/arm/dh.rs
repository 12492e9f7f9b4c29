//! General Denavit–Hartenberg chains of three joints.
//!
//! # Conventions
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
//! (here `a_i`, `α_i` are the parameters of the link *before* joint `i`) and
//! joint `i` moves about / along the `z` axis of frame `i`.
//!
//! For a revolute joint `θ_i = q_i + theta` (the stored `theta` is the joint
//! offset) and `d_i = d`; for a prismatic joint `d_i = q_i + d` (the stored
//! `d` is the offset) and `θ_i = theta`. Lengths in m, angles in rad, joint
//! values in rad (revolute) or m (prismatic). Rotations are right-handed,
//! positive counter-clockwise about the axis.
//!
//! The end-effector point is the tool point `t` expressed in the last frame:
//! `p = o_3 + R_3 t`, with `(R_3, o_3)` the pose of frame 3 in the base
//! frame `0`.

use nalgebra::{Matrix3, Vector3};

use super::{ArmError, col};
use crate::Real;
use crate::math::sin_cos;

/// Whether a joint rotates (`q` in rad) or slides (`q` in m).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the joint axis: `θ = q + offset`.
    Revolute,
    /// Translation along the joint axis: `d = q + offset`.
    Prismatic,
}

/// Which DH convention a joint's parameters follow (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DhConvention {
    /// Standard (distal) DH: `A = Rz(θ) Tz(d) Tx(a) Rx(α)`.
    Standard,
    /// Modified (proximal, Craig) DH: `A = Rx(α) Tx(a) Rz(θ) Tz(d)`.
    Modified,
}

/// One joint of a DH chain.
///
/// `a` and `d` in m, `alpha` and `theta` in rad. For a revolute joint
/// `theta` is the joint offset (`θ = q + theta`); for a prismatic joint `d`
/// is the offset (`d = q + d`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DhJoint<T> {
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Standard or modified DH.
    pub convention: DhConvention,
    /// Link length `a` along `x` (m).
    pub a: T,
    /// Link twist `α` about `x` (rad).
    pub alpha: T,
    /// Offset `d` along `z` (m); the joint offset for a prismatic joint.
    pub d: T,
    /// Angle `θ` about `z` (rad); the joint offset for a revolute joint.
    pub theta: T,
}

impl<T: Real> DhJoint<T> {
    /// A standard-DH revolute joint: `θ = q + theta_offset`.
    pub fn revolute(a: T, alpha: T, d: T, theta_offset: T) -> Self {
        Self {
            kind: JointKind::Revolute,
            convention: DhConvention::Standard,
            a,
            alpha,
            d,
            theta: theta_offset,
        }
    }

    /// A standard-DH prismatic joint: `d = q + d_offset`.
    pub fn prismatic(a: T, alpha: T, d_offset: T, theta: T) -> Self {
        Self {
            kind: JointKind::Prismatic,
            convention: DhConvention::Standard,
            a,
            alpha,
            d: d_offset,
            theta,
        }
    }

    /// The same parameters read in the modified (Craig) convention.
    pub fn modified(self) -> Self {
        Self {
            convention: DhConvention::Modified,
            ..self
        }
    }

    fn validate(&self) -> Result<(), ArmError> {
        if !self.a.finite() {
            return Err(ArmError::NonFinite("DH a"));
        }
        if !self.alpha.finite() {
            return Err(ArmError::NonFinite("DH alpha"));
        }
        if !self.d.finite() {
            return Err(ArmError::NonFinite("DH d"));
        }
        if !self.theta.finite() {
            return Err(ArmError::NonFinite("DH theta"));
        }
        Ok(())
    }
}

/// A three-joint DH chain with a tool point in the last frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DhChain<T> {
    /// Joints 1, 2, 3 from the base outwards.
    pub joints: [DhJoint<T>; 3],
    /// Tool point `t` in frame 3 (m): `p = o_3 + R_3 t`.
    pub tool: Vector3<T>,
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
    /// Checks every parameter is finite; the payload names the first that is
    /// not.
    pub fn validate(&self) -> Result<(), ArmError> {
        for j in &self.joints {
            j.validate()?;
        }
        if !(self.tool.x.finite() && self.tool.y.finite() && self.tool.z.finite()) {
            return Err(ArmError::NonFinite("tool"));
        }
        Ok(())
    }

    /// Joint kinds, base outwards.
    pub fn kinds(&self) -> [JointKind; 3] {
        [
            self.joints[0].kind,
            self.joints[1].kind,
            self.joints[2].kind,
        ]
    }

    /// All frames of the chain at `q`, starting from pose `(r0, o0)` of
    /// frame 0. Straight product of the DH transforms (one `sin_cos` per
    /// joint angle and per twist).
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
            let (theta, d) = match j.kind {
                JointKind::Revolute => (qi + j.theta, j.d),
                JointKind::Prismatic => (j.theta, qi + j.d),
            };
            let (st, ct) = sin_cos(theta);
            let (sa, ca) = sin_cos(j.alpha);
            match j.convention {
                DhConvention::Standard => {
                    f.axis[i] = col::<T, 2>(&r);
                    f.axis_origin[i] = o;
                    r = post_rz(&r, st, ct);
                    o += col::<T, 2>(&r) * d + col::<T, 0>(&r) * j.a;
                    r = post_rx(&r, sa, ca);
                }
                DhConvention::Modified => {
                    o += col::<T, 0>(&r) * j.a;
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

    /// Position `p(q)` of the tool point in frame 0 (m).
    pub fn fk(&self, q: &Vector3<T>) -> Vector3<T> {
        self.frames(q, &Matrix3::identity(), &Vector3::zeros()).tip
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

    /// One link `(a, α, d, θ)` places the next origin at
    /// `(a cθ, a sθ, d)` in standard DH and at `(a, −d sα, d cα)` in
    /// modified DH (translation along the new `z` after `Rx(α)`).
    fn single_link<T: Real>() {
        let (a, al, d, th) = (c::<T>(0.3), c::<T>(0.5), c::<T>(0.2), c::<T>(0.7));
        let z = DhJoint::revolute(T::zero(), T::zero(), T::zero(), T::zero());
        let std_chain = DhChain {
            joints: [DhJoint::revolute(a, al, d, th), z, z],
            tool: Vector3::zeros(),
        };
        let p = std_chain.fk(&Vector3::zeros());
        let tol = c::<T>(1e-6);
        assert!((p - Vector3::new(a * th.cos(), a * th.sin(), d)).amax() < tol);
        let mod_chain = DhChain {
            joints: [DhJoint::revolute(a, al, d, th).modified(), z, z],
            ..std_chain
        };
        let p = mod_chain.fk(&Vector3::zeros());
        assert!((p - Vector3::new(a, -d * al.sin(), d * al.cos())).amax() < tol);
    }

    #[test]
    fn single_link_f32() {
        single_link::<f32>();
    }

    #[test]
    fn single_link_f64() {
        single_link::<f64>();
    }
}
