//! The paper's experiment (§IV) as a closed-loop simulation: a human leads
//! two follower arms in a triangle through a passive master arm.
//!
//! The whole loop runs at the tick period `dt`:
//!
//! 1. The human's intention is the sinusoid `x_des(t) = x_offs + A ∘ sin(ω t)`;
//!    the hand is a [`HumanHand`] (mass–spring–damper towards `x_des`) that
//!    holds the master's handle, so the master's end-effector is the hand.
//! 2. The master is passive and weightless here (no gravity compensation is
//!    needed): its joints follow the hand by analytic inverse kinematics
//!    (the branch nearest the last one), `q̇_m = J_m⁻¹ ṗ`.
//! 3. [`Hitl::tick`](hitl_formation::hitl::Hitl::tick) computes the
//!    followers' joint-rate commands and the master torques `τ`. With feedback on, the force the torques exert on
//!    the hand, `F = J_m⁻ᵀ τ`, pushes it; with feedback off the hand feels
//!    nothing.
//! 4. Each follower is a [`JointRatePlant`]: joint-rate saturation and a
//!    first-order actuator lag, the "dynamic effects" of the paper.
//!
//! The error of a follower is its position against the prescribed shape
//! placed at the leader: `x_i − (x_h + (p*_i − p*_0))` by translation only,
//! and with the best-fitting rotation about the leader too (a distance-based
//! law does not fix the orientation), beside the distance errors
//! `|z_k| − d_k`, which are blind to rotation.

use hitl_formation::Real;
use hitl_formation::formation::{Formation, FormationLaw};
use hitl_formation::hitl::{HitlFlags, HitlOutput};
use hitl_workloads::PaperConfig;
use nalgebra::{Matrix3, Vector3};

use crate::run::{Bodies, Models, steps, tick};
use crate::{SimError, WindowedStats, best_fit_rotation};

/// Which formation law the followers run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LawKind {
    /// The gradient law (6).
    Gradient,
    /// The modified law (9), `ė` from a filtered backward difference.
    Modified,
}

/// The parameters of one run. [`PaperScenario::paper`] gives the documented
/// defaults; every field can be changed for sweeps.
///
/// With the `serde` feature a scenario reads from a file (the paper's is
/// `examples/configs/paper.toml`), checked by the models a run builds:
/// `control` is the [`PaperConfig`],
/// checked by building its loops; `law` and `feedback` are not in the
/// file, since each run chooses them (a file reads as the modified law
/// without feedback).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        bound(
            serialize = "T: Real + serde::Serialize",
            deserialize = "T: Real + serde::Deserialize<'de>"
        ),
        try_from = "Unchecked<T>",
        into = "Unchecked<T>"
    )
)]
pub struct PaperScenario<T: Real> {
    /// The followers' law.
    pub law: LawKind,
    /// Whether the haptic force reaches the hand (Fig. 11) or not (Figs. 5–10).
    pub feedback: bool,
    /// The control side: arms, shape, gains, impedance and HITL parameters.
    /// Its `period` is the tick period and the integration step (s), its
    /// `offset` the leader's offset `x_offs` (m), its `joint_rate_limit`
    /// the followers' plant saturation too (rad/s).
    pub config: PaperConfig<T>,
    /// Simulated time (s).
    pub duration: T,
    /// End of the first window (s); the later window runs to the end.
    pub first_end: T,
    /// Length of the periodic window at the end of the run (s): a whole
    /// number of the leader's periods, so that its statistics are those of
    /// the periodic steady state. A run shorter than it has the whole run
    /// as its periodic window.
    pub periodic_window: T,
    /// The leader stops (its intention holds still) from this time on (s).
    pub rest_after: Option<T>,
    /// Leader amplitude `A` (m).
    pub amplitude: Vector3<T>,
    /// Leader angular frequency `ω` (rad/s).
    pub omega: Vector3<T>,
    /// Follower actuator lag `τ_a` (s).
    pub actuator_lag: T,
    /// Hand mass (kg), stiffness (N/m), damping (N·s/m).
    pub hand: (T, T, T),
}

/// A [`PaperScenario`] as a file holds it, before the models have checked
/// it: every field but the run's choices, `law` and `feedback`.
#[cfg(feature = "serde")]
#[derive(Clone, Copy, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Unchecked<T: Real> {
    control: PaperConfig<T>,
    duration: T,
    first_end: T,
    periodic_window: T,
    #[serde(default)]
    rest_after: Option<T>,
    amplitude: Vector3<T>,
    omega: Vector3<T>,
    actuator_lag: T,
    hand: (T, T, T),
}

