//! The distance-based gradient law (6).

use heapless::Vec;
use nalgebra::SVector;

use crate::formation::law::{
    EdgeTerm, Leaders, agent_pass, check_gain, check_gains, edge_pass, edge_terms,
    every_agent_linked, finish, prepare, reported,
};
use crate::error::Limit;
use crate::formation::certificate::refuse_unstable;
use crate::formation::{
    Formation, FormationLaw, LawError, LawInput, LawReport, RateSource, SampledLoop,
};
use crate::math::Real;

/// The gradient law (6): for every agent `i`,
///
/// ```text
/// u_i = − Σ_{j ∈ N_i} δ_k e_k z_ij          stacked: u = −R(x)ᵀ Δ e
/// ```
///
/// with `z_ij = x_i − x_j` (m), `e_k = |z_k|² − d_k²` (eq. 7, m²),
/// `Δ = diag δ`, and gains `δ_k > 0` in **1/(m²·s)**, so that `u_i` is in
/// m/s. Sign: an edge that is too long (`e_k > 0`) pulls its two agents
/// together; too short pushes them apart.
///
/// It is the negative gradient `u = −∇_x V_δ` of the gain-weighted potential
/// `V_δ = ¼ Σ_k δ_k e_k²` (eq. 8 with weights; `V_δ = δ V` for uniform
/// gains), so along `ẋ = u`, `dV_δ/dt = −|∇V_δ|² ≤ 0`. The law is
/// decentralised: `u_i` needs only the relative positions `z_ij` of `i`'s
/// neighbours and rotates with them (see
/// [`AgentController`](crate::formation::AgentController)).
///
/// Cost: one pass over the edges (no square root), plus `O(n)` to zero the
/// output and check finiteness once.
///
/// ```
/// use hitl_formation::{formation::Formation, graph::Graph};
/// use hitl_formation::formation::{FormationLaw, GradientLaw, LawInput};
/// use hitl_formation::nalgebra::Vector2;
/// let f = Formation::from_distances(Graph::<3, 3>::triangle().unwrap(), &[1.0; 3]).unwrap();
/// let law = GradientLaw::uniform(f, 2.0).unwrap();
/// let x = [Vector2::new(0.0, 0.0), Vector2::new(2.0, 0.0), Vector2::new(1.0, 1.0)];
/// let mut u = [Vector2::zeros(); 3];
/// law.compute(&mut (), LawInput::positions(&x), &mut u).unwrap();
/// // Every edge is too long: the formation contracts, and Σ u_i = 0.
/// assert!(u[0].x > 0.0 && u[1].x < 0.0);
/// assert!((u[0] + u[1] + u[2]).norm() < 1e-12);
/// ```
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(bound(serialize = "T: crate::Real + serde::Serialize", deserialize = "T: crate::Real + serde::Deserialize<'de>")),
    serde(try_from = "crate::config::RawGradientLaw<T, N, E>", into = "crate::config::RawGradientLaw<T, N, E>")
)]
pub struct GradientLaw<T: Real, const N: usize, const E: usize> {
    formation: Formation<T, N, E>,
    delta: Vec<T, E>,
    /// Per edge: endpoints, `d_k²`, the collapse threshold `2ρ² d_k²` and
    /// `δ_k` (`η_k = 0`), the table the passes read.
    terms: Vec<EdgeTerm<T>, E>,
    /// Every agent has an edge: the final check may sum the output alone.
    linked: bool,
    leaders: Leaders<N>,
}

impl<T: Real, const N: usize, const E: usize> GradientLaw<T, N, E> {
    /// The law with gains `delta[k]` (1/(m²·s)), one per edge in label
    /// order.
    ///
    /// # Errors
    /// [`LawError::GainCount`], or [`LawError::InvalidGain`] naming the
    /// first edge whose gain is not finite and `> 0`; [`LawError::Flexible`]
    /// for a flexible formation not [opted out](Formation::allow_flexible).
    pub fn try_new(formation: Formation<T, N, E>, delta: &[T]) -> Result<Self, LawError> {
        check_gains("delta", delta, formation.graph().edge_count(), Limit::Positive)?;
        check_rigid(&formation)?;
        Ok(Self::with_gains(formation, delta.iter().copied()))
    }

    /// The law with the same gain `delta` (1/(m²·s)) on every edge.
    ///
    /// # Errors
    /// As [`GradientLaw::try_new`] (edge 0 is named).
    pub fn uniform(formation: Formation<T, N, E>, delta: T) -> Result<Self, LawError> {
        check_gain("delta", delta, 0, Limit::Positive)?;
        check_rigid(&formation)?;
        let edges = formation.graph().edge_count();
        Ok(Self::with_gains(formation, core::iter::repeat_n(delta, edges)))
    }

