//! The human-in-the-loop controller of the paper's Figs. 2–3 (§III): one
//! tick of the whole system.
//!
//! Agent 0 of the formation is the **leader**: the end-effector of a passive
//! 3-DOF master robot that a person moves, at `x_h = FK(q_master)`. Agents
//! `1..n` are **followers**: 3-DOF arms on their own bases carrying the
//! object. Each tick, from the master's joint positions and rates and the
//! followers' joint positions, [`Hitl::tick`] computes:
//!
//! 1. **Follower commands.** The formation law `L` ((6) or (9)) evaluated at
//!    the end-effector positions `[x_h, x_1, …, x_{n−1}]` (world frame, m)
//!    gives each follower a task velocity `u_i` (m/s), optionally limited in
//!    norm ([`VelocityLimit`], direction kept), then turned into joint rates
//!    by the follower's resolved rate (damped near singularities, scaled to
//!    the joint-rate limits, [`Arm3::resolved_rate_with_jacobian`]).
//! 2. **Master reference.** A virtual leader `x_m`, started at `x_h`, moves
//!    with
//!    ```text
//!    ẋ_m = ẋ_h + u_0(x_m) + k_c (x_h − x_m)          (Euler, period T)
//!    ```
//!    where `u_0(x_m)` is the law's output for the leader evaluated with the
//!    leader at `x_m` and the followers where they are. While the formation
//!    holds, `u_0 = 0` and `x_m = x_h`; when the followers lag, `u_0` pulls
//!    `x_m` back towards a formation-consistent place. The leak `k_c ≥ 0`
//!    (1/s) removes the force that would otherwise remain at rest, since in
//!    3D the leader positions consistent with two followers form a circle on
//!    which `u_0 = 0` away from `x_h`.
//! 3. **Haptic torques.** The impedance law (13) of `e = x_m − x_h` gives
//!    `F = M ë + D ė + K e` (N), which pulls the hand towards `x_m`, mapped
//!    to master joint torques `τ = J_mᵀ F + g(q_m)` with the optional
//!    gravity compensation `g` ([`Impedance::step`]).
//!
//! The followers see the human's actual position `x_h` as their leader; the
//! reference `x_m` exists only to tell the human, through `F`, where the
//! formation wants the leader to be (the paper's "`F_d ≈ 0`" when it
//! holds).
//!
//! **Measurement freshness.** Every reading carries an age in ticks.
//! A follower whose reading is older than `max_age`, non-finite, or that
//! *jumps* (its end-effector more than `max_follower_step` metres from its
//! previous fresh reading's) *holds*: it is commanded zero joint rate, its
//! last used position stands in for it in the law, and it is flagged
//! ([`HitlFlags::stale`], [`HitlFlags::jumped`]). A master reading that is
//! stale, non-finite, *jumps* (the hand moves more than `max_master_step`
//! metres in one tick) or *freezes* (bit-identical joint positions for
//! `freeze_ticks` ticks while the reported joint rates are not zero) is a
//! fault: zero torque, every follower holds, and the coupling re-starts from
//! `x_m = x_h` with fresh filters once good readings return.
//!
//! **Re-sync is not latched.** The first good tick after any fault takes
//! the master's reading as it is, without the master's jump check (the
//! hand's previous position is not trusted after a fault): a master that
//! jumped, or came back from a stale spell somewhere else, is followed from
//! its new position on the next tick, and the followers move towards the
//! formation around it at their rate limits; the human feels no force from
//! the re-sync itself (`x_m = x_h`). The followers' jump check stays on
//! through faults: each compares with its own previous fresh reading, which
//! stays valid while the follower holds. An application that must confirm a re-sync (an operator
//! acknowledgement, several consistent ticks) keeps its own latch and, until
//! it is released, does not apply the tick's torques and rates.
//!
//! [`Hitl::tick`] never allocates and never panics: every problem ends in a
//! [`HitlOutput`] whose [`HitlFlags`] say what happened; on a fault the
//! output is the documented safe one: every follower rate, the master
//! torque and force, and the diagnostics (positions, task velocities,
//! distance errors, potential) zero; the reference at its last finite value;
//! no output flag, only [`HitlFlags::fault`] and the flags of the readings.
//!
//! **Cost.** The leader's law output at `x_m` comes from
//! [`FormationLaw::compute_agent`], which visits only the leader's edges;
//! the follower solves skip the singular values away from singularities
//! ([`Arm3::resolved_rate_with_jacobian`]); the finiteness checks add the
//! values of a stage and test the sum once ([`FiniteCheck`]).
//!
//! **Parts.** The configuration, [`Hitl`] (made by [`Hitl::builder`],
//! validated once, with its [`HitlParams`]), is split from the mutable
//! [`HitlState`], so one configuration can drive several loops and a
//! re-sync never touches it.
//!
//! # Example
//!
//! A master and two followers, elbow arms, carrying a triangle under law
//! (9) with a filtered `ė`, at 1 kHz. The same code runs in `f32` on
//! firmware (without std: `default-features = false, features = ["libm"]`).
//!
//! ```
//! use hitl_formation::arm::ElbowDims;
//! use hitl_formation::hitl::HitlStateOf;
//! use hitl_formation::nalgebra::{Isometry3, Vector3};
//! use hitl_formation::prelude::*;
//!
//! # fn main() -> Result<(), hitl_formation::Error> {
//! let period = 1e-3; // s
//! // Elbow arms: shoulder height 0.1 m, links 0.2 m, joint rates ≤ 2 rad/s.
//! let limits = JointLimits::rates(Vector3::repeat(2.0))?;
//! let elbow = |x: f64, y: f64| {
//!     let dims = ElbowDims { d1: 0.1, a2: 0.2, a3: 0.2 };
//!     Arm3::try_new(Kinematics::Elbow(dims), Isometry3::translation(x, y, 0.0), limits)
//! };
//! let master = elbow(0.0, 0.0)?;
//! let followers = [elbow(0.45, -0.25)?, elbow(0.45, 0.25)?];
//!
//! // The shape: where the three hands start (m, world frame). Agent 0 is
//! // the master; agent i is followers[i - 1].
//! let up = Vector3::new(0.0, 0.6, -1.2); // IK seed: elbow up
//! let q0 = [
//!     master.ik_nearest(&Vector3::new(0.2, 0.0, 0.2), &up)?,
//!     followers[0].ik_nearest(&Vector3::new(0.3, -0.12, 0.2), &up)?,
//!     followers[1].ik_nearest(&Vector3::new(0.3, 0.12, 0.2), &up)?,
//! ];
//! let x0 = [master.fk(&q0[0]), followers[0].fk(&q0[1]), followers[1].fk(&q0[2])];
//! let shape = Formation::<f64, 3, 3>::from_reference(Graph::triangle()?, &x0)?;
//!
//! // Law (9): δ = 200, η = 60, ė filtered at 50 rad/s (at the tick period,
//! // which `build` checks); the master is the law's leader.
//! let rate = RateSource::Filtered(DifferenceFilter::try_new(period, 50.0)?);
//! let law = ModifiedLaw::uniform(shape, 200.0, 60.0, rate)?.with_leaders(&[0])?;
//! // Impedance (13): K = 300 N/m, D = 3 N·s/m, ė filtered at 200 rad/s,
//! // |F| ≤ 10 N.
//! let imp = Impedance::builder(period, 200.0)
//!     .stiffness_diagonal(Vector3::repeat(300.0))
//!     .damping_diagonal(Vector3::repeat(3.0))
//!     .force_limit(10.0)
//!     .build()?;
//! // The loop at the impedance's period, with a leak k_c = 0.5 1/s.
//! let hitl: Hitl<f64, _, 3, 3> = Hitl::builder(law, master, &followers, imp)
//!     .leak(0.5)
//!     .build()?;
//! let mut state: HitlStateOf<f64, ModifiedLaw<f64, 3, 3>, 3> = hitl.new_state();
//!
//! // Each tick: the joint readings in; master torques and follower
//! // joint-rate commands out.
//! let readings = [FollowerReading::fresh(q0[1]), FollowerReading::fresh(q0[2])];
//! let input = HitlInput {
//!     q_master: q0[0],
//!     qd_master: Vector3::zeros(),
//!     master_age: 0,
//!     followers: &readings,
//! };
//! let mut out = HitlOutput::new();
//! hitl.tick_into(&mut state, &input, &mut out);
//! assert!(out.flags.is_nominal());
//! // On the shape and at rest: no force on the hand, the followers still.
//! assert!(out.force.norm() < 1e-6);
//! assert!(out.follower_rates[1].norm() < 1e-6 && out.follower_rates[2].norm() < 1e-6);
//! // `out.torque` goes to the master's motors (N·m), `out.follower_rates[i]`
//! // to follower i's joint-rate loop (rad/s).
//! # Ok(())
//! # }
//! ```

