//! Kinematics of 3-DOF arms: DH chains, closed forms, Jacobians, inverse
//! kinematics, resolved rate, singularity measures and gravity torques.
//!
//! An [`Arm3`] is a kinematic model ([`Kinematics`]: a closed-form preset or
//! a general [`DhChain`]), a base isometry (the pose of the arm's base frame
//! `0` in the world) and joint limits. Every output is in the world frame:
//!
//! ```text
//! p_w(q) = R_b p(q) + t_b,   J_w(q) = R_b J(q),   (J̇q̇)_w = R_b J̇q̇
//! ```
//!
//! Units: m, rad, s, N, N·m. Joint values are rad (revolute) or m
//! (prismatic). All calls are allocation-free and never panic:
//!
//! - constructors validate parameters once (`try_new` and friends) and name
//!   the parameter at fault in an [`ArmError`];
//! - [`Arm3::fk`], [`Arm3::jacobian`], [`Arm3::fk_jacobian`] and
//!   [`Arm3::jdot_qdot`] are total: a non-finite `q` gives a non-finite
//!   output (NaN propagates), never a panic. [`Arm3::try_fk_jacobian`] checks
//!   the input and the output and returns [`ArmError::NonFinite`];
//! - inverse kinematics, resolved rate and gravity torques return `Result`s.
//!
//! ```
//! use hitl_formation::arm::{Arm3, ElbowDims, JointLimits, Kinematics};
//! use nalgebra::{Isometry3, Vector3};
//!
//! let arm = Arm3::<f64>::try_new(
//!     Kinematics::Elbow(ElbowDims { d1: 0.3, a2: 0.4, a3: 0.35 }),
//!     Isometry3::translation(1.0, 0.0, 0.0),
//!     JointLimits::unbounded(),
//! )
//! .unwrap();
//! let (p, j) = arm.fk_jacobian(&Vector3::new(0.1, 0.5, -0.8));
//! let sols = arm.ik(&p).unwrap();
//! assert_eq!(sols.len(), 4); // shoulder front/back × elbow up/down
//! assert!(arm.singularity(&j).manipulability > 0.0);
//! ```

mod dh;
mod error;
mod gravity;
mod ik;
mod presets;
mod rate;
mod singular;

pub use dh::{DhChain, DhConvention, DhJoint, JointKind};
pub use error::ArmError;
pub use gravity::{GravityModel, LinkMass};
pub use ik::{DlsOptions, DlsSolution, IkSolutions};
pub use presets::{CartesianDims, CylindricalDims, ElbowDims, ScaraDims, SphericalDims};
pub use rate::{RateOptions, RateReport};
pub use singular::{Singularity, singular_values};

use core::cmp::Ordering;

use nalgebra::{Isometry3, Matrix3, Vector3};

use crate::Real;
use crate::math::{norm, sqrt};

/// Column `K` of `m`, by its entries: a column view's arithmetic goes
/// through nalgebra's iterator constructor, whose length check LLVM does
/// not always remove (a panic path), depending on what it inlined where.
#[inline(always)]
pub(crate) fn col<T: Real, const K: usize>(m: &Matrix3<T>) -> Vector3<T> {
    Vector3::new(m[(0, K)], m[(1, K)], m[(2, K)])
}

/// The kinematic model of a 3-DOF arm: a closed-form preset or a general DH
/// chain. All closed forms are in the arm's base frame `0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kinematics<T> {
    /// Anthropomorphic (elbow) RRR arm.
    Elbow(ElbowDims<T>),
    /// SCARA-type RRP arm.
    Scara(ScaraDims<T>),
    /// Spherical (Stanford-type) RRP arm.
    Spherical(SphericalDims<T>),
    /// Cylindrical RPP arm.
    Cylindrical(CylindricalDims<T>),
    /// Cartesian PPP arm.
    Cartesian(CartesianDims<T>),
    /// Any three-joint DH chain (general product, no closed-form IK).
    Dh(DhChain<T>),
}

impl<T: Real> Kinematics<T> {
    /// The same kinematics as a DH chain (the presets' tables are documented
    /// on their dimension types).
    pub fn to_dh(&self) -> DhChain<T> {
        match self {
            Self::Elbow(k) => k.dh(),
            Self::Scara(k) => k.dh(),
            Self::Spherical(k) => k.dh(),
            Self::Cylindrical(k) => k.dh(),
            Self::Cartesian(k) => k.dh(),
            Self::Dh(k) => *k,
        }
    }

