//! Kinematics of 3-DOF arms: DH chains, closed forms, Jacobians, inverse
//! kinematics, resolved rate, singularity measures and gravity torques.
//!
//! An [`Arm3`] is a kinematic model ([`Kinematics`]: a closed-form preset or
//! a general [`DhChain`]), a base pose (the pose of the arm's base frame `0`
//! in the world, from an isometry or a homogeneous matrix) and joint limits.
//! Every output is in the world frame:
//!
//! ```text
//! p_w(q) = R_b p(q) + t_b,   J_w(q) = R_b J(q),   (J̇q̇)_w = R_b J̇q̇
//! ```
//!
//! Each kind of kinematics evaluates `(p, J)` once, in one function;
//! [`Arm3::fk`], [`Arm3::jacobian`], [`Arm3::fk_jacobian`] and
//! [`Arm3::fk_jacobian_into`] all derive from it, and [`Arm3::jdot_qdot`]
//! from each kind's `J̇q̇`.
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
//! use hitl_formation::nalgebra::{Isometry3, Vector3};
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

mod base;
mod dh;
mod error;
mod gravity;
mod ik;
mod presets;
mod rate;
mod singular;

pub use base::{BASE_ORTHONORMAL_TOL, isometry_from_homogeneous};
pub use dh::{DhChain, DhConvention, DhJoint, JointKind};
pub use error::ArmError;
pub use gravity::{GravityModel, LinkMass};
pub use ik::{DlsOptions, DlsSolution, IkSolutions};
pub use presets::{CartesianDims, CylindricalDims, ElbowDims, ScaraDims, SphericalDims};
pub use rate::{RateOptions, RateReport};
pub use singular::{Singularity, singular_values};

use core::cmp::Ordering;

use nalgebra::{Isometry3, Matrix3, Matrix4, Vector3};

use self::base::Base;
use crate::Real;
use crate::math::{all_finite, norm};

/// Column `K` of `m`, by its entries: arithmetic on nalgebra's column views
/// goes through an iterator constructor with a length check, a panic path
/// the control path must not have.
#[inline(always)]
pub(crate) fn col<T: Real, const K: usize>(m: &Matrix3<T>) -> Vector3<T> {
    Vector3::new(m[(0, K)], m[(1, K)], m[(2, K)])
}

/// The kinematic model of a 3-DOF arm: a closed-form preset or a general DH
/// chain. All closed forms are in the arm's base frame `0`.
///
/// ```
/// use hitl_formation::arm::{ElbowDims, JointKind};
/// use hitl_formation::nalgebra::{Isometry3, Vector3};
/// use hitl_formation::prelude::*;
///
/// let elbow = Kinematics::Elbow(ElbowDims { d1: 0.3, a2: 0.4, a3: 0.35 }); // m
/// assert_eq!(elbow.kinds(), [JointKind::Revolute; 3]);
/// // The closed form and the general product of its DH table agree.
/// let arm = Arm3::try_new(elbow, Isometry3::identity(), JointLimits::unbounded())?;
/// let q = Vector3::new(0.3, -0.5, 1.1); // rad
/// let (p, j) = arm.fk_jacobian(&q);
/// let (p_dh, j_dh) = arm.as_dh().fk_jacobian(&q);
/// assert!((p - p_dh).norm() < 1e-12 && (j - j_dh).norm() < 1e-12);
/// assert_eq!(arm.as_dh().kinematics(), &Kinematics::Dh(elbow.to_dh()));
/// # Ok::<(), hitl_formation::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(bound(serialize = "T: crate::Real + serde::Serialize", deserialize = "T: crate::Real + serde::Deserialize<'de>"))
)]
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

    /// `(p(q), J(q))` in the world for the base `base`: the one evaluation
    /// of FK+J. Each kind computes it in its base frame and the base pose is
    /// applied after, except the elbow, which folds the base rotation into
    /// its own trigonometry (see [`ElbowDims::fk_jacobian`]).
    #[inline]
    fn fk_jacobian_world(&self, q: &Vector3<T>, base: &Base<T>) -> (Vector3<T>, Matrix3<T>) {
        match self {
            Self::Elbow(k) => k.fk_jacobian_world(q, base),
            Self::Scara(k) => base.apply(k.fk_jacobian(q)),
            Self::Spherical(k) => base.apply(k.fk_jacobian(q)),
            Self::Cylindrical(k) => base.apply(k.fk_jacobian(q)),
            Self::Cartesian(k) => base.apply(k.fk_jacobian(q)),
            Self::Dh(k) => base.apply(k.fk_jacobian(q)),
        }
    }

    /// `J̇(q, q̇) q̇` in the base frame (m/s²).
    #[inline]
    fn jdot_qdot(&self, q: &Vector3<T>, qd: &Vector3<T>) -> Vector3<T> {
        match self {
            Self::Elbow(k) => k.jdot_qdot(q, qd),
            Self::Scara(k) => k.jdot_qdot(q, qd),
            Self::Spherical(k) => k.jdot_qdot(q, qd),
            Self::Cylindrical(k) => k.jdot_qdot(q, qd),
            Self::Cartesian(k) => k.jdot_qdot(q, qd),
            Self::Dh(k) => k.jdot_qdot(q, qd),
        }
    }
}

