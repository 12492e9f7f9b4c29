//! The crate's error convention, and [`Error`]: any error of the crate in
//! one type.
//!
//! **Convention.** Every error type of the crate is a small `Copy` enum
//! whose variant says what kind of problem it is; its payload names the
//! parameter (a `&'static str`, the name of the argument or field, never a
//! sentence), the index where it is one of many (an edge, an agent, a
//! slot), and the offending [`Value`] and its [`Limit`] where there is one.
//! An inner error's message carries no module prefix: [`Error`] adds its
//! origin exactly once (`"formation law: gain `delta` of edge 1 = 0 must be
//! finite and > 0"`), and an error that wraps another (a formation error
//! inside a law error) shows the inner one as it is.

use core::fmt;

use crate::arm::ArmError;
use crate::formation::{FormationError, LawError};
use crate::framework::FrameworkError;
use crate::graph::GraphError;
use crate::hitl::HitlError;
use crate::impedance::ImpedanceError;
use crate::math::Real;

/// A number in an error's payload: the value that was refused, or a bound
/// of its [`Limit`].
///
/// Stored as `f64` whatever float type the caller uses (an `f32` converts
/// exactly), so one error type serves both. Equality is bitwise (a `NaN`
/// payload equals itself, `0` and `−0` differ), which keeps every error
/// type `Eq` and lets a test compare an error that carries a NaN.
#[derive(Clone, Copy, Debug)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Value(f64);

impl Value {
    /// The value `v`.
    #[inline]
    pub const fn new(v: f64) -> Self {
        Self(v)
    }

    /// The value of a scalar of the crate's float types.
    #[inline]
    pub fn of<T: Real>(v: T) -> Self {
        Self(v.as_f64())
    }

    /// The number.
    #[inline]
    pub const fn get(self) -> f64 {
        self.0
    }
}

impl PartialEq for Value {
    fn eq(&self, other: &Self) -> bool {
        self.0.to_bits() == other.0.to_bits()
    }
}

impl Eq for Value {}

impl From<f64> for Value {
    fn from(v: f64) -> Self {
        Self(v)
    }
}

impl From<f32> for Value {
    fn from(v: f32) -> Self {
        Self(f64::from(v))
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.0, f)
    }
}

/// The range a parameter must lie in, as an error reports it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum Limit {
    /// Finite and `> 0`.
    Positive,
    /// Finite and `≥ 0`.
    NonNegative,
    /// In `[min, max]`, both included (a bound may be infinite).
    Range {
        /// The least allowed value.
        min: Value,
        /// The largest allowed value.
        max: Value,
    },
}

impl Limit {
    /// `true` when `v` satisfies the limit (never for NaN).
    pub fn admits<T: Real>(&self, v: T) -> bool {
        match *self {
            Self::Positive => v.finite() && v > T::zero(),
            Self::NonNegative => v.finite() && v >= T::zero(),
            Self::Range { min, max } => {
                let v = v.as_f64();
                v >= min.get() && v <= max.get()
            }
        }
    }
}

impl fmt::Display for Limit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Positive => write!(f, "finite and > 0"),
            Self::NonNegative => write!(f, "finite and >= 0"),
            Self::Range { min, max } => write!(f, "in [{min}, {max}]"),
        }
    }
}

