//! The human-in-the-loop controller of the paper's Figs. 2–3 (§III,
//! `docs/design.md#the-hitl-coupling`): one tick of the whole system.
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
//! ([`Arm3::resolved_rate_with_jacobian`]); the finiteness checks are one
//! test of a sum per stage, with the culprit named in a cold path. On a
//! Cortex-M4F the whole tick of the paper's three-arm loop is measured by
//! `scripts/count-m4.sh` (figures in the README).
//!
//! **Size.** A `Hitl`, its [`HitlState`] and a [`HitlOutput`] are plain
//! values (no heap): for the three-arm `f32` loop 1,264, 736 and 296 bytes
//! (`size_of` on a 64-bit host; less on a 32-bit target), and the tick's stack high-water mark on the Cortex-M4F is
//! under 1 KiB (`scripts/count-m4.sh`).
//!
//! # Example
//!
//! A master and two followers, elbow arms, carrying a triangle under law
//! (9) with a filtered `ė`, at 1 kHz. The same code runs in `f32` on
//! firmware (without std: `default-features = false, features = ["libm"]`).
//!
//! ```
//! use hitl_formation::arm::ElbowDims;
//! use hitl_formation::formation::{DifferenceFilter, ModifiedLaw, RateSource};
//! use hitl_formation::nalgebra::{Isometry3, Vector3};
//! use hitl_formation::{
//!     Arm3, FollowerReading, Formation, Graph, Hitl, HitlInput, HitlParams, HitlStateOf,
//!     Impedance, JointLimits, Kinematics,
//! };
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
//! // which `Hitl::try_new` checks); the master is the law's leader.
//! let rate = RateSource::Filtered(DifferenceFilter::try_new(period, 50.0)?);
//! let law = ModifiedLaw::uniform(shape, 200.0, 60.0, rate)?.with_leaders(&[0])?;
//! // Impedance (13): K = 300 N/m, D = 3 N·s/m, ė filtered at 200 rad/s,
//! // |F| ≤ 10 N.
//! let imp = Impedance::builder(period, 200.0)
//!     .stiffness_diagonal(Vector3::repeat(300.0))
//!     .damping_diagonal(Vector3::repeat(3.0))
//!     .force_limit(10.0)
//!     .build()?;
//! let mut params = HitlParams::new(period);
//! params.leak = 0.5; // 1/s
//! let hitl: Hitl<f64, _, 3, 3> = Hitl::try_new(law, master, &followers, imp, None, params)?;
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
//! let out = hitl.tick(&mut state, &input);
//! assert!(out.flags.is_nominal());
//! // On the shape and at rest: no force on the hand, the followers still.
//! assert!(out.force.norm() < 1e-6);
//! assert!(out.follower_rates[1].norm() < 1e-6 && out.follower_rates[2].norm() < 1e-6);
//! // `out.torque` goes to the master's motors (N·m), `out.follower_rates[i]`
//! // to follower i's joint-rate loop (rad/s).
//! # Ok(())
//! # }
//! ```

use core::fmt;

use heapless::Vec;
use nalgebra::{Matrix3, Vector3};

use crate::arm::{Arm3, ArmError, GravityModel, RateOptions};
use crate::formation::{Formation, FormationLaw, LawError, LawInput, VelocityLimit};
use crate::impedance::{Fault, Impedance, ImpedanceState, Status};
use crate::math::{Real, all_finite, sum_of};

/// Something wrong with the configuration of a [`Hitl`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum HitlError {
    /// The number of follower arms differs from the law's followers.
    FollowerCount {
        /// Followers in the law (`n − 1`).
        expected: usize,
        /// Arms given.
        got: usize,
    },
    /// The formation has more agents than the controller's capacity `N`, or
    /// more than 64 (the width of the flag masks).
    TooManyAgents,
    /// Agent 0 must be the law's only leader; the payload is the offending
    /// agent: `0` when agent 0 is not a leader (build the law with
    /// `.with_leaders(&[0])`), another agent when it is a leader too.
    Leaders(usize),
    /// A parameter is NaN, infinite or out of range; the payload names it
    /// (`"rate.sigma0"` and `"rate.lambda_max"` for [`HitlParams::rate`]).
    InvalidParameter(&'static str),
    /// A component's sample period differs from the tick period (beyond
    /// 10⁻⁶ relative); the payload names it: `"impedance"`, or `"law"` for
    /// the law's rate filter ([`FormationLaw::sample_period`]).
    PeriodMismatch(&'static str),
}

impl fmt::Display for HitlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::FollowerCount { expected, got } => {
                write!(
                    f,
                    "{got} follower arms given, the law has {expected} followers"
                )
            }
            Self::TooManyAgents => write!(f, "too many agents for the controller's capacity"),
            Self::Leaders(0) => write!(
                f,
                "agent 0 (the master) is not a leader of the law: build the law \
                 with `.with_leaders(&[0])`"
            ),
            Self::Leaders(a) => write!(
                f,
                "agent {a} is a leader of the law: agent 0 (the master) must be \
                 its only leader"
            ),
            Self::InvalidParameter(p) => write!(f, "invalid parameter: {p}"),
            Self::PeriodMismatch(what) => {
                write!(f, "the {what}'s sample period differs from the tick period")
            }
        }
    }
}