#[cfg(feature = "serde")]
impl<T: Real> From<PaperScenario<T>> for Unchecked<T> {
    fn from(s: PaperScenario<T>) -> Self {
        Self {
            control: s.config,
            duration: s.duration,
            first_end: s.first_end,
            periodic_window: s.periodic_window,
            rest_after: s.rest_after,
            amplitude: s.amplitude,
            omega: s.omega,
            actuator_lag: s.actuator_lag,
            hand: s.hand,
        }
    }
}

/// One validation path: the models and the windows a run builds first
/// (the `control` part was checked by building its loops). A file reads
/// as the modified law without feedback.
#[cfg(feature = "serde")]
impl<T: Real> TryFrom<Unchecked<T>> for PaperScenario<T> {
    type Error = SimError;
    fn try_from(u: Unchecked<T>) -> Result<Self, SimError> {
        let s = Self {
            law: LawKind::Modified,
            feedback: false,
            config: u.control,
            duration: u.duration,
            first_end: u.first_end,
            periodic_window: u.periodic_window,
            rest_after: u.rest_after,
            amplitude: u.amplitude,
            omega: u.omega,
            actuator_lag: u.actuator_lag,
            hand: u.hand,
        };
        Models::new(&s)?;
        Summary::new(&s)?;
        Ok(s)
    }
}

impl<T: Real> PaperScenario<T> {
    /// The documented scenario: the control side is the paper's
    /// configuration ([`PaperConfig::paper`], which documents its values);
    /// the leader moves with `A = (50, 50, 30)` mm, `ω = (1.5, 1.5, 3)` rad/s
    /// for 20 s; the followers' actuators lag by 100 ms behind their
    /// joint-rate limit (the motion constraints are active); the hand is
    /// 1.5 kg, 300 N/m, 10 N·s/m. The first window is the first 5 s; the
    /// periodic window the last `4π/1.5 ≈ 8.38` s, two periods of the
    /// motion (the common period of 1.5 and 3 rad/s is `2π/1.5`), and a
    /// whole number of periods at 0.5, 1.5 and 2 times these frequencies.
    pub fn paper(law: LawKind, feedback: bool) -> Self {
        let f = T::of_f64;
        Self {
            law,
            feedback,
            config: PaperConfig::paper(),
            duration: f(20.0),
            first_end: f(5.0),
            periodic_window: f(4.0 * core::f64::consts::PI / 1.5),
            rest_after: None,
            amplitude: Vector3::new(f(0.05), f(0.05), f(0.03)),
            omega: Vector3::new(f(1.5), f(1.5), f(3.0)),
            actuator_lag: f(0.1),
            hand: (f(1.5), f(300.0), f(10.0)),
        }
    }
}

/// What a run records at each tick (passed to the observer).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample<T: Real> {
    /// Time (s).
    pub t: T,
    /// The human's intention `x_des` (m).
    pub intention: Vector3<T>,
    /// The intention's velocity `ẋ_des` (m/s).
    pub intention_velocity: Vector3<T>,
    /// The hand = master end-effector `x_h` (m).
    pub leader: Vector3<T>,
    /// The hand's velocity `ẋ_h` (m/s).
    pub leader_velocity: Vector3<T>,
    /// The master reference `x_m` (m).
    pub reference: Vector3<T>,
    /// Follower end-effector positions (m).
    pub followers: [Vector3<T>; 2],
    /// Their desired positions: the shape placed at the leader by
    /// translation (m).
    pub desired: [Vector3<T>; 2],
    /// Follower errors against `desired` (m).
    pub error: [Vector3<T>; 2],
    /// Follower errors against the shape placed at the leader with the
    /// best-fitting rotation (m).
    pub error_rotated: [Vector3<T>; 2],
    /// Distance errors `|z_k| − d_k` (m): edges (0,1), (0,2), (1,2).
    pub distance_errors: [T; 3],
    /// The haptic force `F` (N) the master renders.
    pub force: Vector3<T>,
    /// The tick's flags.
    pub flags: HitlFlags,
}

/// Statistics of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Summary<T: Real> {
    /// Per follower, error against the translated shape.
    pub error: [WindowedStats<T>; 2],
    /// Per follower, error against the best-fitting rotated shape.
    pub error_rotated: [WindowedStats<T>; 2],
    /// Distance errors, all three edges in one vector `(e01, e02, e12)`.
    pub distance: WindowedStats<T>,
    /// The haptic force.
    pub force: WindowedStats<T>,
    /// The hand's deviation from the intended path, `x_h − x_des`: what
    /// the feedback costs the human.
    pub hand_deviation: WindowedStats<T>,
    /// The hand's velocity `ẋ_h`: its RMS is the leader's RMS speed.
    pub leader_velocity: WindowedStats<T>,
    /// The intention's velocity `ẋ_des`, the speed the human meant.
    pub intention_velocity: WindowedStats<T>,
    /// `|F|` at the last tick (N).
    pub final_force: T,
    /// Largest `|x_m − x_h|` over the run (m).
    pub peak_reference_offset: T,
    /// Ticks that ended in a fault.
    pub faults: u64,
    /// Ticks in which any follower's rates were scaled to the rate limits.
    pub rate_limited_ticks: u64,
}

