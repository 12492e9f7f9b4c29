//! The closed-loop simulation of `hitl-formation`: the paper's experiment
//! (its §IV) with a simulated human at the master.
//!
//! - [`Sinusoid`]: the leader's intention `x_des(t) = x_offs + A ∘ sin(ω t)`;
//! - [`HumanHand`]: the hand holding the master's handle, a mass–spring–damper
//!   pulled towards the intention and pushed by the haptic force;
//! - [`JointRatePlant`]: a follower's joints, with joint-rate saturation and a
//!   first-order actuator lag;
//! - [`rk4_step`], [`semi_implicit_euler_step`]: fixed-step integrators;
//! - [`ErrorStats`], [`WindowedStats`], [`best_fit_rotation`]: the error
//!   metrics (RMS and peak over a transient and a steady window, the
//!   shape's best-fitting rotation);
//! - [`PaperScenario`]: the paper's experiment as one run, the loop built
//!   from the paper configuration [`hitl_workloads::PaperConfig`] (defined
//!   once there, shared with the firmware and the counters);
//! - [`DecentralizedScenario`]: the same experiment with a per-robot
//!   controller on each follower, beside the centralised loop.
//!
//! A crate of its own rather than a feature of the control crate
//! (`docs/design.md#the-simulation-crate`): the control crate's API stays the
//! control path the firmware links, and the models, scenarios and their
//! host-side dependencies stay out of it.
//!
//! ```
//! use hitl_sim::{LawKind, PaperScenario};
//!
//! // Law (9), with and without the haptic force on the hand, for 3 s.
//! let run = |feedback| {
//!     let mut sc = PaperScenario::<f64>::paper(LawKind::Modified, feedback);
//!     sc.duration = 3.0; // s
//!     sc.transient_end = 2.0; // s
//!     sc.run(|_| {})
//! };
//! let (open, felt) = (run(false)?, run(true)?);
//! assert_eq!(felt.faults, 0);
//! // The followers' error against the shape placed at the leader (m).
//! assert!(felt.transient_rms() < open.transient_rms());
//! # Ok::<(), hitl_sim::SimError>(())
//! ```

mod decentral;
mod error;
mod hand;
mod integrate;
mod leader;
mod metrics;
mod plant;
mod run;
mod scenario;

pub use decentral::{DecentralizedScenario, DecentralizedSummary};
pub use error::SimError;
pub use hand::{HumanHand, HumanHandState};
pub use integrate::{rk4_step, semi_implicit_euler_step};
pub use leader::Sinusoid;
pub use metrics::{ErrorStats, WindowedStats, best_fit_rotation};
pub use plant::{JointRatePlant, JointState};
pub use scenario::{LawKind, PaperScenario, Sample, Summary};
