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
//! 3. [`Hitl::tick`] computes the followers' joint-rate commands and the
//!    master torques `τ`. With feedback on, the force the torques exert on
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

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use super::error::SimError;
use super::{
    HumanHand, HumanHandState, JointRatePlant, JointState, Sinusoid, WindowedStats,
    best_fit_rotation,
};
use crate::arm::{Arm3, ElbowDims, JointLimits, Kinematics};
use crate::formation::{
    DifferenceFilter, Formation, FormationLaw, GradientLaw, ModifiedLaw, RateSource,
};
use crate::graph::Graph;
use crate::hitl::{FollowerReading, Hitl, HitlFlags, HitlInput};
use crate::impedance::Impedance;
use crate::math::Real;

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
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperScenario<T: Real> {
    /// The followers' law.
    pub law: LawKind,
    /// Whether the haptic force reaches the hand (Fig. 11) or not (Figs. 5–10).
    pub feedback: bool,
    /// Simulated time (s).
    pub duration: T,
    /// Tick period and integration step (s).
    pub dt: T,
    /// End of the transient window (s); the steady window runs to the end.
    pub transient_end: T,
    /// The leader stops (its intention holds still) from this time on (s).
    pub rest_after: Option<T>,
    /// Leader offset `x_offs` (m, world frame).
    pub offset: Vector3<T>,
    /// Leader amplitude `A` (m).
    pub amplitude: Vector3<T>,
    /// Leader angular frequency `ω` (rad/s).
    pub omega: Vector3<T>,
    /// Gain `δ` of every edge (1/(m²·s)).
    pub delta: T,
    /// Gain `η` of every edge for law (9) (1/m²).
    pub eta: T,
    /// Cutoff of the `ė` difference filter (rad/s).
    pub rate_cutoff: T,
    /// Follower joint-rate limit (rad/s), the same for every joint.
    pub joint_rate_limit: T,
    /// Follower actuator lag `τ_a` (s).
    pub actuator_lag: T,
    /// Hand mass (kg), stiffness (N/m), damping (N·s/m).
    pub hand: (T, T, T),
    /// Impedance stiffness `K` (N/m), damping `D` (N·s/m), mass `M` (kg),
    /// per axis.
    pub impedance: (T, T, T),
    /// Force limit (N).
    pub force_limit: T,
    /// Cutoff of the impedance's difference filters (rad/s).
    pub impedance_cutoff: T,
    /// Leak `k_c` of the master reference (1/s).
    pub leak: T,
}

impl<T: Real> PaperScenario<T> {
    /// The documented scenario: three anthropomorphic arms (shoulder height
    /// 0.1 m, links 0.2 m and 0.2 m) on bases at `(0, 0, 0)`,
    /// `(0.45, −0.25, 0)` and `(0.45, 0.25, 0)`; the master's tip starts at
    /// `x_offs = (0.2, 0, 0.2)` and the followers' at `(0.3, ∓0.12, 0.2)`
    /// (a triangle of sides 0.156, 0.156 and 0.24 m); the leader moves with
    /// `A = (50, 50, 30)` mm, `ω = (1.5, 1.5, 3)` rad/s for 20 s at 1 kHz;
    /// `δ = 200`, `η = 60`, `ė` filter 50 rad/s; joint rates limited to
    /// 0.5 rad/s with a 100 ms lag (the motion constraints are active); hand 1.5 kg, 300 N/m, 10 N·s/m; impedance
    /// `K = 300 N/m`, `D = 3 N·s/m`, `M = 0`, force limit 10 N, filter
    /// 200 rad/s; leak 0.5 /s; transient window the first 5 s.
    pub fn paper(law: LawKind, feedback: bool) -> Self {
        let f = T::of_f64;
        Self {
            law,
            feedback,
            duration: f(20.0),
            dt: f(1e-3),
            transient_end: f(5.0),
            rest_after: None,
            offset: Vector3::new(f(0.2), f(0.0), f(0.2)),
            amplitude: Vector3::new(f(0.05), f(0.05), f(0.03)),
            omega: Vector3::new(f(1.5), f(1.5), f(3.0)),
            delta: f(200.0),
            eta: f(60.0),
            rate_cutoff: f(50.0),
            joint_rate_limit: f(0.5),
            actuator_lag: f(0.1),
            hand: (f(1.5), f(300.0), f(10.0)),
            impedance: (f(300.0), f(3.0), f(0.0)),
            force_limit: f(10.0),
            impedance_cutoff: f(200.0),
            leak: f(0.5),
        }
    }