impl core::error::Error for HitlError {}

/// Why a tick gave the safe output (zero torque, every follower holding).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum HitlFault {
    /// The number of follower readings differs from the number of followers.
    FollowerCount {
        /// Followers.
        expected: usize,
        /// Readings given.
        got: usize,
    },
    /// The master's joint positions or rates are NaN or infinite.
    NonFiniteMaster,
    /// The master's reading is older than `max_age` ticks.
    MasterStale,
    /// The master's end-effector moved more than `max_master_step` in one
    /// tick.
    MasterJump,
    /// The master's joint positions have not changed for `freeze_ticks`
    /// ticks although its joint rates say it moves.
    MasterFrozen,
    /// A follower has no usable position yet (its first reading was
    /// non-finite); the payload is the agent.
    NoFollowerPosition(usize),
    /// Forward kinematics, a Jacobian or a follower's resolved rate came out
    /// non-finite (overflow of finite inputs).
    Kinematics,
    /// The master reference `x_m` or its rate `ẋ_m` left the type's range
    /// (overflow of finite inputs); the state keeps the last finite `x_m`.
    ReferenceOverflow,
    /// The formation law refused its input.
    Law(LawError),
    /// The impedance law faulted.
    Impedance(Fault),
}

impl fmt::Display for HitlFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::FollowerCount { expected, got } => {
                write!(f, "{got} follower readings for {expected} followers")
            }
            Self::NonFiniteMaster => write!(f, "master reading is not finite"),
            Self::MasterStale => write!(f, "master reading is stale"),
            Self::MasterJump => write!(f, "master reading jumped"),
            Self::MasterFrozen => write!(f, "master reading is frozen"),
            Self::NoFollowerPosition(a) => write!(f, "follower {a} has no valid position yet"),
            Self::Kinematics => write!(f, "kinematics gave a non-finite result"),
            Self::ReferenceOverflow => write!(f, "the master reference left the type's range"),
            Self::Law(e) => write!(f, "formation law: {e}"),
            Self::Impedance(e) => write!(f, "impedance: {e}"),
        }
    }
}

/// Tunable parameters of the coupling and the measurement checks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HitlParams<T> {
    /// Tick period `T` (s), `> 0`.
    pub period: T,
    /// Leak `k_c ≥ 0` (1/s) of the master reference towards the hand.
    pub leak: T,
    /// Optional norm limit on the followers' task velocities (m/s).
    pub speed_limit: Option<T>,
    /// Resolved-rate damping options of the followers.
    pub rate: RateOptions<T>,
    /// Readings older than this many ticks are stale.
    pub max_age: u32,
    /// Largest plausible hand motion in one tick (m), `> 0`.
    pub max_master_step: T,
    /// Largest plausible motion of a follower's end-effector between two
    /// successive fresh readings (m), `> 0` (its square finite): a reading
    /// beyond it is not used (the follower holds and is flagged in
    /// [`HitlFlags::jumped`]). The default assumes a new sample every tick;
    /// for a sensor slower than the loop, whose samples repeat, allow the
    /// motion of one sensor period.
    pub max_follower_step: T,
    /// Ticks of bit-identical master joint positions, with non-zero
    /// reported rates, that make a freeze; 0 disables the check.
    pub freeze_ticks: u32,
}

impl<T: Real> HitlParams<T> {
    /// Defaults for a loop of period `T`: no leak, no speed limit, the
    /// default resolved-rate damping ([`RateOptions::default`]: `σ0 = 0.02`,
    /// `λ_max = 0.05`), readings stale after 10 ticks, a master or follower
    /// jump above `5 m/s · T`, a freeze after 50 ticks.
    pub fn new(period: T) -> Self {
        Self {
            period,
            leak: T::zero(),
            speed_limit: None,
            rate: RateOptions::default(),
            max_age: 10,
            max_master_step: period * T::of_f64(5.0),
            max_follower_step: period * T::of_f64(5.0),
            freeze_ticks: 50,
        }
    }
}

/// The configuration of the HITL loop: the law, the arms, the impedance and
/// the parameters. Immutable; the mutable part is [`HitlState`].
///
/// `N` is the capacity in agents (at most 64) and `E` in edges; they must
/// hold the law's formation.
#[derive(Clone, Debug)]
pub struct Hitl<T: Real, L, const N: usize, const E: usize> {
    law: L,
    master: Arm3<T>,
    followers: Vec<Arm3<T>, N>,
    impedance: Impedance<T>,
    gravity: Option<GravityModel<T>>,
    speed: Option<VelocityLimit<T>>,
    params: HitlParams<T>,
}

