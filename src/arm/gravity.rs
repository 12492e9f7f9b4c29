//! Gravity torques of a link-mass model.

use nalgebra::Vector3;

use super::{Arm3, ArmError, JointKind};
use crate::Real;
use crate::math::c;

/// Mass and centre of mass of one link.
///
/// Link `i` is the body moved by joint `i`; its frame is DH frame `i` of the
/// arm's DH table ([`super::Kinematics::to_dh`]; for the presets the tables
/// documented on their dimension types), so a point mass at the tool of an
/// elbow arm's forearm is `com = 0` on link 3.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(bound(serialize = "T: crate::Real + serde::Serialize", deserialize = "T: crate::Real + serde::Deserialize<'de>"))
)]
pub struct LinkMass<T> {
    /// Mass (kg), `≥ 0`.
    pub mass: T,
    /// Centre of mass in link frame `i` (m).
    pub com: Vector3<T>,
}

/// Point masses (or COM + mass) of the three links and the gravity vector.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(bound(serialize = "T: crate::Real + serde::Serialize", deserialize = "T: crate::Real + serde::Deserialize<'de>")),
    serde(
        try_from = "crate::config::RawGravityModel<T>",
        into = "crate::config::RawGravityModel<T>"
    )
)]
pub struct GravityModel<T> {
    links: [LinkMass<T>; 3],
    g: Vector3<T>,
}

impl<T: Real> GravityModel<T> {
    /// Validated model: masses finite and `≥ 0`, COMs and `g` finite. `g` is
    /// the gravity acceleration in the world frame (m/s²).
    pub fn try_new(links: [LinkMass<T>; 3], g: Vector3<T>) -> Result<Self, ArmError> {
        const M: [&str; 3] = ["links[0].mass", "links[1].mass", "links[2].mass"];
        const C: [&str; 3] = ["links[0].com", "links[1].com", "links[2].com"];
        for ((l, m), cn) in links.iter().zip(M).zip(C) {
            if !l.mass.finite() {
                return Err(ArmError::NonFinite(m));
            }
            if l.mass < T::zero() {
                return Err(ArmError::InvalidParameter {
                    name: m,
                    limit: ">= 0",
                });
            }
            if !l.com.iter().all(|x| x.finite()) {
                return Err(ArmError::NonFinite(cn));
            }
        }
        if !g.iter().all(|x| x.finite()) {
            return Err(ArmError::NonFinite("g"));
        }
        Ok(Self { links, g })
    }

    /// [`GravityModel::try_new`] with standard gravity `g = (0, 0, −9.81)`
    /// m/s² (world `z` up).
    pub fn try_with_standard_gravity(links: [LinkMass<T>; 3]) -> Result<Self, ArmError> {
        Self::try_new(links, Vector3::new(T::zero(), T::zero(), c(-9.81)))
    }

    /// The links.
    pub fn links(&self) -> &[LinkMass<T>; 3] {
        &self.links
    }

    /// The gravity vector in the world (m/s²).
    pub fn gravity(&self) -> &Vector3<T> {
        &self.g
    }

    /// Potential energy `U(q) = −Σ_i m_i gᵀ c_i(q)` (J), `c_i` the world COM
    /// of link `i`; zero at the world origin. Errors: [`ArmError::NonFinite`]
    /// `("q")`, or `("potential")` on overflow.
    pub fn potential(&self, arm: &Arm3<T>, q: &Vector3<T>) -> Result<T, ArmError> {
        check_q(q)?;
        let f =
            arm.kinematics()
                .to_dh()
                .frames(q, arm.base_rotation(), &arm.base().translation.vector);
        let mut u = T::zero();
        for (i, l) in self.links.iter().enumerate() {
            let com = f.link_origin[i] + f.link_rot[i] * l.com;
            u -= l.mass * self.g.dot(&com);
        }
        if !u.finite() {
            return Err(ArmError::NonFinite("potential"));
        }
        Ok(u)
    }

    /// Gravity torques `τ_g(q) = ∂U/∂q = −Σ_i m_i J_ci(q)ᵀ g` (N·m for a
    /// revolute joint, N for a prismatic one).
    ///
    /// Sign: `τ_g` is what the actuators must apply to hold the arm still
    /// (gravity compensation); the rigid-body model reads
    /// `M(q) q̈ + C(q, q̇) q̇ + τ_g(q) = τ`. Per joint `j`, with `M_j = Σ_{i≥j} m_i`
    /// and `S_j = Σ_{i≥j} m_i c_i`: revolute `τ_j = −z_j · ((S_j − M_j o_j) × g)`,
    /// prismatic `τ_j = −M_j z_j · g`. Uses the general DH frames.
    /// Errors: [`ArmError::NonFinite`]`("q")`, or `("torques")` when a
    /// finite `q` gave a non-finite torque (an overflow: absurd joint
    /// values, masses or gravity).
    pub fn torques(&self, arm: &Arm3<T>, q: &Vector3<T>) -> Result<Vector3<T>, ArmError> {
        check_q(q)?;
        let chain = arm.kinematics().to_dh();
        let f = chain.frames(q, arm.base_rotation(), &arm.base().translation.vector);
        let kinds = chain.kinds();
        let mut tau = Vector3::zeros();
        let mut mass = T::zero();
        let mut moment = Vector3::zeros();
        for i in (0..3).rev() {
            let l = &self.links[i];
            mass += l.mass;
            moment += (f.link_origin[i] + f.link_rot[i] * l.com) * l.mass;
            let z = f.axis[i];
            tau[i] = match kinds[i] {
                JointKind::Revolute => -z.dot(&(moment - f.axis_origin[i] * mass).cross(&self.g)),
                JointKind::Prismatic => -mass * z.dot(&self.g),
            };
        }
        if !tau.iter().all(|x: &T| x.finite()) {
            return Err(ArmError::NonFinite("torques"));
        }
        Ok(tau)
    }
}

fn check_q<T: Real>(q: &Vector3<T>) -> Result<(), ArmError> {
    if q.iter().all(|x| x.finite()) {
        Ok(())
    } else {
        Err(ArmError::NonFinite("q"))
    }
}
