//! Velocity saturation that keeps direction.

use nalgebra::SVector;

use crate::error::{Limit, Value};
use crate::formation::LawError;
use crate::framework::FrameworkError;
use crate::math::{Real, Scaled, all_finite, sqrt};
use crate::formation::law::check_parameter;

/// A speed limit `|u_i| ≤ v_max` (m/s) applied by scaling: an input over
/// the limit becomes `u_i · v_max / |u_i|`, so its direction is kept.
///
/// This is the motion constraint the paper blames for formation breakups:
/// once several agents saturate, the law is no longer a gradient flow and
/// the formation can lose its shape, so every call reports which agents
/// were limited. A square root is taken only for saturated agents.
///
/// A non-finite input vector (which the laws in this crate never produce) is
/// replaced by zero and counted as saturated. A finite vector so large that
/// `|u_i|²` overflows is scaled like any other (its norm is computed from
/// the vector divided by its largest entry).
///
/// ```
/// use hitl_formation::formation::VelocityLimit;
/// use hitl_formation::nalgebra::Vector2;
/// let lim = VelocityLimit::try_new(1.0).unwrap();
/// let mut u = [Vector2::new(3.0, 4.0), Vector2::new(0.1, 0.0)];
/// let mut flags = [false; 2];
/// let rep = lim.apply(&mut u, Some(&mut flags)).unwrap();
/// assert_eq!((rep.count, rep.first), (1, Some(0)));
/// assert!((u[0] - Vector2::new(0.6, 0.8)).norm() < 1e-12);
/// assert_eq!(flags, [true, false]);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(bound(serialize = "T: crate::Real + serde::Serialize", deserialize = "T: crate::Real + serde::Deserialize<'de>")),
    serde(try_from = "crate::config::RawVelocityLimit<T>", into = "crate::config::RawVelocityLimit<T>")
)]
pub struct VelocityLimit<T> {
    v_max: T,
    v_max2: T,
}

/// The rare branch of [`VelocityLimit::clamp`]: `|u|²` is not finite, either
/// because `u` is (zeroed) or because the square overflowed (scaled through
/// `u / max|u_i|`).
#[cold]
#[inline(never)]
fn clamp_cold<T: Real, const D: usize>(u: &mut SVector<T, D>, v_max: T) -> Option<T> {
    let s = Scaled::of(u);
    if !s.scale.finite() || !all_finite(u.as_slice()) {
        *u = SVector::zeros();
        return Some(T::max_value().unwrap_or(T::one()));
    }
    *u = s.with_norm(v_max);
    // |u| / v_max = m·|unit| / v_max, saturating at the type's maximum.
    let ratio = s.scale / v_max * s.len;
    Some(if ratio.finite() {
        ratio
    } else {
        T::max_value().unwrap_or(T::one())
    })
}

/// Which agents a [`VelocityLimit`] scaled.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SaturationReport<T> {
    /// Number of agents scaled down.
    pub count: usize,
    /// The lowest-numbered agent scaled down, if any.
    pub first: Option<usize>,
    /// The largest `|u_i| / v_max` before scaling among the saturated agents
    /// (`0` when none saturated; the type's maximum for a non-finite input).
    pub worst_ratio: T,
}

impl<T> SaturationReport<T> {
    /// `true` when some agent was limited.
    pub fn active(&self) -> bool {
        self.count > 0
    }
}

impl<T: Real> VelocityLimit<T> {
    /// A limit of `v_max` (m/s).
    ///
    /// # Errors
    /// [`LawError::InvalidParameter`] (`"v_max"`) unless finite and positive
    /// with a square `v_max²` that is finite and a normal number (the range
    /// `[√MIN_POSITIVE, √MAX]` of the type, roughly
    /// `10⁻¹⁹ ≤ v_max ≤ 10¹⁹` for `f32`, `10⁻¹⁵⁴ ≤ v_max ≤ 10¹⁵⁴` for
    /// `f64`), so that the comparison `|u|² ≤ v_max²` is exact in range.
    pub fn try_new(v_max: T) -> Result<Self, LawError> {
        check_parameter("v_max", v_max, Limit::Positive)?;
        let v_max2 = v_max * v_max;
        let min = T::MIN_POSITIVE;
        if !(v_max2.finite() && v_max2 >= min) {
            return Err(LawError::InvalidParameter {
                parameter: "v_max",
                value: Value::of(v_max),
                limit: Limit::Range {
                    min: Value::of(sqrt(min)),
                    max: Value::of(sqrt(T::max_value().unwrap_or(T::one()))),
                },
            });
        }
        Ok(Self { v_max, v_max2 })
    }

    /// The limit `v_max` (m/s).
    pub fn v_max(&self) -> T {
        self.v_max
    }

    /// Limits one vector in place; returns `|u| / v_max` before scaling when
    /// it was scaled (the type's maximum for a non-finite vector, now zero), else `None`.
    #[inline]
    pub fn clamp<const D: usize>(&self, u: &mut SVector<T, D>) -> Option<T> {
        let n2 = u.norm_squared();
        if n2 <= self.v_max2 {
            return None;
        }
        if n2.finite() {
            let norm = sqrt(n2);
            *u *= self.v_max / norm;
            return Some(norm / self.v_max);
        }
        clamp_cold(u, self.v_max)
    }

    /// Limits every entry of `u`. When `flags` is given (at least `u.len()`
    /// long) it receives `true` for each saturated agent, `false` otherwise.
    ///
    /// # Errors
    /// [`FrameworkError::BufferTooSmall`] (as [`LawError::Framework`]) when `flags` is shorter than `u` (then
    /// nothing is changed).
    pub fn apply<const D: usize>(
        &self,
        u: &mut [SVector<T, D>],
        flags: Option<&mut [bool]>,
    ) -> Result<SaturationReport<T>, LawError> {
        self.apply_where(u, flags, |_| true)
    }

    /// Like [`VelocityLimit::apply`], but only for the agents where
    /// `select(i)` is `true` (e.g. `|i| !law.is_leader(i)` to leave the
    /// leaders' law outputs untouched); the others are neither changed nor
    /// flagged.
    ///
    /// # Errors
    /// As [`VelocityLimit::apply`].
    pub fn apply_where<const D: usize>(
        &self,
        u: &mut [SVector<T, D>],
        mut flags: Option<&mut [bool]>,
        mut select: impl FnMut(usize) -> bool,
    ) -> Result<SaturationReport<T>, LawError> {
        if let Some(f) = flags.as_deref()
            && f.len() < u.len()
        {
            return Err(FrameworkError::BufferTooSmall {
                buffer: "flags",
                needed: u.len(),
                got: f.len(),
            }
            .into());
        }
        let mut rep = SaturationReport {
            count: 0,
            first: None,
            worst_ratio: T::zero(),
        };
        for (i, ui) in u.iter_mut().enumerate() {
            let hit = if select(i) { self.clamp(ui) } else { None };
            if let Some(f) = flags.as_deref_mut().and_then(|f| f.get_mut(i)) {
                *f = hit.is_some();
            }
            if let Some(ratio) = hit {
                rep.count += 1;
                rep.first = rep.first.or(Some(i));
                rep.worst_ratio = rep.worst_ratio.max(ratio);
            }
        }
        Ok(rep)
    }
}
