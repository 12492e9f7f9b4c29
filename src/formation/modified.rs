//! The modified law (9) with a derivative term, and the three sources of
//! the edge rates `ė_k`.

use heapless::Vec;
use nalgebra::SVector;

use crate::formation::law::{
    EdgeTerm, agent_of_whole, agent_pass, at, check_gain, check_gains, check_parameter,
    check_velocity_count, edge_pass, edge_terms, finish, prepare, report, reported,
};
use crate::error::{Limit, Value};
#[cfg(doc)]
use crate::formation::Certificate;
use crate::formation::certificate::refuse_unstable;
use crate::formation::{
    Formation, FormationLaw, GradientLaw, LawError, LawInput, LawReport, SampledLoop, SolverReport,
};
use crate::graph::Edge;
use crate::math::stacked::{amax, axpy, aypx, copy, div, dot, scal};
use crate::math::{Real, all_finite, c, sqrt};

/// A filtered backward difference: the estimate `r_n` of `ė` from samples
/// `e_n` taken every `T` seconds.
///
/// It is a first-order low-pass filter of cutoff `ω_c` (rad/s),
/// discretised by backward Euler, applied to the backward difference:
///
/// ```text
/// r_n = r_{n−1} + α · ((e_n − e_{n−1}) / T − r_{n−1}),    α = ω_c T / (1 + ω_c T)
/// ```
///
/// `0 < α ≤ 1` for every `ω_c T > 0`, so the filter by itself is stable at
/// any rate; the loop it closes with law (9) is not: it needs, among
/// others, `α (1 + η μ_max) < 2` (see [`Certificate`]), which a high
/// cut-off or the raw difference breaks. `α = 1` ([`DifferenceFilter::raw`],
/// `ω_c = ∞`) is the plain backward difference. A ramp `e = a t` is tracked exactly in steady state
/// (`r → a`); the estimate lags by about `T/2 + 1/ω_c`.
///
/// **First call, no derivative kick.** The first sample after creation or
/// [`reset`](ModifiedState::reset) (and, in the per-robot controller, after
/// a neighbour was dropped) only primes the memory: `e_{n−1} := e_n`,
/// `r_n := 0`. The filter assumes it is called exactly once per period `T`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(bound(serialize = "T: crate::Real + serde::Serialize", deserialize = "T: crate::Real + serde::Deserialize<'de>")),
    serde(try_from = "crate::config::RawDifferenceFilter<T>", into = "crate::config::RawDifferenceFilter<T>")
)]
pub struct DifferenceFilter<T> {
    period: T,
    cutoff: Option<T>,
    alpha: T,
    /// `1/T` (1/s).
    inv_period: T,
    /// Set by [`DifferenceFilter::allow_unstable`].
    unstable_allowed: bool,
}

/// A positive, finite period whose reciprocal (the filter's `1/T`) is
/// finite too: a subnormal period would make every filtered rate NaN. The
/// refusal of a positive period too small for its reciprocal reports the
/// range `[1/MAX, MAX]` (`MAX` the type's largest finite value).
fn check_period<T: Real>(period: T) -> Result<(), LawError> {
    check_parameter("period", period, Limit::Positive)?;
    if (T::one() / period).finite() {
        return Ok(());
    }
    let max = T::max_value().unwrap_or(T::one());
    Err(LawError::InvalidParameter {
        parameter: "period",
        value: Value::of(period),
        limit: Limit::Range {
            min: Value::of(T::one() / max),
            max: Value::of(max),
        },
    })
}

impl<T: Real> DifferenceFilter<T> {
    /// A filter for sample period `period` (s) and cutoff `cutoff` (rad/s).
    ///
    /// # Errors
    /// [`LawError::InvalidParameter`] (`"period"` or `"cutoff"`) unless both
    /// are finite and positive, and `1/period` finite.
    pub fn try_new(period: T, cutoff: T) -> Result<Self, LawError> {
        check_period(period)?;
        check_parameter("cutoff", cutoff, Limit::Positive)?;
        let wt = cutoff * period;
        let alpha = wt / (T::one() + wt);
        Ok(Self {
            period,
            cutoff: Some(cutoff),
            alpha,
            inv_period: T::one() / period,
            unstable_allowed: false,
        })
    }

    /// The unfiltered backward difference `r_n = (e_n − e_{n−1}) / T`.
    ///
    /// # Errors
    /// [`LawError::InvalidParameter`] (`"period"`) unless it is finite and
    /// positive, and `1/period` finite.
    pub fn raw(period: T) -> Result<Self, LawError> {
        check_period(period)?;
        Ok(Self {
            period,
            cutoff: None,
            alpha: T::one(),
            inv_period: T::one() / period,
            unstable_allowed: false,
        })
    }

    /// The sample period `T` (s).
    pub fn period(&self) -> T {
        self.period
    }

