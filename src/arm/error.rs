//! Errors of the arm module.

use core::fmt;

/// What went wrong in an arm construction or an arm computation.
///
/// Small and `Copy`, so it can be returned from the control path. Payloads
/// name the offending parameter or input (`"a2"`, `"q"`, `"target"`), never
/// a value of a fixed float type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ArmError {
    /// A parameter or an input is NaN or infinite where a finite value is
    /// required. The payload names it.
    NonFinite(&'static str),
    /// A parameter is finite but outside its admissible range (for example a
    /// link length that must be positive). The payload names it and the rule.
    InvalidParameter(&'static str),
    /// A joint limit pair has `lo > hi` (or a rate limit is not positive).
    /// The payload names the joint limit.
    InvalidLimits(&'static str),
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
            Self::NonFinite(what) => write!(f, "arm: `{what}` is not finite"),
            Self::InvalidParameter(what) => write!(f, "arm: invalid parameter: {what}"),
            Self::InvalidLimits(what) => write!(f, "arm: invalid joint limits: {what}"),
            Self::Unreachable => f.write_str("arm: target outside the workspace"),
            Self::OutOfLimits => {
                f.write_str("arm: target reachable only outside the joint position limits")
            }
            Self::NoClosedForm => {
                f.write_str("arm: no closed-form inverse kinematics for a general DH chain")
            }
            Self::LocalMinimum { iterations } => write!(
                f,
                "arm: damped least squares stalled away from the target after {iterations} iterations"
            ),
            Self::NoConvergence { iterations } => write!(
                f,
                "arm: damped least squares did not converge in {iterations} iterations"
            ),
        }
    }
}

impl core::error::Error for ArmError {}
