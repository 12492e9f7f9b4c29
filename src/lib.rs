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

/// Every item of the crate, only with a math feature: without one, the
/// `compile_error!` above is the only error (not a cascade of missing
/// `RealField` implementations from nalgebra).
macro_rules! with_math {
    ($($item:item)*) => {
        $(
            #[cfg(any(feature = "std", feature = "libm"))]
            $item
        )*
    };
}

with_math! {
    pub mod arm;
    #[cfg(feature = "serde")]
    pub mod config;
    pub mod error;
    pub mod formation;
    pub mod framework;
    pub mod graph;
    pub mod hitl;
    pub mod impedance;
    pub mod math;

    pub mod prelude;

    pub use error::Error;
    pub use math::Real;

    /// The `nalgebra` this crate is built on (its vectors and matrices are in
    /// every signature), so that users need not match its version by hand.
    pub use nalgebra;
}
