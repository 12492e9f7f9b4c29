//! The loop's parameters, set through [`HitlBuilder`](super::HitlBuilder)
//! and validated once when it builds.

use crate::arm::RateOptions;
use crate::formation::VelocityLimit;
use crate::math::Real;

use super::HitlError;

/// The validated parameters of a [`Hitl`](super::Hitl): the coupling and
/// the checks of the readings. Read-only; set them on the
/// [`HitlBuilder`](super::HitlBuilder) (whose methods have the same names).
///
/// `hitl` below is the loop of the [`Hitl`](super::Hitl) example: three
/// Cartesian gantries at the origin (`p = (q3, q2, q1)`, m), the triangle
/// `x0` under law (6), with the builder's defaults:
///
/// ```
/// # use hitl_formation::arm::CartesianDims;
/// # use hitl_formation::nalgebra::{Isometry3, Vector3};
/// # use hitl_formation::prelude::*;
/// # let gantry = Arm3::try_new(
/// #     Kinematics::Cartesian(CartesianDims { offset: Vector3::zeros() }),
/// #     Isometry3::identity(),
/// #     JointLimits::unbounded(),
/// # )?;
/// # let x0 = [Vector3::zeros(), Vector3::new(0.3, 0.0, 0.0), Vector3::new(0.0, 0.3, 0.0)];
/// # let shape = Formation::from_reference(Graph::triangle()?, &x0)?;
/// # let law = GradientLaw::uniform(shape, 1.0)?.with_leaders(&[0])?;
/// # let imp = Impedance::builder(1e-3, 200.0).stiffness_diagonal(Vector3::repeat(100.0)).build()?;
/// # let hitl = Hitl::<f64, _, 3, 3>::builder(law, gantry, &[gantry, gantry], imp).build()?;
/// let p = hitl.params();
/// assert_eq!(p.period(), 1e-3); // the impedance's (s)
/// assert_eq!(p.leak(), 0.0); // no leak (1/s)
/// assert_eq!(p.speed_limit(), None);
/// assert_eq!(p.max_age(), 10); // ticks
/// assert!((p.max_master_step() - 5.0 * 1e-3).abs() < 1e-15); // 5 m/s · T (m)
/// assert!((p.max_follower_step() - 5.0 * 1e-3).abs() < 1e-15);
/// assert_eq!(p.freeze_ticks(), 50);
/// # Ok::<(), hitl_formation::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(bound(
        serialize = "T: crate::Real + serde::Serialize",
        deserialize = "T: crate::Real + serde::Deserialize<'de>"
    )),
    serde(
        try_from = "crate::config::RawHitlParams<T>",
        into = "crate::config::RawHitlParams<T>"
    )
)]
pub struct HitlParams<T: Real> {
    pub(super) period: T,
    pub(super) leak: T,
    pub(super) speed: Option<VelocityLimit<T>>,
    pub(super) rate: RateOptions<T>,
    pub(super) max_age: u32,
    pub(super) max_master_step2: T,
    pub(super) max_master_step: T,
    pub(super) max_follower_step: T,
    pub(super) max_follower_step2: T,
    pub(super) freeze_ticks: u32,
}

impl<T: Real> HitlParams<T> {
    /// The tick period `T` (s), `> 0`.
    pub fn period(&self) -> T {
        self.period
    }

    /// The leak `k_c ≥ 0` (1/s) of the master reference towards the hand.
    pub fn leak(&self) -> T {
        self.leak
    }

    /// The norm limit on the followers' task velocities (m/s), if any.
    pub fn speed_limit(&self) -> Option<T> {
        self.speed.map(|s| s.v_max())
    }

    /// The followers' resolved-rate damping options.
    pub fn rate(&self) -> RateOptions<T> {
        self.rate
    }

    /// Readings older than this many ticks are stale.
    pub fn max_age(&self) -> u32 {
        self.max_age
    }

    /// The largest plausible hand motion in one tick (m).
    pub fn max_master_step(&self) -> T {
        self.max_master_step
    }

    /// The largest plausible motion of a follower's end-effector between
    /// two successive fresh readings (m).
    pub fn max_follower_step(&self) -> T {
        self.max_follower_step
    }

    /// Ticks of bit-identical master joint positions with non-zero reported
    /// rates that make a freeze; 0 when the check is off.
    pub fn freeze_ticks(&self) -> u32 {
        self.freeze_ticks
    }
}

