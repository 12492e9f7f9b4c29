//! The common interface of the whole-formation laws and the pieces they
//! share: inputs, reports, gain validation, leaders and the edge pass.

use nalgebra::SVector;

use crate::error::{Limit, Value};
use crate::formation::{Formation, LawError};
use crate::framework::{FrameworkError, check_len};
use crate::graph::{Edge, Graph};
use crate::math::{FiniteCheck, Real, all_finite, c};

/// An edge counts as *collapsed* when `|z_k| < COLLAPSED_LENGTH_RATIO · d_k`.
///
/// A collapsed edge (coincident or nearly coincident agents) is not an
/// error: the law's output stays finite and is the exact formula (the edge
/// contributes `δ_k e_k z_ij ≈ 0`, since the gradient has no direction to
/// push along), but the edge cannot recover its length by itself, so every
/// law reports it ([`LawReport::collapsed_edges`]).
pub const COLLAPSED_LENGTH_RATIO: f64 = 1e-3;

/// What a whole-formation law is given at one call.
#[derive(Clone, Copy, Debug)]
pub struct LawInput<'a, T: Real, const D: usize> {
    /// Positions `x_i` (m), one per agent, in one common frame. Leaders'
    /// entries are their actual (or, in the HITL loop, reference) positions.
    pub positions: &'a [SVector<T, D>],
    /// Velocities `ẋ_i` (m/s), one per agent, when measured. Needed by
    /// [`RateSource::Measured`](crate::formation::RateSource::Measured); with
    /// [`RateSource::Exact`](crate::formation::RateSource::Exact) and leaders,
    /// the leaders' entries give their velocity `v_L` (the other entries are
    /// not read).
    pub velocities: Option<&'a [SVector<T, D>]>,
}

impl<'a, T: Real, const D: usize> LawInput<'a, T, D> {
    /// Positions only.
    #[inline]
    pub fn positions(positions: &'a [SVector<T, D>]) -> Self {
        Self {
            positions,
            velocities: None,
        }
    }

    /// Positions and velocities.
    #[inline]
    pub fn with_velocities(
        positions: &'a [SVector<T, D>],
        velocities: &'a [SVector<T, D>],
    ) -> Self {
        Self {
            positions,
            velocities: Some(velocities),
        }
    }
}

/// How the conjugate-gradient solve of the exact closed loop went.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SolverReport<T> {
    /// Conjugate-gradient iterations used.
    pub iterations: usize,
    /// Final relative residual `|b − A u| / |b|` (as recurred by CG); `0`
    /// when the right-hand side is zero.
    pub relative_residual: T,
    /// The residual reached the configured tolerance within the iteration
    /// budget. When `false` the output is the last (finite) iterate.
    pub converged: bool,
}

/// What a successful law call reports beside its output.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct LawReport<T> {
    /// Edges with `|z_k| < COLLAPSED_LENGTH_RATIO · d_k` (coincident agents):
    /// see [`COLLAPSED_LENGTH_RATIO`]. Zero in normal operation.
    pub collapsed_edges: usize,
    /// The lowest-labelled collapsed edge, if any.
    pub first_collapsed: Option<usize>,
    /// The linear solve of the exact closed loop
    /// ([`RateSource::Exact`](crate::formation::RateSource::Exact)); `None`
    /// for the other laws.
    pub solver: Option<SolverReport<T>>,
}

impl<T> LawReport<T> {
    /// `true` when nothing is flagged (no collapsed edge, solver converged).
    pub fn is_clean(&self) -> bool {
        self.collapsed_edges == 0 && self.solver.as_ref().is_none_or(|s| s.converged)
    }
}

