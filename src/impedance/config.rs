//! The immutable configuration [`Impedance`] and its validating
//! [`ImpedanceBuilder`].

use nalgebra::{Matrix3, Vector3};

use super::ImpedanceError;
use super::gain::validate_psd;
use super::passivity::PassivityReport;
use crate::Real;
use crate::math::c;

/// How per-joint torque limits are enforced on `τ = Jᵀ F (+ g)`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum TorqueLimitMode {
    /// Scale the haptic part `Jᵀ F` by one factor `s ∈ [0, 1]`, the largest
    /// for which `|g_i + s (JᵀF)_i| ≤ τ_max,i` on every joint. The
    /// rendered Cartesian force keeps its direction (it is `s F`) and the
    /// gravity compensation `g` is applied in full. If `g` alone exceeds a
    /// limit, `s = 0` and `g` is clamped per joint
    /// ([`Status::gravity_clamped`](super::Status::gravity_clamped)).
    /// The default.
    #[default]
    ScaleUniform,
    /// Clamp every joint torque to `[−τ_max,i, τ_max,i]` independently.
    /// Uses each joint's full capacity but turns the rendered force.
    ClampPerJoint,
}

/// Validated, immutable configuration of the impedance law (13).
///
/// Holds the gains `M` (kg), `D` (N·s/m), `K` (N/m) as symmetric positive
/// semi-definite 3×3 matrices in the Cartesian frame of the error, the
/// sample period `T` (s), the derivative-filter cutoff `ω_c` (rad/s) with
/// its precomputed coefficients, and the force/torque limits. Built only
/// through [`Impedance::try_new`] or [`ImpedanceBuilder::build`], so every
/// instance is valid. One configuration can drive any number of devices,
/// each with its own [`ImpedanceState`](super::ImpedanceState); swapping
/// the configuration between updates is bumpless (see the
/// [module docs](super)).
///
/// ```
/// use hitl_formation::impedance::Impedance;
/// use hitl_formation::nalgebra::{Matrix3, Vector3};
///
/// // K = 300 N/m, D = 3 N·s/m, no mass; T = 1 ms, ė filtered at 200 rad/s.
/// let (k, d) = (Matrix3::identity() * 300.0, Matrix3::identity() * 3.0);
/// let imp = Impedance::try_new(1e-3, 200.0, Matrix3::zeros(), d, k)?;
/// // Passive on a device with b = 0.5 N·s/m per axis, since
/// // b > (T/2)(K + ω_c D) = 0.0005 · (300 + 600) = 0.45 N·s/m.
/// let report = imp.passivity(Vector3::repeat(0.5));
/// assert!((report.required_damping - Vector3::repeat(0.45)).norm() < 1e-12);
/// assert!(report.margin.min() > 0.0);
/// // A stiffer spring needs more device damping than the device has.
/// let stiff = imp.to_builder().stiffness_diagonal(Vector3::repeat(3000.0));
/// assert!(stiff.require_passive(Vector3::repeat(0.5)).build().is_err());
/// # Ok::<(), hitl_formation::impedance::ImpedanceError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(bound(serialize = "T: crate::Real + serde::Serialize", deserialize = "T: crate::Real + serde::Deserialize<'de>")),
    serde(try_from = "crate::config::RawImpedance<T>", into = "crate::config::RawImpedance<T>")
)]
pub struct Impedance<T: Real> {
    pub(crate) period: T,
    pub(crate) cutoff: T,
    /// Filter pole `β = (2 − ω_c T)/(2 + ω_c T)`.
    pub(crate) beta: T,
    /// Filter gain `γ = 2 ω_c/(2 + ω_c T)` (1/s).
    pub(crate) gamma: T,
    pub(crate) mass: Matrix3<T>,
    pub(crate) damping: Matrix3<T>,
    pub(crate) stiffness: Matrix3<T>,
    /// The shape of `K`, `D`, `M`, detected once, so an update of diagonal
    /// gains skips the zero products.
    pub(crate) gains: Gains<T>,
    pub(crate) force_limit: Option<T>,
    /// The square of the force limit below which a squared force norm is
    /// clearly under the limit: `min(0.99 f_max², max)` when `f_max²` is
    /// normal or `+∞`, else `−1` (never); unused without a limit.
    pub(crate) force_clear_sq: T,
    pub(crate) torque_limits: Option<Vector3<T>>,
    pub(crate) torque_limit_mode: TorqueLimitMode,
    pub(crate) torque_rate_limit: Option<Vector3<T>>,
    /// `torque_rate_limit · T`: the largest torque change per sample (N·m).
    pub(crate) torque_step: Option<Vector3<T>>,
}

