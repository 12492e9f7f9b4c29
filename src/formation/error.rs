//! Errors of the formation laws, the per-robot controller, saturation and
//! the step bound.

use core::fmt;

use crate::error::{Limit, Value};
use crate::formation::FormationError;
use crate::framework::FrameworkError;

/// What is wrong with a law's configuration or with the data passed to it.
///
/// Configuration errors (gains, periods, leaders) come from the `try_new`
/// constructors; data errors (counts, non-finite inputs) come from the
/// control-path calls, which then leave their outputs zeroed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum LawError {
    /// The number of gains differs from the number of edges.
    GainCount {
        /// Which gain (`"delta"` or `"eta"`).
        gain: &'static str,
        /// Edges in the graph.
        expected: usize,
        /// Gains given.
        got: usize,
    },
    /// A gain is outside its [`Limit`]: `δ_k` must be finite and `> 0`,
    /// `η_k` finite and `≥ 0`.
    InvalidGain {
        /// Which gain (`"delta"` or `"eta"`).
        gain: &'static str,
        /// The edge label `k` (for the per-robot controller: the neighbour
        /// slot).
        edge: usize,
        /// The gain given.
        value: Value,
        /// What it must satisfy.
        limit: Limit,
    },
    /// A scalar parameter is outside its [`Limit`] (a sample period, a
    /// cutoff, a tolerance, a speed or age limit).
    InvalidParameter {
        /// The parameter's name, as in the constructor's signature.
        parameter: &'static str,
        /// The value given.
        value: Value,
        /// What it must satisfy.
        limit: Limit,
    },
    /// The per-robot controller was asked for the exact closed loop
    /// ([`RateSource::Exact`](crate::formation::RateSource::Exact)), a
    /// centralised solve that has no per-robot form.
    CentralisedRate,
    /// A leader index names no agent.
    LeaderOutOfRange {
        /// The index given.
        agent: usize,
        /// The number of agents.
        n: usize,
    },
    /// The same agent was named leader twice.
    DuplicateLeader {
        /// The agent.
        agent: usize,
    },
    /// The number of positions differs from the number of agents.
    PositionCount {
        /// Agents in the formation.
        expected: usize,
        /// Positions given.
        got: usize,
    },
    /// A position has a NaN or infinite coordinate.
    NonFinitePosition {
        /// The agent.
        agent: usize,
    },
    /// An output buffer or workspace is too short.
    BufferTooSmall {
        /// The buffer's parameter name.
        buffer: &'static str,
        /// Length needed.
        needed: usize,
        /// Length given.
        got: usize,
    },
    /// The call needs velocities (measured edge rates, or the exact closed
    /// loop with leaders) and none were given.
    MissingVelocities,
    /// The number of velocities differs from the number of agents.
    VelocityCount {
        /// Agents in the graph.
        expected: usize,
        /// Velocities given.
        got: usize,
    },
    /// A velocity has a NaN or infinite coordinate.
    NonFiniteVelocity {
        /// The agent.
        agent: usize,
    },
    /// All inputs were finite but the law overflowed (absurdly large
    /// positions or gains); the output was zeroed.
    NonFiniteOutput {
        /// The first agent whose input came out non-finite.
        agent: usize,
    },
    /// The per-robot controller got a different number of readings than it
    /// has neighbour slots.
    ReadingCount {
        /// Neighbour slots configured.
        expected: usize,
        /// Readings given.
        got: usize,
    },
    /// An agent index names no agent of the formation.
    AgentOutOfRange {
        /// The index given.
        agent: usize,
        /// The number of agents.
        n: usize,
    },
    /// More neighbours than the per-robot controller's capacity `K`.
    NeighbourCapacity {
        /// Neighbours asked for.
        requested: usize,
        /// The capacity `K`.
        capacity: usize,
    },
    /// The law's sampled loop is unstable at its own period: the
    /// linearised loop's spectral radius is at least 1 (see
    /// [`Certificate`](crate::formation::Certificate)). Opt out with
    /// [`DifferenceFilter::allow_unstable`](crate::formation::DifferenceFilter::allow_unstable).
    Unstable {
        /// The spectral radius `ρ ≥ 1` (dimensionless).
        spectral_radius: Value,
    },
    /// The formation's graph is flexible
    /// ([`Formation::is_flexible`](crate::formation::Formation::is_flexible)):
    /// the distances do not pin the shape down. Opt out with
    /// [`Formation::allow_flexible`](crate::formation::Formation::allow_flexible).
    Flexible,
    /// The prescribed distances do not determine the linearisation the
    /// certificate needs (some two edges at a follower do not close a
    /// triangle of the graph): a realisation of the shape must be given
    /// ([`ModifiedLaw::certify_at`](crate::formation::ModifiedLaw::certify_at)).
    RealisationNeeded,
    /// A formation error (positions, distances, buffers), shown as it is.
    Formation(FormationError),
}

