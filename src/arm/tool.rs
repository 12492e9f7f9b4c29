//! The tool point: a fixed offset in the flange frame, and what it adds to
//! the position, the Jacobian and `J̇q̇` of the flange point.
//!
//! The flange frame is frame 3 of the arm's standard DH table (documented on
//! each preset's dimensions; a [`DhChain`](super::DhChain) names its own
//! frames), with rotation `R_03(q)` in the base frame `0`. A tool `t` (m) in
//! that frame is carried by the last link, so with `w = R_03 t`:
//!
//! ```text
//! p_tool   = p_3 + w                                          (T1)
//! J_tool   = J_p − [w]× J_ω,  column i: J_i + z_{i−1} × w      (T2)
//! (J̇q̇)_tool = J̇q̇ + α × w + ω × (ω × w)                      (T3)
//! ```
//!
//! `J_ω` stacks the angular-velocity columns: `z_{i−1}` (the unit axis of
//! joint `i`, counter-clockwise positive) for a revolute joint, zero for a
//! prismatic one. `ω = J_ω q̇` is the angular velocity of the last link,
//! `ẇ = ω × w` gives (T2), and the derivative of `ẇ` at `q̈ = 0` gives (T3)
//! with `α = Σ_i q̇_i ż_{i−1}`, `ż_{i−1} = ω_{<i} × z_{i−1}` (the axis of
//! joint `i` turns with the joints before it, whose angular velocity is
//! `ω_{<i} = Σ_{j<i} q̇_j z_{j−1}`).
//!
//! Each preset gives `R_03` and its revolute axes in closed form from its
//! own trigonometry (see [`Flange`]); this module holds the one correction
//! (T1)–(T3) every preset applies.

use nalgebra::{Matrix3, Vector3};

use super::col;
use crate::Real;

/// The flange frame of a closed-form preset at some `q`, in the base frame:
/// its rotation `R_03` and the angular-velocity columns `J_ω` (the unit axes
/// `z_{i−1}` of the revolute joints, zero for the prismatic ones).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Flange<T: Real> {
    /// `R_03`: columns `x_3`, `y_3`, `z_3` in frame 0.
    pub rot: Matrix3<T>,
    /// `J_ω` by columns: `z_{i−1}` for a revolute joint `i`, zero for a
    /// prismatic one.
    pub spin: [Vector3<T>; 3],
}

impl<T: Real> Flange<T> {
    /// `(p_tool, J_tool)` from the flange point's `(p_3, J_p)`, eqs. (T1)
    /// and (T2) of the module docs.
    #[inline]
    pub(crate) fn fk_jacobian(
        &self,
        (p, j): (Vector3<T>, Matrix3<T>),
        tool: &Vector3<T>,
    ) -> (Vector3<T>, Matrix3<T>) {
        let w = self.rot * tool;
        let [z1, z2, z3] = &self.spin;
        let j = Matrix3::from_columns(&[
            col::<T, 0>(&j) + z1.cross(&w),
            col::<T, 1>(&j) + z2.cross(&w),
            col::<T, 2>(&j) + z3.cross(&w),
        ]);
        (p + w, j)
    }

    /// `(J̇q̇)_tool` from the flange point's `J̇q̇` (m/s²), eq. (T3) of the
    /// module docs.
    #[inline]
    pub(crate) fn jdot_qdot(
        &self,
        jdqd: Vector3<T>,
        qd: &Vector3<T>,
        tool: &Vector3<T>,
    ) -> Vector3<T> {
        let w = self.rot * tool;
        let [z1, z2, z3] = &self.spin;
        // ω after each joint, and α = Σ q̇_i (ω_{<i} × z_{i−1}); the first
        // axis is fixed in the base (ω_{<1} = 0).
        let w1 = z1 * qd.x;
        let w2 = w1 + z2 * qd.y;
        let omega = w2 + z3 * qd.z;
        let alpha = w1.cross(z2) * qd.y + w2.cross(z3) * qd.z;
        jdqd + alpha.cross(&w) + omega.cross(&omega.cross(&w))
    }
}
