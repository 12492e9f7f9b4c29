//! Errors of the arm module.

use core::fmt;

use crate::Real;

/// What went wrong in an arm construction or an arm computation.
///
/// Small and `Copy`, so it can be returned from the control path. Payloads
/// name the offending parameter or input (`"a2"`, `"q"`, `"target"`) and,
/// where there is one, the limit it broke (`"> 0"`), never a value of a
/// fixed float type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum ArmError {
    /// A parameter or an input is NaN or infinite where a finite value is
    /// required. The payload names it.
    NonFinite(&'static str),
    /// A parameter is finite but outside its admissible range (for example a
    /// link length that must be positive).
    InvalidParameter {
        /// The parameter (`"a2"`, `"tol"`, `"base rotation"`).
        name: &'static str,
        /// What it must be (`"> 0"`).
        limit: &'static str,
    },
    /// A joint limit is not admissible: `lo_i > hi_i`, a position limit on
    /// the wrong side of infinity, or a rate limit that is not positive.
    InvalidLimits {
        /// The limit (`"lo[1]"`, `"rate[0]"`).
        name: &'static str,
        /// What it must be (`"<= hi[1] and < +inf"`).
        limit: &'static str,
    },
    /// The target position is outside the workspace of the arm: no joint
    /// vector reaches it, whatever the joint limits.
    Unreachable,
    /// The target is reachable by the kinematic chain, but every branch of
    /// the analytic solution violates the joint position limits.
    OutOfLimits,
    /// The arm has no closed-form inverse kinematics (a general DH chain):
    /// use the damped-least-squares solver instead.
    NoClosedForm,
    /// Damped least squares stopped at a stationary point of the distance to
    /// the target with the residual above tolerance: the target is
    /// unreachable from this seed (outside the workspace, beyond a joint
    /// limit, or a local minimum). Retrying from another seed may help.
    LocalMinimum {
        /// Iterations done before the stall was detected.
        iterations: u32,
    },
    /// Damped least squares used its iteration budget without reaching the
    /// tolerance and without stalling.
    NoConvergence {
        /// Iterations done (the budget).
        iterations: u32,
    },
}

impl fmt::Display for ArmError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite(name) => write!(f, "`{name}` must be finite"),
            Self::InvalidParameter { name, limit } => write!(f, "`{name}` must be {limit}"),
            Self::InvalidLimits { name, limit } => {
                write!(f, "joint limit `{name}` must be {limit}")
            }
            Self::Unreachable => f.write_str("target outside the workspace"),
            Self::OutOfLimits => {
                f.write_str("target reachable only outside the joint position limits")
            }
            Self::NoClosedForm => {
                f.write_str("no closed-form inverse kinematics for a general DH chain")
            }
            Self::LocalMinimum { iterations } => write!(
                f,
                "damped least squares stalled away from the target after {iterations} iterations"
            ),
            Self::NoConvergence { iterations } => write!(
                f,
                "damped least squares did not converge in {iterations} iterations"
            ),
        }
    }
}

impl core::error::Error for ArmError {}

/// [`ArmError::NonFinite`] naming a parameter that is NaN or infinite.
pub(crate) fn finite<T: Real>(x: T, name: &'static str) -> Result<(), ArmError> {
    if x.finite() {
        Ok(())
    } else {
        Err(ArmError::NonFinite(name))
    }
}

/// [`ArmError::InvalidParameter`] naming a finite parameter that is not
/// positive.
pub(crate) fn positive<T: Real>(x: T, name: &'static str) -> Result<(), ArmError> {
    if x > T::zero() {
        Ok(())
    } else {
        Err(ArmError::InvalidParameter { name, limit: "> 0" })
    }
}
