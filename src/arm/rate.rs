//! Resolved-rate control for follower arms.

use nalgebra::{Matrix3, Vector3};

use super::{Arm3, ArmError, singular_values};
use crate::Real;
use crate::scalar::c;

/// Tuning of the damped resolved-rate solve and of damped least squares.
///
/// Damping law (Nakamura–Hanafusa 1986, Chiaverini 1997): with `σ3` the
/// smallest singular value of `J`,
///
/// ```text
/// λ² = 0                              if σ3 ≥ σ0
/// λ² = λ_max² (1 − (σ3/σ0)²)          if σ3 < σ0
/// ```
///
/// so damping grows smoothly from 0 at `σ3 = σ0` to `λ_max` at the
/// singularity. `σ0` and `λ_max` carry the units of `J` (m/rad for a
/// revolute column); size them to the arm (a few percent of the link
/// length is typical).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateOptions<T> {
    /// Threshold `σ0 > 0` below which damping starts.
    pub sigma0: T,
    /// Damping `λ_max > 0` at the singularity.
    pub lambda_max: T,
}

impl<T: Real> RateOptions<T> {
    /// Validated options: both finite and `> 0`.
    pub fn try_new(sigma0: T, lambda_max: T) -> Result<Self, ArmError> {
        let s = Self { sigma0, lambda_max };
        s.validate()?;
        Ok(s)
    }

    pub(crate) fn validate(&self) -> Result<(), ArmError> {
        if !self.sigma0.finite() {
            return Err(ArmError::NonFinite("sigma0"));
        }
        if !self.lambda_max.finite() {
            return Err(ArmError::NonFinite("lambda_max"));
        }
        if self.sigma0 <= T::zero() {
            return Err(ArmError::InvalidParameter("sigma0 must be > 0"));
        }
        if self.lambda_max <= T::zero() {
            return Err(ArmError::InvalidParameter("lambda_max must be > 0"));
        }
        Ok(())
    }

    /// The damping `λ` for a smallest singular value `σ3` (law above).
    #[inline]
    pub fn damping(&self, sigma_min: T) -> T {
        if sigma_min >= self.sigma0 {
            T::zero()
        } else {
            let r = sigma_min / self.sigma0;
            self.lambda_max * (T::one() - r * r).sqrt_fast()
        }
    }
}

impl<T: Real> Default for RateOptions<T> {
    /// `σ0 = 0.02`, `λ_max = 0.05` (m/rad), suited to links of 0.2–1 m.
    fn default() -> Self {
        Self {
            sigma0: c(0.02),
            lambda_max: c(0.05),
        }
    }
}

/// What the resolved-rate call did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateReport<T> {
    /// Uniform scale `s ∈ [0, 1]` applied to meet the rate limits (`0` only
    /// when it underflows, for a `q̇*` beyond the type's range times the
    /// limit; the returned rate is then `q̇*` scaled through its unit
    /// direction, still within the limits).
    pub scale: T,
    /// `true` when `s < 1` (a rate limit was hit).
    pub saturated: bool,
    /// `true` when damping was applied (`σ3 < σ0`: near a singularity).
    pub damped: bool,
    /// The damping `λ` used (0 when undamped).
    pub damping: T,
    /// Smallest singular value `σ3` of `J`.
    pub sigma_min: T,
}

impl<T: Real> Arm3<T> {
    /// Joint rates `q̇` realising the world-frame tool velocity `ẋ` (m/s) at
    /// `q`, damped near singularities, scaled to the rate limits.
    ///
    /// `q̇* = J⁻¹ ẋ` when `σ3 ≥ σ0`, else the damped least-squares solution
    /// `q̇* = Jᵀ (J Jᵀ + λ² I)⁻¹ ẋ` (see [`RateOptions`]). Then
    /// `q̇ = s q̇*`, `s = min(1, min_i rate_i / |q̇*_i|)`: one uniform scale,
    /// so the direction of `q̇` (and of the realised tool velocity `J q̇`) is
    /// kept. Position limits are not enforced here (the integrator of `q`
    /// clamps). Errors: invalid `opts` as [`RateOptions::try_new`] says
    /// ([`ArmError::NonFinite`] `"sigma0"`/`"lambda_max"` or
    /// [`ArmError::InvalidParameter`]); [`ArmError::NonFinite`] naming
    /// `"q"`, `"xd"` or `"jacobian"`, or `"qd"` when finite inputs gave a
    /// non-finite rate (an overflow: `|ẋ|/σ3` beyond the type's range).
    pub fn resolved_rate(
        &self,
        q: &Vector3<T>,
        xd: &Vector3<T>,
        opts: &RateOptions<T>,
    ) -> Result<(Vector3<T>, RateReport<T>), ArmError> {
        if !q.iter().all(|x| x.finite()) {
            return Err(ArmError::NonFinite("q"));
        }
        self.resolved_rate_with_jacobian(&self.jacobian(q), xd, opts)
    }