/// The gains `K`, `D`, `M` of an [`Impedance`] by shape: derived from the
/// matrices in [`ImpedanceBuilder::build`], never set on its own.
///
/// For finite `e`, `v`, `a`, the diagonal forms give the full mat-vecs'
/// `(K e + D v) + M a` (in that order), except that the zero products of
/// the off-diagonal (and, without mass, the mass) terms are not added, which
/// can only change the sign of a zero force component.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Gains<T: Real> {
    /// `K`, `D` diagonal (their diagonals) and `M = 0`.
    DiagonalNoMass { k: Vector3<T>, d: Vector3<T> },
    /// `K`, `D`, `M` all diagonal: their diagonals.
    Diagonal {
        k: Vector3<T>,
        d: Vector3<T>,
        m: Vector3<T>,
    },
    /// Some off-diagonal entry is non-zero: full mat-vecs.
    Full,
}

impl<T: Real> Gains<T> {
    /// The shape of validated gains, which are exactly symmetric
    /// ([`validate_psd`] symmetrises them), so the upper triangle decides.
    fn of(k: &Matrix3<T>, d: &Matrix3<T>, m: &Matrix3<T>) -> Self {
        let z = T::zero();
        let diagonal = |x: &Matrix3<T>| x.m12 == z && x.m13 == z && x.m23 == z;
        if !(diagonal(k) && diagonal(d) && diagonal(m)) {
            Self::Full
        } else if m.m11 == z && m.m22 == z && m.m33 == z {
            Self::DiagonalNoMass {
                k: k.diagonal(),
                d: d.diagonal(),
            }
        } else {
            Self::Diagonal {
                k: k.diagonal(),
                d: d.diagonal(),
                m: m.diagonal(),
            }
        }
    }
}

/// Builder for [`Impedance`]; every parameter is checked in
/// [`build`](Self::build).
///
/// Gains default to zero, limits to none, the torque-limit mode to
/// [`TorqueLimitMode::ScaleUniform`], and passivity is not required.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpedanceBuilder<T: Real> {
    period: T,
    cutoff: T,
    mass: Matrix3<T>,
    damping: Matrix3<T>,
    stiffness: Matrix3<T>,
    force_limit: Option<T>,
    torque_limits: Option<Vector3<T>>,
    torque_limit_mode: TorqueLimitMode,
    torque_rate_limit: Option<Vector3<T>>,
    device_damping: Option<Vector3<T>>,
}

impl<T: Real> ImpedanceBuilder<T> {
    /// Starts a configuration with sample period `period` (s, `> 0`) and
    /// derivative-filter cutoff `cutoff` (rad/s, `0 < cutoff · period ≤ 2`;
    /// `cutoff = 2 / period` makes the filters plain backward differences).
    pub fn new(period: T, cutoff: T) -> Self {
        Self {
            period,
            cutoff,
            mass: Matrix3::zeros(),
            damping: Matrix3::zeros(),
            stiffness: Matrix3::zeros(),
            force_limit: None,
            torque_limits: None,
            torque_limit_mode: TorqueLimitMode::ScaleUniform,
            torque_rate_limit: None,
            device_damping: None,
        }
    }

    /// Virtual mass `M_d` (kg), a symmetric PSD matrix.
    pub fn mass(mut self, m: Matrix3<T>) -> Self {
        self.mass = m;
        self
    }
    /// Virtual mass `M_d = diag(m)` (kg).
    pub fn mass_diagonal(self, m: Vector3<T>) -> Self {
        self.mass(Matrix3::from_diagonal(&m))
    }
    /// Virtual damping `D_d` (N·s/m), a symmetric PSD matrix.
    pub fn damping(mut self, d: Matrix3<T>) -> Self {
        self.damping = d;
        self
    }
    /// Virtual damping `D_d = diag(d)` (N·s/m).
    pub fn damping_diagonal(self, d: Vector3<T>) -> Self {
        self.damping(Matrix3::from_diagonal(&d))
    }
    /// Virtual stiffness `K_d` (N/m), a symmetric PSD matrix.
    pub fn stiffness(mut self, k: Matrix3<T>) -> Self {
        self.stiffness = k;
        self
    }
    /// Virtual stiffness `K_d = diag(k)` (N/m).
    pub fn stiffness_diagonal(self, k: Vector3<T>) -> Self {
        self.stiffness(Matrix3::from_diagonal(&k))
    }
    /// Saturates the Cartesian force to `|F| ≤ f_max` (N, `> 0`), keeping
    /// its direction.
    pub fn force_limit(mut self, f_max: T) -> Self {
        self.force_limit = Some(f_max);
        self
    }
    /// Per-joint torque limits `|τ_i| ≤ τ_max,i` (N·m, each `> 0`),
    /// enforced as [`torque_limit_mode`](Self::torque_limit_mode) says.
    pub fn torque_limits(mut self, tau_max: Vector3<T>) -> Self {
        self.torque_limits = Some(tau_max);
        self
    }
    /// How the torque limits are enforced (default
    /// [`TorqueLimitMode::ScaleUniform`]).
    pub fn torque_limit_mode(mut self, mode: TorqueLimitMode) -> Self {
        self.torque_limit_mode = mode;
        self
    }
    /// Per-joint torque-rate limits `|τ_k,i − τ_k−1,i| ≤ ρ_i T` (N·m/s,
    /// each `> 0`). The increment is scaled uniformly, so it keeps its
    /// direction in joint space.
    pub fn torque_rate_limit(mut self, rho: Vector3<T>) -> Self {
        self.torque_rate_limit = Some(rho);
        self
    }
    /// Refuses, with [`ImpedanceError::NotPassive`], gains whose passivity
    /// margin ([`Impedance::passivity`]) for this physical device damping
    /// `b` (N·s/m per Cartesian axis, each `≥ 0`) is not positive on every
    /// axis.
    pub fn require_passive(mut self, device_damping: Vector3<T>) -> Self {
        self.device_damping = Some(device_damping);
        self
    }