    /// The cutoff `ω_c` (rad/s), `None` for the raw difference.
    pub fn cutoff(&self) -> Option<T> {
        self.cutoff
    }

    /// The smoothing factor `α = ω_c T / (1 + ω_c T)`.
    pub fn alpha(&self) -> T {
        self.alpha
    }

    /// Opts out of the stability check: a [`ModifiedLaw`] built with this
    /// filter is accepted even when its sampled loop is unstable at the
    /// filter's period. For studying instability, never for running a
    /// robot.
    pub fn allow_unstable(mut self) -> Self {
        self.unstable_allowed = true;
        self
    }

    /// `true` after [`DifferenceFilter::allow_unstable`].
    pub fn unstable_allowed(&self) -> bool {
        self.unstable_allowed
    }

    /// One filter step on `(e_{n−1}, r_{n−1})` in place; returns `r_n`
    /// (`0` when not `primed`).
    #[inline(always)]
    pub(crate) fn step(&self, prev: &mut T, rate: &mut T, primed: bool, e: T) -> T {
        let r = if primed {
            self.advance(*prev, *rate, self.alpha, e)
        } else {
            T::zero()
        };
        *prev = e;
        *rate = r;
        r
    }

    /// [`step`](Self::step) without a branch, for the passes over a
    /// [`ModifiedState`]: `gate` is `α` when primed and `0` when priming,
    /// where `r + 0·(…) = r = 0` exactly, since the state's memory is zero
    /// then (a fresh or [`reset`](ModifiedState::reset) state) and the `(…)`
    /// is finite (an overflow there gives NaN, and the call then fails with
    /// [`LawError::NonFiniteOutput`]).
    #[inline(always)]
    pub(crate) fn step_gated(&self, prev: &mut T, rate: &mut T, gate: T, e: T) -> T {
        let r = self.advance(*prev, *rate, gate, e);
        *prev = e;
        *rate = r;
        r
    }

    /// `r + a·((e − e_prev)·(1/T) − r)`, as written: a chain of dependent
    /// operations, which LLVM's SLP vectorizer leaves scalar (the form
    /// `r + (α/T)(e − e_prev) − α r` has two independent products, which it
    /// packs into shuffled SSE2 lanes at a cost).
    #[inline(always)]
    fn advance(&self, prev: T, rate: T, a: T, e: T) -> T {
        rate + a * ((e - prev) * self.inv_period - rate)
    }
}

/// Settings of the conjugate-gradient solve of the exact closed loop.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(bound(serialize = "T: crate::Real + serde::Serialize", deserialize = "T: crate::Real + serde::Deserialize<'de>")),
    serde(try_from = "crate::config::RawExactSolver<T>", into = "crate::config::RawExactSolver<T>")
)]
pub struct ExactSolver<T> {
    rel_tol: T,
    max_iterations: usize,
}

impl<T: Real> ExactSolver<T> {
    /// Stops when the residual falls to `rel_tol · |b|` or after
    /// `max_iterations` iterations, whichever comes first.
    ///
    /// # Errors
    /// [`LawError::InvalidParameter`]: `"rel_tol"` unless finite and
    /// positive, `"max_iterations"` when zero.
    pub fn try_new(rel_tol: T, max_iterations: usize) -> Result<Self, LawError> {
        check_parameter("rel_tol", rel_tol, Limit::Positive)?;
        if max_iterations == 0 {
            return Err(LawError::InvalidParameter {
                parameter: "max_iterations",
                value: Value::new(0.0),
                limit: Limit::Range {
                    min: Value::new(1.0),
                    max: Value::new(usize::MAX as f64),
                },
            });
        }
        Ok(Self {
            rel_tol,
            max_iterations,
        })
    }

    /// The relative residual tolerance.
    pub fn rel_tol(&self) -> T {
        self.rel_tol
    }

    /// The iteration budget.
    pub fn max_iterations(&self) -> usize {
        self.max_iterations
    }
}

impl<T: Real> Default for ExactSolver<T> {
    /// `rel_tol = √ε / 10` (≈ 1.5·10⁻⁹ for `f64`, 3.5·10⁻⁵ for `f32`),
    /// `max_iterations = 500`.
    fn default() -> Self {
        Self {
            rel_tol: sqrt(T::EPSILON) * c(0.1),
            max_iterations: 500,
        }
    }
}

