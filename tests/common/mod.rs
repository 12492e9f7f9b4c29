//! The shared test support of the integration tests (`tests/*.rs`): scalar
//! helpers and tolerances, the runners that run one generic test for `f32`
//! and `f64`, formation cases ([`formations`]) and arm presets ([`arms`]).
//!
//! Each test file that needs it declares `mod common;`; what a file does not
//! use is dead code there, hence the `allow`s.
#![allow(dead_code, unused_imports, unused_macros)]

pub mod arms;
pub mod formations;

pub use arms::*;
pub use formations::*;

use hitl_formation::Real;
use nalgebra::{SMatrix, SVector, Vector2, Vector3};
use proptest::test_runner::TestCaseError;

// ------------------------------------------------------------ scalars

/// `x` in the scalar type under test.
pub fn t<T: Real>(x: f64) -> T {
    T::of_f64(x)
}

/// A 2-vector in the scalar type under test.
pub fn v2<T: Real>(x: f64, y: f64) -> Vector2<T> {
    Vector2::new(t(x), t(y))
}

/// A 3-vector in the scalar type under test.
pub fn v3<T: Real>(x: f64, y: f64, z: f64) -> Vector3<T> {
    Vector3::new(t(x), t(y), t(z))
}

/// A vector or matrix in `f64`, for comparisons in the wider type.
pub fn to64<T: Real, const R: usize, const C: usize>(p: &SMatrix<T, R, C>) -> SMatrix<f64, R, C> {
    p.map(|a| a.as_f64())
}

/// An `f64` vector or matrix cast to the scalar type under test.
pub fn from64<T: Real, const R: usize, const C: usize>(p: &SMatrix<f64, R, C>) -> SMatrix<T, R, C> {
    p.map(T::of_f64)
}

// ------------------------------------------------------------ tolerances

/// Whether the scalar type under test is `f32` (`Real` is sealed to `f32`
/// and `f64`, so the machine epsilon tells them apart).
pub fn is_f32<T: Real>() -> bool {
    T::EPSILON.as_f64() > 1e-10
}

/// Picks a tolerance (or any figure) by scalar type.
pub fn tol<T: Real>(t32: f64, t64: f64) -> f64 {
    if is_f32::<T>() { t32 } else { t64 }
}

/// The relative tolerance of the formation-law property tests: the
/// rounding of sums over a few edges, in units of the case's scale.
pub fn rel_tol<T: Real>() -> f64 {
    tol::<T>(2e-5, 1e-11)
}

/// Largest coordinate difference between two lists (in f64).
pub fn max_diff<T: Real, const D: usize>(a: &[SVector<T, D>], b: &[SVector<T, D>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (to64(p) - to64(q)).amax())
        .fold(0.0, f64::max)
}

// ------------------------------------------------------------ runners

/// The outcome of a property check: `Result<(), String>` or
/// `Result<(), TestCaseError>`, as a proptest case outcome.
pub trait CheckOutcome {
    /// The outcome as proptest takes it.
    fn into_case(self) -> Result<(), TestCaseError>;
}

impl CheckOutcome for Result<(), String> {
    fn into_case(self) -> Result<(), TestCaseError> {
        self.map_err(TestCaseError::fail)
    }
}

impl CheckOutcome for Result<(), TestCaseError> {
    fn into_case(self) -> Result<(), TestCaseError> {
        self
    }
}

/// Runs each generic test `fn name<T: Real>()` for `f32` and `f64`: the
/// tests are `name::f32` and `name::f64`.
macro_rules! for_both_floats {
    ($($name:ident),+ $(,)?) => {
        $(
            mod $name {
                #[test]
                fn f32() {
                    super::$name::<f32>();
                }
                #[test]
                fn f64() {
                    super::$name::<f64>();
                }
            }
        )+
    };
}
pub(crate) use for_both_floats;

/// Runs a property check for `f32` and `f64` as the proptest tests
/// `name::f32` and `name::f64`, `cases` cases each. The check is an
/// expression in the type alias `T` (bound to `f32`, then `f64`) and the
/// drawn arguments, giving a [`CheckOutcome`]:
/// `prop_for_both_floats!(name, 64, (u in strategy()), check::<T, 2>(&u));`,
/// or the name of a `fn check<T: Real>(..)` taking the drawn arguments in
/// order: `prop_for_both_floats!(name, 64, (u in strategy()), check);`.
macro_rules! prop_for_both_floats {
    ($name:ident, $cases:expr, ($($arg:ident in $strat:expr),+ $(,)?), $check:ident) => {
        prop_for_both_floats!($name, $cases, ($($arg in $strat),+), $check::<T>($($arg),+));
    };
    ($name:ident, $cases:expr, ($($arg:ident in $strat:expr),+ $(,)?), $check:expr) => {
        mod $name {
            use super::*;
            proptest::proptest! {
                #![proptest_config(proptest::test_runner::Config::with_cases($cases))]
                #[test]
                fn f32($($arg in $strat),+) {
                    type T = f32;
                    $crate::common::CheckOutcome::into_case($check)?;
                }
                #[test]
                fn f64($($arg in $strat),+) {
                    type T = f64;
                    $crate::common::CheckOutcome::into_case($check)?;
                }
            }
        }
    };
}
pub(crate) use prop_for_both_floats;

/// SplitMix64: a small seeded generator, so generated test sets are
/// reproducible.
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[-1, 1)`.
    pub fn symmetric(&mut self) -> f64 {
        self.unit() * 2.0 - 1.0
    }

    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Log-uniform in `[lo, hi]`.
    pub fn decades(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + (hi.ln() - lo.ln()) * self.unit()).exp()
    }

    /// Uniform in `0..n`.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}