    /// The follower tip positions of the prescribed shape relative to the
    /// master's, `p*_i − p*_0` (m).
    pub fn shape_offsets() -> [Vector3<T>; 2] {
        let f = T::of_f64;
        [
            Vector3::new(f(0.1), f(-0.12), f(0.0)),
            Vector3::new(f(0.1), f(0.12), f(0.0)),
        ]
    }
}

/// What a run records at each tick (passed to the observer).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample<T: Real> {
    /// Time (s).
    pub t: T,
    /// The human's intention `x_des` (m).
    pub intention: Vector3<T>,
    /// The hand = master end-effector `x_h` (m).
    pub leader: Vector3<T>,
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
    /// Largest transient RMS error of the two followers (m).
    pub fn transient_rms(&self) -> T {
        self.error[0]
            .transient
            .rms()
            .max(self.error[1].transient.rms())
    }

    /// Largest transient peak error of the two followers (m).
    pub fn transient_peak(&self) -> T {
        self.error[0]
            .transient
            .peak()
            .max(self.error[1].transient.peak())
    }

    /// Largest steady RMS error of the two followers (m).
    pub fn steady_rms(&self) -> T {
        self.error[0].steady.rms().max(self.error[1].steady.rms())
    }

    /// Largest steady peak error of the two followers (m).
    pub fn steady_peak(&self) -> T {
        self.error[0].steady.peak().max(self.error[1].steady.peak())
    }
}

/// The physical set-up of the scenario.
pub(crate) struct Rig<T: Real> {
    pub(crate) master: Arm3<T>,
    pub(crate) followers: [Arm3<T>; 2],
    pub(crate) x_ref: [Vector3<T>; 3],
    pub(crate) shape: Formation<T, 3, 3>,
}

pub(crate) fn err<E>(what: &'static str) -> impl Fn(E) -> SimError {
    move |_| SimError::NonFinite(what)
}

fn elbow<T: Real>(base: Vector3<T>, rate: T) -> Result<Arm3<T>, SimError> {
    let f = T::of_f64;
    let inf = T::one() / T::zero();
    let limits = JointLimits::try_new(
        Vector3::repeat(-inf),
        Vector3::repeat(inf),
        Vector3::repeat(rate),
    )
    .map_err(|_| SimError::NonPositive("joint rate limit"))?;
    Arm3::try_new(
        Kinematics::Elbow(ElbowDims {
            d1: f(0.1),
            a2: f(0.2),
            a3: f(0.2),
        }),
        Isometry3::from_parts(Translation3::from(base), UnitQuaternion::identity()),
        limits,
    )
    .map_err(err("arm"))
}

/// The "elbow up" joints nearest which the arms start.
pub(crate) fn elbow_up<T: Real>() -> Vector3<T> {
    Vector3::new(T::zero(), T::of_f64(0.6), T::of_f64(-1.2))
}

impl<T: Real> PaperScenario<T> {
    /// Runs the scenario, calling `observer` after every tick.
    ///
    /// # Errors
    /// [`SimError`] for bad parameters (naming them) or when the master
    /// cannot follow the hand (the intention leaves the workspace).
    pub fn run(&self, observer: impl FnMut(&Sample<T>)) -> Result<Summary<T>, SimError> {
        let Rig {
            master,
            followers,
            x_ref,
            shape,
        } = self.rig()?;
        match self.law {
            LawKind::Gradient => {
                let law = GradientLaw::uniform(shape, self.delta)
                    .and_then(|l| l.with_leaders(&[0]))
                    .map_err(err("delta"))?;
                self.run_with(law, master, followers, x_ref, observer)
            }
            LawKind::Modified => {
                let law = self.modified_law(shape)?;
                self.run_with(law, master, followers, x_ref, observer)
            }
        }
    }

