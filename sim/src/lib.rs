//! Simulation building blocks for tests, examples and benches (`no_std`
//! too): the leader's intention, a human hand, integrators and metrics.
//!
//! Nothing here is on the firmware control path; it exists so that the
//! library's claims can be checked in closed loop, the way the paper's §IV
//! does, and so that users can reproduce them.

mod decentral;
mod error;
mod hand;
mod integrate;
mod leader;
mod metrics;
mod plant;
mod scenario;

pub use decentral::{DecentralizedScenario, DecentralizedSummary};
pub use error::SimError;
pub use hand::{HumanHand, HumanHandState};
pub use integrate::{rk4_step, semi_implicit_euler_step};
pub use leader::Sinusoid;
pub use metrics::{ErrorStats, WindowedStats, best_fit_rotation};
pub use plant::{JointRatePlant, JointState};
pub use scenario::{LawKind, PaperScenario, Sample, Summary};