/// A whole-formation law: from the positions (and velocities) of all agents
/// in one frame, the input `u_i` (m/s) of every agent.
///
/// Configuration (formation, gains, leaders) lives in the implementing type
/// and is immutable; whatever changes from call to call (derivative-filter
/// memory, solver scratch) lives in [`FormationLaw::State`], so one law can
/// drive several independent simulations.
///
/// **Output layout.** `u[..n]` receives one vector per agent. A follower's
/// entry is its velocity command. A leader's entry is the law's output for
/// the leader — what the law would command it, evaluated at the position
/// given for it — which the caller does not apply to the leader (its motion
/// is given from outside) but may feed back, e.g. as the `u_0` of the
/// master reference `ẋ_m = ẋ_h + u_0` (`docs/design.md#the-hitl-coupling`).
///
/// **Never panics.** Wrong lengths or non-finite inputs return an error and
/// leave `u[..n]` zeroed (when `u` is long enough); a successful call never
/// writes NaN or ±∞.
///
/// One simulation for either law: a follower pushed off a triangle, the
/// two followers single integrators `ẋ_i = u_i` (eq. 5), Euler at 10 ms.
///
/// ```
/// use hitl_formation::nalgebra::Vector2;
/// use hitl_formation::prelude::*;
///
/// fn settle<L: FormationLaw<f64, 2>>(law: &L, x: &mut [Vector2<f64>; 3]) -> Result<(), Error> {
///     let (mut state, mut u) = (law.new_state(), [Vector2::zeros(); 3]);
///     for _ in 0..2_000 {
///         law.compute(&mut state, LawInput::positions(x), &mut u)?;
///         for i in (0..3).filter(|&i| !law.is_leader(i)) {
///             x[i] += 0.01 * u[i];
///         }
///     }
///     Ok(())
/// }
///
/// let x_ref = [[0.0, 0.0], [1.0, 0.0], [0.5, 0.8]].map(Vector2::from); // m
/// let shape = Formation::from_reference(Graph::<3, 3>::triangle()?, &x_ref)?;
/// let law6 = GradientLaw::uniform(shape.clone(), 1.0)?.with_leaders(&[0])?;
/// let rate = RateSource::Filtered(DifferenceFilter::try_new(0.01, 20.0)?);
/// let law9 = ModifiedLaw::uniform(shape.clone(), 1.0, 0.5, rate)?.with_leaders(&[0])?;
/// let (mut a, mut b) = (x_ref, x_ref);
/// a[1].x += 0.2; // 20 cm out
/// b[1].x += 0.2;
/// settle(&law6, &mut a)?;
/// settle(&law9, &mut b)?;
/// assert!(shape.potential(&a)? < 1e-12 && shape.potential(&b)? < 1e-12); // m⁴
/// assert_eq!(a[0], x_ref[0]); // the leader was not moved
/// # Ok::<(), Error>(())
/// ```
pub trait FormationLaw<T: Real, const D: usize> {
    /// Per-simulation mutable state (`()` for memoryless laws).
    type State;

    /// A fresh state (filters un-primed).
    fn new_state(&self) -> Self::State;

    /// The number of agents `n`.
    fn agent_count(&self) -> usize;

    /// `true` when `agent` is a leader.
    fn is_leader(&self, agent: usize) -> bool;

    /// The sample period (s) the law's state assumes between calls, when it
    /// assumes one: the period of a derivative filter
    /// ([`RateSource::Filtered`](crate::formation::RateSource)). `None`
    /// (the provided default) for laws without one. A loop that calls the
    /// law at another period gets wrong rates, so
    /// [`HitlBuilder::build`](crate::hitl::HitlBuilder::build) refuses it.
    fn sample_period(&self) -> Option<T> {
        None
    }

    /// The set-up check of a loop that calls the law every `period`
    /// seconds on single integrators, leaders held still: `Err` with
    /// [`LawError::Unstable`] when the linearised sampled loop is unstable
    /// at that period ([`Certificate`](crate::formation::Certificate)),
    /// `Ok(())` otherwise. When the distances alone do not determine the
    /// linearisation, only what is unstable at every realisation is
    /// refused (see [`ModifiedLaw::try_new`](crate::formation::ModifiedLaw::try_new)).
    /// The provided default accepts every period, for laws without a
    /// certificate.
    ///
    /// # Errors
    /// [`LawError::Unstable`]; [`LawError::InvalidParameter`] (`"period"`)
    /// unless `period` and `1/period` are finite and positive.
    fn check_sampled(&self, period: T) -> Result<(), LawError> {
        let _ = period;
        Ok(())
    }

    /// Computes the inputs into `u[..n]`.
    ///
    /// # Errors
    /// [`LawError::Framework`] ([`PositionCount`](crate::framework::FrameworkError::PositionCount),
    /// [`BufferTooSmall`](crate::framework::FrameworkError::BufferTooSmall),
    /// [`NonFinitePosition`](crate::framework::FrameworkError::NonFinitePosition)), velocity errors where velocities
    /// are read, [`LawError::NonFiniteOutput`] on overflow.
    fn compute(
        &self,
        state: &mut Self::State,
        input: LawInput<'_, T, D>,
        u: &mut [SVector<T, D>],
    ) -> Result<LawReport<T>, LawError>;