impl<T: Real> Summary<T> {
    /// Largest RMS error of the two followers over the first window (m).
    pub fn first_rms(&self) -> T {
        self.error[0].first.rms().max(self.error[1].first.rms())
    }

    /// Largest peak error of the two followers over the first window (m).
    pub fn first_peak(&self) -> T {
        self.error[0].first.peak().max(self.error[1].first.peak())
    }

    /// Largest RMS error of the two followers over the later window (m).
    pub fn later_rms(&self) -> T {
        self.error[0].later.rms().max(self.error[1].later.rms())
    }

    /// Largest peak error of the two followers over the later window (m).
    pub fn later_peak(&self) -> T {
        self.error[0].later.peak().max(self.error[1].later.peak())
    }

    /// Largest statistic `f` of the two followers' errors (m).
    pub fn worst(&self, f: impl Fn(&WindowedStats<T>) -> T) -> T {
        f(&self.error[0]).max(f(&self.error[1]))
    }

    /// Largest statistic `f` of the two followers' errors with the
    /// best-fitting rotation (m).
    pub fn worst_rotated(&self, f: impl Fn(&WindowedStats<T>) -> T) -> T {
        f(&self.error_rotated[0]).max(f(&self.error_rotated[1]))
    }

    /// The row of the paper's table (the README's first table), in its
    /// units: the followers' error RMS and peak over the first window and
    /// over the later one (mm), the rotation-fitted (shape) error RMS over
    /// the first window (mm), the peak distance error (mm), and the haptic
    /// force's RMS and peak (N), each the worse of the two followers.
    pub fn paper_row(&self) -> [T; 8] {
        let mm = T::of_f64(1e3);
        [
            self.first_rms() * mm,
            self.first_peak() * mm,
            self.later_rms() * mm,
            self.later_peak() * mm,
            self.worst_rotated(|w| w.first.rms()) * mm,
            self.distance.whole.peak() * mm,
            self.force.whole.rms(),
            self.force.whole.peak(),
        ]
    }

    /// The leader's RMS speed over the intention's over the whole run: below
    /// one when the hand is held back.
    pub fn leader_speed_ratio(&self) -> T {
        self.leader_velocity.whole.rms() / self.intention_velocity.whole.rms()
    }

    /// The fraction of ticks in which a follower's rates were scaled to the
    /// rate limits.
    pub fn rate_limited_fraction(&self) -> T {
        let n = self.force.whole.count().max(1);
        T::of_f64(self.rate_limited_ticks as f64 / n as f64)
    }

    /// Peak distance error over the whole run relative to the edge's length,
    /// the largest over the edges (dimensionless).
    pub fn peak_relative_distance_error(&self, lengths: &[T; 3]) -> T {
        let p = self.distance.whole.peak_axis();
        (0..3).fold(T::zero(), |m, k| m.max(p[k] / lengths[k]))
    }
}

impl<T: Real> Summary<T> {
    /// An empty summary over the scenario's windows.
    fn new(sc: &PaperScenario<T>) -> Result<Self, SimError> {
        let w = WindowedStats::try_new(T::zero(), sc.first_end, sc.duration)?
            .with_periodic_from((sc.duration - sc.periodic_window).max(T::zero()))?;
        Ok(Self {
            error: [w; 2],
            error_rotated: [w; 2],
            distance: w,
            force: w,
            hand_deviation: w,
            leader_velocity: w,
            intention_velocity: w,
            final_force: T::zero(),
            peak_reference_offset: T::zero(),
            faults: 0,
            rate_limited_ticks: 0,
        })
    }

    /// Adds one tick's sample.
    fn push(&mut self, s: &Sample<T>) {
        if s.flags.fault.is_some() {
            self.faults += 1;
        }
        if s.flags.rate_limited != 0 {
            self.rate_limited_ticks += 1;
        }
        for i in 0..2 {
            self.error[i].push(s.t, &s.error[i]);
            self.error_rotated[i].push(s.t, &s.error_rotated[i]);
        }
        let de = s.distance_errors;
        self.distance.push(s.t, &Vector3::new(de[0], de[1], de[2]));
        self.force.push(s.t, &s.force);
        self.hand_deviation.push(s.t, &(s.leader - s.intention));
        self.leader_velocity.push(s.t, &s.leader_velocity);
        self.intention_velocity.push(s.t, &s.intention_velocity);
        self.final_force = s.force.norm();
        self.peak_reference_offset = self
            .peak_reference_offset
            .max((s.reference - s.leader).norm());
    }
}