/// The mutable state of a [`Hitl`] loop.
#[derive(Clone, Debug)]
pub struct HitlState<T: Real, S, const N: usize> {
    law_followers: S,
    law_reference: S,
    impedance: ImpedanceState<T>,
    synced: bool,
    x_m: Vector3<T>,
    xd_m: Vector3<T>,
    last_x_h: Vector3<T>,
    last_q_m: Vector3<T>,
    frozen_for: u32,
    /// By agent (entry 0, the master's, unused).
    followers: [FollowerMemory<T>; N],
    work: Work<T, N>,
}

/// What the loop remembers of one follower between ticks.
#[derive(Clone, Copy, Debug)]
struct FollowerMemory<T: Real> {
    /// The last joint positions used (rad or m), valid when `have_q`.
    last_q: Vector3<T>,
    /// A reading has been used. The first fresh reading always is (it has
    /// nothing to jump from), so this also says that `prev_x` is valid.
    have_q: bool,
    /// The end-effector position of the last fresh reading, used or not
    /// (m): the reference of the jump check, valid when `have_q`. It stays
    /// valid through faults and stale spells (the follower holds).
    prev_x: Vector3<T>,
    /// The last joint-rate command (rad/s or m/s).
    last_cmd: Vector3<T>,
}

impl<T: Real> FollowerMemory<T> {
    fn empty() -> Self {
        Self {
            last_q: Vector3::zeros(),
            have_q: false,
            prev_x: Vector3::zeros(),
            last_cmd: Vector3::zeros(),
        }
    }
}

/// The [`HitlState`] of a loop whose law is `L`: the name to store it
/// under, e.g. `HitlStateOf<f32, ModifiedLaw<f32, 3, 3>, 3>` beside a
/// `Hitl<f32, ModifiedLaw<f32, 3, 3>, 3, 3>`.
pub type HitlStateOf<T, L, const N: usize> = HitlState<T, <L as FormationLaw<T, 3>>::State, N>;

/// The tick's work space, kept in the state so that no tick clears or
/// copies arrays of it on the stack. Every entry a tick uses (agents
/// `0..n`), the same tick has written first; entries from `n` to the
/// capacity are never used.
#[derive(Clone, Debug)]
struct Work<T: Real, const N: usize> {
    /// World Jacobians by agent (entry 0: the master's `J_m`).
    jac: [Matrix3<T>; N],
    /// Velocity estimates by agent (m/s).
    vel: [Vector3<T>; N],
    /// Law outputs by agent (m/s); scratch of the reference evaluation.
    u: [Vector3<T>; N],
    /// Positions with the leader at the reference `x_m` (m).
    pos_m: [Vector3<T>; N],
}

impl<T: Real, S, const N: usize> HitlState<T, S, N> {
    /// The master reference `x_m` (m).
    pub fn reference(&self) -> Vector3<T> {
        self.x_m
    }

    /// The impedance law's state.
    pub fn impedance(&self) -> &ImpedanceState<T> {
        &self.impedance
    }
}

/// One follower's reading for a tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FollowerReading<T: Real> {
    /// Joint positions `q_i` (rad or m).
    pub q: Vector3<T>,
    /// Measured joint rates, when the follower has them; otherwise the
    /// tick estimates the follower's velocity `J q̇` from its last command.
    /// Non-finite rates are replaced by the last command and flagged
    /// ([`HitlFlags::rates_replaced`]). Law (6), and law (9) with a
    /// filtered `ė` ([`RateSource::Filtered`](crate::formation::RateSource)),
    /// never read the followers' velocities.
    pub qd: Option<Vector3<T>>,
    /// Ticks since the reading was taken (0 = this tick).
    pub age: u32,
}

impl<T: Real> FollowerReading<T> {
    /// A fresh reading of joint positions only.
    pub fn fresh(q: Vector3<T>) -> Self {
        Self {
            q,
            qd: None,
            age: 0,
        }
    }
}

/// The inputs of one tick.
#[derive(Clone, Copy, Debug)]
pub struct HitlInput<'a, T: Real> {
    /// Master joint positions `q_m`.
    pub q_master: Vector3<T>,
    /// Master joint rates `q̇_m`.
    pub qd_master: Vector3<T>,
    /// Ticks since the master reading was taken.
    pub master_age: u32,
    /// One reading per follower, agent `i` at index `i − 1`.
    pub followers: &'a [FollowerReading<T>],
}