    /// The law of validated gains `delta`, one per edge.
    fn with_gains(formation: Formation<T, N, E>, gains: impl Iterator<Item = T>) -> Self {
        let mut delta = Vec::new();
        for dk in gains {
            // As many as the edges, which are at most E: the push fits.
            let _ = delta.push(dk);
        }
        Self {
            terms: edge_terms(&formation, delta.iter().map(|&dk| (dk, T::zero()))),
            linked: every_agent_linked(formation.graph()),
            formation,
            delta,
            leaders: Leaders::none(),
        }
    }

    /// The same law with `leaders` as leader agents (replacing any earlier
    /// set). Leaders change nothing in the formula of (6); they mark which
    /// outputs are commands and which are the leaders' law outputs.
    ///
    /// # Errors
    /// [`LawError::LeaderOutOfRange`], [`LawError::DuplicateLeader`].
    pub fn with_leaders(mut self, leaders: &[usize]) -> Result<Self, LawError> {
        self.leaders = Leaders::try_new(leaders, self.formation.graph().agent_count())?;
        Ok(self)
    }

    /// The formation.
    #[inline]
    pub fn formation(&self) -> &Formation<T, N, E> {
        &self.formation
    }

    /// The gains `δ_k` (1/(m²·s)) by edge label.
    #[inline]
    pub fn delta(&self) -> &[T] {
        &self.delta
    }

    /// The leader agents, in increasing order.
    pub fn leaders(&self) -> impl Iterator<Item = usize> + '_ {
        self.leaders.iter()
    }

    pub(crate) fn leader_set(&self) -> &Leaders<N> {
        &self.leaders
    }

    /// `true` when every agent has an edge, so the final check of a pass
    /// that propagates every input into the output may sum the output alone
    /// (`traced` in [`finish`]).
    pub(crate) fn linked(&self) -> bool {
        self.linked
    }
}

/// [`LawError::Flexible`] for a flexible formation not opted out.
fn check_rigid<T: Real, const N: usize, const E: usize>(
    f: &Formation<T, N, E>,
) -> Result<(), LawError> {
    if f.is_flexible() && !f.flexible_allowed() {
        Err(LawError::Flexible)
    } else {
        Ok(())
    }
}

impl<T: Real, const D: usize, const N: usize, const E: usize> FormationLaw<T, D>
    for GradientLaw<T, N, E>
{
    type State = ();

    fn new_state(&self) -> Self::State {}

    fn agent_count(&self) -> usize {
        self.formation.graph().agent_count()
    }

    fn is_leader(&self, agent: usize) -> bool {
        self.leaders.contains(agent)
    }

    /// Law (6) is law (9) with `η = 0`, whose rate source is then unused.
    fn check_sampled(&self, period: T) -> Result<(), LawError> {
        let lp = SampledLoop::try_new(period, RateSource::Measured)?;
        let follower = |i| !self.leaders.contains(i);
        let eta = [T::zero(); E];
        let eta = eta.get(..self.delta.len()).unwrap_or(&[]);
        refuse_unstable(&self.formation, follower, &self.delta, eta, &lp)
    }

    /// Computes (6) into `u[..n]` (m/s) from the positions (m) of
    /// `input` (velocities are not read). See [`FormationLaw`] for the
    /// output layout and error behaviour.
    ///
    /// # Errors
    /// [`LawError::Framework`] ([`PositionCount`](crate::framework::FrameworkError::PositionCount),
    /// [`BufferTooSmall`](crate::framework::FrameworkError::BufferTooSmall),
    /// [`NonFinitePosition`](crate::framework::FrameworkError::NonFinitePosition)),
    /// [`LawError::NonFiniteOutput`].
    fn compute(
        &self,
        _state: &mut (),
        input: LawInput<'_, T, D>,
        u: &mut [SVector<T, D>],
    ) -> Result<LawReport<T>, LawError> {
        let x = input.positions;
        let n = self.formation.graph().agent_count();
        let u = prepare::<T, D, N>(n, x, u)?;
        let edges = self.formation.graph().edges();
        let d2 = self.formation.distances_squared();
        let ones = core::iter::repeat(());
        let collapsed = edge_pass(&self.terms, ones, x, u, |t, (), _, _, e| t.delta * e);
        finish(x, None, u, self.linked)?;
        reported(collapsed, edges, d2, x)
    }

    fn compute_agent(
        &self,
        _state: &mut (),
        input: LawInput<'_, T, D>,
        agent: usize,
        _scratch: &mut [SVector<T, D>],
    ) -> Result<SVector<T, D>, LawError> {
        let n = self.formation.graph().agent_count();
        let ones = core::iter::repeat(());
        let x = input.positions;
        agent_pass(agent, n, &self.terms, ones, x, None, |t, (), _, _, e| {
            t.delta * e
        })
    }
}

impl<T: Real, const N: usize, const E: usize> AsRef<Formation<T, N, E>> for GradientLaw<T, N, E> {
    fn as_ref(&self) -> &Formation<T, N, E> {
        &self.formation
    }
}
