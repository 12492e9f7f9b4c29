//! The discrete-time step bound of law (6): how large may `δ·T` be?

use nalgebra::SVector;

use crate::formation::{GradientLaw, LawError};
use crate::framework::{check_len, check_positions};
use crate::math::{Real, c, symmetric_eigenvalues};

/// The Euler step bound of the gradient law at a realisation `x*` of the
/// prescribed shape.
///
/// The Euler-discretised law `x⁺ = x + T u(x)` with `u = −∇V_δ`
/// (`V_δ = ¼ Σ δ_k e_k²`) linearises at `x*` to
/// `x⁺ − x* ≈ (I − T ∇²V_δ(x*)) (x − x*)`. At the target `e = 0`, so the
/// Hessian is
///
/// ```text
/// ∇²V_δ(x*) = 2 R(x*)ᵀ Δ R(x*)          (uniform δ: 2δ RᵀR)
/// ```
///
/// positive semi-definite, with zero eigenvalues along the rigid motions
/// (which the law leaves alone). The step is locally stable — converges
/// to the set of realisations — iff `T · λ_max < 2`, and diverges from it
/// (oscillating) when `T · λ_max > 2`. For uniform gains the largest stable
/// product is `(δT)_max = 2 / λ_max(2RᵀR) = 1 / λ_max(RᵀR)` in m⁻²
/// ([`StepBound::max_delta_period`]).
///
/// **It is the bound of law (6) only.** Law (9) as it runs, with `ė`
/// measured or from a filtered difference, can diverge well inside it (the
/// filtered-rate loop needs, among others, `α (1 + η μ_max) < 2`): its
/// stability is decided by [`Certificate`](crate::formation::Certificate)
/// ([`ModifiedLaw::certify`](crate::formation::ModifiedLaw::certify)),
/// which every `ModifiedLaw` with a filtered source passes at construction.
/// Only for the exact source of (9), a simulation device
/// (`u = −(I + 2RᵀHR)⁻¹∇V_δ`, linearisation `I − T P⁻¹∇²V_δ` with
/// `P ⪰ I`), is this bound sufficient.
///
/// `λ_max` depends on the shape and its scale (`∝ d²`), so compute it at a
/// realisation, e.g. the reference configuration the distances came from;
/// [`StepBound::shape_residual`] says how far `x*` is from one.
///
/// ```
/// use hitl_formation::{formation::Formation, graph::Graph};
/// use hitl_formation::formation::{GradientLaw, StepBound};
/// use hitl_formation::nalgebra::Vector2;
/// let x = [Vector2::new(0.0, 0.0), Vector2::new(1.0, 0.0), Vector2::new(0.5, 0.8)];
/// let f = Formation::from_reference(Graph::<3, 3>::triangle().unwrap(), &x).unwrap();
/// let law = GradientLaw::uniform(f, 5.0).unwrap();
/// let mut ws = [0.0; 36];
/// let b = StepBound::try_new(&law, &x, &mut ws).unwrap();
/// // Is δ = 5 too high for a 1 kHz loop? For a 10 Hz one?
/// assert!(b.check(1e-3).stable);
/// assert!(!b.check(0.1).stable);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepBound<T> {
    lambda_max: T,
    conservative: bool,
    shape_residual: T,
}

/// The answer to "is my gain too high for my loop rate?".
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GainCheck<T> {
    /// `T · λ_max < 2`: the Euler step is locally stable at the shape.
    pub stable: bool,
    /// `T · λ_max / 2`: below 1 is stable; the margin is `1 − step_ratio`.
    pub step_ratio: T,
    /// `2 / (T · λ_max)`: the factor by which all gains `δ_k` could be
    /// multiplied (or `T` lengthened) before reaching the bound.
    pub gain_headroom: T,
    /// The largest stable period `2 / λ_max` (s).
    pub max_period: T,
}

/// The checks of the step bounds' inputs: `x_star` one finite position for
/// each of `n` agents, `workspace` at least `len` scalars; its first `len`
/// are returned zeroed.
fn checked_workspace<'w, T: Real, const D: usize>(
    x_star: &[SVector<T, D>],
    n: usize,
    workspace: &'w mut [T],
    len: usize,
) -> Result<&'w mut [T], LawError> {
    check_positions(n, x_star)?;
    check_len("workspace", len, workspace.len())?;
    let w = &mut workspace[..len];
    w.fill(T::zero());
    Ok(w)
}

