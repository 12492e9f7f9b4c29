//! The leader's intention of the paper's §IV: `x_des(t) = x_offs + A ∘ sin(ω t + φ)`.

use nalgebra::Vector3;

use hitl_formation::Real;

use crate::error::{SimError, finite_vec};

/// A per-axis sinusoid `x_des(t) = x_offs + A ∘ sin(ω ∘ t + φ)` (m), the
/// human leader's intended position in the paper's experiment (`∘` is the
/// element-wise product; `ω` in rad/s, `φ` in rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sinusoid<T: Real> {
    offset: Vector3<T>,
    amplitude: Vector3<T>,
    omega: Vector3<T>,
    phase: Vector3<T>,
}

impl<T: Real> Sinusoid<T> {
    /// A sinusoid with offset `x_offs` (m), amplitude `A` (m), angular
    /// frequency `ω` (rad/s) and phase `φ` (rad), per axis.
    ///
    /// # Errors
    /// [`SimError::NonFinite`] naming the first non-finite vector.
    pub fn try_new(
        offset: Vector3<T>,
        amplitude: Vector3<T>,
        omega: Vector3<T>,
        phase: Vector3<T>,
    ) -> Result<Self, SimError> {
        finite_vec(&offset, "offset")?;
        finite_vec(&amplitude, "amplitude")?;
        finite_vec(&omega, "omega")?;
        finite_vec(&phase, "phase")?;
        Ok(Self {
            offset,
            amplitude,
            omega,
            phase,
        })
    }

    /// A motionless leader at `offset`.
    pub fn at_rest(offset: Vector3<T>) -> Result<Self, SimError> {
        Self::try_new(offset, Vector3::zeros(), Vector3::zeros(), Vector3::zeros())
    }

    /// `x_des(t)` (m).
    pub fn position(&self, t: T) -> Vector3<T> {
        Vector3::from_fn(|i, _| {
            self.offset[i] + self.amplitude[i] * (self.omega[i] * t + self.phase[i]).sin()
        })
    }

    /// `ẋ_des(t) = A ∘ ω ∘ cos(ω t + φ)` (m/s).
    pub fn velocity(&self, t: T) -> Vector3<T> {
        Vector3::from_fn(|i, _| {
            self.amplitude[i] * self.omega[i] * (self.omega[i] * t + self.phase[i]).cos()
        })
    }

    /// `ẍ_des(t) = −A ∘ ω² ∘ sin(ω t + φ)` (m/s²).
    pub fn acceleration(&self, t: T) -> Vector3<T> {
        Vector3::from_fn(|i, _| {
            -self.amplitude[i]
                * self.omega[i]
                * self.omega[i]
                * (self.omega[i] * t + self.phase[i]).sin()
        })
    }

    /// The offset `x_offs` (m).
    pub fn offset(&self) -> Vector3<T> {
        self.offset
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_finite_differences() {
        let s = Sinusoid::try_new(
            Vector3::new(0.1, 0.2, 0.3),
            Vector3::new(0.05, 0.02, 0.0),
            Vector3::new(1.0, 2.0, 3.0),
            Vector3::new(0.0, 0.5, 0.0),
        )
        .unwrap();
        let (t, h) = (0.7f64, 1e-6);
        let fd_v = (s.position(t + h) - s.position(t - h)) / (2.0 * h);
        let fd_a = (s.velocity(t + h) - s.velocity(t - h)) / (2.0 * h);
        assert!((fd_v - s.velocity(t)).norm() < 1e-8);
        assert!((fd_a - s.acceleration(t)).norm() < 1e-7);
        assert_eq!(s.position(0.0).x, 0.1);
    }

    #[test]
    fn rejects_non_finite() {
        let z = Vector3::<f32>::zeros();
        assert_eq!(
            Sinusoid::try_new(z, Vector3::new(f32::NAN, 0.0, 0.0), z, z),
            Err(SimError::NonFinite("amplitude"))
        );
    }
}