/// Where the edge rates `ė_k` of law (9) come from.
///
/// A follower 10 cm off a triangle, every agent at rest: measured rates
/// give `ė = 0`, so law (9) is law (6); the exact closed loop solves
/// `(I + 2RᵀHR) u = −RᵀΔe`, whose solution is never longer than law (6)'s
/// `−RᵀΔe`, since `I + 2RᵀHR ⪰ I`.
///
/// ```
/// use hitl_formation::formation::ExactSolver;
/// use hitl_formation::nalgebra::Vector2;
/// use hitl_formation::prelude::*;
///
/// let x_ref = [[0.0, 0.0], [1.0, 0.0], [0.5, 0.8]].map(Vector2::from); // m
/// let shape = Formation::from_reference(Graph::<3, 3>::triangle()?, &x_ref)?;
/// let mut x = x_ref;
/// x[2].y += 0.1;
/// let (rest, zero) = ([Vector2::zeros(); 3], [Vector2::zeros(); 3]);
/// let norm = |u: &[Vector2<f64>; 3]| u.iter().map(|v| v.norm_squared()).sum::<f64>().sqrt();
///
/// let law6 = GradientLaw::uniform(shape.clone(), 1.0)?;
/// let mut u6 = zero;
/// law6.compute(&mut (), LawInput::positions(&x), &mut u6)?; // law (6) has no state
///
/// let measured = ModifiedLaw::uniform(shape.clone(), 1.0, 0.5, RateSource::Measured)?;
/// let mut u = zero;
/// let input = LawInput::with_velocities(&x, &rest); // m, m/s
/// measured.compute(&mut measured.new_state(), input, &mut u)?;
/// assert!((0..3).all(|i| (u[i] - u6[i]).norm() < 1e-15));
///
/// let exact = ModifiedLaw::uniform(shape, 1.0, 0.5, RateSource::Exact(ExactSolver::default()))?;
/// exact.compute(&mut exact.new_state(), LawInput::positions(&x), &mut u)?;
/// assert!(u[2].y < 0.0 && norm(&u) <= norm(&u6)); // pulled down, more gently
/// # Ok::<(), hitl_formation::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(bound(serialize = "T: crate::Real + serde::Serialize", deserialize = "T: crate::Real + serde::Deserialize<'de>"))
)]
pub enum RateSource<T> {
    /// (a) From measured velocities: `ė_k = 2 z_kᵀ (ẋ_i − ẋ_j)`. Every call
    /// needs [`LawInput::velocities`].
    Measured,
    /// (b) From a [`DifferenceFilter`] of `e_k` with memory per edge in the
    /// [`ModifiedState`]; call once per sample period.
    Filtered(DifferenceFilter<T>),
    /// (c) For simulating single integrators `ẋ = u`: the exact closed loop,
    /// where `ė = 2 R u` and (9) becomes the linear system
    /// `(I + 2RᵀHR) u = −RᵀΔe` (`H = diag η`), solved by matrix-free
    /// conjugate gradients ([`ExactSolver`]). With leaders moving at given
    /// velocities `v_L`, the followers solve
    /// `(I + 2R_FᵀHR_F) u_F = −R_Fᵀ(Δe + 2HR_L v_L)`.
    Exact(ExactSolver<T>),
}

/// The mutable state of a [`ModifiedLaw`]: derivative-filter memory (one
/// `e_{k}` and one `r_k` per edge, capacity `E`) and conjugate-gradient
/// scratch (three vectors of capacity `N`).
///
/// Its size is `(2E + 3DN)` scalars; for large capacities, box it.
#[derive(Clone, Debug)]
pub struct ModifiedState<T: Real, const D: usize, const N: usize, const E: usize> {
    prev: [T; E],
    rate: [T; E],
    primed: bool,
    r: [SVector<T, D>; N],
    p: [SVector<T, D>; N],
    q: [SVector<T, D>; N],
}

impl<T: Real, const D: usize, const N: usize, const E: usize> ModifiedState<T, D, N, E> {
    /// A fresh state (filter un-primed).
    pub fn new() -> Self {
        Self {
            prev: [T::zero(); E],
            rate: [T::zero(); E],
            primed: false,
            r: [SVector::zeros(); N],
            p: [SVector::zeros(); N],
            q: [SVector::zeros(); N],
        }
    }

    /// Forgets the filter memory (zeroes it): the next call primes it
    /// (`ė = 0`).
    pub fn reset(&mut self) {
        self.prev.fill(T::zero());
        self.rate.fill(T::zero());
        self.primed = false;
    }

    /// The filtered edge rates `r_k` (m²/s) of the last call, by edge label
    /// (only meaningful with [`RateSource::Filtered`]).
    pub fn filtered_rates(&self) -> &[T] {
        &self.rate
    }
}

impl<T: Real, const D: usize, const N: usize, const E: usize> Default
    for ModifiedState<T, D, N, E>
{
    fn default() -> Self {
        Self::new()
    }
}