    /// The law's output `u_agent` (m/s) for one agent alone: entry `agent`
    /// of what [`compute`](Self::compute) would give on the same input and
    /// state.
    ///
    /// The HITL loop needs only the leader's output at the master reference
    /// `x_m` (`docs/design.md#the-hitl-coupling`); this is that evaluation without the rest of the
    /// formation. The provided implementation runs [`compute`](Self::compute)
    /// into `scratch` (at least `n` long) and returns its entry `agent`.
    /// [`GradientLaw`](crate::formation::GradientLaw) and
    /// [`ModifiedLaw`](crate::formation::ModifiedLaw) with measured or
    /// filtered rates override it: they visit only the edges incident to
    /// `agent` (the same terms, added in the same order, so the result is
    /// bit-identical), read only the positions (and velocities) of `agent`
    /// and its neighbours, and leave `scratch` untouched.
    ///
    /// **State.** Where a law keeps memory per edge (the derivative filter
    /// of [`RateSource::Filtered`](crate::formation::RateSource::Filtered)),
    /// an overriding implementation advances only the edges incident to
    /// `agent`. Use a state either for whole calls or for the calls of one
    /// agent, not both (the HITL loop keeps a separate state for its
    /// reference evaluation).
    ///
    /// # Errors
    /// [`LawError::AgentOutOfRange`] for `agent ≥ n`; otherwise the kinds
    /// [`compute`](Self::compute) returns, for what is read: a wrong
    /// position or velocity count, missing velocities, a non-finite
    /// position or velocity of `agent` or a neighbour, an overflowing
    /// output (named by agent). Non-finite values of agents that are not
    /// neighbours are not read, so not reported; when several checks fail
    /// the one named may differ from `compute`'s.
    fn compute_agent(
        &self,
        state: &mut Self::State,
        input: LawInput<'_, T, D>,
        agent: usize,
        scratch: &mut [SVector<T, D>],
    ) -> Result<SVector<T, D>, LawError> {
        agent_of_whole(self, state, input, agent, scratch)
    }
}

/// [`FormationLaw::compute_agent`] by the whole call: `compute` into
/// `scratch`, then its entry `agent`.
pub(crate) fn agent_of_whole<T: Real, const D: usize, L: FormationLaw<T, D> + ?Sized>(
    law: &L,
    state: &mut L::State,
    input: LawInput<'_, T, D>,
    agent: usize,
    scratch: &mut [SVector<T, D>],
) -> Result<SVector<T, D>, LawError> {
    let n = law.agent_count();
    if agent >= n {
        return Err(LawError::AgentOutOfRange { agent, n });
    }
    law.compute(state, input, scratch)?;
    scratch
        .get(agent)
        .copied()
        .ok_or(LawError::AgentOutOfRange { agent, n })
}

/// Validates a gain vector: one value per edge, each within `limit`.
pub(crate) fn check_gains<T: Real>(
    gain: &'static str,
    values: &[T],
    edges: usize,
    limit: Limit,
) -> Result<(), LawError> {
    if values.len() != edges {
        return Err(LawError::GainCount {
            gain,
            expected: edges,
            got: values.len(),
        });
    }
    for (edge, &v) in values.iter().enumerate() {
        check_gain(gain, v, edge, limit)?;
    }
    Ok(())
}

/// Validates one gain (see [`check_gains`]).
pub(crate) fn check_gain<T: Real>(
    gain: &'static str,
    v: T,
    edge: usize,
    limit: Limit,
) -> Result<(), LawError> {
    if limit.admits(v) {
        Ok(())
    } else {
        Err(LawError::InvalidGain {
            gain,
            edge,
            value: Value::of(v),
            limit,
        })
    }
}

/// Validates a scalar parameter against `limit`.
pub(crate) fn check_parameter<T: Real>(
    parameter: &'static str,
    v: T,
    limit: Limit,
) -> Result<(), LawError> {
    if limit.admits(v) {
        Ok(())
    } else {
        Err(LawError::InvalidParameter {
            parameter,
            value: Value::of(v),
            limit,
        })
    }
}

/// The set of leaders, as a mask over the agent capacity `N`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Leaders<const N: usize> {
    mask: [bool; N],
    count: usize,
}

