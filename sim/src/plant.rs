//! Follower arm plant: joint-rate saturation and first-order actuator lag.

use nalgebra::Vector3;

use hitl_formation::Real;

use crate::error::{SimError, non_negative, positive};

/// A velocity-controlled 3-joint arm with the "dynamic effects" the paper
/// blames for formation breakups (§II): each joint's rate follows the
/// commanded rate through a first-order lag of time constant `τ_a` (s),
/// after the command is clamped to the joint's rate limit `q̇_max` (rad/s or
/// m/s for prismatic joints):
///
/// ```text
/// τ_a q̈ = sat(q̇_cmd) − q̇,   sat clamps each joint to [−q̇_max, q̇_max]
/// ```
///
/// Real drives saturate joint by joint, so the clamp here does not keep the
/// command's direction (the controller's own limiter does; see the arm
/// module's resolved rate).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointRatePlant<T: Real> {
    rate_limit: Vector3<T>,
    lag: T,
}

/// Joint positions and rates of a [`JointRatePlant`].
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct JointState<T: Real> {
    /// Joint positions `q` (rad or m).
    pub q: Vector3<T>,
    /// Joint rates `q̇` (rad/s or m/s).
    pub qd: Vector3<T>,
}

impl<T: Real> JointRatePlant<T> {
    /// A plant with per-joint rate limits `q̇_max > 0` and lag `τ_a ≥ 0` (s;
    /// zero for none). An infinite rate limit means no saturation.
    ///
    /// # Errors
    /// [`SimError`] naming the parameter.
    pub fn try_new(rate_limit: Vector3<T>, lag: T) -> Result<Self, SimError> {
        for &l in rate_limit.iter() {
            if l.partial_cmp(&T::zero()).is_none() {
                return Err(SimError::NonFinite("rate_limit"));
            }
            if l <= T::zero() {
                return Err(SimError::NonPositive {
                    name: "rate_limit",
                    value: l.as_f64(),
                });
            }
        }
        non_negative(lag, "lag")?;
        Ok(Self { rate_limit, lag })
    }

    /// One step of `dt` seconds with the command held: the lag is
    /// discretised exactly, `q̇⁺ = q̇ + (1 − e^{−dt/τ_a}) (sat(q̇_cmd) − q̇)`,
    /// then `q⁺ = q + dt·q̇⁺`. A non-finite command is treated as zero.
    ///
    /// # Errors
    /// [`SimError::NonPositive`] for a step that is not positive.
    pub fn step(
        &self,
        s: &JointState<T>,
        dt: T,
        qd_cmd: &Vector3<T>,
    ) -> Result<JointState<T>, SimError> {
        positive(dt, "dt")?;
        let target = Vector3::from_fn(|i, _| {
            let c = qd_cmd[i];
            let c = if c.finite() { c } else { T::zero() };
            c.max(-self.rate_limit[i]).min(self.rate_limit[i])
        });
        let alpha = if self.lag > T::zero() {
            T::one() - (-dt / self.lag).exp()
        } else {
            T::one()
        };
        let qd = s.qd + (target - s.qd) * alpha;
        Ok(JointState {
            q: s.q + qd * dt,
            qd,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lag_reaches_63_percent_after_one_time_constant() {
        let p = JointRatePlant::try_new(Vector3::repeat(10.0f64), 0.05).unwrap();
        let mut s = JointState::default();
        for _ in 0..50 {
            s = p.step(&s, 1e-3, &Vector3::new(1.0, 0.0, 0.0)).unwrap();
        }
        assert!((s.qd.x - (1.0 - (-1.0f64).exp())).abs() < 1e-9);
    }

    #[test]
    fn saturates_per_joint() {
        let p = JointRatePlant::try_new(Vector3::new(1.0f32, 2.0, f32::INFINITY), 0.0).unwrap();
        let s = p
            .step(&JointState::default(), 0.1, &Vector3::new(5.0, -5.0, 50.0))
            .unwrap();
        assert_eq!(s.qd, Vector3::new(1.0, -2.0, 50.0));
        let s = p
            .step(
                &JointState::default(),
                0.1,
                &Vector3::new(f32::NAN, 0.0, 0.0),
            )
            .unwrap();
        assert_eq!(s.qd.x, 0.0);
    }

    #[test]
    fn validates() {
        assert_eq!(
            JointRatePlant::try_new(Vector3::new(1.0f64, 0.0, 1.0), 0.0),
            Err(SimError::NonPositive {
                name: "rate_limit",
                value: 0.0
            })
        );
        assert_eq!(
            JointRatePlant::try_new(Vector3::repeat(1.0f64), -1.0),
            Err(SimError::Negative {
                name: "lag",
                value: -1.0
            })
        );
        let p = JointRatePlant::try_new(Vector3::repeat(1.0f64), 0.0).unwrap();
        assert_eq!(
            p.step(&JointState::default(), 0.0, &Vector3::zeros()),
            Err(SimError::NonPositive {
                name: "dt",
                value: 0.0
            })
        );
    }
}