    /// Joint kinds, base outwards.
    pub fn kinds(&self) -> [JointKind; 3] {
        use JointKind::{Prismatic as P, Revolute as R};
        match self {
            Self::Elbow(_) => [R, R, R],
            Self::Scara(_) | Self::Spherical(_) => [R, R, P],
            Self::Cylindrical(_) => [R, P, P],
            Self::Cartesian(_) => [P, P, P],
            Self::Dh(k) => k.kinds(),
        }
    }

    fn validate(&self) -> Result<(), ArmError> {
        match self {
            Self::Elbow(k) => k.validate(),
            Self::Scara(k) => k.validate(),
            Self::Spherical(k) => k.validate(),
            Self::Cylindrical(k) => k.validate(),
            Self::Cartesian(k) => k.validate(),
            Self::Dh(k) => k.validate(),
        }
    }

    #[inline]
    fn fk(&self, q: &Vector3<T>) -> Vector3<T> {
        match self {
            Self::Elbow(k) => k.fk(q),
            Self::Scara(k) => k.fk(q),
            Self::Spherical(k) => k.fk(q),
            Self::Cylindrical(k) => k.fk(q),
            Self::Cartesian(k) => k.fk(q),
            Self::Dh(k) => k.fk(q),
        }
    }

    #[inline]
    fn fk_jacobian(&self, q: &Vector3<T>) -> (Vector3<T>, Matrix3<T>) {
        match self {
            Self::Elbow(k) => k.fk_jacobian(q),
            Self::Scara(k) => k.fk_jacobian(q),
            Self::Spherical(k) => k.fk_jacobian(q),
            Self::Cylindrical(k) => k.fk_jacobian(q),
            Self::Cartesian(k) => k.fk_jacobian(q),
            Self::Dh(k) => k.fk_jacobian(q),
        }
    }

    #[inline]
    fn jdot_qdot(&self, q: &Vector3<T>, qd: &Vector3<T>) -> Vector3<T> {
        match self {
            Self::Elbow(k) => k.jdot_qdot(q, qd),
            Self::Scara(k) => k.jdot_qdot(q, qd),
            Self::Spherical(k) => k.jdot_qdot(q, qd),
            Self::Cylindrical(k) => k.jdot_qdot(q, qd),
            Self::Cartesian(_) => Vector3::zeros(),
            Self::Dh(k) => k.jdot_qdot(q, qd),
        }
    }
}

/// Joint position limits `lo ≤ q ≤ hi` (rad or m) and joint-rate limits
/// `|q̇_i| ≤ rate_i` (rad/s or m/s). Infinite values mean "no limit".
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits<T> {
    /// Lower position limits.
    pub lo: Vector3<T>,
    /// Upper position limits.
    pub hi: Vector3<T>,
    /// Rate limits (`> 0`, may be `+∞`).
    pub rate: Vector3<T>,
}

impl<T: Real> JointLimits<T> {
    /// No position or rate limit.
    pub fn unbounded() -> Self {
        let inf = T::one() / T::zero();
        Self {
            lo: Vector3::repeat(-inf),
            hi: Vector3::repeat(inf),
            rate: Vector3::repeat(inf),
        }
    }

    /// Joint-rate limits `|q̇_i| ≤ rate_i` (rad/s or m/s) and no position
    /// limits.
    ///
    /// # Errors
    /// As [`JointLimits::try_new`]: `rate_i` NaN or `≤ 0`.
    pub fn rates(rate: Vector3<T>) -> Result<Self, ArmError> {
        let inf = T::one() / T::zero();
        Self::try_new(Vector3::repeat(-inf), Vector3::repeat(inf), rate)
    }

    /// Validated limits: `lo_i ≤ hi_i`, no NaN, `lo_i < +∞`, `hi_i > −∞`,
    /// `rate_i > 0` (`+∞` allowed).
    pub fn try_new(lo: Vector3<T>, hi: Vector3<T>, rate: Vector3<T>) -> Result<Self, ArmError> {
        let s = Self { lo, hi, rate };
        s.validate()?;
        Ok(s)
    }