impl<const N: usize> Leaders<N> {
    pub(crate) fn none() -> Self {
        Self {
            mask: [false; N],
            count: 0,
        }
    }

    pub(crate) fn try_new(agents: &[usize], n: usize) -> Result<Self, LawError> {
        let mut l = Self::none();
        for &a in agents {
            if a >= n || a >= N {
                return Err(LawError::LeaderOutOfRange { agent: a, n });
            }
            if l.mask[a] {
                return Err(LawError::DuplicateLeader { agent: a });
            }
            l.mask[a] = true;
            l.count += 1;
        }
        Ok(l)
    }

    #[inline]
    pub(crate) fn contains(&self, agent: usize) -> bool {
        self.mask.get(agent).copied().unwrap_or(false)
    }

    #[inline]
    pub(crate) fn count(&self) -> usize {
        self.count
    }

    #[inline]
    pub(crate) fn mask(&self) -> &[bool; N] {
        &self.mask
    }

    pub(crate) fn iter(&self) -> impl Iterator<Item = usize> + '_ {
        self.mask
            .iter()
            .enumerate()
            .filter_map(|(i, &l)| l.then_some(i))
    }
}

/// Checks the lengths of positions and output, then zeroes `u[..n]`.
/// Returns the output re-sliced to `n`. `N` is the agent capacity.
#[inline]
pub(crate) fn prepare<'u, T: Real, const D: usize, const N: usize>(
    n: usize,
    x: &[SVector<T, D>],
    u: &'u mut [SVector<T, D>],
) -> Result<&'u mut [SVector<T, D>], LawError> {
    check_len("u", n, u.len())?;
    let u = &mut u[..n];
    zero_out::<T, D, N>(u);
    if x.len() != n {
        return Err(FrameworkError::PositionCount {
            expected: n,
            got: x.len(),
        }
        .into());
    }
    Ok(u)
}

/// `u_i = 0` for every entry. For a small output at full capacity
/// (`u.len() == N`, the small fixed-size outputs of the firmware's
/// formations) the zeros are stored one scalar at a time, inline: the zero
/// is passed through [`black_box`](core::hint::black_box), which keeps the
/// compiler from turning the stores back into a call to `memset`, whose
/// set-up outweighs a handful of stores. Otherwise `fill` (`memset`).
#[inline(always)]
fn zero_out<T: Real, const D: usize, const N: usize>(u: &mut [SVector<T, D>]) {
    let small = core::mem::size_of::<[SVector<T, D>; N]>() <= 64;
    match <&mut [SVector<T, D>; N]>::try_from(&mut *u) {
        Ok(full) if small => {
            let z = core::hint::black_box(T::zero());
            for ui in full.iter_mut() {
                *ui = SVector::repeat(z);
            }
        }
        _ => u.fill(SVector::zeros()),
    }
}

/// Checks the velocity count.
#[inline]
pub(crate) fn check_velocity_count<T: Real, const D: usize>(
    n: usize,
    v: &[SVector<T, D>],
) -> Result<(), LawError> {
    if v.len() != n {
        return Err(LawError::VelocityCount {
            expected: n,
            got: v.len(),
        });
    }
    Ok(())
}

/// The post-pass check that folds input validation into one sum: if the
/// scalar sum of every coordinate of the `u_i` and `x_i` [and `v_i`] is
/// finite, every term is (NaN and ±∞ propagate through sums, and `∞ − ∞`
/// is NaN). Otherwise a cold re-scan names the culprit and
/// `u` is zeroed; a spurious alarm (a finite but overflowing sum) passes.
///
/// With `traced` the sum is over the coordinates of the `u_i` alone. The caller sets it when every
/// input is known to reach the output: after the edge pass of law (6) or
/// of (9) with measured or filtered rates, on a graph where every agent has
/// an edge ([`every_agent_linked`]). There a non-finite coordinate of `x_i`
/// (or `v_i`) makes `z_k`, then `e_k` (or `ė_k`), then `c_k` non-finite for
/// every edge `k` at `i`, so every coordinate of `c_k z_k` is NaN or ±∞ (a
/// zero coordinate of `z_k` times a non-finite `c_k` is NaN), and so is
/// the sum `u_i` it is added to. The culprit is named as without `traced`.
#[inline]
pub(crate) fn finish<T: Real, const D: usize>(
    x: &[SVector<T, D>],
    v: Option<&[SVector<T, D>]>,
    u: &mut [SVector<T, D>],
    traced: bool,
) -> Result<(), LawError> {
    // A vector sum, then one finiteness test of its coordinates. It starts
    // from `−0`, the identity of `+` (even for `−0`).
    let mut acc = SVector::<T, D>::repeat(-T::zero());
    if traced {
        for ui in u.iter() {
            acc += ui;
        }
    } else {
        for (ui, xi) in u.iter().zip(x) {
            acc += ui + xi;
        }
        if let Some(v) = v {
            for vi in v {
                acc += vi;
            }
        }
    }
    let mut check = FiniteCheck::new();
    check.add_all(&acc);
    if check.all_finite() {
        return Ok(());
    }
    finish_cold(x, v, u)
}

