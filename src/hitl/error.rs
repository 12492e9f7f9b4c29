//! Why a [`Hitl`](super::Hitl) was refused at construction, and why a tick
//! gave the safe output.

use core::fmt;

use crate::error::Value;
use crate::formation::LawError;
use crate::impedance::Fault;

/// Why [`HitlBuilder::build`](super::HitlBuilder::build) refused the loop.
///
/// Parameter payloads name the builder method that set the value
/// (`"period"`, `"leak"`, `"speed_limit"`, `"max_master_step"`,
/// `"max_follower_step"`, and `"rate.sigma0"` or `"rate.lambda_max"` for
/// the fields of [`rate`](super::HitlBuilder::rate)).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum HitlError {
    /// The law has more agents than the loop can hold: the capacity `N`, and
    /// at most 64 (the width of the flag masks).
    TooManyAgents {
        /// Agents in the law.
        agents: usize,
        /// The most the loop holds, `min(N, 64)`.
        capacity: usize,
    },
    /// The number of follower arms differs from the law's followers.
    FollowerCount {
        /// Followers in the law (`n − 1`).
        expected: usize,
        /// Arms given.
        got: usize,
    },
    /// Agent 0 must be the law's only leader; the payload is the offending
    /// agent: `0` when agent 0 is not a leader (build the law with
    /// `.with_leaders(&[0])`), another agent when it is a leader too.
    Leaders(usize),
    /// The parameter is NaN or infinite.
    NonFinite(&'static str),
    /// The parameter must be greater than zero.
    NotPositive(&'static str),
    /// The parameter must not be negative.
    Negative(&'static str),
    /// The parameter's square leaves the type's normal range (the tick
    /// compares squared lengths), e.g. a `max_follower_step` above `10¹⁹` m
    /// in `f32`; or, for `"period"`, its reciprocal does (`1/T` overflows).
    OutOfRange(&'static str),
    /// A component's sample period differs from the tick period (beyond
    /// 10⁻⁶ relative); the payload names it: `"impedance"`, or `"law"` for
    /// the law's rate filter ([`FormationLaw::sample_period`]).
    ///
    /// [`FormationLaw::sample_period`]: crate::formation::FormationLaw::sample_period
    PeriodMismatch(&'static str),
    /// The law's sampled loop is unstable at the tick period
    /// ([`FormationLaw::check_sampled`](crate::formation::FormationLaw::check_sampled));
    /// opt out with [`HitlBuilder::allow_unstable`](super::HitlBuilder::allow_unstable).
    Unstable {
        /// The spectral radius `ρ ≥ 1` of the linearised loop
        /// (dimensionless).
        spectral_radius: Value,
    },
}

impl fmt::Display for HitlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::TooManyAgents { agents, capacity } => {
                write!(f, "{agents} agents, more than the capacity of {capacity}")
            }
            Self::FollowerCount { expected, got } => {
                write!(f, "{got} follower arms for {expected} followers")
            }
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
            Self::NonFinite(p) => write!(f, "parameter `{p}` must be finite"),
            Self::NotPositive(p) => write!(f, "parameter `{p}` must be > 0"),
            Self::Negative(p) => write!(f, "parameter `{p}` must be ≥ 0"),
            Self::OutOfRange(p) => {
                write!(f, "parameter `{p}` is too large: its square overflows")
            }
            Self::PeriodMismatch(p) => {
                write!(f, "the sample period of `{p}` differs from the tick period")
            }
            Self::Unstable { spectral_radius } => write!(
                f,
                "the law's sampled loop is unstable at the tick period: spectral radius {spectral_radius} must be < 1"
            ),
        }
    }
}

impl core::error::Error for HitlError {}

/// Why a tick gave the safe output (zero torque, every follower holding).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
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
    /// non-finite or stale); the payload is the agent.
    NoFollowerPosition(usize),
    /// Forward kinematics, a Jacobian, the gravity torques or a follower's
    /// resolved rate came out non-finite (overflow of finite inputs).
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

impl core::error::Error for HitlFault {}
