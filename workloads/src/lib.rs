//! Workloads shared by the `hitl-formation` firmware image, its instruction
//! counters, its benches and its simulation, so that all of them measure
//! and run the same code on the same data:
//!
//! - [`PaperConfig`]: the paper's configuration (arms, shape, gains of laws (6)
//!   and (9), impedance law (13), HITL parameters), generic over the scalar
//!   so that the `f32` firmware and the `f64` simulation share one
//!   definition;
//! - [`measured`]: the paper's loop built, primed by a seeded drive and
//!   ticked, and the per-piece workloads on the data of that tick;
//! - [`seeded`]: seeded arms, joint pools, formations and impedance inputs
//!   of the benches and the host counter.
//!
//! `no_std`; the `std` feature (host) or the `libm` feature (firmware)
//! selects the library's float math.
#![no_std]

#[cfg(feature = "std")]
extern crate alloc;

pub mod measured;
mod paper;
pub mod seeded;

pub use measured::{
    ANGLES, Bench, Law, LawState, Loop, LoopState, PRIME_TICKS, Parts, TickOutput, build,
    fk_jacobian_arm, fk_jacobian_elbow, impedance_step, law_inputs, max_diff, resolved_rate, setup,
    tick, tick_into, tick_is_live, tick_max_diff,
};
pub use paper::{PERIOD, PaperConfig, PaperHitl};