    /// Validates everything and builds the configuration.
    ///
    /// Checks in this order, each error naming the parameter: `period`
    /// (finite, `> 0`), `cutoff` (finite, `> 0`, `cutoff · period ≤ 2`, and
    /// large enough that the filter pole `β` is below 1 in `T`, i.e.
    /// `cutoff · period` above a few machine epsilons; `γ` finite),
    /// `mass`, `damping`, `stiffness` (finite, symmetric, non-negative
    /// diagonal, PSD — see [`ImpedanceError`]), `force_limit`,
    /// `torque_limits`, `torque_rate_limit` (finite, `> 0`),
    /// `device_damping` (finite, `≥ 0`), then passivity if required.
    pub fn build(self) -> Result<Impedance<T>, ImpedanceError> {
        let period = positive(self.period, "period")?;
        let cutoff = positive(self.cutoff, "cutoff")?;
        let wt = cutoff * period;
        // Allow 2/T computed in floating point to pass.
        if wt > c::<T>(2.0) * (T::one() + c::<T>(4.0) * T::EPSILON) {
            return Err(ImpedanceError::OutOfRange("cutoff"));
        }
        let wt = if wt > c::<T>(2.0) { c::<T>(2.0) } else { wt };
        let den = c::<T>(2.0) + wt;
        let beta = (c::<T>(2.0) - wt) / den;
        let gamma = c::<T>(2.0) * cutoff / den;
        // A filter pole that rounds to 1 (ω_c T below a few ε) would turn
        // the dirty derivatives into accumulators; a gain γ that overflows
        // (a subnormal period with a huge cutoff) would fault every update.
        if !(beta < T::one() && gamma.finite()) {
            return Err(ImpedanceError::OutOfRange("cutoff"));
        }

        let mass = validate_psd(&self.mass, "mass")?;
        let damping = validate_psd(&self.damping, "damping")?;
        let stiffness = validate_psd(&self.stiffness, "stiffness")?;
        let force_limit = match self.force_limit {
            Some(f) => Some(positive(f, "force_limit")?),
            None => None,
        };
        let torque_limits = match self.torque_limits {
            Some(v) => Some(positive3(v, "torque_limits")?),
            None => None,
        };
        let torque_rate_limit = match self.torque_rate_limit {
            Some(v) => Some(positive3(v, "torque_rate_limit")?),
            None => None,
        };
        let force_clear_sq = match force_limit {
            Some(f) if f * f >= T::MIN_POSITIVE => {
                let max = T::max_value().unwrap_or(T::one());
                let x = f * f * c::<T>(0.99);
                if x < max { x } else { max }
            }
            _ => -T::one(),
        };
        let cfg = Impedance {
            period,
            cutoff,
            beta,
            gamma,
            mass,
            damping,
            stiffness,
            gains: Gains::of(&stiffness, &damping, &mass),
            force_limit,
            force_clear_sq,
            torque_limits,
            torque_limit_mode: self.torque_limit_mode,
            torque_rate_limit,
            torque_step: torque_rate_limit.map(|r| r * period),
        };
        if let Some(b) = self.device_damping {
            if !b.iter().all(|x| x.finite()) {
                return Err(ImpedanceError::NonFinite("device_damping"));
            }
            if b.iter().any(|&x| x < T::zero()) {
                return Err(ImpedanceError::Negative("device_damping"));
            }
            let report = cfg.passivity(b);
            for (m, axis) in report.margin.iter().zip(["x", "y", "z"]) {
                if *m <= T::zero() {
                    return Err(ImpedanceError::NotPassive(axis));
                }
            }
        }
        Ok(cfg)
    }
}

