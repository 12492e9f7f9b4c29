//! Fuzz harnesses for `hitl-formation`.
//!
//! Each module has a `run(data: &[u8])` that decodes the bytes into a
//! configuration and a sequence of calls, makes the calls, and asserts the
//! library's documented guarantees (a failed assertion is a crash, as is a
//! panic inside the library):
//!
//! - [`graph_formation`]: graph constructors, edge insertion, formations
//!   from distances and from reference configurations, rigidity, step bound;
//! - [`laws`]: laws (6) and (9) with all three rate sources, leaders,
//!   velocity saturation and the per-robot controller;
//! - [`arm`]: every arm preset and a DH chain: FK/Jacobian, analytic and
//!   DLS inverse kinematics, resolved rate, singularity measures, gravity;
//! - [`impedance`]: the impedance builder and law (13) with limits, faults
//!   and resets;
//! - [`hitl`]: the HITL loop's constructor and tick on arbitrary arms,
//!   laws, gains and readings (stale, non-finite, frozen, jumping).
//!
//! The same functions back the libFuzzer targets (`fuzz_targets/`) and the
//! libFuzzer-free smoke runner (`src/bin/smoke.rs`).

pub mod arm;
pub mod bytes;
pub mod graph_formation;
pub mod hitl;
pub mod impedance;
pub mod laws;

/// The harnesses by name, in the order the scripts run them.
pub const TARGETS: [(&str, fn(&[u8])); 5] = [
    ("graph_formation", graph_formation::run),
    ("laws", laws::run),
    ("arm", arm::run),
    ("impedance", impedance::run),
    ("hitl", hitl::run),
];