/// What a tick flags beside its outputs.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct HitlFlags {
    /// `Some` when the tick gave the safe output. The flags of the outputs
    /// ([`speed_limited`](Self::speed_limited),
    /// [`rate_limited`](Self::rate_limited), [`damped`](Self::damped),
    /// [`collapsed_edges`](Self::collapsed_edges),
    /// [`impedance`](Self::impedance)) are then clear: a faulted tick has
    /// only the safe outputs. The flags of the readings
    /// ([`stale`](Self::stale), [`jumped`](Self::jumped),
    /// [`rates_replaced`](Self::rates_replaced)) say what the tick found of
    /// the follower readings before it stopped (nothing, all zero, if it
    /// stopped at the master or at a follower).
    pub fault: Option<HitlFault>,
    /// Bit `i`: agent `i`'s reading (the follower at
    /// `HitlInput::followers[i − 1]`) was not used — stale, non-finite, or
    /// a jump (then [`jumped`](Self::jumped) has bit `i` too) — so the
    /// follower holds: zero joint rate, its last used position in the law.
    /// Bit 0 (the master) is never set: a bad master reading is a fault.
    pub stale: u64,
    /// Bit `i`: agent `i`'s end-effector moved more than
    /// [`HitlParams::max_follower_step`] since its previous fresh reading
    /// (used or not; none before the first), so this reading was not used.
    /// A one-tick outlier holds the follower for two ticks (the outlier,
    /// then the step back from it) and changes nothing else; a lasting step
    /// is taken on the tick after it — so is an outlier that repeats for
    /// two ticks or more, which the follower then follows.
    pub jumped: u64,
    /// Bit `i`: agent `i`'s measured joint rates
    /// ([`FollowerReading::qd`]) were NaN or infinite; its velocity
    /// estimate used its last command instead.
    pub rates_replaced: u64,
    /// Bit `i`: agent `i`'s task velocity was scaled to the speed limit.
    pub speed_limited: u64,
    /// Bit `i`: agent `i`'s joint rates were scaled to the rate limits.
    pub rate_limited: u64,
    /// Bit `i`: agent `i` was near a singularity (damped resolved rate).
    pub damped: u64,
    /// Edges of nearly coincident agents in the follower law.
    pub collapsed_edges: usize,
    /// The impedance law's limits and faults.
    pub impedance: Status,
}

impl HitlFlags {
    /// `true` when nothing was flagged at all.
    pub fn is_nominal(&self) -> bool {
        self.fault.is_none()
            && self.stale == 0
            && self.jumped == 0
            && self.rates_replaced == 0
            && self.speed_limited == 0
            && self.rate_limited == 0
            && self.damped == 0
            && self.collapsed_edges == 0
            && self.impedance.is_nominal()
    }
}

/// The outputs and diagnostics of one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HitlOutput<T: Real, const N: usize, const E: usize> {
    /// Joint-rate commands, by agent (entry 0, the master, is zero).
    pub follower_rates: [Vector3<T>; N],
    /// Master joint torques `τ` (N·m).
    pub torque: Vector3<T>,
    /// The haptic force `F` (N) rendered on the hand.
    pub force: Vector3<T>,
    /// End-effector positions by agent (m); entry 0 is `x_h`. Zero on a
    /// fault, like every diagnostic.
    pub positions: [Vector3<T>; N],
    /// The master reference `x_m` (m) after the tick.
    pub reference: Vector3<T>,
    /// The followers' task velocities `u_i` (m/s) after the speed limit.
    pub task_velocities: [Vector3<T>; N],
    /// Distance errors `|z_k| − d_k` (m) by edge; saturated at the type's
    /// largest finite value should `|z_k|` overflow.
    pub distance_errors: [T; E],
    /// The potential `V` (m⁴, eq. 8) of the actual formation; saturated at
    /// the type's largest finite value when `V` is beyond the type's range
    /// (e.g. agents `10¹⁰` m apart in `f32`, where the law's output is
    /// still finite).
    pub potential: T,
    /// Flags.
    pub flags: HitlFlags,
}

impl<T: Real, const N: usize, const E: usize> HitlOutput<T, N, E> {
    fn zero() -> Self {
        Self {
            follower_rates: [Vector3::zeros(); N],
            torque: Vector3::zeros(),
            force: Vector3::zeros(),
            positions: [Vector3::zeros(); N],
            reference: Vector3::zeros(),
            task_velocities: [Vector3::zeros(); N],
            distance_errors: [T::zero(); E],
            potential: T::zero(),
            flags: HitlFlags::default(),
        }
    }
}