/// The modified law (9): for every agent `i`,
///
/// ```text
/// u_i = − Σ_{j ∈ N_i} (δ_k e_k + η_k ė_k) z_ij,      ė_k = 2 z_kᵀ ż_k
/// ```
///
/// with `δ_k > 0` in **1/(m²·s)** and `η_k ≥ 0` in **1/m²** (so `η ė` and
/// `δ e` are both in 1/s and `u_i` in m/s); signs as in [`GradientLaw`]: an
/// edge that is too long and still lengthening pulls harder. With `η = 0`
/// it is exactly (6). `ė_k` comes from a [`RateSource`].
///
/// **Stability (exact closed loop, continuous time).** For single integrators `ẋ = u`,
/// `ė = 2R u`, so (9) reads `u = −RᵀΔe − 2RᵀHR u`, i.e.
///
/// ```text
/// u = −(I + 2RᵀHR)⁻¹ RᵀΔe
/// ```
///
/// a gradient flow preconditioned by the symmetric positive definite
/// `(I + 2RᵀHR)⁻¹` (eigenvalues in `(0, 1]`). For uniform `δ`,
/// `∇V = Rᵀe` and
///
/// ```text
/// dV/dt = ∇Vᵀ u = −δ eᵀR (I + 2RᵀHR)⁻¹ Rᵀe ≤ 0
/// ```
///
/// with equality only where `Rᵀe = 0` (the critical points of `V`, which
/// include the prescribed shape). For per-edge `δ` the same holds for
/// `V_δ = ¼ Σ δ_k e_k²`. The derivative term slows the approach along stiff
/// directions (it damps the fast edge modes) but never reverses the descent.
/// That argument is for continuous time: sampled, with measured or filtered
/// `ė`, the loop can diverge at gains where it holds, and
/// [`Certificate`] says where it does not.
///
/// Cost: measured and filtered sources are one pass over the edges; the
/// exact source is one pass for the right-hand side plus one per CG
/// iteration (at most `D·n` in exact arithmetic), and one more when there
/// are leaders.
///
/// ```
/// use hitl_formation::nalgebra::Vector2;
/// use hitl_formation::prelude::*;
///
/// // A unit triangle, agent 0 the leader; ė filtered at 20 rad/s, 100 Hz.
/// let x_ref = [[0.0, 0.0], [1.0, 0.0], [0.5, 0.8]].map(Vector2::from);
/// let shape = Formation::from_reference(Graph::<3, 3>::triangle()?, &x_ref)?;
/// let rate = RateSource::Filtered(DifferenceFilter::try_new(0.01, 20.0)?);
/// let law = ModifiedLaw::uniform(shape, 1.0, 0.5, rate)?.with_leaders(&[0])?;
/// let (mut state, mut x, mut u) = (law.new_state(), x_ref, [Vector2::zeros(); 3]);
/// x[1].x += 0.2; // follower 1 starts 20 cm out
/// for _ in 0..2_000 {
///     law.compute(&mut state, LawInput::positions(&x), &mut u)?;
///     x[1] += 0.01 * u[1]; // single integrators (5), Euler at the filter's period
///     x[2] += 0.01 * u[2];
/// }
/// assert!(law.formation().potential(&x)? < 1e-12); // back on the shape (m⁴)
/// # Ok::<(), hitl_formation::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(bound(serialize = "T: crate::Real + serde::Serialize", deserialize = "T: crate::Real + serde::Deserialize<'de>")),
    serde(try_from = "crate::config::RawModifiedLaw<T, N, E>", into = "crate::config::RawModifiedLaw<T, N, E>")
)]
pub struct ModifiedLaw<T: Real, const N: usize, const E: usize> {
    gradient: GradientLaw<T, N, E>,
    eta: Vec<T, E>,
    /// Per edge: endpoints, `d_k²`, the collapse threshold `2ρ² d_k²` and
    /// `(δ_k, η_k)`, the table the passes read.
    terms: Vec<EdgeTerm<T>, E>,
    rate: RateSource<T>,
}

impl<T: Real, const N: usize, const E: usize> ModifiedLaw<T, N, E> {
    /// The law with per-edge gains `delta[k]` (1/(m²·s)) and `eta[k]`
    /// (1/m²), in edge-label order, and edge rates from `rate`.
    ///
    /// With a filtered source, the sampled loop at the filter's period must
    /// be stable ([`ModifiedLaw::certify`]) unless the filter
    /// [allows otherwise](DifferenceFilter::allow_unstable). When the
    /// distances do not determine the linearisation (some two edges at an
    /// agent close no triangle of the graph), the check refuses, for
    /// uniform gains, what is unstable at every realisation; the rest it
    /// accepts, and [`ModifiedLaw::certify_at`] decides at the realisation.
    /// Leaders named later only shrink the modes of the loop (`G_F ⪯ G`),
    /// which, without lag, keeps a stable loop stable.
    ///
    /// # Errors
    /// [`LawError::GainCount`], or [`LawError::InvalidGain`] naming the
    /// first bad edge (`δ_k` must be finite and `> 0`, `η_k` finite and
    /// `≥ 0`); [`LawError::Unstable`].
    pub fn try_new(
        formation: Formation<T, N, E>,
        delta: &[T],
        eta: &[T],
        rate: RateSource<T>,
    ) -> Result<Self, LawError> {
        let m = formation.graph().edge_count();
        check_gains("eta", eta, m, Limit::NonNegative)?;
        let gradient = GradientLaw::try_new(formation, delta)?;
        let mut e = Vec::new();
        for &v in eta {
            let _ = e.push(v);
        }
        Self::assemble(gradient, e, rate).refuse_unstable()
    }