impl LawError {
    /// The messages of the set-up checks of the sampled loop and the shape.
    fn fmt_setup(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::Unstable { spectral_radius } => write!(
                f,
                "sampled loop unstable at its period: spectral radius {spectral_radius} must be < 1"
            ),
            Self::Flexible => write!(f, "the formation's graph is flexible (not rigid)"),
            Self::RealisationNeeded => {
                write!(f, "the distances do not determine the shape's linearisation")
            }
            // Only the three above are passed here.
            _ => fmt::Debug::fmt(self, f),
        }
    }
}

impl fmt::Display for LawError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::GainCount {
                gain,
                expected,
                got,
            } => write!(f, "{got} values of {gain} given for {expected} edges"),
            Self::InvalidGain {
                gain,
                edge,
                value,
                limit,
            } => write!(f, "gain `{gain}` of edge {edge} = {value} must be {limit}"),
            Self::InvalidParameter {
                parameter,
                value,
                limit,
            } => write!(f, "parameter `{parameter}` = {value} must be {limit}"),
            Self::CentralisedRate => write!(
                f,
                "the exact rate source is a centralised solve and has no per-robot form"
            ),
            Self::LeaderOutOfRange { agent, n } => {
                write!(
                    f,
                    "leader {agent} does not exist (the formation has {n} agents)"
                )
            }
            Self::DuplicateLeader { agent } => write!(f, "agent {agent} named leader twice"),
            // The position and buffer errors are the framework's, worded
            // as there.
            Self::PositionCount { expected, got } => {
                FrameworkError::PositionCount { expected, got }.fmt(f)
            }
            Self::NonFinitePosition { agent } => FrameworkError::NonFinitePosition { agent }.fmt(f),
            Self::BufferTooSmall {
                buffer,
                needed,
                got,
            } => FrameworkError::BufferTooSmall {
                buffer,
                needed,
                got,
            }
            .fmt(f),
            Self::MissingVelocities => write!(f, "this law needs velocities and none were given"),
            Self::VelocityCount { expected, got } => {
                write!(f, "{got} velocities given for {expected} agents")
            }
            Self::NonFiniteVelocity { agent } => {
                write!(f, "velocity of agent {agent} must be finite")
            }
            Self::NonFiniteOutput { agent } => write!(
                f,
                "law output of agent {agent} overflowed (inputs finite but too large)"
            ),
            Self::ReadingCount { expected, got } => {
                write!(f, "{got} neighbour readings given for {expected} slots")
            }
            Self::AgentOutOfRange { agent, n } => {
                write!(
                    f,
                    "agent {agent} does not exist (the formation has {n} agents)"
                )
            }
            Self::NeighbourCapacity {
                requested,
                capacity,
            } => write!(
                f,
                "{requested} neighbours asked for, the controller holds at most {capacity}"
            ),
            Self::Unstable { .. } | Self::Flexible | Self::RealisationNeeded => self.fmt_setup(f),
            Self::Formation(e) => fmt::Display::fmt(&e, f),
        }
    }
}

impl core::error::Error for LawError {}

impl From<FormationError> for LawError {
    fn from(e: FormationError) -> Self {
        Self::Formation(e)
    }
}

/// The framework's position and buffer checks, as the laws report them
/// (the same variants, the same words).
impl From<FrameworkError> for LawError {
    fn from(e: FrameworkError) -> Self {
        match e {
            FrameworkError::PositionCount { expected, got } => Self::PositionCount { expected, got },
            FrameworkError::NonFinitePosition { agent } => Self::NonFinitePosition { agent },
            FrameworkError::BufferTooSmall {
                buffer,
                needed,
                got,
            } => Self::BufferTooSmall {
                buffer,
                needed,
                got,
            },
        }
    }
}
