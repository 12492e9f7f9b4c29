//! Formations: the prescribed shape and the distance-based laws that hold it
//! (paper §II, eqs. 6–9; `docs/design.md#formation-laws`).
//!
//! A [`Formation`] is a sensing graph with a prescribed distance `d_k > 0`
//! per edge. Its errors, potential and gradient (eqs. 7–8) are the inputs of
//! every formation law.
//!
//! The laws, for single-integrator agents `ẋ_i = u_i` (eq. 5), with
//! `z_ij = x_i − x_j` and `e_k = |z_k|² − d_k²`:
//!
//! | law | formula | type |
//! |---|---|---|
//! | gradient (6) | `u_i = −Σ_{j∈N_i} δ_k e_k z_ij` | [`GradientLaw`] |
//! | modified (9) | `u_i = −Σ_{j∈N_i} (δ_k e_k + η_k ė_k) z_ij` | [`ModifiedLaw`], `ė_k` from a [`RateSource`] |
//! | per robot | either, from `i`'s own measurements in its own frame | [`AgentController`] |
//!
//! Units: `δ` in 1/(m²·s), `η` in 1/m², `u` in m/s. Both whole-formation
//! laws implement [`FormationLaw`]. Around them: [`VelocityLimit`]
//! (saturation that keeps direction) and [`StepBound`] (the largest stable
//! Euler step / gain).

mod agent;
mod certificate;
mod error;
mod gradient;
mod law;
mod modified;
mod realise;
mod saturation;
mod shape;
mod stability;

pub use agent::{
    AgentController, AgentOutput, AgentRate, AgentState, NeighbourGains, NeighbourReading,
};
pub use certificate::{Certificate, Method, SampledLoop, StabilityReport, StableLimit};
pub use error::LawError;
pub use gradient::GradientLaw;
pub use law::{COLLAPSED_LENGTH_RATIO, FormationLaw, LawInput, LawReport, SolverReport};
pub use modified::{DifferenceFilter, ExactSolver, ModifiedLaw, ModifiedState, RateSource};
pub use saturation::{SaturationReport, VelocityLimit};
pub use shape::{Formation, FormationError};
pub use stability::{GainCheck, StepBound};