    /// The law with the same `delta` (1/(m²·s)) and `eta` (1/m²) on every
    /// edge.
    ///
    /// # Errors
    /// As [`ModifiedLaw::try_new`] (edge 0 is named), including the
    /// stability check.
    pub fn uniform(
        formation: Formation<T, N, E>,
        delta: T,
        eta: T,
        rate: RateSource<T>,
    ) -> Result<Self, LawError> {
        check_gain("eta", eta, 0, Limit::NonNegative)?;
        let gradient = GradientLaw::uniform(formation, delta)?;
        let mut e = Vec::new();
        for _ in 0..gradient.formation().graph().edge_count() {
            let _ = e.push(eta);
        }
        Self::assemble(gradient, e, rate).refuse_unstable()
    }

    /// The law from its validated parts, with its edge table.
    fn assemble(gradient: GradientLaw<T, N, E>, eta: Vec<T, E>, rate: RateSource<T>) -> Self {
        let gains = gradient.delta().iter().copied().zip(eta.iter().copied());
        Self {
            terms: edge_terms(gradient.formation(), gains),
            gradient,
            eta,
            rate,
        }
    }

    /// The same law with `leaders` as leader agents (see [`FormationLaw`]).
    ///
    /// # Errors
    /// [`LawError::LeaderOutOfRange`], [`LawError::DuplicateLeader`].
    pub fn with_leaders(mut self, leaders: &[usize]) -> Result<Self, LawError> {
        self.gradient = self.gradient.with_leaders(leaders)?;
        Ok(self)
    }

    /// The formation.
    pub fn formation(&self) -> &Formation<T, N, E> {
        self.gradient.formation()
    }

    /// The proportional part: law (6) with the same `δ` and leaders.
    pub fn gradient(&self) -> &GradientLaw<T, N, E> {
        &self.gradient
    }

    /// The gains `δ_k` (1/(m²·s)).
    pub fn delta(&self) -> &[T] {
        self.gradient.delta()
    }

    /// The gains `η_k` (1/m²).
    pub fn eta(&self) -> &[T] {
        &self.eta
    }

    /// The source of `ė_k`.
    pub fn rate(&self) -> RateSource<T> {
        self.rate
    }