mod builder;
mod diagnostics;
mod error;
mod output;
mod params;
mod readings;
mod state;
mod tick;

use heapless::Vec;

use crate::arm::{Arm3, GravityModel};
use crate::formation::{Formation, FormationLaw};
use crate::impedance::Impedance;
use crate::math::Real;

pub use builder::HitlBuilder;
pub use diagnostics::HitlFlags;
pub use error::{HitlError, HitlFault};
pub use output::HitlOutput;
pub use params::HitlParams;
pub use readings::{FollowerReading, HitlInput};
pub use state::{HitlState, HitlStateOf};

#[cfg(doc)]
use crate::{arm::RateOptions, formation::VelocityLimit, math::FiniteCheck};

/// The configuration of the HITL loop: the law, the arms, the impedance and
/// the parameters, validated once by [`HitlBuilder::build`]. Immutable; the
/// mutable part is [`HitlState`].
///
/// `N` is the capacity in agents (at most 64) and `E` in edges; they must
/// hold the law's formation.
///
/// Three Cartesian gantries (the tool at `p = (q3, q2, q1)`, m) holding a
/// triangle under law (6); the [module docs](self) build the paper's loop of
/// elbow arms under law (9) and tick it.
///
/// ```
/// use hitl_formation::arm::CartesianDims;
/// use hitl_formation::hitl::HitlError;
/// use hitl_formation::nalgebra::{Isometry3, Vector3};
/// use hitl_formation::prelude::*;
///
/// let gantry = Arm3::try_new(
///     Kinematics::Cartesian(CartesianDims { offset: Vector3::zeros() }),
///     Isometry3::identity(),
///     JointLimits::unbounded(),
/// )?;
/// let x0 = [Vector3::zeros(), Vector3::new(0.3, 0.0, 0.0), Vector3::new(0.0, 0.3, 0.0)];
/// let shape = Formation::from_reference(Graph::triangle()?, &x0)?;
/// let law = GradientLaw::uniform(shape, 1.0)?.with_leaders(&[0])?;
/// let imp = Impedance::builder(1e-3, 200.0) // T = 1 ms, ė filtered at 200 rad/s
///     .stiffness_diagonal(Vector3::repeat(100.0)) // K = 100 N/m
///     .build()?;
///
/// // One follower arm for the law's two followers: refused, by count.
/// let short = Hitl::<f64, _, 3, 3>::builder(law.clone(), gantry, &[gantry], imp).build();
/// assert_eq!(short.err(), Some(HitlError::FollowerCount { expected: 2, got: 1 }));
///
/// let hitl = Hitl::<f64, _, 3, 3>::builder(law, gantry, &[gantry, gantry], imp)
///     .speed_limit(0.25) // m/s
///     .build()?;
/// assert_eq!(hitl.params().period(), 1e-3); // the impedance's
/// assert_eq!(hitl.params().speed_limit(), Some(0.25));
/// assert_eq!(hitl.followers().len(), 2);
/// # Ok::<(), hitl_formation::Error>(())
/// ```
#[derive(Clone, Debug)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(bound(
        serialize = "T: crate::Real + serde::Serialize, \
                     L: FormationLaw<T, 3> + AsRef<Formation<T, N, E>> + Clone + serde::Serialize",
        deserialize = "T: crate::Real + serde::Deserialize<'de>, \
                       L: FormationLaw<T, 3> + AsRef<Formation<T, N, E>> + serde::Deserialize<'de>"
    )),
    serde(
        try_from = "crate::config::RawHitl<T, L, N>",
        into = "crate::config::RawHitl<T, L, N>"
    )
)]
pub struct Hitl<T: Real, L, const N: usize, const E: usize> {
    law: L,
    master: Arm3<T>,
    followers: Vec<Arm3<T>, N>,
    impedance: Impedance<T>,
    gravity: Option<GravityModel<T>>,
    params: HitlParams<T>,
}

