//! Construction errors and run-time faults of the impedance law.

use core::fmt;

/// Why an [`Impedance`](super::Impedance) configuration was refused.
///
/// Every payload names the offending builder parameter (`"period"`,
/// `"cutoff"`, `"mass"`, `"damping"`, `"stiffness"`, `"force_limit"`,
/// `"torque_limits"`, `"torque_rate_limit"`, `"device_damping"`), except
/// [`ImpedanceError::NotPassive`], whose payload names the failing axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum ImpedanceError {
    /// The parameter holds a NaN or an infinity.
    NonFinite(&'static str),
    /// The parameter must be strictly positive (period, cutoff, limits).
    NotPositive(&'static str),
    /// The parameter (or a diagonal entry of a gain matrix) is negative.
    Negative(&'static str),
    /// The gain matrix is not symmetric within tolerance.
    Asymmetric(&'static str),
    /// The symmetric gain matrix has a negative eigenvalue beyond tolerance.
    NotPositiveSemidefinite(&'static str),
    /// The parameter is outside its documented range (the filter cutoff
    /// must satisfy `cutoff · period ≤ 2`).
    OutOfRange(&'static str),
    /// Passivity was required and the Colgate–Schenkel margin of this axis
    /// (`"x"`, `"y"` or `"z"`) is not positive.
    NotPassive(&'static str),
}

impl fmt::Display for ImpedanceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite(p) => write!(f, "impedance parameter `{p}` is not finite"),
            Self::NotPositive(p) => write!(f, "impedance parameter `{p}` must be positive"),
            Self::Negative(p) => write!(f, "impedance parameter `{p}` is negative"),
            Self::Asymmetric(p) => write!(f, "impedance gain `{p}` is not symmetric"),
            Self::NotPositiveSemidefinite(p) => {
                write!(f, "impedance gain `{p}` is not positive semi-definite")
            }
            Self::OutOfRange(p) => write!(f, "impedance parameter `{p}` is out of range"),
            Self::NotPassive(axis) => write!(
                f,
                "impedance gains violate the passivity bound on axis `{axis}`"
            ),
        }
    }
}

impl core::error::Error for ImpedanceError {}

/// A run-time fault of the law: the update returned zero force and zero
/// torque.
///
/// Faults latch in the [`ImpedanceState`](super::ImpedanceState): every
/// later update returns zero and the same fault until
/// [`ImpedanceState::reset`](super::ImpedanceState::reset).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum Fault {
    /// An input held a NaN or an infinity; the payload names it
    /// (`"error"`, `"force"`, `"jacobian"` or `"gravity"`).
    NonFiniteInput(&'static str),
    /// The filter or torque state held a NaN or an infinity.
    NonFiniteState,
    /// Finite inputs produced a non-finite result (overflow); the payload
    /// names it (`"force"` or `"torque"`).
    NonFiniteOutput(&'static str),
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFiniteInput(p) => write!(f, "impedance input `{p}` is not finite"),
            Self::NonFiniteState => write!(f, "impedance state is not finite"),
            Self::NonFiniteOutput(p) => write!(f, "impedance output `{p}` overflowed"),
        }
    }
}

impl core::error::Error for Fault {}
