//! The main types of each layer, for a glob import.
//!
//! ```
//! use hitl_formation::prelude::*;
//! ```
//!
//! The data flow, in order: a sensing [`Graph`] with positions is a
//! [`Framework`] (rigidity); with prescribed distances it is a
//! [`Formation`], which the laws [`GradientLaw`] (6) and [`ModifiedLaw`]
//! (9) hold through the [`FormationLaw`] interface, one robot at a time
//! through an [`AgentController`]; [`Arm3`] gives the kinematics of each
//! robot, [`Impedance`] the master arm's law (13), and [`Hitl`] runs the
//! loop. Everything else is reached by its module path
//! (`hitl_formation::formation::VelocityLimit`, ...).

pub use crate::Error;
pub use crate::arm::{Arm3, JointLimits, Kinematics};
pub use crate::formation::{
    AgentController, DifferenceFilter, Formation, FormationLaw, GradientLaw, LawInput, ModifiedLaw,
    RateSource,
};
pub use crate::framework::Framework;
pub use crate::graph::Graph;
pub use crate::hitl::{FollowerReading, Hitl, HitlInput, HitlOutput, HitlParams, HitlState};
pub use crate::impedance::{Impedance, ImpedanceState};
pub use crate::math::Real;