    fn validate(&self) -> Result<(), ArmError> {
        const LO: [&str; 3] = [
            "lo[0] must be <= hi[0], < +inf",
            "lo[1] must be <= hi[1], < +inf",
            "lo[2] must be <= hi[2], < +inf",
        ];
        const HI: [&str; 3] = [
            "hi[0] must be > -inf",
            "hi[1] must be > -inf",
            "hi[2] must be > -inf",
        ];
        const RATE: [&str; 3] = [
            "rate[0] must be > 0",
            "rate[1] must be > 0",
            "rate[2] must be > 0",
        ];
        let inf = T::one() / T::zero();
        for i in 0..3 {
            let (lo, hi, r) = (self.lo[i], self.hi[i], self.rate[i]);
            // `!(a <= b)` also rejects NaN.
            let ordered = matches!(lo.partial_cmp(&hi), Some(Ordering::Less | Ordering::Equal));
            if !ordered || lo == inf {
                return Err(ArmError::InvalidLimits(LO[i]));
            }
            if hi == -inf {
                return Err(ArmError::InvalidLimits(HI[i]));
            }
            if r.partial_cmp(&T::zero()) != Some(Ordering::Greater) {
                return Err(ArmError::InvalidLimits(RATE[i]));
            }
        }
        Ok(())
    }

    /// `true` when every `lo_i ≤ q_i ≤ hi_i` (false for NaN).
    pub fn contains(&self, q: &Vector3<T>) -> bool {
        (0..3).all(|i| self.lo[i] <= q[i] && q[i] <= self.hi[i])
    }

    /// `x` clamped into the limits of joint `i` (`i < 3`; other `i` return
    /// `x`).
    pub fn clamp_one(&self, i: usize, x: T) -> T {
        match (self.lo.get(i), self.hi.get(i)) {
            (Some(&lo), Some(_)) if x < lo => lo,
            (Some(_), Some(&hi)) if x > hi => hi,
            _ => x,
        }
    }

    /// `q` clamped into the limits, component-wise (NaN stays NaN).
    pub fn clamp(&self, q: &Vector3<T>) -> Vector3<T> {
        Vector3::from_fn(|i, _| {
            let x = q[i];
            if x < self.lo[i] {
                self.lo[i]
            } else if x > self.hi[i] {
                self.hi[i]
            } else {
                x
            }
        })
    }
}

/// A 3-DOF arm: kinematics, base pose in the world, joint limits.
///
/// Immutable once built; one `Arm3` serves every tick of a control loop.
///
/// The base rotation `R_b` is classified once, at construction, so that the
/// world-frame outputs cost little more than the base-frame ones:
///
/// - `R_b = I` (every entry within `4ε` of the identity's, `ε` the machine
///   epsilon): only `t_b` is added;
/// - `R_b = R_z(θ)`, a rotation about `z_0` (the off-diagonal blocks exactly
///   zero, `R_zz` within `4ε` of 1): the `x`, `y` rows turn by `θ` (four
///   products per vector); the elbow's [`Arm3::fk_jacobian`] folds the turn
///   into its `(cos q1, sin q1)` instead (four products in all);
/// - any other rotation: the full product by `R_b`.
///
/// The three give the same results up to rounding (a few ulps: the
/// classes drop multiplications by entries that are 0, or 1 to within
/// `4ε`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arm3<T: Real> {
    kin: Kinematics<T>,
    base: Isometry3<T>,
    rot: Matrix3<T>,
    class: BaseClass<T>,
    limits: JointLimits<T>,
    reach: T,
}

/// The class of an arm's base rotation (see [`Arm3`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum BaseClass<T> {
    /// `R_b = I`.
    Identity,
    /// `R_b = R_z(θ)`, `(c, s) = (cos θ, sin θ)`.
    AboutZ {
        /// `cos θ`.
        c: T,
        /// `sin θ`.
        s: T,
    },
    /// Any other rotation.
    General,
}

impl<T: Real> BaseClass<T> {
    fn of(r: &Matrix3<T>) -> Self {
        let z = T::zero();
        let tol = T::EPSILON * crate::math::c(4.0);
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

    /// `R_b v`.
    #[inline(always)]
    fn rotate(&self, rot: &Matrix3<T>, v: &Vector3<T>) -> Vector3<T> {
        match *self {
            Self::Identity => *v,
            Self::AboutZ { c, s } => Vector3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z),
            Self::General => rot * v,
        }
    }

