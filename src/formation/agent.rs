//! The per-robot (decentralised) controller that one robot's firmware runs.

use heapless::Vec;
use nalgebra::SVector;

use crate::error::{Limit, Value};
use crate::formation::law::{COLLAPSED_LENGTH_RATIO, check_gain, check_parameter};
use crate::formation::shape::check_square;
use crate::formation::{
    DifferenceFilter, FormationError, GradientLaw, LawError, ModifiedLaw, RateSource,
};
use crate::math::{Real, c};

/// The configuration of one neighbour slot of an [`AgentController`]:
/// which neighbour, over which edge, and the distance and gains of that
/// edge, validated once here.
///
/// ```
/// use hitl_formation::formation::NeighbourGains;
/// // Neighbour 2 over edge 1: d = 0.3 m, δ = 4 1/(m²·s), η = 0.5 1/m².
/// let nb = NeighbourGains::try_new(2, 1, 0.3, 4.0, 0.5).unwrap();
/// assert_eq!((nb.agent(), nb.edge(), nb.distance()), (2, 1, 0.3));
/// assert!(NeighbourGains::try_new(2, 1, 0.3, 0.0, 0.5).is_err()); // δ must be > 0
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NeighbourGains<T> {
    agent: usize,
    edge: usize,
    distance: T,
    delta: T,
    eta: T,
}

impl<T: Real> NeighbourGains<T> {
    /// The slot of neighbour `agent` (its agent number `j`) over edge
    /// `edge` (the label `k` of `{i, j}`), both labels for the caller that
    /// the law does not use; the prescribed distance `distance` (`d_k`, m,
    /// `> 0`), the proportional gain `delta` (`δ_k`, 1/(m²·s), `> 0`) and
    /// the derivative gain `eta` (`η_k`, 1/m², `≥ 0`; ignored by
    /// [`AgentRate::Proportional`]).
    ///
    /// # Errors
    /// With `edge` as the edge of the error:
    /// [`FormationError::NonFiniteDistance`],
    /// [`FormationError::NonPositiveDistance`],
    /// [`FormationError::DistanceOutOfRange`] (as [`LawError::Formation`]),
    /// [`LawError::InvalidGain`].
    pub fn try_new(
        agent: usize,
        edge: usize,
        distance: T,
        delta: T,
        eta: T,
    ) -> Result<Self, LawError> {
        if !distance.finite() {
            return Err(FormationError::NonFiniteDistance { edge }.into());
        }
        if distance <= T::zero() {
            return Err(FormationError::NonPositiveDistance {
                edge,
                value: Value::of(distance),
            }
            .into());
        }
        check_square(distance, edge)?;
        check_gain("delta", delta, edge, Limit::Positive)?;
        check_gain("eta", eta, edge, Limit::NonNegative)?;
        Ok(Self {
            agent,
            edge,
            distance,
            delta,
            eta,
        })
    }

    /// The neighbour's agent number `j`.
    pub fn agent(&self) -> usize {
        self.agent
    }

    /// The edge label `k` of `{i, j}`.
    pub fn edge(&self) -> usize {
        self.edge
    }

    /// The prescribed distance `d_k` (m).
    pub fn distance(&self) -> T {
        self.distance
    }

    /// The proportional gain `δ_k` (1/(m²·s)).
    pub fn delta(&self) -> T {
        self.delta
    }

    /// The derivative gain `η_k` (1/m²).
    pub fn eta(&self) -> T {
        self.eta
    }
}

/// Where a per-robot controller gets `ė_k`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AgentRate<T> {
    /// No derivative term: law (6).
    Proportional,
    /// Law (9) with `ė_k = 2 pᵀw` from the measured relative velocity
    /// ([`NeighbourReading::velocity`]).
    Measured,
    /// Law (9) with a [`DifferenceFilter`] of `e_k` per neighbour; call the
    /// controller once per period.
    Filtered(DifferenceFilter<T>),
}

/// What agent `i` measures of neighbour `j` at one tick, **in its own body
/// frame** (any rotation and origin: the law never needs the global frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NeighbourReading<T: Real, const D: usize> {
    /// Where the neighbour is, seen from agent `i`: `p = x_j − x_i` (m) in
    /// `i`'s frame. (The law's `z_ij` is `−p`.)
    pub offset: SVector<T, D>,
    /// The neighbour's velocity relative to `i`, `w = ẋ_j − ẋ_i` (m/s) in
    /// `i`'s frame, when measured. Read only by [`AgentRate::Measured`].
    pub velocity: Option<SVector<T, D>>,
    /// Age of the measurement (s): `0` when taken this tick. A reading
    /// older than the controller's `max_age`, or with a negative or NaN
    /// age, is stale and dropped.
    pub age: T,
}

