//! Resolved-rate control for follower arms.

use nalgebra::{Matrix3, Vector3};

use super::error::{finite, positive};
use super::{Arm3, ArmError, singular_values};
use crate::Real;
use crate::math::{adjugate, all_finite, c, dls_solve, solve_scaled, sqrt};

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
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(bound(serialize = "T: crate::Real + serde::Serialize", deserialize = "T: crate::Real + serde::Deserialize<'de>")),
    serde(try_from = "crate::config::RawRateOptions<T>", into = "crate::config::RawRateOptions<T>")
)]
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

    /// The error of options that are not valid (the fallback is not
    /// reached: callers ask only when a check failed).
    #[cold]
    #[inline(never)]
    fn invalid(&self) -> ArmError {
        match self.validate() {
            Err(e) => e,
            Ok(()) => ArmError::InvalidParameter {
                name: "RateOptions",
                limit: "valid",
            },
        }
    }

    pub(crate) fn validate(&self) -> Result<(), ArmError> {
        finite(self.sigma0, "sigma0")?;
        finite(self.lambda_max, "lambda_max")?;
        positive(self.sigma0, "sigma0")?;
        positive(self.lambda_max, "lambda_max")
    }

    /// The damping `λ` for a smallest singular value `σ3` (law above).
    #[inline]
    pub fn damping(&self, sigma_min: T) -> T {
        if sigma_min >= self.sigma0 {
            T::zero()
        } else {
            let r = sigma_min / self.sigma0;
            self.lambda_max * sqrt(T::one() - r * r)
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
    /// The value of `σ3` the damping law was evaluated at: a lower bound
    /// `b ≤ σ3` of the smallest singular value of `J`, exact (`b = σ3`)
    /// whenever it is below `σ0`. When the cheap bound
    /// `2|det J| / ‖J‖²_F ≤ σ3` already clears `σ0`, it is that bound and
    /// no singular value decomposition is done (see
    /// [`Arm3::resolved_rate_with_jacobian`]); otherwise `σ3` itself.
    pub sigma_min_bound: T,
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
    ///
    /// **Cost.** The damping needs only to know whether `σ3 ≥ σ0`. Since
    /// `|det J| = σ1 σ2 σ3` and `σ1 σ2 ≤ (σ1² + σ2²)/2 ≤ ‖J‖²_F / 2`,
    ///
    /// ```text
    /// b = 2 |det J| / ‖J‖²_F ≤ σ3
    /// ```
    ///
    /// so when `b ≥ σ0` (tested as `2|det J| ≥ σ0 ‖J‖²_F`, all finite) the
    /// solve is undamped and is done at once by the adjugate,
    /// `q̇* = adj(J) ẋ / det J`, from the cofactors that gave `det J`: no
    /// singular values, no second factorisation. Otherwise (near a
    /// singularity, or a `J` whose products leave the type's range) the
    /// singular values decide, as the damping law says. Both paths give the
    /// same `q̇*` up to rounding; [`RateReport::sigma_min_bound`] says which
    /// value of `σ3` was used.
    pub fn resolved_rate_with_jacobian(
        &self,
        j: &Matrix3<T>,
        xd: &Vector3<T>,
        opts: &RateOptions<T>,
    ) -> Result<(Vector3<T>, RateReport<T>), ArmError> {
        // The options are checked in two parts. Here only the signs
        // (which also rejects NaN); the fast path then admits no `σ0 = +∞`
        // (`σ0 ‖J‖²_F` would be `+∞` or NaN against a finite `2|det J|`),
        // and `λ_max − λ_max` (0, or NaN for a `λ_max` that is not finite)
        // rides on the rates' sum. The general path validates them in full
        // before anything else, so every invalid option is refused, with
        // the error [`RateOptions::try_new`] gives.
        if !(opts.sigma0 > T::zero() && opts.lambda_max > T::zero()) {
            return Err(opts.invalid());
        }
        // `x − x` is the point: 0 for finite `x`, NaN for ±∞ and NaN.
        #[allow(clippy::eq_op)]
        let lambda_check = opts.lambda_max - opts.lambda_max;
        // The fast path reads every entry of `J` into `‖J‖²_F` and of `ẋ`
        // into `q̇*`, and takes only finite `‖J‖²_F`; so a finite `q̇*`
        // proves finite inputs, and the inputs are checked only on the slow
        // path (NaN and ±∞ survive the sums). One sum tests the three rates;
        // when it is not finite (also when finite rates overflow it, or
        // when `adj(J) ẋ` overflowed where `q̇*` is representable) the
        // general path decides.
        match fast_solve(j, xd, opts.sigma0) {
            Some((qd, b)) if (qd.x + qd.y + qd.z + lambda_check).finite() => {
                Ok(self.limit_rates(qd, b, T::zero()))
            }
            fast => self.general_rate(j, xd, opts, fast),
        }
    }

    /// [`Arm3::resolved_rate_with_jacobian`] past the fast path: the
    /// options' full validation, then the fast solve's rates if they are
    /// all finite (their sum may have overflowed), else the inputs' checks
    /// and [`slow_solve`].
    #[cold]
    #[inline(never)]
    fn general_rate(
        &self,
        j: &Matrix3<T>,
        xd: &Vector3<T>,
        opts: &RateOptions<T>,
        fast: Option<(Vector3<T>, T)>,
    ) -> Result<(Vector3<T>, RateReport<T>), ArmError> {
        opts.validate()?;
        let fast = fast.filter(|(qd, _)| all_finite(qd.as_slice()));
        let (qd, sigma_min_bound, lambda) = match fast {
            Some((qd, b)) => (qd, b, T::zero()),
            None => {
                check_inputs(j, xd)?;
                slow_solve(j, xd, opts)
            }
        };
        if !all_finite(qd.as_slice()) {
            return Err(ArmError::NonFinite("qd"));
        }
        Ok(self.limit_rates(qd, sigma_min_bound, lambda))
    }

    /// `q̇ = s q̇*` within the rate limits (finite `q̇*`), and the report.
    ///
    /// `s = min(1, min_i rate_i / |q̇*_i|)`: the ratio is `≥ 1` for a joint
    /// within its limit (`+∞` for `q̇*_i = 0`, never NaN: `rate_i > 0`) and
    /// `< 1` for one beyond it, so `s` is the smallest ratio of the joints
    /// beyond their limits, and `1` when there is none (then `q̇* · 1`
    /// leaves `q̇*` unchanged).
    #[inline(always)]
    fn limit_rates(
        &self,
        qd: Vector3<T>,
        sigma_min_bound: T,
        lambda: T,
    ) -> (Vector3<T>, RateReport<T>) {
        let r = &self.limits().rate;
        let mut scale = T::one();
        for i in 0..3 {
            let s = r[i] / qd[i].abs();
            if s < scale {
                scale = s;
            }
        }
        let mut y = qd * scale;
        if scale == T::zero() {
            y = underflowed(qd.x, qd.y, qd.z, r);
        }
        // Rounding guard: `q̇* s` is within the limits up to an ulp (several
        // for subnormal limits). Comparisons, not `min`/`max` (for `f32`
        // without std, calls to libm); `|y_i| > rate_i` is `y_i > rate_i`
        // or `y_i < −rate_i`.
        for i in 0..3 {
            if y[i].abs() > r[i] {
                y[i] = onto_limit(y[i], r[i]);
            }
        }
        (
            y,
            RateReport {
                scale,
                saturated: scale < T::one(),
                damped: lambda > T::zero(),
                damping: lambda,
                sigma_min_bound,
            },
        )
    }
}

/// `q̇*` scaled through its unit direction to the binding limit, for a scale
/// `lim / |q̇*_i|` that underflowed to 0 (a rate beyond the type's range
/// times the limit): the direction is still kept. The binding joint `i` is
/// the first whose ratio underflowed.
#[cold]
#[inline(never)]
fn underflowed<T: Real>(x: T, y: T, z: T, r: &Vector3<T>) -> Vector3<T> {
    let qd = Vector3::new(x, y, z);
    let mut i = 0;
    while i < 2 && r[i] / qd[i].abs() != T::zero() {
        i += 1;
    }
    (qd / qd[i].abs()) * r[i]
}

/// `±lim` with the sign of `y`, for a `|y| > lim` (the rounding guard of
/// the rate scaling; out of line, so the usual case is one test a joint).
#[cold]
#[inline(never)]
fn onto_limit<T: Real>(y: T, lim: T) -> T {
    if y > T::zero() { lim } else { -lim }
}

/// The undamped solve when the cheap bound `b = 2|det J|/‖J‖²_F ≤ σ3`
/// clears `σ0`: `(J⁻¹ ẋ, b)` by the adjugate. `None` when it does not (or
/// when a product leaves the type's range), for [`slow_solve`] to decide.
/// `sigma0 > 0` (the caller checks its sign; a `+∞` or NaN never clears).
#[inline(always)]
fn fast_solve<T: Real>(j: &Matrix3<T>, xd: &Vector3<T>, sigma0: T) -> Option<(Vector3<T>, T)> {
    let (adj, det) = adjugate(j);
    let f2 = j.norm_squared();
    let two_det = (det + det).abs();
    // Both normal and finite (else the slow path, which rescales `J`); the
    // `!(a >= b)` form also sends NaN there.
    // `f2` is finite then too: with `σ0 > 0`, a `‖J‖²_F = +∞` would need
    // `2|det J| = +∞`.
    if !(two_det >= sigma0 * f2 && two_det >= T::MIN_POSITIVE && two_det.finite()) {
        return None;
    }
    Some(((adj * xd) * (T::one() / det), two_det / f2))
}

/// `Err` naming `ẋ` or `J` when one is not finite.
#[cold]
#[inline(never)]
fn check_inputs<T: Real>(j: &Matrix3<T>, xd: &Vector3<T>) -> Result<(), ArmError> {
    if !all_finite(xd.as_slice()) {
        return Err(ArmError::NonFinite("xd"));
    }
    if !all_finite(j.as_slice()) {
        return Err(ArmError::NonFinite("jacobian"));
    }
    Ok(())
}

/// The solve decided by the singular values: `(q̇*, σ3, λ)`, undamped (by
/// [`solve_scaled`]) when `σ3 ≥ σ0`, damped least squares otherwise (and
/// with `λ_max` should the undamped inverse fail).
#[cold]
#[inline(never)]
fn slow_solve<T: Real>(
    j: &Matrix3<T>,
    xd: &Vector3<T>,
    opts: &RateOptions<T>,
) -> (Vector3<T>, T, T) {
    let sigma_min = singular_values(j).z;
    let mut lambda = opts.damping(sigma_min);
    if lambda == T::zero() {
        if let Some(qd) = solve_scaled(j, xd) {
            return (qd, sigma_min, lambda);
        }
        lambda = opts.lambda_max;
    }
    (dls_solve(j, xd, lambda), sigma_min, lambda)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::{ElbowDims, JointLimits, Kinematics};
    use nalgebra::Isometry3;

    fn arm<T: Real>(rate: f64) -> Arm3<T> {
        let kin = Kinematics::Elbow(ElbowDims {
            d1: c(0.3),
            a2: c(0.4),
            a3: c(0.35),
        });
        let lim = JointLimits::rates(Vector3::repeat(T::of_f64(rate))).unwrap();
        Arm3::try_new(kin, Isometry3::identity(), lim).unwrap()
    }

    /// Invalid options are refused with the error `validate` names, also
    /// with a `J` the fast path takes (where only the signs are tested up
    /// front), and before any error of the other inputs.
    fn invalid_options_on_the_fast_path<T: Real>() {
        let arm = arm::<T>(1.0);
        let j = Matrix3::<T>::identity();
        let xd = Vector3::new(c(0.1), c(-0.2), c(0.3));
        let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -0.0, -1.0];
        let check = |s0: f64, lm: f64| {
            let o = RateOptions {
                sigma0: T::of_f64(s0),
                lambda_max: T::of_f64(lm),
            };
            let want = o.validate().unwrap_err();
            assert_eq!(arm.resolved_rate_with_jacobian(&j, &xd, &o), Err(want));
            let nan = Matrix3::repeat(T::of_f64(f64::NAN));
            assert_eq!(arm.resolved_rate_with_jacobian(&nan, &xd, &o), Err(want));
        };
        for &b in &bad {
            check(b, 0.05);
            check(0.02, b);
            for &b2 in &bad {
                check(b, b2);
            }
        }
        let o = RateOptions::default();
        let (qd, rep) = arm.resolved_rate_with_jacobian(&j, &xd, &o).unwrap();
        assert_eq!(qd, xd);
        assert!(!rep.saturated && !rep.damped && rep.scale == T::one());
    }

    /// Finite rates whose sum overflows leave the fast path and are still
    /// used as the fast solve gave them.
    fn rate_sum_overflow<T: Real>() {
        let arm = arm::<T>(1.0);
        let big = T::of_f64(if core::mem::size_of::<T>() == 4 {
            3e38
        } else {
            1.7e308
        });
        let xd = Vector3::new(big, big, c(0.0));
        let (qd, rep) = arm
            .resolved_rate_with_jacobian(&Matrix3::identity(), &xd, &RateOptions::default())
            .unwrap();
        assert!(rep.saturated && !rep.damped, "{rep:?}");
        assert_eq!(rep.sigma_min_bound, c(2.0 / 3.0));
        let tol = T::EPSILON * c(2.0);
        assert!((qd.x - T::one()).abs() <= tol && qd.x <= T::one(), "{qd}");
        assert!(qd.x == qd.y && qd.z == T::zero(), "{qd}");
    }

    #[test]
    fn invalid_options_on_the_fast_path_f32() {
        invalid_options_on_the_fast_path::<f32>();
    }

    #[test]
    fn invalid_options_on_the_fast_path_f64() {
        invalid_options_on_the_fast_path::<f64>();
    }

    #[test]
    fn rate_sum_overflow_f32() {
        rate_sum_overflow::<f32>();
    }

    #[test]
    fn rate_sum_overflow_f64() {
        rate_sum_overflow::<f64>();
    }
}