    /// `R_b M`.
    #[inline(always)]
    fn rotate_mat(&self, rot: &Matrix3<T>, m: &Matrix3<T>) -> Matrix3<T> {
        match *self {
            Self::Identity => *m,
            Self::AboutZ { c, s } => {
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
            Self::General => rot * m,
        }
    }

    /// `R_bᵀ v`.
    #[inline(always)]
    fn rotate_back(&self, rot: &Matrix3<T>, v: &Vector3<T>) -> Vector3<T> {
        match self {
            Self::Identity => *v,
            _ => rot.transpose() * v,
        }
    }
}

fn vec_finite<T: Real>(v: &Vector3<T>) -> bool {
    v.x.finite() && v.y.finite() && v.z.finite()
}

impl<T: Real> Arm3<T> {
    /// Builds an arm, validating every parameter (finite dimensions, link
    /// lengths positive where the closed form needs it, a finite base with a
    /// unit quaternion, `lo ≤ hi` limits).
    pub fn try_new(
        kin: Kinematics<T>,
        base: Isometry3<T>,
        limits: JointLimits<T>,
    ) -> Result<Self, ArmError> {
        kin.validate()?;
        limits.validate()?;
        let qv = base.rotation.quaternion().coords;
        if !(vec_finite(&base.translation.vector) && qv.iter().all(|x| x.finite())) {
            return Err(ArmError::NonFinite("base"));
        }
        let tol = sqrt(T::EPSILON) * crate::math::c(16.0);
        if (sqrt(qv.norm_squared()) - T::one()).abs() > tol {
            return Err(ArmError::InvalidParameter(
                "base rotation must be a unit quaternion",
            ));
        }
        let reach = reach_bound(&kin.to_dh(), &limits);
        let rot = base.rotation.to_rotation_matrix().into_inner();
        Ok(Self {
            kin,
            base,
            rot,
            class: BaseClass::of(&rot),
            limits,
            reach,
        })
    }

    /// The same arm with another base pose.
    pub fn with_base(self, base: Isometry3<T>) -> Result<Self, ArmError> {
        Self::try_new(self.kin, base, self.limits)
    }

    /// The same arm with other joint limits.
    pub fn with_limits(self, limits: JointLimits<T>) -> Result<Self, ArmError> {
        Self::try_new(self.kin, self.base, limits)
    }

    /// The same arm evaluated by the general DH product instead of its
    /// closed form (for cross-checks; slower).
    pub fn as_dh(&self) -> Self {
        Self {
            kin: Kinematics::Dh(self.kin.to_dh()),
            ..*self
        }
    }

    /// The kinematic model.
    pub fn kinematics(&self) -> &Kinematics<T> {
        &self.kin
    }

    /// The base pose in the world.
    pub fn base(&self) -> &Isometry3<T> {
        &self.base
    }

    /// The base rotation as a matrix `R_b`.
    pub fn base_rotation(&self) -> &Matrix3<T> {
        &self.rot
    }

    /// The joint limits.
    pub fn limits(&self) -> &JointLimits<T> {
        &self.limits
    }

    /// An upper bound `R` on the distance from the base origin to the tool
    /// point over all joint values within the limits (m; `+∞` with an
    /// unbounded prismatic joint): `R = Σ_i √(a_i² + max|d_i|²) + |t|`.
    pub fn reach(&self) -> T {
        self.reach
    }

    /// Tool-point position `p(q)` in the world (m). Total: NaN in, NaN out.
    #[inline]
    pub fn fk(&self, q: &Vector3<T>) -> Vector3<T> {
        self.class.rotate(&self.rot, &self.kin.fk(q)) + self.base.translation.vector
    }

    /// Position Jacobian `J(q) = ∂p/∂q` in the world (m/rad or m/m).
    #[inline]
    pub fn jacobian(&self, q: &Vector3<T>) -> Matrix3<T> {
        self.class.rotate_mat(&self.rot, &self.kin.fk_jacobian(q).1)
    }

