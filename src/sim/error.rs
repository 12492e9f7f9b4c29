use core::fmt;

/// A simulation model was given a bad parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum SimError {
    /// A parameter is NaN or infinite.
    NonFinite(&'static str),
    /// A parameter that must be positive is zero or negative.
    NonPositive(&'static str),
    /// A parameter that must be non-negative is negative.
    Negative(&'static str),
    /// A time window is empty or reversed.
    BadWindow(&'static str),
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite(p) => write!(f, "{p} is not finite"),
            Self::NonPositive(p) => write!(f, "{p} must be positive"),
            Self::Negative(p) => write!(f, "{p} must not be negative"),
            Self::BadWindow(p) => write!(f, "{p} must start before it ends"),
        }
    }
}

impl core::error::Error for SimError {}

use crate::math::Real;
use nalgebra::Vector3;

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
        Err(SimError::NonPositive(name))
    } else {
        Ok(())
    }
}

pub(crate) fn non_negative<T: Real>(v: T, name: &'static str) -> Result<(), SimError> {
    if !v.finite() {
        Err(SimError::NonFinite(name))
    } else if v < T::zero() {
        Err(SimError::Negative(name))
    } else {
        Ok(())
    }
}
