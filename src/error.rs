//! [`Error`]: any error of setting the crate up, in one type.

use core::fmt;

use crate::arm::ArmError;
use crate::formation::{FormationError, LawError};
use crate::framework::FrameworkError;
use crate::graph::GraphError;
use crate::hitl::HitlError;
use crate::impedance::ImpedanceError;
use crate::sim::SimError;

/// Any error of the crate's constructors and checks, for start-up code that
/// builds a loop from several of them: every error type of the crate
/// converts into it, so `?` works across them in a function returning
/// `Result<_, hitl_formation::Error>`. Firmware without an allocator has no
/// `Box<dyn Error>`; this is the same convenience without one (a `Copy`
/// value, no heap). [`source`](core::error::Error::source) gives the error
/// it wraps.
///
/// ```
/// use hitl_formation::{Formation, GradientLaw, Graph};
/// use hitl_formation::nalgebra::Vector3;
///
/// fn law() -> Result<GradientLaw<f64, 3, 3>, hitl_formation::Error> {
///     let graph = Graph::<3, 3>::from_edges(3, &[(0, 1), (1, 2), (0, 2)])?;
///     let shape = [
///         Vector3::new(0.0, 0.0, 0.0),
///         Vector3::new(0.3, 0.0, 0.0),
///         Vector3::new(0.15, 0.26, 0.0),
///     ];
///     let formation = Formation::from_reference(graph, &shape)?;
///     Ok(GradientLaw::uniform(formation, 1.0)?.with_leaders(&[0])?)
/// }
/// assert!(law().is_ok());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Error {
    /// From [`Graph`](crate::Graph) construction.
    Graph(GraphError),
    /// From [`Formation`](crate::Formation) construction or its checks.
    Formation(FormationError),
    /// From a rigidity test ([`Framework`](crate::Framework)).
    Framework(FrameworkError),
    /// From a formation law's construction or evaluation.
    Law(LawError),
    /// From an arm's construction, kinematics or solvers.
    Arm(ArmError),
    /// From the impedance law's construction.
    Impedance(ImpedanceError),
    /// From the HITL loop's construction.
    Hitl(HitlError),
    /// From a simulation model's construction.
    Sim(SimError),
}

macro_rules! wrap {
    ($($variant:ident($ty:ty)),* $(,)?) => {
        $(
            impl From<$ty> for Error {
                fn from(e: $ty) -> Self {
                    Self::$variant(e)
                }
            }
        )*
    };
}

wrap!(
    Graph(GraphError),
    Formation(FormationError),
    Framework(FrameworkError),
    Law(LawError),
    Arm(ArmError),
    Impedance(ImpedanceError),
    Hitl(HitlError),
    Sim(SimError),
);

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Graph(e) => write!(f, "graph: {e}"),
            Self::Formation(e) => write!(f, "formation: {e}"),
            Self::Framework(e) => write!(f, "framework: {e}"),
            Self::Law(e) => write!(f, "formation law: {e}"),
            Self::Arm(e) => write!(f, "arm: {e}"),
            Self::Impedance(e) => write!(f, "impedance: {e}"),
            Self::Hitl(e) => write!(f, "HITL loop: {e}"),
            Self::Sim(e) => write!(f, "simulation: {e}"),
        }
    }
}

impl core::error::Error for Error {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        Some(match self {
            Self::Graph(e) => e,
            Self::Formation(e) => e,
            Self::Framework(e) => e,
            Self::Law(e) => e,
            Self::Arm(e) => e,
            Self::Impedance(e) => e,
            Self::Hitl(e) => e,
            Self::Sim(e) => e,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::error::Error as _;

    /// Every error type converts, keeps its value, names its source, and
    /// says where it came from.
    #[test]
    fn every_error_converts_and_keeps_its_source() {
        let cases: [(Error, &str); 8] = [
            (GraphError::SelfLoop { agent: 1 }.into(), "graph: "),
            (FormationError::NonPositiveDistance { edge: 2 }.into(), "formation: "),
            (FrameworkError::NonFinitePosition { agent: 0 }.into(), "framework: "),
            (LawError::MissingVelocities.into(), "formation law: "),
            (ArmError::Unreachable.into(), "arm: "),
            (ImpedanceError::NonFinite("mass").into(), "impedance: "),
            (HitlError::NonFinite("leak").into(), "HITL loop: "),
            (SimError::NonFinite("t").into(), "simulation: "),
        ];
        for (e, prefix) in cases {
            let shown = std::format!("{e}");
            let inner = std::format!("{}", e.source().expect("a source"));
            assert_eq!(shown, std::format!("{prefix}{inner}"), "{e:?}");
        }
        assert_eq!(
            Error::from(ArmError::Unreachable),
            Error::Arm(ArmError::Unreachable)
        );
    }
}