    /// `(p(q), J(q))` in the world, sharing the trigonometry: the
    /// kinematics of a control tick. [`fk_jacobian_into`](Self::fk_jacobian_into)
    /// writes the same into caller-owned storage (the HITL tick uses it).
    #[inline]
    pub fn fk_jacobian(&self, q: &Vector3<T>) -> (Vector3<T>, Matrix3<T>) {
        self.fk_jacobian_world(q)
    }

    /// [`Arm3::fk_jacobian`] written into `p` (m) and `j` (m/rad or m/m),
    /// for a loop that keeps them in its own state or output: the results
    /// are stored where they go, not returned and copied (on a Cortex-M4F
    /// the copy costs about a tenth of the kinematics). The same bits.
    #[inline]
    pub fn fk_jacobian_into(&self, q: &Vector3<T>, p: &mut Vector3<T>, j: &mut Matrix3<T>) {
        self.fk_jacobian_sum_into(q, p, j);
    }

    /// [`Arm3::fk_jacobian_into`], returning the sum of the entries of `p`
    /// and `j` (in some order): finite if they all are, and NaN or ±∞ if
    /// one is not (or if the sum overflowed). For the HITL tick's
    /// finiteness tests, summed from registers rather than reloaded.
    #[inline(never)]
    pub(crate) fn fk_jacobian_sum_into(
        &self,
        q: &Vector3<T>,
        p: &mut Vector3<T>,
        j: &mut Matrix3<T>,
    ) -> T {
        let sum = |p: &Vector3<T>, j: &Matrix3<T>| {
            crate::math::sum_of(p.as_slice()) + crate::math::sum_of(j.as_slice())
        };
        // The elbow inline, the other kinematics behind a tail call: the
        // elbow's path needs no stack frame of theirs.
        if let Kinematics::Elbow(k) = &self.kin {
            let (pw, jw) = k.fk_jacobian_world(q, &self.class, &self.rot, &self.base.translation.vector);
            (*p, *j) = (pw, jw);
            return sum(&pw, &jw);
        }
        self.fk_jacobian_sum_other(q, p, j)
    }

    /// [`Arm3::fk_jacobian_sum_into`] for the kinematics other than the
    /// elbow.
    #[inline(never)]
    fn fk_jacobian_sum_other(&self, q: &Vector3<T>, p: &mut Vector3<T>, j: &mut Matrix3<T>) -> T {
        let (pw, jw) = self.fk_jacobian_other(q);
        (*p, *j) = (pw, jw);
        crate::math::sum_of(pw.as_slice()) + crate::math::sum_of(jw.as_slice())
    }

    /// The body of [`Arm3::fk_jacobian`] and
    /// [`Arm3::fk_jacobian_into`], inlined into each.
    #[inline(always)]
    fn fk_jacobian_world(&self, q: &Vector3<T>) -> (Vector3<T>, Matrix3<T>) {
        let t = &self.base.translation.vector;
        // The elbow first, by its own test: the cheapest dispatch for the
        // per-tick preset (one compare; a six-way jump table costs more,
        // on x86-64 too).
        if let Kinematics::Elbow(k) = &self.kin {
            return k.fk_jacobian_world(q, &self.class, &self.rot, t);
        }
        self.fk_jacobian_other(q)
    }

    /// [`Arm3::fk_jacobian_world`] for the kinematics other than the elbow.
    #[inline(always)]
    fn fk_jacobian_other(&self, q: &Vector3<T>) -> (Vector3<T>, Matrix3<T>) {
        let t = &self.base.translation.vector;
        let (p, j) = match &self.kin {
            // Never taken (returned above). Not `k.fk_jacobian(q)`: LLVM
            // cannot prove this arm dead through the niche-encoded tag, and
            // would keep a second, base-frame copy of the elbow's
            // kinematics (0.9 KiB on a Cortex-M4) on the control path. NaN,
            // as for any undefined result; no panic path.
            Kinematics::Elbow(_) => {
                let nan = T::zero() / T::zero();
                return (Vector3::repeat(nan), Matrix3::repeat(nan));
            }
            Kinematics::Scara(k) => k.fk_jacobian(q),
            Kinematics::Spherical(k) => k.fk_jacobian(q),
            Kinematics::Cylindrical(k) => k.fk_jacobian(q),
            Kinematics::Cartesian(k) => k.fk_jacobian(q),
            Kinematics::Dh(k) => k.fk_jacobian(q),
        };
        (
            self.class.rotate(&self.rot, &p) + t,
            self.class.rotate_mat(&self.rot, &j),
        )
    }