/// The per-neighbour memory of an [`AgentController`] (derivative filters).
#[derive(Clone, Debug, PartialEq)]
pub struct AgentState<T: Real, const K: usize> {
    prev: [T; K],
    rate: [T; K],
    primed: u64,
}

impl<T: Real, const K: usize> AgentState<T, K> {
    /// Fresh memory: every filter un-primed.
    pub fn new() -> Self {
        Self {
            prev: [T::zero(); K],
            rate: [T::zero(); K],
            primed: 0,
        }
    }

    /// Un-primes every filter.
    pub fn reset(&mut self) {
        self.primed = 0;
    }
}

impl<T: Real, const K: usize> Default for AgentState<T, K> {
    fn default() -> Self {
        Self::new()
    }
}

/// The output of one [`AgentController`] tick. Bit `s` of each mask refers
/// to neighbour slot `s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgentOutput<T: Real, const D: usize> {
    /// The input `u_i` (m/s) in the agent's own frame; always finite.
    pub u: SVector<T, D>,
    /// Neighbours that contributed.
    pub used: usize,
    /// Neighbours left out of `u_i`: missing, stale or rejected.
    pub dropped: u64,
    /// The subset of `dropped` whose reading was present and fresh but not
    /// finite (or whose contribution overflowed).
    pub rejected: u64,
    /// Neighbours at `|p| < COLLAPSED_LENGTH_RATIO · d` (coincident):
    /// contributing, but unable to recover their distance.
    pub collapsed: u64,
    /// With [`AgentRate::Measured`]: neighbours without a finite relative
    /// velocity, whose derivative term was left out (the proportional term
    /// still counts).
    pub rate_missing: u64,
    /// The sum of the contributions overflowed; `u` was set to zero.
    pub overflow: bool,
}

