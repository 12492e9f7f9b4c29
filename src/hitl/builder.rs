//! [`HitlBuilder`]: the one way to make a [`Hitl`], validated once.

use heapless::Vec;

use crate::arm::{Arm3, GravityModel, RateOptions};
use crate::formation::{Formation, FormationLaw, LawError};
use crate::impedance::Impedance;
use crate::math::Real;

use super::params::RawParams;
use super::{Hitl, HitlError, HitlParams};

/// Builds a [`Hitl`] from its law, arms and impedance, with optional
/// parameters; made by [`Hitl::builder`]. Nothing is checked before
/// [`build`](Self::build), which checks everything once.
///
/// Defaults: the tick period of the impedance, no gravity compensation, no
/// leak, no speed limit, the default resolved-rate damping
/// ([`RateOptions::default`]), readings stale after 10 ticks, master and
/// follower jumps above `5 m/s · T`, a freeze after 50 ticks.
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
/// use hitl_formation::hitl::HitlError;
///
/// // The impedance runs at 1 ms: a 2 ms tick would filter at the wrong rate.
/// let r = Hitl::<f64, _, 3, 3>::builder(law, gantry, &[gantry, gantry], imp)
///     .period(2e-3)
///     .build();
/// assert_eq!(r.err(), Some(HitlError::PeriodMismatch("impedance")));
/// # Ok::<(), hitl_formation::Error>(())
/// ```
#[derive(Clone, Debug)]
#[must_use = "a builder does nothing until `build`"]
pub struct HitlBuilder<'a, T: Real, L, const N: usize, const E: usize> {
    law: L,
    master: Arm3<T>,
    followers: &'a [Arm3<T>],
    impedance: Impedance<T>,
    gravity: Option<GravityModel<T>>,
    params: RawParams<T>,
    unstable_allowed: bool,
}

impl<'a, T, L, const N: usize, const E: usize> HitlBuilder<'a, T, L, N, E>
where
    T: Real,
    L: FormationLaw<T, 3> + AsRef<Formation<T, N, E>>,
{
    /// The builder of [`Hitl::builder`], with every option at its default.
    pub(super) fn new(
        law: L,
        master: Arm3<T>,
        followers: &'a [Arm3<T>],
        impedance: Impedance<T>,
    ) -> Self {
        Self {
            law,
            master,
            followers,
            impedance,
            gravity: None,
            params: RawParams::new(),
            unstable_allowed: false,
        }
    }

    /// The tick period `T` (s), `> 0`; by default the impedance's. The
    /// impedance's and the law's rate filter's periods must match it.
    pub fn period(mut self, period: T) -> Self {
        self.params.period = Some(period);
        self
    }

    /// Gravity compensation of the master: `g(q_m)` is added to the haptic
    /// torques.
    pub fn gravity(mut self, model: GravityModel<T>) -> Self {
        self.gravity = Some(model);
        self
    }

    /// The leak `k_c ≥ 0` (1/s) of the master reference towards the hand.
    pub fn leak(mut self, k_c: T) -> Self {
        self.params.leak = k_c;
        self
    }

    /// A norm limit `v_max > 0` (m/s) on the followers' task velocities
    /// (direction kept).
    pub fn speed_limit(mut self, v_max: T) -> Self {
        self.params.speed_limit = Some(v_max);
        self
    }

    /// The followers' resolved-rate damping (`σ0`, `λ_max` finite, `> 0`).
    pub fn rate(mut self, rate: RateOptions<T>) -> Self {
        self.params.rate = rate;
        self
    }

    /// Readings older than `ticks` ticks are stale.
    pub fn max_age(mut self, ticks: u32) -> Self {
        self.params.max_age = ticks;
        self
    }

    /// The largest plausible hand motion in one tick (m), `> 0`, its square
    /// finite: a larger one is a [`MasterJump`](super::HitlFault::MasterJump).
    pub fn max_master_step(mut self, metres: T) -> Self {
        self.params.max_master_step = Some(metres);
        self
    }

    /// The largest plausible motion of a follower's end-effector between
    /// two successive fresh readings (m), `> 0`, its square finite: a
    /// reading beyond it is not used (the follower holds and is flagged in
    /// [`HitlFlags::jumped`](super::HitlFlags::jumped)). The default
    /// assumes a new sample every tick; for a sensor slower than the loop,
    /// whose samples repeat, allow the motion of one sensor period.
    pub fn max_follower_step(mut self, metres: T) -> Self {
        self.params.max_follower_step = Some(metres);
        self
    }

    /// Ticks of bit-identical master joint positions, with non-zero
    /// reported rates, that make a freeze; 0 disables the check.
    pub fn freeze_ticks(mut self, ticks: u32) -> Self {
        self.params.freeze_ticks = ticks;
        self
    }

    /// Opts out of the stability check of [`build`](Self::build): the loop
    /// is built even when the law's sampled loop is unstable at the tick
    /// period. For studying instability on a simulated plant, never for
    /// driving arms.
    pub fn allow_unstable(mut self) -> Self {
        self.unstable_allowed = true;
        self
    }

    /// Every parameter at once, from another loop's
    /// [`Hitl::params`](super::Hitl::params) (later calls override them).
    pub fn params(mut self, params: &HitlParams<T>) -> Self {
        self.params = RawParams::from_params(params);
        self
    }

    /// The loop, or what does not fit, checked in this order: the agent
    /// count, the leaders, the follower count, each parameter (in the order
    /// of the methods above, `rate` after `max_follower_step` and
    /// `speed_limit` last), then the sample periods of the impedance and of
    /// the law, then the law's sampled loop at the tick period
    /// ([`FormationLaw::check_sampled`]: the followers as single
    /// integrators, the master held still), unless
    /// [`allow_unstable`](Self::allow_unstable).
    ///
    /// # Errors
    /// [`HitlError`] naming what does not fit.
    pub fn build(self) -> Result<Hitl<T, L, N, E>, HitlError> {
        let n = self.law.agent_count();
        let capacity = N.min(64);
        if n > capacity {
            return Err(HitlError::TooManyAgents {
                agents: n,
                capacity,
            });
        }
        // An empty law has no agent 0 to lead it.
        if n == 0 {
            return Err(HitlError::Leaders(0));
        }
        if self.followers.len() + 1 != n {
            return Err(HitlError::FollowerCount {
                expected: n - 1,
                got: self.followers.len(),
            });
        }
        if !self.law.is_leader(0) {
            return Err(HitlError::Leaders(0));
        }
        if let Some(a) = (1..n).find(|&a| self.law.is_leader(a)) {
            return Err(HitlError::Leaders(a));
        }
        let params = self.params.validate(self.impedance.period())?;
        let differs = |t: T| (t - params.period).abs() > params.period * T::of_f64(1e-6);
        if differs(self.impedance.period()) {
            return Err(HitlError::PeriodMismatch("impedance"));
        }
        if self.law.sample_period().is_some_and(differs) {
            return Err(HitlError::PeriodMismatch("law"));
        }
        if !self.unstable_allowed {
            self.law.check_sampled(params.period).map_err(|e| match e {
                LawError::Unstable { spectral_radius } => HitlError::Unstable { spectral_radius },
                _ => HitlError::NotPositive("period"),
            })?;
        }
        // `n − 1 < N` arms, checked above.
        let followers = Vec::from_slice(self.followers).map_err(|_| HitlError::TooManyAgents {
            agents: n,
            capacity,
        })?;
        Ok(Hitl {
            law: self.law,
            master: self.master,
            followers,
            impedance: self.impedance,
            gravity: self.gravity,
            params,
        })
    }
}