/// `true` when every agent of `graph` is an endpoint of at least one edge
/// (no isolated agent): the condition for a `traced` [`finish`].
pub(crate) fn every_agent_linked<const N: usize, const E: usize>(graph: &Graph<N, E>) -> bool {
    let mut linked = [false; N];
    for e in graph.edges() {
        for a in [e.i, e.j] {
            if let Some(l) = linked.get_mut(a) {
                *l = true;
            }
        }
    }
    linked.iter().take(graph.agent_count()).all(|&l| l)
}

#[cold]
#[inline(never)]
fn finish_cold<T: Real, const D: usize>(
    x: &[SVector<T, D>],
    v: Option<&[SVector<T, D>]>,
    u: &mut [SVector<T, D>],
) -> Result<(), LawError> {
    let bad = |p: &SVector<T, D>| !all_finite(p.as_slice());
    let err = if let Some(agent) = x.iter().position(bad) {
        Some(FrameworkError::NonFinitePosition { agent }.into())
    } else if let Some(agent) = v.and_then(|v| v.iter().position(bad)) {
        Some(LawError::NonFiniteVelocity { agent })
    } else {
        u.iter()
            .position(bad)
            .map(|agent| LawError::NonFiniteOutput { agent })
    };
    match err {
        Some(e) => {
            u.fill(SVector::zeros());
            Err(e)
        }
        None => Ok(()),
    }
}

/// One edge's constants, gathered in one table so that a pass reads them
/// with one length and one stride: the endpoints, `d_k²` (m²), the
/// threshold `θ_k = 2ρ² d_k²` (m²) of the collapse flag of [`edge_pass`]
/// (`ρ` = [`COLLAPSED_LENGTH_RATIO`], precomputed so the pass compares
/// `|z_k|²` against it without a multiplication) and the gains `δ_k` and
/// `η_k` (`0` for law (6), which does not read it).
///
/// `δ_k` and `η_k` are not neighbours, nor are `d_k²` and `θ_k`: LLVM's SLP
/// vectorizer packs two products (or differences) of adjacent loads into
/// shuffled SSE2 lanes, and the shuffles cost more than the packing saves
/// (`δ_k e_k + η_k r_k` of the filtered law on x86-64).
///
/// `repr(C)` keeps the fields in their declared order, which is the point.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub(crate) struct EdgeTerm<T> {
    pub(crate) edge: Edge,
    pub(crate) delta: T,
    pub(crate) d2: T,
    pub(crate) eta: T,
    pub(crate) thr: T,
}

/// The [`EdgeTerm`]s of `formation` in label order, with the gains
/// `(δ_k, η_k)` of `gains` (one pair per edge).
pub(crate) fn edge_terms<T: Real, const N: usize, const E: usize>(
    formation: &Formation<T, N, E>,
    gains: impl IntoIterator<Item = (T, T)>,
) -> heapless::Vec<EdgeTerm<T>, E> {
    let two_rho2: T = c(2.0 * COLLAPSED_LENGTH_RATIO * COLLAPSED_LENGTH_RATIO);
    let mut terms = heapless::Vec::new();
    let edges = formation.graph().edges().iter();
    for ((&edge, &d2), (delta, eta)) in edges.zip(formation.distances_squared()).zip(gains) {
        // One entry per edge, and a formation has at most E edges.
        let _ = terms.push(EdgeTerm {
            edge,
            delta,
            d2,
            eta,
            thr: two_rho2 * d2,
        });
    }
    terms
}

