//! Peer kinematics libraries on the elbow arm of `hitl-formation`, for the
//! comparisons of `cargo xtask count-peers` and of the `arm` bench:
//!
//! - [`k_elbow`]: the arm as a chain of the `k` crate;
//! - [`reference`](mod@reference): the arm, the joint pool of the host FK+J workload and
//!   this crate's FK+J of every joint vector, which each peer must
//!   reproduce before it is counted (the Pinocchio harness,
//!   `peers/pinocchio/fkj.cpp`, reads them as text).
//!
//! Every peer builds the same arm from the same numbers
//! ([`hitl_workloads::seeded::ELBOW`] on [`hitl_workloads::seeded::base`]):
//! the standard DH table of `ElbowDims::dh` (`docs/design.md#arms`),
//! joint 1 about `z0` at the base, joint 2 about `z1` after `Tz(d1)
//! Rx(π/2)`, joint 3 about `z2` after `Tx(a2)`, the tool at `Tx(a3)`.

pub mod k_elbow;
pub mod reference;

/// The `k` crate, for the bounds its chains put on the scalar.
pub use k;