/// Declares [`Error`] from one table of its variants, each with the error
/// type it wraps and the prefix of its message: the enum, the `From`
/// conversions, `Display` (prefix, then the inner message) and `source`.
macro_rules! crate_error {
    ($(#[$meta:meta])* pub enum Error {
        $($(#[$doc:meta])* $variant:ident($ty:ty) => $prefix:literal),* $(,)?
    }) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        #[cfg_attr(feature = "defmt", derive(defmt::Format))]
        #[non_exhaustive]
        pub enum Error {
            $($(#[$doc])* $variant($ty),)*
        }

        $(
            impl From<$ty> for Error {
                fn from(e: $ty) -> Self {
                    Self::$variant(e)
                }
            }
        )*

        impl fmt::Display for Error {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                match self {
                    $(Self::$variant(e) => write!(f, concat!($prefix, ": {}"), e),)*
                }
            }
        }

        impl core::error::Error for Error {
            fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
                Some(match self {
                    $(Self::$variant(e) => e,)*
                })
            }
        }
    };
}

crate_error! {
    /// Any error of the crate's constructors and checks, for start-up code that
    /// builds a loop from several of them: every error type of the crate
    /// converts into it, so `?` works across them in a function returning
    /// `Result<_, hitl_formation::Error>`. Firmware without an allocator has no
    /// `Box<dyn Error>`; this is the same convenience without one (a `Copy`
    /// value, no heap). [`source`](core::error::Error::source) gives the error
    /// it wraps.
    ///
    /// ```
    /// use hitl_formation::formation::{Formation, GradientLaw};
    /// use hitl_formation::graph::Graph;
    /// use hitl_formation::nalgebra::Vector3;
    ///
    /// fn law() -> Result<GradientLaw<f64, 3, 3>, hitl_formation::Error> {
    ///     let graph = Graph::<3, 3>::from_edges(3, &[(0, 1), (1, 2), (0, 2)])?;
    ///     let shape = [
    ///         Vector3::new(0.0, 0.0, 0.0),
    ///         Vector3::new(0.3, 0.0, 0.0),
    ///         Vector3::new(0.15, 0.26, 0.0),
    ///     ];
    ///     let formation = Formation::from_reference(graph, &shape)?;
    ///     Ok(GradientLaw::uniform(formation, 1.0)?.with_leaders(&[0])?)
    /// }
    /// assert!(law().is_ok());
    /// ```
    pub enum Error {
        /// From [`Graph`](crate::graph::Graph) construction.
        Graph(GraphError) => "graph",
        /// From [`Formation`](crate::formation::Formation) construction or
        /// its checks.
        Formation(FormationError) => "formation",
        /// From a rigidity test ([`Framework`](crate::framework::Framework)).
        Framework(FrameworkError) => "framework",
        /// From a formation law's construction or evaluation.
        Law(LawError) => "formation law",
        /// From an arm's construction, kinematics or solvers.
        Arm(ArmError) => "arm",
        /// From the impedance law's construction.
        Impedance(ImpedanceError) => "impedance",
        /// From the HITL loop's construction.
        Hitl(HitlError) => "HITL loop",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::error::Error as _;

    /// Every error type converts, keeps its value, names its source, and
    /// says where it came from.
    #[test]
    fn every_error_converts_and_keeps_its_source() {
        let cases: [(Error, &str); 7] = [
            (GraphError::SelfLoop { agent: 1 }.into(), "graph: "),
            (
                FormationError::NonPositiveDistance {
                    edge: 2,
                    value: Value::new(0.0),
                }
                .into(),
                "formation: ",
            ),
            (FrameworkError::NonFinitePosition { agent: 0 }.into(), "framework: "),
            (LawError::MissingVelocities.into(), "formation law: "),
            (ArmError::Unreachable.into(), "arm: "),
            (ImpedanceError::NonFinite("mass").into(), "impedance: "),
            (HitlError::NonFinite("leak").into(), "HITL loop: "),
        ];
        for (e, prefix) in cases {
            let shown = std::format!("{e}");
            let inner = std::format!("{}", e.source().expect("a source"));
            assert_eq!(shown, std::format!("{prefix}{inner}"), "{e:?}");
        }
        assert_eq!(
            Error::from(ArmError::Unreachable),
            Error::Arm(ArmError::Unreachable)
        );
    }

    /// A nested error (a formation error inside a law error) shows its
    /// origin once, the outermost, and the inner message as it is.
    #[test]
    fn nested_errors_show_one_origin() {
        let inner = FormationError::NonPositiveDistance {
            edge: 2,
            value: Value::new(-1.0),
        };
        let e = Error::from(LawError::Formation(inner));
        assert_eq!(
            std::format!("{e}"),
            "formation law: distance of edge 2 = -1 m must be > 0"
        );
        let e = Error::from(FormationError::Framework(
            FrameworkError::NonFinitePosition { agent: 3 },
        ));
        assert_eq!(
            std::format!("{e}"),
            "formation: position of agent 3 must be finite"
        );
    }

    /// Payloads are a name, a value and a limit, and display as such.
    #[test]
    fn payloads_name_value_and_limit() {
        let e = LawError::InvalidGain {
            gain: "delta",
            edge: 1,
            value: Value::new(0.0),
            limit: Limit::Positive,
        };
        assert_eq!(
            std::format!("{e}"),
            "gain `delta` of edge 1 = 0 must be finite and > 0"
        );
        let e = LawError::InvalidParameter {
            parameter: "max_age",
            value: Value::new(-0.5),
            limit: Limit::Range {
                min: Value::new(0.0),
                max: Value::new(f64::INFINITY),
            },
        };
        assert_eq!(
            std::format!("{e}"),
            "parameter `max_age` = -0.5 must be in [0, inf]"
        );
    }

    /// `Value` equality is bitwise: a NaN payload equals itself, so errors
    /// carrying one compare; `f32` payloads convert exactly.
    #[test]
    fn value_equality_is_bitwise() {
        assert_eq!(Value::new(f64::NAN), Value::new(f64::NAN));
        assert_ne!(Value::new(0.0), Value::new(-0.0));
        assert_eq!(Value::of(0.1f32), Value::from(0.1f32));
        assert_eq!(Value::of(0.1f32).get(), f64::from(0.1f32));
        assert!(Limit::Positive.admits(1.0f32) && !Limit::Positive.admits(f32::INFINITY));
        assert!(Limit::NonNegative.admits(0.0f64) && !Limit::NonNegative.admits(f64::NAN));
        let r = Limit::Range {
            min: Value::new(1.0),
            max: Value::new(2.0),
        };
        assert!(r.admits(1.0f64) && r.admits(2.0f32) && !r.admits(2.5f64) && !r.admits(f64::NAN));
    }
}
