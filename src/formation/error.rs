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
    /// A formation error (distances, triangles, the graph), shown as it is.
    Formation(FormationError),
    /// A position or buffer error, the framework's checks
    /// ([`FrameworkError::PositionCount`],
    /// [`FrameworkError::NonFinitePosition`],
    /// [`FrameworkError::BufferTooSmall`]), shown as it is.
    Framework(FrameworkError),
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
            Self::Framework(e) => fmt::Display::fmt(&e, f),
        }
    }
}

impl core::error::Error for LawError {}

/// A formation error that is the framework's position or buffer check
/// becomes [`LawError::Framework`], so that each error has one form.
impl From<FormationError> for LawError {
    fn from(e: FormationError) -> Self {
        match e {
            FormationError::Framework(e) => Self::Framework(e),
            e => Self::Formation(e),
        }
    }
}

impl From<FrameworkError> for LawError {
    fn from(e: FrameworkError) -> Self {
        Self::Framework(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate alloc;
    use alloc::format;

    /// A framework error reaches a law error in one form, whether it comes
    /// straight from the framework's checks or through a formation's, and
    /// shows the framework's words with no prefix of its own.
    #[test]
    fn framework_errors_have_one_form_and_their_own_words() {
        let inner = FrameworkError::NonFinitePosition { agent: 3 };
        let direct = LawError::from(inner);
        let via_formation = LawError::from(FormationError::Framework(inner));
        assert_eq!(direct, LawError::Framework(inner));
        assert_eq!(via_formation, direct);
        assert_eq!(format!("{direct}"), format!("{inner}"));
        assert_eq!(format!("{direct}"), "position of agent 3 must be finite");
        let shape = FormationError::NonFiniteDistance { edge: 1 };
        assert_eq!(LawError::from(shape), LawError::Formation(shape));
    }
}