impl<T, L, const N: usize, const E: usize> Hitl<T, L, N, E>
where
    T: Real,
    L: FormationLaw<T, 3> + AsRef<Formation<T, N, E>>,
{
    /// A builder of the loop of `law`, whose agent 0 is the `master` arm
    /// and agent `i` the arm `followers[i − 1]`, rendering the force of
    /// `impedance` on the master.
    pub fn builder(
        law: L,
        master: Arm3<T>,
        followers: &[Arm3<T>],
        impedance: Impedance<T>,
    ) -> HitlBuilder<'_, T, L, N, E> {
        HitlBuilder::new(law, master, followers, impedance)
    }

    /// A fresh state: the next tick syncs `x_m` to the hand.
    pub fn new_state(&self) -> HitlState<T, L::State, N> {
        HitlState::new(|| self.law.new_state())
    }

    /// The law.
    pub fn law(&self) -> &L {
        &self.law
    }

    /// The master arm.
    pub fn master(&self) -> &Arm3<T> {
        &self.master
    }

    /// The follower arms (agent `i` at index `i − 1`).
    pub fn followers(&self) -> &[Arm3<T>] {
        &self.followers
    }

    /// The impedance configuration.
    pub fn impedance(&self) -> &Impedance<T> {
        &self.impedance
    }

    /// The master's gravity model, if the torques compensate gravity.
    pub fn gravity(&self) -> Option<&GravityModel<T>> {
        self.gravity.as_ref()
    }

    /// The parameters.
    pub fn params(&self) -> &HitlParams<T> {
        &self.params
    }

    /// Runs one tick (see the module docs for what it computes and how it
    /// treats bad readings).
    pub fn tick(&self, s: &mut HitlState<T, L::State, N>, input: &HitlInput<'_, T>) -> HitlOutput<T, N, E> {
        let mut out = HitlOutput::new();
        self.tick_into(s, input, &mut out);
        out
    }

    /// [`Hitl::tick`] writing its output into `out`, every field
    /// overwritten: for a firmware that keeps one output buffer
    /// ([`HitlOutput::new`]) rather than receiving a new value each tick.
    pub fn tick_into(
        &self,
        s: &mut HitlState<T, L::State, N>,
        input: &HitlInput<'_, T>,
        out: &mut HitlOutput<T, N, E>,
    ) {
        // The readings' flags start clear; a fault keeps what the tick
        // found of the readings, and every other field is written by the
        // stages or by the safe output.
        out.flags.stale = 0;
        out.flags.jumped = 0;
        out.flags.rates_replaced = 0;
        if let Err(fault) = self.run_stages(s, input, out) {
            self.safe_output(s, out, fault);
        }
    }
}