    /// The arms (master, followers) with their bases, the reference tip
    /// positions and the prescribed shape.
    pub(crate) fn rig(&self) -> Result<Rig<T>, SimError> {
        let f = T::of_f64;
        let master = elbow(Vector3::zeros(), f(1e3))?;
        let followers = [
            elbow(
                Vector3::new(f(0.45), f(-0.25), f(0.0)),
                self.joint_rate_limit,
            )?,
            elbow(
                Vector3::new(f(0.45), f(0.25), f(0.0)),
                self.joint_rate_limit,
            )?,
        ];
        let offs = Self::shape_offsets();
        let x_ref = [self.offset, self.offset + offs[0], self.offset + offs[1]];
        let graph = Graph::<3, 3>::triangle().map_err(err("graph"))?;
        let shape = Formation::from_reference(graph, &x_ref).map_err(err("shape"))?;
        Ok(Rig {
            master,
            followers,
            x_ref,
            shape,
        })
    }

    /// Law (9) with the scenario's gains, filtered `ė`, leader 0.
    pub(crate) fn modified_law(
        &self,
        shape: Formation<T, 3, 3>,
    ) -> Result<ModifiedLaw<T, 3, 3>, SimError> {
        let filter =
            DifferenceFilter::try_new(self.dt, self.rate_cutoff).map_err(err("rate_cutoff"))?;
        ModifiedLaw::uniform(shape, self.delta, self.eta, RateSource::Filtered(filter))
            .and_then(|l| l.with_leaders(&[0]))
            .map_err(err("delta or eta"))
    }

    /// The impedance law of the scenario.
    pub(crate) fn impedance_law(&self) -> Result<Impedance<T>, SimError> {
        let (k, d, m) = self.impedance;
        Impedance::builder(self.dt, self.impedance_cutoff)
            .stiffness_diagonal(Vector3::repeat(k))
            .damping_diagonal(Vector3::repeat(d))
            .mass_diagonal(Vector3::repeat(m))
            .force_limit(self.force_limit)
            .build()
            .map_err(err("impedance"))
    }

    /// The HITL loop of the scenario.
    pub(crate) fn hitl<L>(
        &self,
        law: L,
        master: Arm3<T>,
        followers: &[Arm3<T>],
        impedance: Impedance<T>,
    ) -> Result<Hitl<T, L, 3, 3>, SimError>
    where
        L: FormationLaw<T, 3> + AsRef<Formation<T, 3, 3>>,
    {
        Hitl::builder(law, master, followers, impedance)
            .period(self.dt)
            .leak(self.leak)
            // The simulated hand can move fast; keep the jump check generous.
            .max_master_step(T::of_f64(0.05))
            .build()
            .map_err(err("hitl"))
    }