impl<T: Real, const D: usize> AgentOutput<T, D> {
    /// `true` when every neighbour contributed fully and nothing is flagged.
    pub fn is_clean(&self) -> bool {
        self.dropped == 0 && self.collapsed == 0 && self.rate_missing == 0 && !self.overflow
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Slot<T> {
    agent: usize,
    edge: usize,
    d2: T,
    delta: T,
    eta: T,
}

/// The formation law as one robot runs it (laws (6) and (9),
/// `docs/design.md#formation-laws`):
///
/// ```text
/// u_i = − Σ_{j ∈ N_i} (δ_k e_k + η_k ė_k) z_ij = Σ_j (δ_k e_k + η_k ė_k) p_j
/// e_k = |p_j|² − d_k²,     ė_k = 2 p_jᵀ w_j
/// ```
///
/// from the neighbours' offsets `p_j = x_j − x_i` (and relative velocities
/// `w_j`) in the robot's own frame; `u_i` comes out in that frame, so
/// rotating the frame rotates `u_i` the same way. It holds at most `K ≤ 64`
/// neighbour slots (checked at compile time) and never allocates.
///
/// A missing, stale (`age > max_age`) or non-finite reading is **dropped**:
/// it contributes nothing, is flagged in [`AgentOutput::dropped`], and its
/// derivative filter restarts when it comes back (no derivative kick).
/// With every reading valid and fresh, the output equals the agent's entry
/// of the whole-formation call ([`FormationLaw::compute`](crate::formation::FormationLaw::compute) of
/// [`GradientLaw`], or of [`ModifiedLaw`] with measured or filtered rates),
/// rotated into
/// the agent's frame. The exact closed loop is a centralised solve and has
/// no per-robot form.
///
/// ```
/// use hitl_formation::{formation::Formation, graph::Graph};
/// use hitl_formation::formation::{AgentController, AgentState, GradientLaw, NeighbourReading};
/// use hitl_formation::nalgebra::Vector2;
/// let f = Formation::from_distances(Graph::<3, 3>::triangle().unwrap(), &[1.0; 3]).unwrap();
/// let law = GradientLaw::uniform(f, 1.0).unwrap();
/// let ctl = AgentController::<f64, 2>::from_gradient(&law, 0, 0.05).unwrap();
/// let mut st = AgentState::new();
/// // Neighbour 1 at 2 m (too far), neighbour 2's reading is stale.
/// let r1 = NeighbourReading { offset: Vector2::new(2.0, 0.0), velocity: None, age: 0.0 };
/// let r2 = NeighbourReading { offset: Vector2::new(0.0, 1.0), velocity: None, age: 0.5 };
/// let out = ctl.compute(&mut st, &[Some(r1), Some(r2)]).unwrap();
/// assert_eq!(out.dropped, 0b10);
/// assert_eq!(out.u, Vector2::new(6.0, 0.0)); // δ e p = 1 · 3 · (2, 0)
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct AgentController<T: Real, const K: usize> {
    slots: Vec<Slot<T>, K>,
    rate: AgentRate<T>,
    max_age: T,
}

impl<T: Real, const K: usize> AgentController<T, K> {
    /// A controller with one slot per entry of `neighbours` (the order of
    /// the readings later), edge rates from `rate`, and readings older than
    /// `max_age` (s; `≥ 0`, `∞` allowed) treated as stale.
    ///
    /// # Errors
    /// [`LawError::NeighbourCapacity`]; [`LawError::InvalidParameter`]
    /// (`"max_age"`).
    pub fn try_new(
        neighbours: &[NeighbourGains<T>],
        rate: AgentRate<T>,
        max_age: T,
    ) -> Result<Self, LawError> {
        const { assert!(K <= 64, "AgentController holds at most 64 neighbours") };
        if neighbours.len() > K {
            return Err(LawError::NeighbourCapacity {
                requested: neighbours.len(),
                capacity: K,
            });
        }
        let ages = Limit::Range {
            min: Value::new(0.0),
            max: Value::new(f64::INFINITY),
        };
        check_parameter("max_age", max_age, ages)?;
        let mut slots = Vec::new();
        for nb in neighbours {
            // At most K entries, checked above.
            let _ = slots.push(Slot {
                agent: nb.agent,
                edge: nb.edge,
                d2: nb.distance * nb.distance,
                delta: nb.delta,
                eta: nb.eta,
            });
        }
        Ok(Self {
            slots,
            rate,
            max_age,
        })
    }

    /// The controller of `agent` under the gradient law `law`: slots in the
    /// order of [`Graph::neighbours`](crate::graph::Graph::neighbours).
    ///
    /// # Errors
    /// [`LawError::AgentOutOfRange`], [`LawError::NeighbourCapacity`],
    /// [`LawError::InvalidParameter`] (`"max_age"`).
    pub fn from_gradient<const N: usize, const E: usize>(
        law: &GradientLaw<T, N, E>,
        agent: usize,
        max_age: T,
    ) -> Result<Self, LawError> {
        Self::from_parts(law, None, AgentRate::Proportional, agent, max_age)
    }

    /// The controller of `agent` under the modified law `law` (measured or
    /// filtered rates).
    ///
    /// # Errors
    /// As [`AgentController::from_gradient`], and
    /// [`LawError::CentralisedRate`] for [`RateSource::Exact`], which has no
    /// per-robot form.
    pub fn from_modified<const N: usize, const E: usize>(
        law: &ModifiedLaw<T, N, E>,
        agent: usize,
        max_age: T,
    ) -> Result<Self, LawError> {
        let rate = match law.rate() {
            RateSource::Measured => AgentRate::Measured,
            RateSource::Filtered(f) => AgentRate::Filtered(f),
            RateSource::Exact(_) => return Err(LawError::CentralisedRate),
        };
        Self::from_parts(law.gradient(), Some(law.eta()), rate, agent, max_age)
    }

    fn from_parts<const N: usize, const E: usize>(
        law: &GradientLaw<T, N, E>,
        eta: Option<&[T]>,
        rate: AgentRate<T>,
        agent: usize,
        max_age: T,
    ) -> Result<Self, LawError> {
        let f = law.formation();
        let n = f.graph().agent_count();
        if agent >= n {
            return Err(LawError::AgentOutOfRange { agent, n });
        }
        let mut nbs: Vec<NeighbourGains<T>, K> = Vec::new();
        for nb in f.graph().neighbours(agent) {
            let k = nb.edge;
            let g = NeighbourGains::try_new(
                nb.agent,
                k,
                f.distances().get(k).copied().unwrap_or(T::one()),
                law.delta().get(k).copied().unwrap_or(T::one()),
                eta.and_then(|e| e.get(k).copied()).unwrap_or(T::zero()),
            )?;
            if nbs.push(g).is_err() {
                return Err(LawError::NeighbourCapacity {
                    requested: f.graph().degree(agent),
                    capacity: K,
                });
            }
        }
        Self::try_new(&nbs, rate, max_age)
    }

    /// The number of neighbour slots.
    pub fn neighbour_count(&self) -> usize {
        self.slots.len()
    }

    /// The `(agent, edge)` labels of the slots, in reading order.
    pub fn slots(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.slots.iter().map(|s| (s.agent, s.edge))
    }

    /// The edge-rate source.
    pub fn rate(&self) -> AgentRate<T> {
        self.rate
    }

    /// One tick: `readings[s]` is the reading of slot `s` (`None` when
    /// missing). Never panics; the output is always finite.
    ///
    /// # Errors
    /// [`LawError::ReadingCount`] when `readings.len()` differs from the
    /// number of slots (the state is then untouched).
    pub fn compute<const D: usize>(
        &self,
        state: &mut AgentState<T, K>,
        readings: &[Option<NeighbourReading<T, D>>],
    ) -> Result<AgentOutput<T, D>, LawError> {
        if readings.len() != self.slots.len() {
            return Err(LawError::ReadingCount {
                expected: self.slots.len(),
                got: readings.len(),
            });
        }
        let mut out = AgentOutput {
            u: SVector::zeros(),
            used: 0,
            dropped: 0,
            rejected: 0,
            collapsed: 0,
            rate_missing: 0,
            overflow: false,
        };
        let slots = self.slots.iter().zip(readings);
        let mem = state.prev.iter_mut().zip(state.rate.iter_mut());
        for (s, ((slot, reading), (prev, rate))) in slots.zip(mem).enumerate() {
            let bit = 1u64 << s;
            let filter = FilterMemory {
                prev,
                rate,
                primed: state.primed & bit != 0,
            };
            match self.contribution(slot, reading.as_ref(), filter, bit, &mut out) {
                Some(g) => {
                    state.primed |= bit;
                    out.u += g;
                    out.used += 1;
                }
                // A dropped neighbour's filter restarts when it comes back.
                None => state.primed &= !bit,
            }
        }
        if out.u.iter().any(|v| !v.finite()) {
            out.u = SVector::zeros();
            out.overflow = true;
        }
        Ok(out)
    }

    /// The term `(δ_k e_k + η_k ė_k) p_j` (m/s) of slot `slot` (bit `bit`
    /// of the masks), or `None` when its reading is dropped: missing or
    /// stale (flagged in `out.dropped`), or non-finite (also in
    /// `out.rejected`). Flags a missing rate and a collapsed edge.
    #[inline]
    fn contribution<const D: usize>(
        &self,
        slot: &Slot<T>,
        reading: Option<&NeighbourReading<T, D>>,
        filter: FilterMemory<'_, T>,
        bit: u64,
        out: &mut AgentOutput<T, D>,
    ) -> Option<SVector<T, D>> {
        let rho2: T = c(COLLAPSED_LENGTH_RATIO * COLLAPSED_LENGTH_RATIO);
        let fresh = reading.filter(|r| r.age >= T::zero() && r.age <= self.max_age);
        let Some(r) = fresh else {
            out.dropped |= bit;
            return None;
        };
        let p = r.offset;
        let n2 = p.norm_squared();
        if !n2.finite() {
            out.dropped |= bit;
            out.rejected |= bit;
            return None;
        }
        let e = n2 - slot.d2;
        let edot = match self.rate {
            AgentRate::Proportional => T::zero(),
            AgentRate::Measured => measured_rate(&p, r.velocity.as_ref()).unwrap_or_else(|| {
                out.rate_missing |= bit;
                T::zero()
            }),
            AgentRate::Filtered(f) => f.step(filter.prev, filter.rate, filter.primed, e),
        };
        let g = p * (slot.delta * e + slot.eta * edot);
        if g.iter().any(|v| !v.finite()) {
            out.dropped |= bit;
            out.rejected |= bit;
            return None;
        }
        if n2 < rho2 * slot.d2 {
            out.collapsed |= bit;
        }
        Some(g)
    }
}

/// One slot's derivative-filter memory `(e_{n−1}, r_{n−1})` and whether it
/// is primed.
struct FilterMemory<'a, T> {
    prev: &'a mut T,
    rate: &'a mut T,
    primed: bool,
}

/// The edge rate `ė_k = 2 pᵀw` (m²/s) from the offset `p` and the relative
/// velocity `w`, or `None` when `w` is missing or the rate is not finite.
#[inline]
fn measured_rate<T: Real, const D: usize>(
    p: &SVector<T, D>,
    w: Option<&SVector<T, D>>,
) -> Option<T> {
    let two: T = c(2.0);
    let d = two * p.dot(w?);
    d.finite().then_some(d)
}