    /// The leader agents, in increasing order.
    pub fn leaders(&self) -> impl Iterator<Item = usize> + '_ {
        self.gradient.leaders()
    }

    /// Per edge, in label order: the filter memory `(e_{k−1}, r_{k−1})` of
    /// [`RateSource::Filtered`].
    fn filter_memory<const D: usize>(
        state: &mut ModifiedState<T, D, N, E>,
    ) -> impl Iterator<Item = FilterEdge<'_, T>> {
        state.prev.iter_mut().zip(state.rate.iter_mut())
    }

    fn measured<const D: usize>(
        &self,
        input: LawInput<'_, T, D>,
        u: &mut [SVector<T, D>],
    ) -> Result<LawReport<T>, LawError> {
        let f = self.gradient.formation();
        let n = f.graph().agent_count();
        let x = input.positions;
        let u = prepare::<T, D, N>(n, x, u)?;
        let v = input.velocities.ok_or(LawError::MissingVelocities)?;
        check_velocity_count(n, v)?;
        let (edges, d2) = (f.graph().edges(), f.distances_squared());
        let ones = core::iter::repeat(());
        let collapsed = edge_pass(&self.terms, ones, x, u, measured_coef(v));
        finish(x, Some(v), u, self.gradient.linked())?;
        reported(collapsed, edges, d2, x)
    }

    fn filtered<const D: usize>(
        &self,
        filter: &DifferenceFilter<T>,
        state: &mut ModifiedState<T, D, N, E>,
        x: &[SVector<T, D>],
        u: &mut [SVector<T, D>],
    ) -> Result<LawReport<T>, LawError> {
        let f = self.gradient.formation();
        let n = f.graph().agent_count();
        let u = prepare::<T, D, N>(n, x, u)?;
        let (edges, d2) = (f.graph().edges(), f.distances_squared());
        let coef = filtered_coef(filter, state.primed);
        let memory = Self::filter_memory(state);
        let collapsed = edge_pass(&self.terms, memory, x, u, coef);
        finish(x, None, u, self.gradient.linked())?;
        state.primed = true;
        reported(collapsed, edges, d2, x)
    }

    /// [`RateSource::Exact`]. Out of line, and built from shared pieces:
    /// one edge pass ([`exact_pass`]) for the right-hand side and the
    /// leaders' outputs, and the vector operations of the conjugate
    /// gradients as small out-of-line loops ([`dot`], [`axpy`], ...), each
    /// with every use in one copy. It is a simulation source: compact, so
    /// that an image which picks its source at run time pays little flash
    /// for it.
    #[inline(never)]
    fn exact<const D: usize>(
        &self,
        solver: &ExactSolver<T>,
        state: &mut ModifiedState<T, D, N, E>,
        input: LawInput<'_, T, D>,
        u: &mut [SVector<T, D>],
    ) -> Result<LawReport<T>, LawError> {
        let f = self.gradient.formation();
        let n = f.graph().agent_count();
        let x = input.positions;
        let u = prepare::<T, D, N>(n, x, u)?;
        let leaders = self.gradient.leader_set();
        // All `false` without leaders: zeroing the leaders' entries is then
        // a no-op, so it needs no test of `has_leaders`.
        let mask = &leaders.mask()[..];
        let has_leaders = leaders.count() > 0;
        let zero = SVector::<T, D>::zeros();
        let v = if has_leaders {
            let v = input.velocities.ok_or(LawError::MissingVelocities)?;
            check_velocity_count(n, v)?;
            for a in leaders.iter() {
                if v.get(a).is_some_and(|va| !all_finite(va.as_slice())) {
                    return Err(LawError::NonFiniteVelocity { agent: a });
                }
            }
            v
        } else {
            &[][..]
        };
        let (edges, d2) = (f.graph().edges(), f.distances_squared());
        let eta = &self.eta[..];
        let ModifiedState { r, p, q, .. } = state;
        // `n ≤ N` by construction; were it not, the empty scratch would
        // leave the solve an empty right-hand side, and zero commands.
        let r = r.get_mut(..n).unwrap_or_default();
        let p = p.get_mut(..n).unwrap_or_default();
        let q = q.get_mut(..n).unwrap_or_default();

        // Right-hand side b = −R_Fᵀ(Δe + 2 H R_L v_L) into r; v_L (zero for
        // the followers) in p, scratch until the solve.
        let w = if has_leaders {
            for ((pi, &m), vi) in p.iter_mut().zip(mask).zip(v) {
                *pi = if m { *vi } else { zero };
            }
            Some(&*p)
        } else {
            None
        };
        let terms = &self.terms[..];
        let collapsed = exact_pass(terms, x, w, r);
        zero_leaders(r, mask);
        // Finite positions and finite b (b is in r; u is zero here).
        finish_out(x, r)?;
        let solved = exact_solve(solver, edges, eta, x, mask, r, p, q, u);
        finish_out(x, u)?;

        if has_leaders {
            // The leaders' law outputs with the true edge rates: followers
            // move with u_F, leaders with v_L.
            for (((pi, &m), vi), ui) in p.iter_mut().zip(mask).zip(v).zip(u.iter()) {
                *pi = if m { *vi } else { *ui };
            }
            exact_pass(terms, x, Some(p), q);
            for a in leaders.iter() {
                if let (Some(ua), Some(&qa)) = (u.get_mut(a), q.get(a)) {
                    *ua = qa;
                }
            }
            finish_out(x, u)?;
        }
        let mut rep = report(collapsed, edges, d2, x);
        rep.solver = Some(solved);
        Ok(rep)
    }
}

/// The edge pass of the exact source into `out` (zeroed first): the
/// coefficient `c_k = δ_k e_k + 2 η_k z_kᵀ (w_i − w_j)` with the velocities
/// `w`, or `c_k = δ_k e_k` without. One copy serves the right-hand side
/// (`w` = the leaders' velocities, zero for the followers; `None` without
/// leaders) and the leaders' outputs (`w` = everyone's velocity). Returns
/// [`edge_pass`]'s collapse flag.
#[inline(never)]
fn exact_pass<T: Real, const D: usize>(
    terms: &[EdgeTerm<T>],
    x: &[SVector<T, D>],
    w: Option<&[SVector<T, D>]>,
    out: &mut [SVector<T, D>],
) -> bool {
    let zero = SVector::<T, D>::zeros();
    let two: T = c(2.0);
    out.fill(zero);
    edge_pass(
        terms,
        core::iter::repeat(()),
        x,
        out,
        |t, (), ed, z, e| match w {
            Some(w) => t.delta * e + two * t.eta * z.dot(&(at(w, ed.i, zero) - at(w, ed.j, zero))),
            None => t.delta * e,
        },
    )
}