/// One pass over the edges: for edge `k = (i, j)` with `z = x_i − x_j` and
/// `e = |z|² − d_k²`, adds `−c_k z` to `u_i` and `+c_k z` to `u_j`, where
/// `c_k = coef(terms[k], m_k, edge, z, e)` (the edge's gains are in
/// `terms[k]`) and `m_k` the `k`-th item of `memory` (the edge's filter memory, zipped in
/// so the hot loop indexes nothing by `k`; `repeat(())` for none). Returns
/// `true` when some edge may be collapsed, `|z_k|² < 2ρ² d_k²` with `ρ` =
/// [`COLLAPSED_LENGTH_RATIO`] (a superset of the collapsed edges:
/// [`report`] counts them exactly).
///
/// **Collapse test.** The sign of `t_k = |z_k|² − θ_k` with the threshold
/// `θ_k = 2ρ² d_k²` precomputed per edge ([`EdgeTerm`]): one subtraction
/// on `|z_k|²`, which the law computes anyway, and the sign bits OR-ed
/// together (no comparison: the Cortex-M4 has no float `min`, and a float
/// comparison there must move the FPU flags to the core before it can
/// select). A rounded difference
/// has the sign of the exact one, and `t_k` is never `−0` (`|z_k|²` is a
/// sum of squares, `+0` at least), so a set sign bit means
/// `fl(|z_k|²) < θ_k`. The exact count ([`report`]) tests the same
/// `fl(|z_k|²)` against `fl(ρ² d_k²)`, which `θ_k` exceeds by nearly the
/// factor 2 (both products are rounded to a relative `ε`, `6·10⁻⁸` for
/// `f32`), so every counted edge flags the pass. The Cortex-M4 ORs the
/// sign bits ([`SignFlag`]); other targets keep the running minimum
/// ([`MinFlag`]), the same answer for finite `t_k`. A NaN (from a
/// non-finite position) may set the flag, or, as the running minimum, hide
/// an earlier edge; either way that call fails, since [`finish`] reports
/// the position.
///
/// **No per-edge branch.** Both indices are clamped to the last agent
/// (`min(i, n − 1)`, a no-op on a validated graph), which proves every
/// access in range, so the loop body is straight-line code with no bounds
/// check and no panic path.
///
/// The caller guarantees `x.len() == u.len() == n`, and that the edges of
/// `terms` come from a graph of `n` agents (so every index is in range).
#[inline(always)]
pub(crate) fn edge_pass<T: Real, const D: usize, M>(
    terms: &[EdgeTerm<T>],
    memory: impl IntoIterator<Item = M>,
    x: &[SVector<T, D>],
    u: &mut [SVector<T, D>],
    mut coef: impl FnMut(&EdgeTerm<T>, M, &Edge, &SVector<T, D>, T) -> T,
) -> bool {
    let mut flag = CollapseFlag::<T>::new();
    // Indices are clamped to the last agent (a no-op on a validated graph),
    // which proves every access in range: no per-edge branch. No agents, no
    // edges.
    let Some(last) = x.len().checked_sub(1) else {
        return false;
    };
    let u = u.get_mut(..=last).unwrap_or_default();
    for (t, m) in terms.iter().zip(memory) {
        let (i, j) = (t.edge.i.min(last), t.edge.j.min(last));
        let (Some(xi), Some(xj)) = (x.get(i), x.get(j)) else {
            continue;
        };
        let z = xi - xj;
        let s = z.norm_squared();
        let ek = s - t.d2;
        flag.add(s - t.thr);
        // The clamped edge (equal to `t.edge` on a validated graph), so the
        // coefficient's own reads by index are provably in range too.
        let ck = coef(t, m, &Edge { i, j }, &z, ek);
        let g = z * ck;
        if let Some(ui) = u.get_mut(i) {
            *ui -= g;
        }
        if let Some(uj) = u.get_mut(j) {
            *uj += g;
        }
    }
    flag.raised()
}

/// The collapse flag of [`edge_pass`]: whether some `t_k < 0`. On the
/// Cortex-M4 (no float `min`, and a float comparison must move the FPU
/// flags to the core) the sign bits of the `t_k` OR-ed together
/// ([`SignFlag`]); elsewhere the running minimum ([`MinFlag`], a native
/// float `min` on x86-64). Both are compiled, and tested against each other,
/// on every target.
#[cfg(target_arch = "arm")]
type CollapseFlag<T> = SignFlag<T>;
#[cfg(not(target_arch = "arm"))]
type CollapseFlag<T> = MinFlag<T>;