/// One follower's reading into its position `x` and world Jacobian `j`:
/// `Ok(Some((good, jumped)))`, where `good` says the reading was used (else
/// the follower holds at its last used joint positions) and `jumped` that
/// it was refused for a jump. A fresh, finite reading is used unless its
/// end-effector moved more than `√max_step2` from the previous fresh
/// reading's (there is none before the first). `Err(())`: nothing to hold
/// at (no reading used yet); `Ok(None)`: the kinematics overflowed.
#[inline(never)]
fn read_follower<T: Real>(
    arm: &Arm3<T>,
    r: &FollowerReading<T>,
    m: &mut FollowerMemory<T>,
    max_age: u32,
    max_step2: T,
    x: &mut Vector3<T>,
    j: &mut Matrix3<T>,
) -> Result<Option<(bool, bool)>, ()> {
    let fresh = r.age <= max_age && sum_finite3(&r.q);
    if !fresh && !m.have_q {
        return Err(());
    }
    // Straight into the slots (no copy of the result): a fault (`None`)
    // gives the safe output, which overwrites them.
    arm.fk_jacobian_into(if fresh { &r.q } else { &m.last_q }, x, j);
    let sum = sum_of(x.as_slice()) + sum_of(j.as_slice());
    if !(sum.finite() || (all_finite(x.as_slice()) && all_finite(j.as_slice())))
    {
        return Ok(None);
    }
    if !fresh {
        return Ok(Some((false, false)));
    }
    // Both positions are finite, so `step2` is not NaN; a step whose square
    // overflows (+∞) is a jump too.
    let step2 = (*x - m.prev_x).norm_squared();
    m.prev_x = *x;
    if m.have_q && step2 > max_step2 {
        // The last used position: its kinematics were finite when it was
        // used, and are the same now.
        arm.fk_jacobian_into(&m.last_q, x, j);
        return Ok(Some((false, true)));
    }
    m.last_q = r.q;
    m.have_q = true;
    Ok(Some((true, false)))
}

/// All entries finite, by one test of the sum (NaN and ±∞ survive it),
/// re-checked entry by entry only when the sum is not finite (it may
/// overflow).
#[inline]
fn sum_finite3<T: Real>(v: &Vector3<T>) -> bool {
    sum_of(v.as_slice()).finite() || all_finite(v.as_slice())
}

/// Which master check fails, in the documented order (non-finite reading,
/// stale, non-finite kinematics); `None` when all pass (a finite sum that
/// overflowed).
#[cold]
#[inline(never)]
fn master_fault<T: Real>(
    q: &Vector3<T>,
    qd: &Vector3<T>,
    stale: bool,
    x: &Vector3<T>,
    xd: &Vector3<T>,
) -> Option<HitlFault> {
    if !(all_finite(q.as_slice()) && all_finite(qd.as_slice())) {
        Some(HitlFault::NonFiniteMaster)
    } else if stale {
        Some(HitlFault::MasterStale)
    } else if !(all_finite(x.as_slice()) && all_finite(xd.as_slice())) {
        Some(HitlFault::Kinematics)
    } else {
        None
    }
}