/// Joint position limits `lo ≤ q ≤ hi` (rad or m) and joint-rate limits
/// `|q̇_i| ≤ rate_i` (rad/s or m/s). Infinite values mean "no limit".
///
/// ```
/// use hitl_formation::arm::{ArmError, JointLimits};
/// use hitl_formation::nalgebra::Vector3;
///
/// let lo = Vector3::new(-3.0, -1.5, -2.5); // rad
/// let hi = Vector3::new(3.0, 1.5, 0.0);
/// let limits = JointLimits::try_new(lo, hi, Vector3::repeat(2.0))?; // ≤ 2 rad/s
/// assert!(limits.contains(&Vector3::new(0.0, 1.0, -1.0)));
/// assert_eq!(limits.clamp(&Vector3::new(0.0, 2.0, 0.5)), Vector3::new(0.0, 1.5, 0.0));
///
/// // Limits the wrong way round are refused by name.
/// let crossed = JointLimits::try_new(hi, lo, Vector3::repeat(2.0));
/// let limit = "<= hi[0] and < +inf";
/// assert_eq!(crossed, Err(ArmError::InvalidLimits { name: "lo[0]", limit }));
/// # Ok::<(), ArmError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(bound(serialize = "T: crate::Real + serde::Serialize", deserialize = "T: crate::Real + serde::Deserialize<'de>")),
    serde(try_from = "crate::config::RawJointLimits<T>", into = "crate::config::RawJointLimits<T>")
)]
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
        const LO: [&str; 3] = ["lo[0]", "lo[1]", "lo[2]"];
        const HI: [&str; 3] = ["hi[0]", "hi[1]", "hi[2]"];
        const LO_LIMIT: [&str; 3] = [
            "<= hi[0] and < +inf",
            "<= hi[1] and < +inf",
            "<= hi[2] and < +inf",
        ];
        const RATE: [&str; 3] = ["rate[0]", "rate[1]", "rate[2]"];
        let inf = T::one() / T::zero();
        for i in 0..3 {
            let (lo, hi, r) = (self.lo[i], self.hi[i], self.rate[i]);
            // `!(a <= b)` also rejects NaN.
            let ordered = matches!(lo.partial_cmp(&hi), Some(Ordering::Less | Ordering::Equal));
            if !ordered || lo == inf {
                return Err(ArmError::InvalidLimits {
                    name: LO[i],
                    limit: LO_LIMIT[i],
                });
            }
            if hi == -inf {
                return Err(ArmError::InvalidLimits {
                    name: HI[i],
                    limit: "> -inf",
                });
            }
            if r.partial_cmp(&T::zero()) != Some(Ordering::Greater) {
                return Err(ArmError::InvalidLimits {
                    name: RATE[i],
                    limit: "> 0",
                });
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
/// world-frame outputs cost little more than the base-frame ones: a base
/// that is a pure translation adds `t_b` only, a base turned about `z_0`
/// turns two rows (the elbow folds that turn into its `(cos q1, sin q1)`),
/// any other base takes the full product by `R_b`. The three give the same
/// results up to rounding.
///
/// ```
/// use hitl_formation::arm::{Arm3, JointLimits, Kinematics, ScaraDims};
/// use hitl_formation::nalgebra::{Matrix4, Vector3};
///
/// // A SCARA mounted 0.8 m up, turned a quarter turn about the vertical.
/// #[rustfmt::skip]
/// let base = Matrix4::new(
///     0.0, -1.0, 0.0, 0.0,
///     1.0,  0.0, 0.0, 0.0,
///     0.0,  0.0, 1.0, 0.8,
///     0.0,  0.0, 0.0, 1.0,
/// );
/// let scara = ScaraDims { d1: 0.0, a1: 0.3, a2: 0.2 };
/// let arm = Arm3::try_from_homogeneous(
///     Kinematics::Scara(scara),
///     &base,
///     JointLimits::unbounded(),
/// )
/// .unwrap();
/// let p = arm.fk(&Vector3::new(0.0, 0.0, 0.1));
/// assert!((p - Vector3::new(0.0, 0.5, 0.7)).norm() < 1e-12);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(bound(serialize = "T: crate::Real + serde::Serialize", deserialize = "T: crate::Real + serde::Deserialize<'de>")),
    serde(try_from = "crate::config::RawArm<T>", into = "crate::config::RawArm<T>")
)]
pub struct Arm3<T: Real> {
    kin: Kinematics<T>,
    base: Base<T>,
    limits: JointLimits<T>,
    reach: T,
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
        let base = Base::try_new(base)?;
        let reach = reach_bound(&kin.to_dh(), &limits);
        Ok(Self {
            kin,
            base,
            limits,
            reach,
        })
    }

    /// [`Arm3::try_new`] with the base pose given as a homogeneous 4×4
    /// matrix (translation in m), validated by [`isometry_from_homogeneous`].
    pub fn try_from_homogeneous(
        kin: Kinematics<T>,
        base: &Matrix4<T>,
        limits: JointLimits<T>,
    ) -> Result<Self, ArmError> {
        Self::try_new(kin, isometry_from_homogeneous(base)?, limits)
    }

    /// The same arm with another base pose.
    pub fn with_base(self, base: Isometry3<T>) -> Result<Self, ArmError> {
        Self::try_new(self.kin, base, self.limits)
    }

    /// The same arm with other joint limits.
    pub fn with_limits(self, limits: JointLimits<T>) -> Result<Self, ArmError> {
        Self::try_new(self.kin, self.base.iso, limits)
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
        &self.base.iso
    }

    /// The base rotation as a matrix `R_b`.
    pub fn base_rotation(&self) -> &Matrix3<T> {
        &self.base.rot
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
        self.fk_jacobian(q).0
    }

    /// Position Jacobian `J(q) = ∂p/∂q` in the world (m/rad or m/m).
    #[inline]
    pub fn jacobian(&self, q: &Vector3<T>) -> Matrix3<T> {
        self.fk_jacobian(q).1
    }

    /// `(p(q), J(q))` in the world (m; m/rad or m/m), sharing the
    /// trigonometry: the kinematics of a control tick.
    #[inline]
    pub fn fk_jacobian(&self, q: &Vector3<T>) -> (Vector3<T>, Matrix3<T>) {
        self.kin.fk_jacobian_world(q, &self.base)
    }

    /// [`Arm3::fk_jacobian`] written into `p` (m) and `j` (m/rad or m/m),
    /// for a loop that keeps them in its own state or output (the HITL tick
    /// does). The same bits.
    #[inline]
    pub fn fk_jacobian_into(&self, q: &Vector3<T>, p: &mut Vector3<T>, j: &mut Matrix3<T>) {
        (*p, *j) = self.fk_jacobian(q);
    }

    /// [`Arm3::fk_jacobian`] with its input and output checked:
    /// `Err(NonFinite("q"))` for a non-finite `q`,
    /// `Err(NonFinite("fk output"))` if the result overflowed.
    pub fn try_fk_jacobian(&self, q: &Vector3<T>) -> Result<(Vector3<T>, Matrix3<T>), ArmError> {
        if !all_finite(q.as_slice()) {
            return Err(ArmError::NonFinite("q"));
        }
        let (p, j) = self.fk_jacobian(q);
        if !(all_finite(p.as_slice()) && all_finite(j.as_slice())) {
            return Err(ArmError::NonFinite("fk output"));
        }
        Ok((p, j))
    }

    /// `J̇(q, q̇) q̇` in the world (m/s²): the velocity-product part of the
    /// tool acceleration `p̈ = J q̈ + J̇ q̇`.
    #[inline]
    pub fn jdot_qdot(&self, q: &Vector3<T>, qd: &Vector3<T>) -> Vector3<T> {
        self.base.rotate(&self.kin.jdot_qdot(q, qd))
    }

    /// Singularity measures of a Jacobian (see [`Singularity`]).
    pub fn singularity(&self, j: &Matrix3<T>) -> Singularity<T> {
        Singularity::of(j)
    }

    /// A world point expressed in the base frame: `R_bᵀ (x − t_b)`.
    #[inline]
    pub(crate) fn world_to_base(&self, x: &Vector3<T>) -> Vector3<T> {
        self.base.world_to_base(x)
    }
}

fn reach_bound<T: Real>(chain: &DhChain<T>, limits: &JointLimits<T>) -> T {
    // Scaled norms: link lengths whose squares underflow still count.
    let mut r = norm(chain.tool());
    for (i, j) in chain.joints().iter().enumerate() {
        let d = match *j {
            DhJoint::Revolute { d, .. } => d.abs(),
            DhJoint::Prismatic { offset, .. } => {
                let a = (limits.lo[i] + offset).abs();
                let b = (limits.hi[i] + offset).abs();
                if a > b { a } else { b }
            }
        };
        r += norm(&nalgebra::Vector2::new(j.a(), d));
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

    #[test]
    fn limits_and_reach_f32() {
        limits_and_reach::<f32>();
    }

    #[test]
    fn limits_and_reach_f64() {
        limits_and_reach::<f64>();
    }
}