/// `some t_k < 0` by the OR of the sign bits (exact for the `t_k` of
/// [`edge_pass`], which are never `−0`).
#[cfg_attr(not(target_arch = "arm"), allow(dead_code))]
struct SignFlag<T>(bool, core::marker::PhantomData<T>);

#[cfg_attr(not(target_arch = "arm"), allow(dead_code))]
impl<T: Real> SignFlag<T> {
    #[inline(always)]
    fn new() -> Self {
        Self(false, core::marker::PhantomData)
    }
    #[inline(always)]
    fn add(&mut self, t: T) {
        self.0 |= t.is_sign_negative();
    }
    #[inline(always)]
    fn raised(&self) -> bool {
        self.0
    }
}

/// `some t_k < 0` by the running minimum.
#[cfg_attr(target_arch = "arm", allow(dead_code))]
struct MinFlag<T>(T);

#[cfg_attr(target_arch = "arm", allow(dead_code))]
impl<T: Real> MinFlag<T> {
    #[inline(always)]
    fn new() -> Self {
        Self(T::one())
    }
    #[inline(always)]
    fn add(&mut self, t: T) {
        // `if`, not `RealField::min` (for `f32` without std a call to
        // libm's software `fminf`).
        self.0 = if self.0 < t { self.0 } else { t };
    }
    #[inline(always)]
    fn raised(&self) -> bool {
        self.0 < T::zero()
    }
}

/// `s[i]`, or `zero` when `i` is out of range. Every index on the control
/// path comes from a validated graph, so the fallback never happens; using
/// it instead of `s[i]` leaves no bounds-check panic in the code (the
/// firmware's `panic-never` link check proves there is none).
#[inline(always)]
pub(crate) fn at<V: Copy>(s: &[V], i: usize, zero: V) -> V {
    match s.get(i) {
        Some(&v) => v,
        None => zero,
    }
}

/// Builds the report after an edge pass; counts collapsed edges (cold) only
/// when the pass flagged one.
#[inline]
pub(crate) fn report<T: Real, const D: usize>(
    collapsed: bool,
    edges: &[Edge],
    d2: &[T],
    x: &[SVector<T, D>],
) -> LawReport<T> {
    if !collapsed {
        return LawReport {
            collapsed_edges: 0,
            first_collapsed: None,
            solver: None,
        };
    }
    collapsed_cold(edges, d2, x)
}

/// `Ok(report(collapsed, …))`, with the `Ok` built on each side of the
/// test: the clean report is then stored straight into the caller's
/// result, where one `Ok` of the merged report is built on the stack and
/// copied, which the two-sided form avoids.
#[inline]
pub(crate) fn reported<T: Real, const D: usize>(
    collapsed: bool,
    edges: &[Edge],
    d2: &[T],
    x: &[SVector<T, D>],
) -> Result<LawReport<T>, LawError> {
    if collapsed {
        return Ok(collapsed_cold(edges, d2, x));
    }
    Ok(report(false, edges, d2, x))
}

#[cold]
#[inline(never)]
fn collapsed_cold<T: Real, const D: usize>(
    edges: &[Edge],
    d2: &[T],
    x: &[SVector<T, D>],
) -> LawReport<T> {
    let rho2: T = c(COLLAPSED_LENGTH_RATIO * COLLAPSED_LENGTH_RATIO);
    let mut count = 0;
    let mut first = None;
    for (k, (e, &d2k)) in edges.iter().zip(d2).enumerate() {
        let zero = SVector::<T, D>::zeros();
        if (at(x, e.i, zero) - at(x, e.j, zero)).norm_squared() < rho2 * d2k {
            count += 1;
            first = first.or(Some(k));
        }
    }
    LawReport {
        collapsed_edges: count,
        first_collapsed: first,
        solver: None,
    }
}

