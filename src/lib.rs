#![doc = include_str!("../README.md")]
#![no_std]
#![cfg_attr(docsrs, feature(doc_cfg))]

#[cfg(feature = "std")]
extern crate std;

#[cfg(not(any(feature = "std", feature = "libm")))]
compile_error!(
    "hitl-formation needs floating-point math: enable the `std` feature (default) \
     or, on targets without std, the `libm` feature"
);

pub mod arm;
pub mod scalar;

pub use arm::{Arm3, ArmError, JointLimits, Kinematics};
pub use scalar::Real;