impl<T: Real> StepBound<T> {
    /// The exact bound of law (6): `λ_max` of `2R(x*)ᵀΔR(x*)` by Jacobi
    /// eigenvalues, with gains and formation from `law`. (For law (9) use
    /// [`ModifiedLaw::certify`](crate::formation::ModifiedLaw::certify):
    /// this bound on its [`gradient`](crate::formation::ModifiedLaw::gradient)
    /// does not cover the derivative term.)
    /// `workspace` needs `(D n)²` scalars. `O((D n)³)`: a set-up call.
    ///
    /// # Errors
    /// [`LawError::Framework`] ([`PositionCount`](crate::framework::FrameworkError::PositionCount),
    /// [`NonFinitePosition`](crate::framework::FrameworkError::NonFinitePosition),
    /// [`BufferTooSmall`](crate::framework::FrameworkError::BufferTooSmall)).
    pub fn try_new<const D: usize, const N: usize, const E: usize>(
        law: &GradientLaw<T, N, E>,
        x_star: &[SVector<T, D>],
        workspace: &mut [T],
    ) -> Result<Self, LawError> {
        let g = law.formation().graph();
        let n = g.agent_count();
        let m = D * n;
        let a = checked_workspace(x_star, n, workspace, m * m)?;
        let two: T = c(2.0);
        for (e, &dk) in g.edges().iter().zip(law.delta()) {
            let z = x_star[e.i] - x_star[e.j];
            for r in 0..D {
                for s in 0..D {
                    let v = two * dk * z[r] * z[s];
                    a[(D * e.i + r) * m + D * e.i + s] += v;
                    a[(D * e.j + r) * m + D * e.j + s] += v;
                    a[(D * e.i + r) * m + D * e.j + s] -= v;
                    a[(D * e.j + r) * m + D * e.i + s] -= v;
                }
            }
        }
        let lambda_max = if m == 0 {
            T::zero()
        } else {
            symmetric_eigenvalues(m, a)
                .iter()
                .fold(T::zero(), |acc, &v| acc.max(v))
        };
        Ok(Self {
            lambda_max,
            conservative: false,
            shape_residual: residual(law, x_star),
        })
    }

    /// A cheap upper bound, `O(n + |E|)`: with `s_i = Σ_{k ∋ i} δ_k |z_k|²`,
    /// `λ_max(2RᵀΔR) ≤ 4 max_i s_i` (since
    /// `(z_kᵀ(w_i − w_j))² ≤ 2|z_k|²(|w_i|² + |w_j|²)`). For formations too
    /// large for [`StepBound::try_new`]; `workspace` needs `n` scalars.
    ///
    /// # Errors
    /// As [`StepBound::try_new`].
    pub fn estimate<const D: usize, const N: usize, const E: usize>(
        law: &GradientLaw<T, N, E>,
        x_star: &[SVector<T, D>],
        workspace: &mut [T],
    ) -> Result<Self, LawError> {
        let g = law.formation().graph();
        let n = g.agent_count();
        let s = checked_workspace(x_star, n, workspace, n)?;
        for (e, &dk) in g.edges().iter().zip(law.delta()) {
            let w = dk * (x_star[e.i] - x_star[e.j]).norm_squared();
            s[e.i] += w;
            s[e.j] += w;
        }
        let smax = s.iter().fold(T::zero(), |acc, &v| acc.max(v));
        Ok(Self {
            lambda_max: c::<T>(4.0) * smax,
            conservative: true,
            shape_residual: residual(law, x_star),
        })
    }

    /// The largest stable product `δ·T` (m⁻²) for uniform gains on `law`'s
    /// formation at `x*`: `1 / λ_max(RᵀR)` (exact, Jacobi; the gains of
    /// `law` are not used). `workspace` needs `(D n)²` scalars.
    ///
    /// # Errors
    /// As [`StepBound::try_new`].
    pub fn max_delta_period<const D: usize, const N: usize, const E: usize>(
        law: &GradientLaw<T, N, E>,
        x_star: &[SVector<T, D>],
        workspace: &mut [T],
    ) -> Result<T, LawError> {
        let unit = GradientLaw::uniform(law.formation().clone(), T::one())?;
        let b = Self::try_new(&unit, x_star, workspace)?;
        Ok(b.max_period())
    }

    /// The largest eigenvalue `λ_max` of `2RᵀΔR` at `x*` (1/s), or an upper
    /// bound on it when [`StepBound::conservative`].
    pub fn lambda_max(&self) -> T {
        self.lambda_max
    }

    /// `true` for the Gershgorin-type upper bound of
    /// [`StepBound::estimate`]: the period it allows is safe but may be
    /// smaller than the true bound.
    pub fn conservative(&self) -> bool {
        self.conservative
    }

    /// `max_k |e_k(x*)| / d_k²`: zero when `x*` realises the shape exactly.
    pub fn shape_residual(&self) -> T {
        self.shape_residual
    }

    /// The largest stable period `2 / λ_max` (s); `∞` (or the type's
    /// maximum) for a formation without edges.
    pub fn max_period(&self) -> T {
        if self.lambda_max > T::zero() {
            c::<T>(2.0) / self.lambda_max
        } else {
            T::max_value().unwrap_or(T::one())
        }
    }

    /// Is the Euler step of period `period` (s) stable with these gains?
    /// A non-finite or non-positive period is reported unstable.
    pub fn check(&self, period: T) -> GainCheck<T> {
        let step_ratio = period * self.lambda_max * c(0.5);
        let ok = period.finite() && period > T::zero() && step_ratio < T::one();
        let gain_headroom = if step_ratio > T::zero() {
            T::one() / step_ratio
        } else {
            T::max_value().unwrap_or(T::one())
        };
        GainCheck {
            stable: ok,
            step_ratio,
            gain_headroom,
            max_period: self.max_period(),
        }
    }
}

fn residual<T: Real, const D: usize, const N: usize, const E: usize>(
    law: &GradientLaw<T, N, E>,
    x: &[SVector<T, D>],
) -> T {
    let f = law.formation();
    f.graph()
        .edges()
        .iter()
        .zip(f.distances_squared())
        .fold(T::zero(), |acc, (e, &d2)| {
            acc.max(((x[e.i] - x[e.j]).norm_squared() - d2).abs() / d2)
        })
}
