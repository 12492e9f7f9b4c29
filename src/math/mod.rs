//! The numeric layer: the scalar trait and every numeric kernel of the
//! crate.
//!
//! The domain modules (graph, framework, formation, arm, impedance, hitl)
//! take their arithmetic from here and this module imports nothing from
//! them. Each kernel states its accuracy:
//!
//! - [`Real`], sealed, implemented for `f32` (firmware on a Cortex-M4F,
//!   whose FPU is single precision) and `f64` (desktop);
//! - [`sin_cos`]: within `2^-52` (`f64`, `|x| ≤ 2^20`) or `1e-7` (`f32`,
//!   every finite `x`) of the exact values;
//! - [`atan2`], off the control path (inverse kinematics);
//! - [`sqrt`]: correctly rounded (`f64`) or within 1 ulp of it (`f32`);
//! - [`FiniteCheck`]: the finiteness test of the control path (callers
//!   add, then check once; the proof is in its docs);
//! - inside the crate: Euclidean norms that neither underflow nor overflow,
//!   3×3 solves (adjugate, Cholesky, damped least squares), Jacobi
//!   eigenvalues and singular values, and the vector operations of
//!   iterative solvers on stacked agent vectors.
//!
//! The `f32` kernels never touch `f64` or `libm`, so an `f32` build runs on
//! a single-precision FPU at full speed.

mod eigen;
mod finite;
mod linalg;
mod norm;
mod real;
mod sqrt;
pub(crate) mod stacked;
mod trig;

pub(crate) use eigen::{
    Square, singular_values, singular_values3, sym_eigenvalues3, symmetric_eigenvalues,
};
pub use finite::{FiniteCheck, all_finite};
pub(crate) use linalg::{adjugate, cholesky3, dls_solve, solve_scaled};
pub(crate) use norm::{Scaled, norm};
pub use real::Real;
pub(crate) use real::c;
pub use sqrt::sqrt;
pub use trig::{SIN_COS_F32_REDUCTION_MAX, atan2, sin_cos, sin_cos3};