impl<T, L, const N: usize, const E: usize> Hitl<T, L, N, E>
where
    T: Real,
    L: FormationLaw<T, 3> + AsRef<Formation<T, N, E>>,
{
    /// A HITL loop. The law's agent 0 must be its only leader; `followers`
    /// holds the arm of agent `i` at index `i − 1`.
    ///
    /// # Errors
    /// [`HitlError`] naming what does not fit.
    pub fn try_new(
        law: L,
        master: Arm3<T>,
        followers: &[Arm3<T>],
        impedance: Impedance<T>,
        gravity: Option<GravityModel<T>>,
        params: HitlParams<T>,
    ) -> Result<Self, HitlError> {
        let n = law.agent_count();
        if n > N || n > 64 || n == 0 {
            return Err(HitlError::TooManyAgents);
        }
        if followers.len() + 1 != n {
            return Err(HitlError::FollowerCount {
                expected: n - 1,
                got: followers.len(),
            });
        }
        if !law.is_leader(0) {
            return Err(HitlError::Leaders(0));
        }
        if let Some(a) = (1..n).find(|&a| law.is_leader(a)) {
            return Err(HitlError::Leaders(a));
        }
        let p = &params;
        if !(p.period.finite() && p.period > T::zero()) {
            return Err(HitlError::InvalidParameter("period"));
        }
        if !(p.leak.finite() && p.leak >= T::zero()) {
            return Err(HitlError::InvalidParameter("leak"));
        }
        if !(p.max_master_step.finite() && p.max_master_step > T::zero()) {
            return Err(HitlError::InvalidParameter("max_master_step"));
        }
        // Its square too: the tick compares squared lengths.
        if !((p.max_follower_step * p.max_follower_step).finite()
            && p.max_follower_step > T::zero())
        {
            return Err(HitlError::InvalidParameter("max_follower_step"));
        }
        if !(p.rate.sigma0.finite() && p.rate.sigma0 > T::zero()) {
            return Err(HitlError::InvalidParameter("rate.sigma0"));
        }
        if !(p.rate.lambda_max.finite() && p.rate.lambda_max > T::zero()) {
            return Err(HitlError::InvalidParameter("rate.lambda_max"));
        }
        let speed = match p.speed_limit {
            Some(v) => Some(
                VelocityLimit::try_new(v)
                    .map_err(|_| HitlError::InvalidParameter("speed_limit"))?,
            ),
            None => None,
        };
        let differs = |t: T| (t - p.period).abs() > p.period * T::of_f64(1e-6);
        if differs(impedance.period()) {
            return Err(HitlError::PeriodMismatch("impedance"));
        }
        if law.sample_period().is_some_and(differs) {
            return Err(HitlError::PeriodMismatch("law"));
        }
        let mut arms = Vec::new();
        for a in followers {
            arms.push(*a).map_err(|_| HitlError::TooManyAgents)?;
        }
        Ok(Self {
            law,
            master,
            followers: arms,
            impedance,
            gravity,
            speed,
            params,
        })
    }

    /// A fresh state: the next tick syncs `x_m` to the hand.
    pub fn new_state(&self) -> HitlState<T, L::State, N> {
        HitlState {
            law_followers: self.law.new_state(),
            law_reference: self.law.new_state(),
            impedance: ImpedanceState::new(),
            synced: false,
            x_m: Vector3::zeros(),
            xd_m: Vector3::zeros(),
            last_x_h: Vector3::zeros(),
            last_q_m: Vector3::zeros(),
            frozen_for: 0,
            followers: [FollowerMemory::empty(); N],
            work: Work {
                jac: [Matrix3::zeros(); N],
                vel: [Vector3::zeros(); N],
                u: [Vector3::zeros(); N],
                pos_m: [Vector3::zeros(); N],
            },
        }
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

    /// The parameters.
    pub fn params(&self) -> &HitlParams<T> {
        &self.params
    }

    /// Runs one tick (see the module docs for what it computes and how it
    /// treats bad readings).
    pub fn tick(
        &self,
        s: &mut HitlState<T, L::State, N>,
        input: &HitlInput<'_, T>,
    ) -> HitlOutput<T, N, E> {
        let mut out = HitlOutput::zero();
        self.tick_into(s, input, &mut out);
        out
    }

    /// [`Hitl::tick`] writing its output into `out` (every field is
    /// overwritten). The same tick without returning the output by value:
    /// on a Cortex-M4 the copy of the output (a few hundred bytes) costs
    /// about as much as an evaluation of the formation law.
    pub fn tick_into(
        &self,
        s: &mut HitlState<T, L::State, N>,
        input: &HitlInput<'_, T>,
        out: &mut HitlOutput<T, N, E>,
    ) {
        // Only the reading flags are cleared here (a fault keeps what the
        // tick found of the readings): the nominal path writes every other
        // field once, a fault gives the safe output.
        out.flags.stale = 0;
        out.flags.jumped = 0;
        out.flags.rates_replaced = 0;
        if let Err(fault) = self.tick_inner(s, input, out) {
            self.safe_output(s, out, fault);
        }
    }

    /// The safe output of a faulted tick: nothing moves, nothing pushes;
    /// the coupling re-syncs once good readings return.
    #[cold]
    #[inline(never)]
    fn safe_output(
        &self,
        s: &mut HitlState<T, L::State, N>,
        out: &mut HitlOutput<T, N, E>,
        fault: HitlFault,
    ) {
        out.follower_rates = [Vector3::zeros(); N];
        out.task_velocities = [Vector3::zeros(); N];
        out.positions = [Vector3::zeros(); N];
        out.torque = Vector3::zeros();
        out.force = Vector3::zeros();
        out.reference = s.x_m;
        out.distance_errors = [T::zero(); E];
        out.potential = T::zero();
        out.flags = HitlFlags {
            fault: Some(fault),
            stale: out.flags.stale,
            jumped: out.flags.jumped,
            rates_replaced: out.flags.rates_replaced,
            ..HitlFlags::default()
        };
        s.synced = false;
        for m in &mut s.followers {
            m.last_cmd = Vector3::zeros();
        }
    }

    fn tick_inner(
        &self,
        s: &mut HitlState<T, L::State, N>,
        input: &HitlInput<'_, T>,
        out: &mut HitlOutput<T, N, E>,
    ) -> Result<(), HitlFault> {
        let n = self.followers.len() + 1;
        let p = &self.params;
        if input.followers.len() + 1 != n {
            return Err(HitlFault::FollowerCount {
                expected: n - 1,
                got: input.followers.len(),
            });
        }

        // Master: validity, freshness, kinematics, plausibility. One
        // finiteness test of the reading and what it gave (NaN and ±∞
        // survive a sum: a non-finite `J` entry reaches `J q̇`); the cold
        // path names the culprit, or clears an overflowing sum.
        let (q_m, qd_m) = (&input.q_master, &input.qd_master);
        // Into its slots (no copy): `x_h` is agent 0's position, `J_m` the
        // work space's entry 0 (until the impedance stage reads it).
        self.master
            .fk_jacobian_into(q_m, &mut out.positions[0], &mut s.work.jac[0]);
        let fk_sum = sum_of(out.positions[0].as_slice()) + sum_of(s.work.jac[0].as_slice());
        let x_h = out.positions[0];
        let xd_h = s.work.jac[0] * *qd_m;
        if !(sum_of(q_m.as_slice()) + sum_of(qd_m.as_slice()) + fk_sum + sum_of(xd_h.as_slice()))
            .finite()
            && let Some(fault) =
                master_fault(q_m, qd_m, input.master_age > p.max_age, &x_h, &xd_h)
        {
            return Err(fault);
        }
        if input.master_age > p.max_age {
            return Err(HitlFault::MasterStale);
        }
        let moving = *qd_m != Vector3::zeros();
        s.frozen_for = if *q_m == s.last_q_m && moving {
            s.frozen_for.saturating_add(1)
        } else {
            0
        };
        s.last_q_m = *q_m;
        if p.freeze_ticks > 0 && s.frozen_for >= p.freeze_ticks {
            return Err(HitlFault::MasterFrozen);
        }
        // Squared lengths: no square root on the nominal path (the norm
        // itself only if the square overflowed).
        let step2 = (x_h - s.last_x_h).norm_squared();
        // `step2 < max²` first: the nominal path's one compare (a step
        // below the bound is finite, and the tests after it give `false`).
        let max2 = p.max_master_step * p.max_master_step;
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        let jumped = s.synced
            && !(step2 < max2)
            && if step2.finite() {
                step2 > max2
            } else {
                // The step scaled by its largest component: its square
                // cannot overflow. A step that is itself infinite gives NaN
                // (or ∞) here, which counts as a jump.
                let d = x_h - s.last_x_h;
                let m = d.amax();
                let len = (d / m).norm_squared().sqrt_fast() * m;
                !len.finite() || len > p.max_master_step
            };
        s.last_x_h = x_h;
        if jumped {
            return Err(HitlFault::MasterJump);
        }

        // Followers: positions, Jacobians, velocity estimates. A fresh,
        // finite reading is used unless its end-effector jumped from the
        // previous fresh reading's; otherwise the follower holds at its
        // last used joint positions.
        let Work { jac, vel, u, pos_m } = &mut s.work;
        let (mut stale, mut jumped, mut replaced) = (0u64, 0u64, 0u64);
        let max_step2 = p.max_follower_step * p.max_follower_step;
        vel[0] = xd_h;
        // Agent a = 1, 2, … zipped with its slots (iterators, not indexing:
        // no bounds-check panic path); the master's slot 0 is skipped by
        // `next` (`skip(1)` would call an out-of-line `nth`).
        let mut slots = (out
            .positions
            .iter_mut()
            .zip(jac.iter_mut())
            .zip(vel.iter_mut()))
        .zip(s.followers.iter_mut());
        slots.next();
        let agents = self.followers.iter().zip(input.followers).zip(slots);
        for (a, ((arm, r), (((pos, jac_a), vel_a), m))) in (1..).zip(agents) {
            let (good, jump) = read_follower(arm, r, m, p.max_age, max_step2, pos, jac_a)
                .map_err(|()| HitlFault::NoFollowerPosition(a))?
                .ok_or(HitlFault::Kinematics)?;
            if !good {
                stale |= 1 << a;
            }
            if jump {
                jumped |= 1 << a;
            }
            let qd = match r.qd {
                Some(qd) if good && sum_finite3(&qd) => qd,
                Some(_) if good => {
                    replaced |= 1 << a;
                    m.last_cmd
                }
                _ if good => m.last_cmd,
                _ => Vector3::zeros(),
            };
            *vel_a = *jac_a * qd;
        }
        // Entries beyond the agents are zero (`get_mut`, not slicing: no
        // panic path; `skip(n)` would call an out-of-line `nth`).
        if let (Some(ps), Some(vs)) = (out.positions.get_mut(n..), vel.get_mut(n..)) {
            ps.fill(Vector3::zeros());
            vs.fill(Vector3::zeros());
        }
        out.flags.jumped = jumped;
        out.flags.rates_replaced = replaced;
        out.flags.stale = stale;

        if !s.synced {
            s.x_m = x_h;
            s.xd_m = xd_h;
            s.law_followers = self.law.new_state();
            s.law_reference = self.law.new_state();
            s.impedance.reset();
            s.frozen_for = 0;
            s.synced = true;
        }

        // 1. Follower commands from the law with the leader at x_h.
        // `get(..n)`, not `[..n]`: no slicing panic path (`n ≤ N` holds by
        // construction, so the error is never taken).
        let too_many = HitlFault::FollowerCount {
            expected: N.saturating_sub(1),
            got: n - 1,
        };
        let (Some(x_n), Some(v_n), Some(u_n)) =
            (out.positions.get(..n), vel.get(..n), u.get_mut(..n))
        else {
            return Err(too_many);
        };
        let report = self
            .law
            .compute(
                &mut s.law_followers,
                LawInput::with_velocities(x_n, v_n),
                u_n,
            )
            .map_err(HitlFault::Law)?;
        out.flags.collapsed_edges = report.collapsed_edges;

        // Their joint rates (before step 2, whose law call may use `u` as
        // scratch). Entry 0 (the master), stale followers and entries
        // beyond the agents get zero.
        out.flags.speed_limited = 0;
        out.flags.rate_limited = 0;
        out.flags.damped = 0;
        let slots = (u.iter().zip(jac.iter()))
            .zip(
                out.task_velocities
                    .iter_mut()
                    .zip(out.follower_rates.iter_mut()),
            )
            .zip(s.followers.iter_mut());
        for (a, (((&u_a, jac_a), (task_a, rate_a)), m)) in (0usize..).zip(slots) {
            let arm = match a.checked_sub(1).and_then(|k| self.followers.get(k)) {
                // `a < n ≤ 64` here: the shift is in range.
                Some(arm) if stale & (1 << a) == 0 => arm,
                _ => {
                    *task_a = Vector3::zeros();
                    *rate_a = Vector3::zeros();
                    m.last_cmd = Vector3::zeros();
                    continue;
                }
            };
            let mut ua = u_a;
            if let Some(lim) = &self.speed
                && lim.clamp(&mut ua).is_some()
            {
                out.flags.speed_limited |= 1 << a;
            }
            *task_a = ua;
            let (qd, rep) = arm
                .resolved_rate_with_jacobian(jac_a, &ua, &p.rate)
                .map_err(|_: ArmError| HitlFault::Kinematics)?;
            if rep.saturated {
                out.flags.rate_limited |= 1 << a;
            }
            if rep.damped {
                out.flags.damped |= 1 << a;
            }
            *rate_a = qd;
            m.last_cmd = qd;
        }

        // 2. The leader's law output with the leader at x_m: the leader's
        // edges only (`compute_agent`).
        *pos_m = out.positions;
        pos_m[0] = s.x_m;
        vel[0] = s.xd_m;
        let (Some(x_n), Some(v_n)) = (pos_m.get(..n), vel.get(..n)) else {
            return Err(too_many);
        };
        let u_0 = self
            .law
            .compute_agent(
                &mut s.law_reference,
                LawInput::with_velocities(x_n, v_n),
                0,
                u,
            )
            .map_err(HitlFault::Law)?;

        // 3. Haptic torques from the error of the reference.
        let e = s.x_m - x_h;
        let tau_g = match &self.gravity {
            Some(g) => Some(
                g.torques(&self.master, q_m)
                    .map_err(|_| HitlFault::Kinematics)?,
            ),
            None => None,
        };
        let imp = self
            .impedance
            .step(&mut s.impedance, &e, &jac[0], tau_g.as_ref());
        if let Some(f) = imp.status.fault {
            return Err(HitlFault::Impedance(f));
        }
        out.force = imp.force;
        out.torque = imp.torque;
        out.flags.impedance = imp.status;

        // 4. Advance the reference: ẋ_m = ẋ_h + u_0(x_m) + k_c (x_h − x_m).
        // A reference beyond the type's range is a fault like an overflowing
        // rate; the state keeps its last finite value.
        let xd_m = xd_h + u_0 - e * p.leak;
        let x_m = s.x_m + xd_m * p.period;
        if !((sum_of(xd_m.as_slice()) + sum_of(x_m.as_slice())).finite()
            || (all_finite(xd_m.as_slice()) && all_finite(x_m.as_slice())))
        {
            return Err(HitlFault::ReferenceOverflow);
        }
        s.xd_m = xd_m;
        s.x_m = x_m;
        out.reference = x_m;

        // Diagnostics of the actual formation. `V` grows as length⁴ and
        // overflows for formations whose law output (length³) is still
        // finite: it saturates, as the distance errors would.
        let max = T::max_value().unwrap_or(T::one());
        let sat = |x: T| if x.finite() { x } else { max };
        let shape = self.law.as_ref();
        let mut v = T::zero();
        let mut edges = shape
            .graph()
            .edges()
            .iter()
            .zip(shape.distances().iter().zip(shape.distances_squared()));
        for de in out.distance_errors.iter_mut() {
            // Entries beyond the edge count are zero. `get`, not indexing:
            // no bounds-check panic path (the edges come from the validated
            // graph, so both ends are always there).
            *de = T::zero();
            let Some((edge, (&d, &d2))) = edges.next() else {
                continue;
            };
            let (Some(xi), Some(xj)) = (out.positions.get(edge.i), out.positions.get(edge.j))
            else {
                continue;
            };
            let z2 = (xi - xj).norm_squared();
            *de = sat(z2.sqrt_fast() - d);
            let ek = z2 - d2;
            v += ek * ek;
        }
        out.potential = sat(v * T::of_f64(0.25));
        out.flags.fault = None;
        Ok(())
    }
}