/// [`finish`] without velocities, one copy for the exact source's checks.
#[inline(never)]
fn finish_out<T: Real, const D: usize>(
    x: &[SVector<T, D>],
    u: &mut [SVector<T, D>],
) -> Result<(), LawError> {
    finish(x, None, u, false)
}

/// Conjugate gradients on `(I + 2RᵀHR) u = b`, restricted to the followers
/// (the entries where `mask` is `true` are held at zero), from `u = 0`; `b`
/// in `r` on entry, `p` and `q` scratch. The system is linear in `b`: it
/// solves for `b / s` with `s = max |b_i|` and scales the solution back, so
/// `|b|²` neither overflows (which would stop CG at once with `u = 0`) nor
/// underflows.
#[allow(clippy::too_many_arguments)]
#[inline]
fn exact_solve<T: Real, const D: usize>(
    solver: &ExactSolver<T>,
    edges: &[Edge],
    eta: &[T],
    x: &[SVector<T, D>],
    mask: &[bool],
    r: &mut [SVector<T, D>],
    p: &mut [SVector<T, D>],
    q: &mut [SVector<T, D>],
    u: &mut [SVector<T, D>],
) -> SolverReport<T> {
    let zero = SVector::<T, D>::zeros();
    let two: T = c(2.0);
    let s = amax(r);
    if s > T::zero() {
        let inv = T::one() / s;
        if inv.finite() {
            scal(r, inv);
        } else {
            div(r, s);
        }
    }
    let bb = dot(r, r);
    let mut rr = bb;
    let tol2 = solver.rel_tol * solver.rel_tol * bb;
    let mut iterations = 0;
    let mut converged = rr <= tol2;
    copy(p, r);
    while !converged && iterations < solver.max_iterations {
        // q = (I + 2RᵀHR) p, restricted to the followers.
        copy(q, p);
        for (ed, &h) in edges.iter().zip(eta) {
            let z = at(x, ed.i, zero) - at(x, ed.j, zero);
            let w = z * (two * h * z.dot(&(at(p, ed.i, zero) - at(p, ed.j, zero))));
            if let Some(qi) = q.get_mut(ed.i) {
                *qi += w;
            }
            if let Some(qj) = q.get_mut(ed.j) {
                *qj -= w;
            }
        }
        zero_leaders(q, mask);
        let pq = dot(p, q);
        if !pq.finite() || pq <= T::zero() {
            break;
        }
        let alpha = rr / pq;
        // `r + q·(−α)` is `r − q·α`, bit for bit.
        axpy(u, p, alpha);
        axpy(r, q, -alpha);
        let rr_new = dot(r, r);
        if !rr_new.finite() {
            // The residual overflowed (a system too ill-conditioned for
            // the type): undo the step and stop at the last iterate.
            axpy(u, p, -alpha);
            axpy(r, q, alpha);
            break;
        }
        iterations += 1;
        converged = rr_new <= tol2;
        let beta = rr_new / rr;
        rr = rr_new;
        aypx(p, r, beta);
    }
    let relative_residual = if bb > T::zero() {
        sqrt(rr / bb)
    } else {
        T::zero()
    };
    if s > T::zero() {
        scal(u, s);
    }
    SolverReport {
        iterations,
        relative_residual,
        converged,
    }
}

/// One edge's memory item in the filtered pass: the filter memory
/// `(e_{k−1}, r_{k−1})`.
type FilterEdge<'a, T> = (&'a mut T, &'a mut T);

/// The edge coefficient of (9) with measured rates,
/// `c_k = δ_k e_k + η_k ė_k` with `ė_k = 2 z_kᵀ (ẋ_i − ẋ_j)` (m²/s) formed
/// first: one definition for the whole call ([`edge_pass`]) and the
/// one-agent call ([`agent_pass`]), so the two agree bit for bit.
///
/// The grouping `η_k · (2 zᵀ(ẋ_i − ẋ_j))` is the same number as
/// `(2 η_k) · zᵀ(ẋ_i − ẋ_j)` (doubling is exact short of overflow), but it
/// keeps LLVM's SLP vectorizer from packing this dot product with `|z_k|²`
/// into shuffled SSE2 lanes, whose shuffles cost more than the packing
/// saves in the edge loop on x86-64 (`D = 3`, `f64`).
fn measured_coef<'v, T: Real, const D: usize>(
    v: &'v [SVector<T, D>],
) -> impl FnMut(&EdgeTerm<T>, (), &Edge, &SVector<T, D>, T) -> T + 'v {
    let two: T = c(2.0);
    move |&EdgeTerm {
              delta: dk, eta: hk, ..
          },
          (),
          ed,
          z,
          e| match (v.get(ed.i), v.get(ed.j)) {
        (Some(vi), Some(vj)) => dk * e + hk * (two * z.dot(&(vi - vj))),
        _ => dk * e,
    }
}

