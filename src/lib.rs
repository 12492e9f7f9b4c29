#![doc = include_str!("../docs/crate.md")]
#![no_std]
#![cfg_attr(docsrs, feature(doc_cfg))]

#[cfg(feature = "std")]
extern crate std;

/// The README's examples, compiled and run as doc tests (the README itself
/// is not the crate's front page: its images do not render there).
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

#[cfg(not(any(feature = "std", feature = "libm")))]
compile_error!(
    "hitl-formation needs floating-point math: enable the `std` feature (default) \
     or, on targets without std, the `libm` feature"
);

// Every item of the crate needs a math feature: without one, the
// `compile_error!` above is the only error (not a cascade of missing
// `RealField` implementations from nalgebra). The modules are declared
// plainly, one `cfg` each (not through a macro), so that the tools that
// walk the module tree find them: rustfmt, and cargo-mutants.
#[cfg(any(feature = "std", feature = "libm"))]
pub mod arm;
#[cfg(all(feature = "serde", any(feature = "std", feature = "libm")))]
pub mod config;
#[cfg(any(feature = "std", feature = "libm"))]
pub mod error;
#[cfg(any(feature = "std", feature = "libm"))]
pub mod formation;
#[cfg(any(feature = "std", feature = "libm"))]
pub mod framework;
#[cfg(any(feature = "std", feature = "libm"))]
pub mod graph;
#[cfg(any(feature = "std", feature = "libm"))]
pub mod hitl;
#[cfg(any(feature = "std", feature = "libm"))]
pub mod impedance;
#[cfg(any(feature = "std", feature = "libm"))]
pub mod math;
#[cfg(any(feature = "std", feature = "libm"))]
pub mod prelude;

#[cfg(any(feature = "std", feature = "libm"))]
pub use error::Error;
#[cfg(any(feature = "std", feature = "libm"))]
pub use math::Real;

/// The `nalgebra` this crate is built on (its vectors and matrices are in
/// every signature), so that users need not match its version by hand.
#[cfg(any(feature = "std", feature = "libm"))]
pub use nalgebra;
