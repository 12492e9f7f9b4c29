//! A human hand as a mass–spring–damper toward the intention
//! (`docs/design.md#the-simulated-human`).

use nalgebra::Vector3;

use hitl_formation::Real;

use crate::error::{SimError, positive};

/// The simulated human arm/hand holding the master's handle.
///
/// ```text
/// m_h p̈ = K_h (x_des − p) + B_h (ẋ_des − ṗ) + F
/// ```
///
/// `p` is the hand (= master end-effector) position (m), `x_des` the
/// intention (m), `F` the haptic force the master applies to the hand (N,
/// positive along the force). Typical values for a human arm: `m_h` 1–2 kg,
/// `K_h` 100–1000 N/m, `B_h` 5–20 N·s/m. A stiff hand ignores the haptic
/// force; a compliant one yields to it, which is what lets feedback matter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HumanHand<T: Real> {
    mass: T,
    stiffness: T,
    damping: T,
}

/// Position (m) and velocity (m/s) of the hand.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct HumanHandState<T: Real> {
    /// Position `p` (m).
    pub position: Vector3<T>,
    /// Velocity `ṗ` (m/s).
    pub velocity: Vector3<T>,
}

impl<T: Real> HumanHand<T> {
    /// A hand of mass `m_h` (kg), stiffness `K_h` (N/m) and damping `B_h`
    /// (N·s/m), all positive and finite.
    ///
    /// # Errors
    /// [`SimError::NonFinite`] or [`SimError::NonPositive`] naming the
    /// parameter.
    pub fn try_new(mass: T, stiffness: T, damping: T) -> Result<Self, SimError> {
        positive(mass, "mass")?;
        positive(stiffness, "stiffness")?;
        positive(damping, "damping")?;
        Ok(Self {
            mass,
            stiffness,
            damping,
        })
    }

    /// `p̈` (m/s²) at the given state, intention and haptic force.
    #[inline]
    pub fn acceleration(
        &self,
        s: &HumanHandState<T>,
        x_des: &Vector3<T>,
        v_des: &Vector3<T>,
        force: &Vector3<T>,
    ) -> Vector3<T> {
        ((x_des - s.position) * self.stiffness + (v_des - s.velocity) * self.damping + force)
            / self.mass
    }

    /// One semi-implicit (symplectic) Euler step of `dt` seconds with the
    /// force held constant over the step (zero-order hold, as a sampled
    /// haptic loop applies it): `v⁺ = v + dt·p̈`, `p⁺ = p + dt·v⁺`.
    pub fn step(
        &self,
        s: &HumanHandState<T>,
        dt: T,
        x_des: &Vector3<T>,
        v_des: &Vector3<T>,
        force: &Vector3<T>,
    ) -> HumanHandState<T> {
        let velocity = s.velocity + self.acceleration(s, x_des, v_des, force) * dt;
        HumanHandState {
            position: s.position + velocity * dt,
            velocity,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settles_where_force_balances_spring() {
        let h = HumanHand::try_new(1.5f64, 400.0, 15.0).unwrap();
        let mut s = HumanHandState::default();
        let f = Vector3::new(4.0, 0.0, 0.0);
        for _ in 0..20_000 {
            s = h.step(&s, 1e-3, &Vector3::zeros(), &Vector3::zeros(), &f);
        }
        // K_h p = F at rest: p = 1 cm.
        assert!((s.position.x - 0.01).abs() < 1e-9);
    }

    #[test]
    fn validates() {
        assert_eq!(
            HumanHand::try_new(0.0f32, 1.0, 1.0),
            Err(SimError::NonPositive {
                name: "mass",
                value: 0.0
            })
        );
        assert_eq!(
            HumanHand::try_new(1.0f32, f32::NAN, 1.0),
            Err(SimError::NonFinite("stiffness"))
        );
    }
}