    fn run_with<L>(
        &self,
        law: L,
        master: Arm3<T>,
        followers: [Arm3<T>; 2],
        x_ref: [Vector3<T>; 3],
        mut observer: impl FnMut(&Sample<T>),
    ) -> Result<Summary<T>, SimError>
    where
        L: FormationLaw<T, 3> + AsRef<Formation<T, 3, 3>>,
    {
        let f = T::of_f64;
        let impedance = self.impedance_law()?;
        let hitl = self.hitl(law, master, &followers, impedance)?;
        let mut state = hitl.new_state();

        let intention =
            Sinusoid::try_new(self.offset, self.amplitude, self.omega, Vector3::zeros())?;
        let hand = HumanHand::try_new(self.hand.0, self.hand.1, self.hand.2)?;
        let plant =
            JointRatePlant::try_new(Vector3::repeat(self.joint_rate_limit), self.actuator_lag)?;
        super::error::positive(self.dt, "dt")?;
        super::error::positive(self.duration, "duration")?;
        let mut stats_t = [
            WindowedStats::try_new(T::zero(), self.transient_end, self.duration)?,
            WindowedStats::try_new(T::zero(), self.transient_end, self.duration)?,
        ];
        let mut stats_r = stats_t;
        let mut stats_d = stats_t[0];
        let mut stats_f = stats_t[0];

        // Start at rest on the prescribed shape.
        let mut hand_s = HumanHandState {
            position: self.offset,
            velocity: Vector3::zeros(),
        };
        let mut q_m = master
            .ik_nearest(&hand_s.position, &elbow_up())
            .map_err(|_| SimError::NonFinite("master start outside the workspace"))?;
        let mut fol = [JointState::default(); 2];
        for (i, s) in fol.iter_mut().enumerate() {
            s.q = followers[i]
                .ik_nearest(&x_ref[i + 1], &elbow_up())
                .map_err(|_| SimError::NonFinite("follower start outside the workspace"))?;
        }
        let offs = Self::shape_offsets();

        let steps = (self.duration / self.dt).round().as_f64() as u64;
        let mut summary_faults = 0u64;
        let mut rate_limited_ticks = 0u64;
        let mut peak_offset = T::zero();
        let mut final_force = T::zero();
        for step in 0..=steps {
            let t = f(step as f64) * self.dt;
            let t_int = match self.rest_after {
                Some(tr) if t > tr => tr,
                _ => t,
            };
            let x_des = intention.position(t_int);
            let v_des = if self.rest_after.is_some_and(|tr| t > tr) {
                Vector3::zeros()
            } else {
                intention.velocity(t)
            };

            // The passive master follows the hand.
            q_m = master
                .ik_nearest(&hand_s.position, &q_m)
                .map_err(|_| SimError::NonFinite("hand left the master's workspace"))?;
            let j_m = master.jacobian(&q_m);
            let qd_m = j_m
                .try_inverse()
                .map(|ji| ji * hand_s.velocity)
                .unwrap_or_else(Vector3::zeros);

            let readings = [
                FollowerReading::fresh(fol[0].q),
                FollowerReading::fresh(fol[1].q),
            ];
            let out = hitl.tick(
                &mut state,
                &HitlInput {
                    q_master: q_m,
                    qd_master: qd_m,
                    master_age: 0,
                    followers: &readings,
                },
            );
            if out.flags.fault.is_some() {
                summary_faults += 1;
            }
            if out.flags.rate_limited != 0 {
                rate_limited_ticks += 1;
            }

            // Metrics of this tick.
            let x_h = out.positions[0];
            let xf = [out.positions[1], out.positions[2]];
            let desired = [x_h + offs[0], x_h + offs[1]];
            let error = [xf[0] - desired[0], xf[1] - desired[1]];
            let rot = best_fit_rotation(&offs, &[xf[0] - x_h, xf[1] - x_h]);
            let error_rotated = [xf[0] - (x_h + rot * offs[0]), xf[1] - (x_h + rot * offs[1])];
            let de = out.distance_errors;
            for i in 0..2 {
                stats_t[i].push(t, &error[i]);
                stats_r[i].push(t, &error_rotated[i]);
            }
            stats_d.push(t, &Vector3::new(de[0], de[1], de[2]));
            stats_f.push(t, &out.force);
            final_force = out.force.norm();
            peak_offset = peak_offset.max((out.reference - x_h).norm());
            observer(&Sample {
                t,
                intention: x_des,
                leader: x_h,
                reference: out.reference,
                followers: xf,
                desired,
                error,
                error_rotated,
                distance_errors: de,
                force: out.force,
                flags: out.flags,
            });

            // Advance the plants over one tick.
            let force_on_hand = if self.feedback {
                hand_force(&j_m, &out.torque)
            } else {
                Vector3::zeros()
            };
            hand_s = hand.step(&hand_s, self.dt, &x_des, &v_des, &force_on_hand);
            for (i, s) in fol.iter_mut().enumerate() {
                *s = plant.step(s, self.dt, &out.follower_rates[i + 1])?;
            }
        }
        Ok(Summary {
            error: stats_t,
            error_rotated: stats_r,
            distance: stats_d,
            force: stats_f,
            final_force,
            peak_reference_offset: peak_offset,
            faults: summary_faults,
            rate_limited_ticks,
        })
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