    /// [`Arm3::resolved_rate`] with the world Jacobian already computed (from
    /// [`Arm3::fk_jacobian`] in the same tick). Same errors.
    pub fn resolved_rate_with_jacobian(
        &self,
        j: &Matrix3<T>,
        xd: &Vector3<T>,
        opts: &RateOptions<T>,
    ) -> Result<(Vector3<T>, RateReport<T>), ArmError> {
        opts.validate()?;
        if !xd.iter().all(|x| x.finite()) {
            return Err(ArmError::NonFinite("xd"));
        }
        if !j.iter().all(|x| x.finite()) {
            return Err(ArmError::NonFinite("jacobian"));
        }
        let sigma_min = singular_values(j).z;
        let mut lambda = opts.damping(sigma_min);
        let mut qd = None;
        if lambda == T::zero() {
            qd = solve_scaled(j, xd);
        }
        let qd = match qd {
            Some(v) => v,
            None => {
                if lambda == T::zero() {
                    lambda = opts.lambda_max;
                }
                dls_solve(j, xd, lambda)
            }
        };
        if !qd.iter().all(|x| x.finite()) {
            return Err(ArmError::NonFinite("qd"));
        }
        let mut scale = T::one();
        let mut binding = None;
        for i in 0..3 {
            let a = qd[i].abs();
            let lim = self.limits().rate[i];
            if a > lim {
                let s = lim / a;
                if s < scale || binding.is_none() {
                    scale = s;
                    binding = Some(i);
                }
            }
        }
        let qd = match binding {
            None => qd,
            // `lim / a` underflowed (a rate beyond the type's range times
            // the limit): scale through the unit direction instead, so the
            // direction is still kept.
            Some(i) if scale == T::zero() => (qd / qd[i].abs()) * self.limits().rate[i],
            Some(_) => qd * scale,
        };
        // Rounding guard: `qd * scale` is within the limits up to an ulp
        // (several for subnormal limits).
        let r = self.limits().rate;
        let qd = Vector3::from_fn(|i, _| qd[i].max(-r[i]).min(r[i]));
        Ok((
            qd,
            RateReport {
                scale,
                saturated: scale < T::one(),
                damped: lambda > T::zero(),
                damping: lambda,
                sigma_min,
            },
        ))
    }
}

/// `J⁻¹ e`, computed as `(J/m)⁻¹ (e/m)` with `m = max |J_ij|` so the
/// determinant of a well-conditioned but tiny (or huge) `J` does not
/// underflow (or overflow) and fail the inverse. `None` when `J/m` is
/// singular.
pub(crate) fn solve_scaled<T: Real>(j: &Matrix3<T>, e: &Vector3<T>) -> Option<Vector3<T>> {
    let m = j.amax();
    if !(m > T::zero() && m.finite()) {
        return None;
    }
    (j / m).try_inverse().map(|ji| (ji * e) / m)
}

/// `Jᵀ (J Jᵀ + λ² I)⁻¹ e`; zero if the solve fails (only for `λ = 0` and a
/// singular `J`, which callers avoid).
pub(crate) fn dls_solve<T: Real>(j: &Matrix3<T>, e: &Vector3<T>, lambda: T) -> Vector3<T> {
    let m = j * j.transpose() + Matrix3::from_diagonal_element(lambda * lambda);
    match m.cholesky() {
        Some(ch) => j.transpose() * ch.solve(e),
        None => Vector3::zeros(),
    }
}