fn positive<T: Real>(x: T, name: &'static str) -> Result<T, ImpedanceError> {
    if !x.finite() {
        Err(ImpedanceError::NonFinite(name))
    } else if x <= T::zero() {
        Err(ImpedanceError::NotPositive(name))
    } else {
        Ok(x)
    }
}

fn positive3<T: Real>(v: Vector3<T>, name: &'static str) -> Result<Vector3<T>, ImpedanceError> {
    for &x in v.iter() {
        positive(x, name)?;
    }
    Ok(v)
}

impl<T: Real> Impedance<T> {
    /// Starts a [`ImpedanceBuilder`] (period in s, cutoff in rad/s).
    pub fn builder(period: T, cutoff: T) -> ImpedanceBuilder<T> {
        ImpedanceBuilder::new(period, cutoff)
    }

    /// Builds a configuration without limits from full gain matrices:
    /// mass `m` (kg), damping `d` (N·s/m), stiffness `k` (N/m), period
    /// (s), cutoff (rad/s). Same checks as [`ImpedanceBuilder::build`].
    pub fn try_new(
        period: T,
        cutoff: T,
        m: Matrix3<T>,
        d: Matrix3<T>,
        k: Matrix3<T>,
    ) -> Result<Self, ImpedanceError> {
        ImpedanceBuilder::new(period, cutoff)
            .mass(m)
            .damping(d)
            .stiffness(k)
            .build()
    }

    /// A builder holding this configuration, to change some parameters and
    /// rebuild (for a bumpless gain change, see the [module docs](super)).
    /// Passivity is not required in the returned builder.
    pub fn to_builder(&self) -> ImpedanceBuilder<T> {
        ImpedanceBuilder {
            period: self.period,
            cutoff: self.cutoff,
            mass: self.mass,
            damping: self.damping,
            stiffness: self.stiffness,
            force_limit: self.force_limit,
            torque_limits: self.torque_limits,
            torque_limit_mode: self.torque_limit_mode,
            torque_rate_limit: self.torque_rate_limit,
            device_damping: None,
        }
    }

    /// Sample period `T` (s).
    pub fn period(&self) -> T {
        self.period
    }
    /// Derivative-filter cutoff `ω_c` (rad/s).
    pub fn cutoff(&self) -> T {
        self.cutoff
    }
    /// Filter coefficients `(β, γ)`: `β = (2 − ω_c T)/(2 + ω_c T)`
    /// (dimensionless pole), `γ = 2 ω_c/(2 + ω_c T)` (1/s).
    pub fn filter_coefficients(&self) -> (T, T) {
        (self.beta, self.gamma)
    }
    /// Virtual mass `M_d` (kg), symmetrised.
    pub fn mass(&self) -> &Matrix3<T> {
        &self.mass
    }
    /// Virtual damping `D_d` (N·s/m), symmetrised.
    pub fn damping(&self) -> &Matrix3<T> {
        &self.damping
    }
    /// Virtual stiffness `K_d` (N/m), symmetrised.
    pub fn stiffness(&self) -> &Matrix3<T> {
        &self.stiffness
    }
    /// Cartesian force limit (N), if any.
    pub fn force_limit(&self) -> Option<T> {
        self.force_limit
    }
    /// Per-joint torque limits (N·m), if any.
    pub fn torque_limits(&self) -> Option<Vector3<T>> {
        self.torque_limits
    }
    /// How torque limits are enforced.
    pub fn torque_limit_mode(&self) -> TorqueLimitMode {
        self.torque_limit_mode
    }
    /// Per-joint torque-rate limits (N·m/s), if any.
    pub fn torque_rate_limit(&self) -> Option<Vector3<T>> {
        self.torque_rate_limit
    }

    /// The direct feed-through `∂F_k/∂e_k = K + γ D + γ² M` (N/m) of one
    /// update (before saturation): how much the force of this sample
    /// depends on this sample's error. Useful to render the impedance
    /// against a known force implicitly, and for loop-gain analysis.
    pub fn feedthrough(&self) -> Matrix3<T> {
        self.stiffness + self.damping * self.gamma + self.mass * (self.gamma * self.gamma)
    }

    /// Colgate–Schenkel passivity margins of this configuration on a device
    /// with physical viscous damping `device_damping` (N·s/m per Cartesian
    /// axis). See [`PassivityReport`] and the [module docs](super).
    pub fn passivity(&self, device_damping: Vector3<T>) -> PassivityReport<T> {
        PassivityReport::new(self, device_damping)
    }
}