/// The parameters as the builder holds them before validation; `None`
/// stands for the default that depends on the period.
#[derive(Clone, Copy, Debug)]
pub(super) struct RawParams<T> {
    pub period: Option<T>,
    pub leak: T,
    pub speed_limit: Option<T>,
    pub rate: RateOptions<T>,
    pub max_age: u32,
    pub max_master_step: Option<T>,
    pub max_follower_step: Option<T>,
    pub freeze_ticks: u32,
}

impl<T: Real> RawParams<T> {
    /// The defaults: no leak, no speed limit, the default resolved-rate
    /// damping, readings stale after 10 ticks, jumps above `5 m/s · T`, a
    /// freeze after 50 ticks.
    pub fn new() -> Self {
        Self {
            period: None,
            leak: T::zero(),
            speed_limit: None,
            rate: RateOptions::default(),
            max_age: 10,
            max_master_step: None,
            max_follower_step: None,
            freeze_ticks: 50,
        }
    }

    /// Takes every parameter of a built loop.
    pub fn from_params(p: &HitlParams<T>) -> Self {
        Self {
            period: Some(p.period),
            leak: p.leak,
            speed_limit: p.speed_limit(),
            rate: p.rate,
            max_age: p.max_age,
            max_master_step: Some(p.max_master_step),
            max_follower_step: Some(p.max_follower_step),
            freeze_ticks: p.freeze_ticks,
        }
    }

    /// Validates every parameter, in the order of the struct; `default_period`
    /// is the impedance's, used when no period was set.
    pub fn validate(&self, default_period: T) -> Result<HitlParams<T>, HitlError> {
        let period = positive("period", self.period.unwrap_or(default_period))?;
        // The loop divides by its period (the rates, the certificate's
        // sampled model): a period so small that `1/T` overflows is out of
        // range, not a period the certificate could judge.
        if !(T::one() / period).finite() {
            return Err(HitlError::OutOfRange("period"));
        }
        let leak = finite("leak", self.leak)?;
        if leak < T::zero() {
            return Err(HitlError::Negative("leak"));
        }
        let five_metres_per_second = period * T::of_f64(5.0);
        let max_master_step = self.max_master_step.unwrap_or(five_metres_per_second);
        let max_master_step2 = square("max_master_step", max_master_step)?;
        let max_follower_step = self.max_follower_step.unwrap_or(five_metres_per_second);
        let max_follower_step2 = square("max_follower_step", max_follower_step)?;
        positive("rate.sigma0", self.rate.sigma0)?;
        positive("rate.lambda_max", self.rate.lambda_max)?;
        let speed = match self.speed_limit {
            Some(v) => {
                square("speed_limit", v)?;
                let limit = VelocityLimit::try_new(v);
                Some(limit.map_err(|_| HitlError::OutOfRange("speed_limit"))?)
            }
            None => None,
        };
        Ok(HitlParams {
            period,
            leak,
            speed,
            rate: self.rate,
            max_age: self.max_age,
            max_master_step,
            max_master_step2,
            max_follower_step,
            max_follower_step2,
            freeze_ticks: self.freeze_ticks,
        })
    }
}

fn finite<T: Real>(name: &'static str, x: T) -> Result<T, HitlError> {
    if x.finite() {
        Ok(x)
    } else {
        Err(HitlError::NonFinite(name))
    }
}

fn positive<T: Real>(name: &'static str, x: T) -> Result<T, HitlError> {
    if finite(name, x)? > T::zero() {
        Ok(x)
    } else {
        Err(HitlError::NotPositive(name))
    }
}

/// `x > 0` with a finite square, which the tick compares squared lengths
/// against: the square.
fn square<T: Real>(name: &'static str, x: T) -> Result<T, HitlError> {
    let x2 = positive(name, x)? * x;
    if x2.finite() {
        Ok(x2)
    } else {
        Err(HitlError::OutOfRange(name))
    }
}

/// A file's parameters pass the builder's checks, in the builder's order.
#[cfg(feature = "serde")]
impl<T: Real> TryFrom<crate::config::RawHitlParams<T>> for HitlParams<T> {
    type Error = HitlError;
    fn try_from(r: crate::config::RawHitlParams<T>) -> Result<Self, HitlError> {
        RawParams {
            period: Some(r.period),
            leak: r.leak,
            speed_limit: r.speed_limit,
            rate: r.rate,
            max_age: r.max_age,
            max_master_step: r.max_master_step,
            max_follower_step: r.max_follower_step,
            freeze_ticks: r.freeze_ticks,
        }
        .validate(r.period)
    }
}