/// The edge pass of one agent `a`: the sum that [`edge_pass`] accumulates
/// into `u_a` (`−c_k z_k` for the edges `k = (a, j)`, `+c_k z_k` for
/// `k = (i, a)`), over the edges incident to `a` only, in label order, with
/// the same operations, so the result is bit-identical to entry `a` of
/// [`edge_pass`]. `coef` is called for the incident edges only (so per-edge
/// memory of the other edges does not advance).
///
/// Checks the position count (`n` agents) and `a < n`, and that the result
/// is finite; otherwise names the first non-finite position among `a` and
/// its neighbours (or velocity, with `v`), or the output, in a cold path.
#[inline(always)]
pub(crate) fn agent_pass<T: Real, const D: usize, M>(
    a: usize,
    n: usize,
    terms: &[EdgeTerm<T>],
    memory: impl IntoIterator<Item = M>,
    x: &[SVector<T, D>],
    v: Option<&[SVector<T, D>]>,
    mut coef: impl FnMut(&EdgeTerm<T>, M, &Edge, &SVector<T, D>, T) -> T,
) -> Result<SVector<T, D>, LawError> {
    if x.len() != n {
        return Err(FrameworkError::PositionCount {
            expected: n,
            got: x.len(),
        }
        .into());
    }
    if a >= n {
        return Err(LawError::AgentOutOfRange { agent: a, n });
    }
    let mut u = SVector::<T, D>::zeros();
    for (t, m) in terms.iter().zip(memory) {
        let e = &t.edge;
        if e.i != a && e.j != a {
            continue;
        }
        let (Some(xi), Some(xj)) = (x.get(e.i), x.get(e.j)) else {
            continue;
        };
        let z = xi - xj;
        let ck = coef(t, m, e, &z, z.norm_squared() - t.d2);
        let g = z * ck;
        if e.i == a {
            u -= g;
        } else {
            u += g;
        }
    }
    // Non-finite positions or velocities of `a` or a neighbour reach `u`
    // (through `z`, `e` and `c_k`), as does an overflow. (One test of the
    // sum of the coordinates; an overflowing sum of finite coordinates is
    // re-checked coordinate by coordinate.)
    let mut check = FiniteCheck::new();
    check.add_all(&u);
    if check.all_finite() || all_finite(u.as_slice()) {
        return Ok(u);
    }
    Err(agent_pass_cold(a, terms, x, v))
}

#[cold]
#[inline(never)]
fn agent_pass_cold<T: Real, const D: usize>(
    a: usize,
    terms: &[EdgeTerm<T>],
    x: &[SVector<T, D>],
    v: Option<&[SVector<T, D>]>,
) -> LawError {
    let bad = |p: &SVector<T, D>| !all_finite(p.as_slice());
    let involved = |k: usize| {
        k == a
            || terms.iter().any(|t| {
                let e = &t.edge;
                (e.i == a && e.j == k) || (e.j == a && e.i == k)
            })
    };
    let first_bad =
        |s: &[SVector<T, D>]| (0..s.len()).find(|&k| involved(k) && s.get(k).is_some_and(bad));
    if let Some(agent) = first_bad(x) {
        FrameworkError::NonFinitePosition { agent }.into()
    } else if let Some(agent) = v.and_then(first_bad) {
        LawError::NonFiniteVelocity { agent }
    } else {
        LawError::NonFiniteOutput { agent: a }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The two collapse flags agree with `some t_k < 0` on every sequence of
    /// the values an edge pass gives them (finite, never `−0`), whichever
    /// one this target uses.
    fn flags_agree<T: Real>() {
        let values = [3.0, 1.0, 0.0, 1e-30, -1e-30, -0.5, -2.0, 7e20, -7e20];
        let mut seq = [0usize; 4];
        // Every sequence of up to four values, in every order.
        for len in 0..=seq.len() {
            let total = values.len().pow(len as u32);
            for code in 0..total {
                let mut c = code;
                for slot in seq.iter_mut().take(len) {
                    *slot = c % values.len();
                    c /= values.len();
                }
                let ts: heapless::Vec<T, 4> = seq[..len]
                    .iter()
                    .map(|&k| T::of_f64(values[k]))
                    .collect();
                let want = ts.iter().any(|&t| t < T::zero());
                let (mut sign, mut min) = (SignFlag::<T>::new(), MinFlag::<T>::new());
                for &t in &ts {
                    sign.add(t);
                    min.add(t);
                }
                assert_eq!(sign.raised(), want, "sign flag on {ts:?}");
                assert_eq!(min.raised(), want, "min flag on {ts:?}");
            }
        }
    }

    #[test]
    fn collapse_flags_agree_f32() {
        flags_agree::<f32>();
    }

    #[test]
    fn collapse_flags_agree_f64() {
        flags_agree::<f64>();
    }
}