impl<T: Real> Sample<T> {
    /// The sample of a tick at time `t` (s) with intention `x_des` (m) moving
    /// at `ẋ_des` (m/s), the hand moving at `ẋ_h` (m/s): the
    /// follower errors against the shape placed at the leader, by
    /// translation and with the best-fitting rotation.
    fn of_tick(
        t: T,
        (intention, intention_velocity): (Vector3<T>, Vector3<T>),
        leader_velocity: Vector3<T>,
        out: &HitlOutput<T, 3, 3>,
    ) -> Self {
        let offs = PaperConfig::<T>::shape_offsets();
        let x_h = out.positions[0];
        let xf = [out.positions[1], out.positions[2]];
        let desired = [x_h + offs[0], x_h + offs[1]];
        let error = [xf[0] - desired[0], xf[1] - desired[1]];
        let rot = best_fit_rotation(&offs, &[xf[0] - x_h, xf[1] - x_h]);
        let error_rotated = [xf[0] - (x_h + rot * offs[0]), xf[1] - (x_h + rot * offs[1])];
        Self {
            t,
            intention,
            intention_velocity,
            leader: x_h,
            leader_velocity,
            reference: out.reference,
            followers: xf,
            desired,
            error,
            error_rotated,
            distance_errors: out.distance_errors,
            force: out.force,
            flags: out.flags,
        }
    }
}

impl<T: Real> PaperScenario<T> {
    /// Runs the scenario, calling `observer` after every tick.
    ///
    /// # Errors
    /// [`SimError`] for bad parameters (naming them) or when the master
    /// cannot follow the hand (the intention leaves the workspace).
    pub fn run(&self, observer: impl FnMut(&Sample<T>)) -> Result<Summary<T>, SimError> {
        match self.law {
            LawKind::Gradient => self.run_with(self.config.gradient_law()?, observer),
            LawKind::Modified => self.run_with(self.config.modified_law()?, observer),
        }
    }

    /// The intention's position and velocity at time `t` (s), held still
    /// after [`rest_after`](Self::rest_after).
    fn intention_at(&self, models: &Models<T>, t: T) -> (Vector3<T>, Vector3<T>) {
        let t_int = match self.rest_after {
            Some(tr) if t > tr => tr,
            _ => t,
        };
        let x_des = models.intention.position(t_int);
        let v_des = if self.rest_after.is_some_and(|tr| t > tr) {
            Vector3::zeros()
        } else {
            models.intention.velocity(t)
        };
        (x_des, v_des)
    }

    /// The closed loop with the followers' law `law`: one tick of the loop
    /// per period, observed, then the plants advanced over the period.
    fn run_with<L>(
        &self,
        law: L,
        mut observer: impl FnMut(&Sample<T>),
    ) -> Result<Summary<T>, SimError>
    where
        L: FormationLaw<T, 3> + AsRef<Formation<T, 3, 3>>,
    {
        let hitl = self.config.hitl(law)?;
        let mut state = hitl.new_state();
        let models = Models::new(self)?;
        let mut summary = Summary::new(self)?;
        let mut bodies = Bodies::at_rest(self, hitl.master(), hitl.followers())?;
        let dt = self.config.period;
        for step in 0..=steps(self) {
            let t = T::of_f64(step as f64) * dt;
            let (x_des, v_des) = self.intention_at(&models, t);
            let (out, j_m) = tick(&hitl, &mut state, &mut bodies, t)?;
            let v_h = bodies.hand.velocity;
            let sample = Sample::of_tick(t, (x_des, v_des), v_h, &out);
            summary.push(&sample);
            observer(&sample);
            let force_on_hand = if self.feedback {
                hand_force(&j_m, &out.torque)
            } else {
                Vector3::zeros()
            };
            bodies.hand = models
                .hand
                .step(&bodies.hand, dt, &x_des, &v_des, &force_on_hand);
            for (s, qd) in bodies.followers.iter_mut().zip(&out.follower_rates[1..]) {
                *s = models.plant.step(s, dt, qd)?;
            }
        }
        Ok(summary)
    }
}

/// The Cartesian force the master's joint torques exert on the hand:
/// `F = J⁻ᵀ τ` (virtual work, massless frictionless master); zero at a
/// singular Jacobian.
fn hand_force<T: Real>(j: &Matrix3<T>, tau: &Vector3<T>) -> Vector3<T> {
    j.transpose()
        .try_inverse()
        .map(|jt| jt * tau)
        .unwrap_or_else(Vector3::zeros)
}