    /// [`Arm3::fk_jacobian`] with its input and output checked:
    /// `Err(NonFinite("q"))` for a non-finite `q`,
    /// `Err(NonFinite("fk output"))` if the result overflowed.
    pub fn try_fk_jacobian(&self, q: &Vector3<T>) -> Result<(Vector3<T>, Matrix3<T>), ArmError> {
        if !vec_finite(q) {
            return Err(ArmError::NonFinite("q"));
        }
        let (p, j) = self.fk_jacobian(q);
        if !(vec_finite(&p) && j.iter().all(|x| x.finite())) {
            return Err(ArmError::NonFinite("fk output"));
        }
        Ok((p, j))
    }

    /// `J̇(q, q̇) q̇` in the world (m/s²): the velocity-product part of the
    /// tool acceleration `p̈ = J q̈ + J̇ q̇`.
    #[inline]
    pub fn jdot_qdot(&self, q: &Vector3<T>, qd: &Vector3<T>) -> Vector3<T> {
        self.class.rotate(&self.rot, &self.kin.jdot_qdot(q, qd))
    }

    /// Singularity measures of a Jacobian (see [`Singularity`]).
    pub fn singularity(&self, j: &Matrix3<T>) -> Singularity<T> {
        Singularity::of(j)
    }

    /// A world point expressed in the base frame: `R_bᵀ (x − t_b)`.
    #[inline]
    pub(crate) fn world_to_base(&self, x: &Vector3<T>) -> Vector3<T> {
        self.class
            .rotate_back(&self.rot, &(x - self.base.translation.vector))
    }
}

fn reach_bound<T: Real>(chain: &DhChain<T>, limits: &JointLimits<T>) -> T {
    // Scaled norms: link lengths whose squares underflow still count.
    let mut r = norm(&chain.tool);
    for (i, j) in chain.joints.iter().enumerate() {
        let d = match j.kind {
            JointKind::Revolute => j.d.abs(),
            JointKind::Prismatic => {
                let a = (limits.lo[i] + j.d).abs();
                let b = (limits.hi[i] + j.d).abs();
                if a > b { a } else { b }
            }
        };
        r += norm(&nalgebra::Vector2::new(j.a, d));
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::c;

    fn limits_and_reach<T: Real>() {
        let lim = JointLimits::<T>::try_new(
            Vector3::new(c(-1.0), c(0.0), c(0.1)),
            Vector3::new(c(1.0), c(2.0), c(0.5)),
            Vector3::repeat(c(1.0)),
        )
        .unwrap();
        assert!(lim.contains(&Vector3::new(c(0.0), c(1.0), c(0.2))));
        assert!(!lim.contains(&Vector3::new(c(0.0), c(1.0), c(f64::NAN))));
        let cl = lim.clamp(&Vector3::new(c(-5.0), c(1.0), c(9.0)));
        assert_eq!(cl, Vector3::new(c(-1.0), c(1.0), c(0.5)));
        assert_eq!(lim.clamp_one(7, c(3.0)), c(3.0));
        // Reach of a spherical arm with d2 = 0, q3 in [0.1, 0.5]: |d1| + 0.5.
        let arm = Arm3::try_new(
            Kinematics::Spherical(SphericalDims {
                d1: c(0.4),
                d2: c(0.0),
            }),
            Isometry3::identity(),
            lim,
        )
        .unwrap();
        assert!((arm.reach() - c(0.9)).abs() < c(1e-6));
        let unb = arm.with_limits(JointLimits::unbounded()).unwrap();
        assert!(!unb.reach().finite());
    }

    /// The bases the benches and the firmware use land in the cheap
    /// classes; the rest stays general.
    fn base_classes<T: Real>() {
        use nalgebra::{Translation3, UnitQuaternion};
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

    #[test]
    fn base_classes_f32() {
        base_classes::<f32>();
    }

    #[test]
    fn base_classes_f64() {
        base_classes::<f64>();
    }

    #[test]
    fn limits_and_reach_f32() {
        limits_and_reach::<f32>();
    }

    #[test]
    fn limits_and_reach_f64() {
        limits_and_reach::<f64>();
    }
}
