use core::fmt;

use hitl_formation::Real;
use nalgebra::Vector3;

/// A simulation model or scenario was given a bad parameter, or a run could
/// not go on.
///
/// Each parameter variant names the parameter as its constructor or field
/// spells it, with the value and the limit it broke. Values are reported in
/// `f64`, which holds every `f32` and `f64` exactly.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum SimError {
    /// A parameter is NaN or infinite.
    NonFinite(&'static str),
    /// A parameter that must be positive is zero or negative.
    NonPositive {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A parameter that must be non-negative is negative.
    Negative {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A parameter is outside its closed range `[min, max]`.
    OutOfRange {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The least value allowed.
        min: f64,
        /// The greatest value allowed.
        max: f64,
    },
    /// A time window does not start before it ends (s).
    EmptyWindow {
        /// The window.
        name: &'static str,
        /// Its start (s).
        start: f64,
        /// Its end (s).
        end: f64,
    },
    /// An arm cannot reach the position the run asks of it: the start of
    /// the shape, or the hand's position when the intention leaves the
    /// master's workspace.
    Unreachable {
        /// The arm: `"master"`, `"follower 1"` or `"follower 2"`.
        arm: &'static str,
        /// The simulated time (s).
        t: f64,
    },
    /// The library refused the configuration ([`PaperConfig`]'s builders,
    /// an agent controller).
    ///
    /// [`PaperConfig`]: hitl_workloads::PaperConfig
    Setup(hitl_formation::Error),
    /// A library call of the run failed (an agent controller, a resolved
    /// rate) at simulated time `t` (s).
    Step {
        /// The simulated time (s).
        t: f64,
        /// The library's error.
        error: hitl_formation::Error,
    },
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite(p) => write!(f, "parameter `{p}` must be finite"),
            Self::NonPositive { name, value } => {
                write!(f, "parameter `{name}` must be positive, got {value}")
            }
            Self::Negative { name, value } => {
                write!(f, "parameter `{name}` must not be negative, got {value}")
            }
            Self::OutOfRange {
                name,
                value,
                min,
                max,
            } => write!(
                f,
                "parameter `{name}` must be in [{min}, {max}], got {value}"
            ),
            Self::EmptyWindow { name, start, end } => write!(
                f,
                "window `{name}` must start before it ends, got [{start}, {end}] s"
            ),
            Self::Unreachable { arm, t } => {
                write!(f, "the {arm} cannot reach its position at t = {t} s")
            }
            Self::Setup(e) => write!(f, "set-up refused: {e}"),
            Self::Step { t, error } => write!(f, "at t = {t} s: {error}"),
        }
    }
}

impl core::error::Error for SimError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            Self::Setup(e) | Self::Step { error: e, .. } => Some(e),
            _ => None,
        }
    }
}

impl From<hitl_formation::Error> for SimError {
    fn from(e: hitl_formation::Error) -> Self {
        Self::Setup(e)
    }
}

pub(crate) fn finite_vec<T: Real>(v: &Vector3<T>, name: &'static str) -> Result<(), SimError> {
    if v.iter().all(|x| x.finite()) {
        Ok(())
    } else {
        Err(SimError::NonFinite(name))
    }
}

pub(crate) fn positive<T: Real>(v: T, name: &'static str) -> Result<(), SimError> {
    if !v.finite() {
        Err(SimError::NonFinite(name))
    } else if v <= T::zero() {
        Err(SimError::NonPositive {
            name,
            value: v.as_f64(),
        })
    } else {
        Ok(())
    }
}

pub(crate) fn non_negative<T: Real>(v: T, name: &'static str) -> Result<(), SimError> {
    if !v.finite() {
        Err(SimError::NonFinite(name))
    } else if v < T::zero() {
        Err(SimError::Negative {
            name,
            value: v.as_f64(),
        })
    } else {
        Ok(())
    }
}