/// The edge coefficient of (9) with filtered rates, `c_k = δ_k e_k + η_k r_k`,
/// stepping the edge's filter: as [`measured_coef`], one definition for both
/// passes.
fn filtered_coef<T: Real, const D: usize>(
    filter: &DifferenceFilter<T>,
    primed: bool,
) -> impl FnMut(&EdgeTerm<T>, FilterEdge<'_, T>, &Edge, &SVector<T, D>, T) -> T + '_ {
    // `α`, or `0` to prime: no branch in the edge loop.
    let gate = if primed { filter.alpha } else { T::zero() };
    move |&EdgeTerm {
              delta: dk, eta: hk, ..
          },
          (pk, rk),
          _,
          _,
          e| {
        let r = filter.step_gated(pk, rk, gate, e);
        dk * e + hk * r
    }
}

/// `v_i = 0` where `mask[i]`.
#[inline(never)]
fn zero_leaders<T: Real, const D: usize>(v: &mut [SVector<T, D>], mask: &[bool]) {
    for (vi, &l) in v.iter_mut().zip(mask) {
        if l {
            *vi = SVector::zeros();
        }
    }
}

impl<T: Real, const D: usize, const N: usize, const E: usize> FormationLaw<T, D>
    for ModifiedLaw<T, N, E>
{
    type State = ModifiedState<T, D, N, E>;

    fn new_state(&self) -> Self::State {
        ModifiedState::new()
    }

    fn agent_count(&self) -> usize {
        self.gradient.formation().graph().agent_count()
    }

    fn is_leader(&self, agent: usize) -> bool {
        self.gradient.leader_set().contains(agent)
    }

    fn sample_period(&self) -> Option<T> {
        match self.rate {
            RateSource::Filtered(f) => Some(f.period()),
            RateSource::Measured | RateSource::Exact(_) => None,
        }
    }

    fn check_sampled(&self, period: T) -> Result<(), LawError> {
        let lp = SampledLoop::try_new(period, self.rate)?;
        let f = self.gradient.formation();
        let follower = |i| !self.gradient.leader_set().contains(i);
        refuse_unstable(f, follower, self.delta(), self.eta(), &lp)
    }

    /// Computes (9) into `u[..n]` (m/s). See [`FormationLaw`] for the output
    /// layout and error behaviour; on error the filter memory is reset.
    ///
    /// # Errors
    /// [`LawError::Framework`] ([`PositionCount`](crate::framework::FrameworkError::PositionCount),
    /// [`BufferTooSmall`](crate::framework::FrameworkError::BufferTooSmall),
    /// [`NonFinitePosition`](crate::framework::FrameworkError::NonFinitePosition)),
    /// [`LawError::MissingVelocities`],
    /// [`LawError::VelocityCount`], [`LawError::NonFiniteVelocity`],
    /// [`LawError::NonFiniteOutput`].
    fn compute(
        &self,
        state: &mut Self::State,
        input: LawInput<'_, T, D>,
        u: &mut [SVector<T, D>],
    ) -> Result<LawReport<T>, LawError> {
        match self.rate {
            RateSource::Measured => self.measured(input, u),
            RateSource::Filtered(f) => {
                let r = self.filtered(&f, state, input.positions, u);
                if r.is_err() {
                    state.reset();
                }
                r
            }
            RateSource::Exact(s) => self.exact(&s, state, input, u),
        }
    }

    fn compute_agent(
        &self,
        state: &mut Self::State,
        input: LawInput<'_, T, D>,
        agent: usize,
        scratch: &mut [SVector<T, D>],
    ) -> Result<SVector<T, D>, LawError> {
        let f = self.gradient.formation();
        let n = f.graph().agent_count();
        let x = input.positions;
        match self.rate {
            RateSource::Measured => {
                let v = input.velocities.ok_or(LawError::MissingVelocities)?;
                check_velocity_count(n, v)?;
                let ones = core::iter::repeat(());
                agent_pass(agent, n, &self.terms, ones, x, Some(v), measured_coef(v))
            }
            RateSource::Filtered(filter) => {
                let primed = state.primed;
                let memory = Self::filter_memory(state);
                let coef = filtered_coef(&filter, primed);
                let r = agent_pass(agent, n, &self.terms, memory, x, None, coef);
                match r {
                    Ok(_) => state.primed = true,
                    Err(_) => state.reset(),
                }
                r
            }
            RateSource::Exact(_) => agent_of_whole(self, state, input, agent, scratch),
        }
    }
}

impl<T: Real, const N: usize, const E: usize> AsRef<Formation<T, N, E>> for ModifiedLaw<T, N, E> {
    fn as_ref(&self) -> &Formation<T, N, E> {
        self.gradient.formation()
    }
}
