//! The file form of the configuration types (feature `serde`): what a
//! configuration file holds, and the one way back to a validated value.
//!
//! Every configuration type of the crate serialises through the plain
//! `Raw*` struct of this module (`#[serde(into = ...)]`) and deserialises
//! into it first, then converts with [`TryFrom`], which calls the type's
//! own constructor (`#[serde(try_from = ...)]`). A file therefore passes
//! the same checks as code does: a bad file can never build an invalid
//! value, and its error is the constructor's (parameter, value, limit),
//! shown through the format's `Error::custom`.
//!
//! | type | file form | validated by |
//! |---|---|---|
//! | [`Graph`] | [`RawGraph`] | [`Graph::from_edges`] |
//! | [`Formation`] | [`RawFormation`] | [`Formation::from_distances`] |
//! | [`GradientLaw`] | [`RawGradientLaw`] | [`GradientLaw::try_new`], [`GradientLaw::with_leaders`] |
//! | [`ModifiedLaw`] | [`RawModifiedLaw`] | [`ModifiedLaw::try_new`], [`ModifiedLaw::with_leaders`] |
//! | [`DifferenceFilter`] | [`RawDifferenceFilter`] | [`DifferenceFilter::try_new`], [`DifferenceFilter::raw`] |
//! | [`ExactSolver`] | [`RawExactSolver`] | [`ExactSolver::try_new`] |
//! | [`VelocityLimit`] | [`RawVelocityLimit`] | [`VelocityLimit::try_new`] |
//! | [`RateOptions`] | [`RawRateOptions`] | [`RateOptions::try_new`] |
//! | [`JointLimits`] | [`RawJointLimits`] | [`JointLimits::try_new`] |
//! | [`DhChain`] | [`RawDhChain`] | [`DhChain::try_new`] |
//! | [`Arm3`] | [`RawArm`] | [`Arm3::try_new`] |
//! | [`Impedance`] | [`RawImpedance`] | [`ImpedanceBuilder::build`] |
//! | [`HitlParams`] | [`RawHitlParams`] | the checks of [`HitlBuilder::build`] |
//! | [`GravityModel`] | [`RawGravityModel`] | [`GravityModel::try_new`] |
//! | [`Hitl`] | [`RawHitl`] | [`HitlBuilder::build`] |
//!
//! A [`Hitl`] is the configuration of the whole loop: its file holds the
//! law (formation, gains, leaders, rate source), the master and follower
//! arms, the impedance, the optional gravity model of the master and the
//! loop's parameters (the tick period among them), and reading it builds
//! the loop, with every check of the builder.
//!
//! The plain data types ([`RateSource`], [`DhJoint`], [`DhConvention`],
//! [`JointKind`](crate::arm::JointKind), [`Kinematics`] and the preset dimensions,
//! [`TorqueLimitMode`]) serialise as they are: they hold no invariant of
//! their own, and the types above that use them validate them.
//!
//! Vectors are arrays `[x, y, z]`; a 3×3 matrix is its nine entries column
//! by column (the impedance gains are symmetric, so rows read the same);
//! an edge is `[i, j]`. Optional fields may be left out: the defaults are
//! those of the constructors and builders.

use heapless::Vec;
use nalgebra::{Isometry3, Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::Real;
use crate::arm::{
    Arm3, ArmError, DhChain, DhConvention, DhJoint, GravityModel, JointLimits, Kinematics, LinkMass,
    RateOptions,
};
use crate::formation::{
    DifferenceFilter, ExactSolver, Formation, FormationError, FormationLaw, GradientLaw, LawError,
    ModifiedLaw, RateSource, VelocityLimit,
};
use crate::graph::{Graph, GraphError};
use crate::hitl::{Hitl, HitlBuilder, HitlError, HitlParams};
use crate::impedance::{Impedance, ImpedanceBuilder, ImpedanceError, TorqueLimitMode};

/// A [`Graph`] as a file holds it: the agent count and the edge list, in
/// label order.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RawGraph<const E: usize> {
    /// Agents `0..agents`.
    pub agents: usize,
    /// Edges `[i, j]`; edge `k` is the `k`-th.
    pub edges: Vec<(usize, usize), E>,
}

impl<const N: usize, const E: usize> From<Graph<N, E>> for RawGraph<E> {
    fn from(g: Graph<N, E>) -> Self {
        let mut edges = Vec::new();
        for e in g.edges() {
            // At most E edges: the push fits.
            let _ = edges.push((e.i, e.j));
        }
        Self {
            agents: g.agent_count(),
            edges,
        }
    }
}

impl<const N: usize, const E: usize> TryFrom<RawGraph<E>> for Graph<N, E> {
    type Error = GraphError;
    fn try_from(r: RawGraph<E>) -> Result<Self, GraphError> {
        Graph::from_edges(r.agents, &r.edges)
    }
}

/// A [`Formation`] as a file holds it: the graph and the prescribed
/// distances (m), one per edge in label order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RawFormation<T: Real, const N: usize, const E: usize> {
    /// The sensing graph.
    pub graph: Graph<N, E>,
    /// `d_k` (m).
    pub distances: Vec<T, E>,
    /// [`Formation::allow_flexible`]; `false` when left out.
    #[serde(default)]
    pub allow_flexible: bool,
}

impl<T: Real, const N: usize, const E: usize> From<Formation<T, N, E>> for RawFormation<T, N, E> {
    fn from(f: Formation<T, N, E>) -> Self {
        Self {
            allow_flexible: f.flexible_allowed(),
            distances: collect(f.distances()),
            graph: f.graph().clone(),
        }
    }
}

impl<T: Real, const N: usize, const E: usize> TryFrom<RawFormation<T, N, E>> for Formation<T, N, E> {
    type Error = FormationError;
    fn try_from(r: RawFormation<T, N, E>) -> Result<Self, FormationError> {
        let f = Formation::from_distances(r.graph, &r.distances)?;
        Ok(if r.allow_flexible {
            f.allow_flexible()
        } else {
            f
        })
    }
}

/// The law (6) as a file holds it: the formation, the gains `δ_k`
/// (1/(m²·s)) by edge label and the leader agents.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RawGradientLaw<T: Real, const N: usize, const E: usize> {
    /// The prescribed shape.
    pub formation: Formation<T, N, E>,
    /// `δ_k`, one per edge.
    pub delta: Vec<T, E>,
    /// The leader agents; none when left out.
    #[serde(default)]
    pub leaders: Vec<usize, N>,
}

impl<T: Real, const N: usize, const E: usize> From<GradientLaw<T, N, E>>
    for RawGradientLaw<T, N, E>
{
    fn from(l: GradientLaw<T, N, E>) -> Self {
        Self {
            delta: collect(l.delta()),
            leaders: leaders(l.leaders()),
            formation: l.formation().clone(),
        }
    }
}

impl<T: Real, const N: usize, const E: usize> TryFrom<RawGradientLaw<T, N, E>>
    for GradientLaw<T, N, E>
{
    type Error = LawError;
    fn try_from(r: RawGradientLaw<T, N, E>) -> Result<Self, LawError> {
        GradientLaw::try_new(r.formation, &r.delta)?.with_leaders(&r.leaders)
    }
}

/// The law (9) as a file holds it: the formation, the gains `δ_k`
/// (1/(m²·s)) and `η_k` (1/m²) by edge label, the source of `ė` and the
/// leader agents.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RawModifiedLaw<T: Real, const N: usize, const E: usize> {
    /// The prescribed shape.
    pub formation: Formation<T, N, E>,
    /// `δ_k`, one per edge.
    pub delta: Vec<T, E>,
    /// `η_k`, one per edge.
    pub eta: Vec<T, E>,
    /// Where `ė` comes from.
    pub rate: RateSource<T>,
    /// The leader agents; none when left out.
    #[serde(default)]
    pub leaders: Vec<usize, N>,
}

impl<T: Real, const N: usize, const E: usize> From<ModifiedLaw<T, N, E>>
    for RawModifiedLaw<T, N, E>
{
    fn from(l: ModifiedLaw<T, N, E>) -> Self {
        Self {
            delta: collect(l.delta()),
            eta: collect(l.eta()),
            rate: l.rate(),
            leaders: leaders(l.leaders()),
            formation: l.formation().clone(),
        }
    }
}

impl<T: Real, const N: usize, const E: usize> TryFrom<RawModifiedLaw<T, N, E>>
    for ModifiedLaw<T, N, E>
{
    type Error = LawError;
    fn try_from(r: RawModifiedLaw<T, N, E>) -> Result<Self, LawError> {
        ModifiedLaw::try_new(r.formation, &r.delta, &r.eta, r.rate)?.with_leaders(&r.leaders)
    }
}

/// A [`DifferenceFilter`] as a file holds it: the period (s) and, for a
/// filtered difference, the cutoff (rad/s).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RawDifferenceFilter<T: Real> {
    /// `T` (s).
    pub period: T,
    /// `ω_c` (rad/s); the plain backward difference when left out.
    #[serde(default)]
    pub cutoff: Option<T>,
    /// [`DifferenceFilter::allow_unstable`]; `false` when left out.
    #[serde(default)]
    pub allow_unstable: bool,
}

impl<T: Real> From<DifferenceFilter<T>> for RawDifferenceFilter<T> {
    fn from(f: DifferenceFilter<T>) -> Self {
        Self {
            period: f.period(),
            cutoff: f.cutoff(),
            allow_unstable: f.unstable_allowed(),
        }
    }
}

impl<T: Real> TryFrom<RawDifferenceFilter<T>> for DifferenceFilter<T> {
    type Error = LawError;
    fn try_from(r: RawDifferenceFilter<T>) -> Result<Self, LawError> {
        let f = match r.cutoff {
            Some(cutoff) => DifferenceFilter::try_new(r.period, cutoff)?,
            None => DifferenceFilter::raw(r.period)?,
        };
        Ok(if r.allow_unstable {
            f.allow_unstable()
        } else {
            f
        })
    }
}

/// An [`ExactSolver`] as a file holds it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RawExactSolver<T: Real> {
    /// Relative residual tolerance, `> 0`.
    pub rel_tol: T,
    /// Iteration budget, `≥ 1`.
    pub max_iterations: usize,
}

impl<T: Real> From<ExactSolver<T>> for RawExactSolver<T> {
    fn from(s: ExactSolver<T>) -> Self {
        Self {
            rel_tol: s.rel_tol(),
            max_iterations: s.max_iterations(),
        }
    }
}

impl<T: Real> TryFrom<RawExactSolver<T>> for ExactSolver<T> {
    type Error = LawError;
    fn try_from(r: RawExactSolver<T>) -> Result<Self, LawError> {
        ExactSolver::try_new(r.rel_tol, r.max_iterations)
    }
}

/// A [`VelocityLimit`] as a file holds it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RawVelocityLimit<T: Real> {
    /// `v_max > 0` (m/s).
    pub v_max: T,
}

impl<T: Real> From<VelocityLimit<T>> for RawVelocityLimit<T> {
    fn from(v: VelocityLimit<T>) -> Self {
        Self { v_max: v.v_max() }
    }
}

impl<T: Real> TryFrom<RawVelocityLimit<T>> for VelocityLimit<T> {
    type Error = LawError;
    fn try_from(r: RawVelocityLimit<T>) -> Result<Self, LawError> {
        VelocityLimit::try_new(r.v_max)
    }
}

/// [`RateOptions`] as a file holds them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RawRateOptions<T: Real> {
    /// `σ0 > 0`.
    pub sigma0: T,
    /// `λ_max > 0`.
    pub lambda_max: T,
}

impl<T: Real> From<RateOptions<T>> for RawRateOptions<T> {
    fn from(o: RateOptions<T>) -> Self {
        Self {
            sigma0: o.sigma0,
            lambda_max: o.lambda_max,
        }
    }
}

impl<T: Real> TryFrom<RawRateOptions<T>> for RateOptions<T> {
    type Error = ArmError;
    fn try_from(r: RawRateOptions<T>) -> Result<Self, ArmError> {
        RateOptions::try_new(r.sigma0, r.lambda_max)
    }
}

/// [`JointLimits`] as a file holds them (rad or m, rad/s or m/s): a vector
/// left out is no limit on any joint, an empty entry (`null` in JSON, which
/// has no infinity) no limit on that joint (`−∞` below, `+∞` above and for
/// the rate). TOML has no empty entry but has `inf`; a TOML writer refuses
/// a vector with some entries infinite and others not.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RawJointLimits<T: Real> {
    /// Lower position limits.
    #[serde(default)]
    pub lo: Option<[Option<T>; 3]>,
    /// Upper position limits.
    #[serde(default)]
    pub hi: Option<[Option<T>; 3]>,
    /// Rate limits.
    #[serde(default)]
    pub rate: Option<[Option<T>; 3]>,
}

impl<T: Real> From<JointLimits<T>> for RawJointLimits<T> {
    fn from(l: JointLimits<T>) -> Self {
        let entries = |v: Vector3<T>| {
            let e = [0, 1, 2].map(|i| v[i].finite().then_some(v[i]));
            e.iter().any(Option::is_some).then_some(e)
        };
        Self {
            lo: entries(l.lo),
            hi: entries(l.hi),
            rate: entries(l.rate),
        }
    }
}

impl<T: Real> TryFrom<RawJointLimits<T>> for JointLimits<T> {
    type Error = ArmError;
    fn try_from(r: RawJointLimits<T>) -> Result<Self, ArmError> {
        let inf = T::one() / T::zero();
        let vector = |e: Option<[Option<T>; 3]>, none: T| {
            Vector3::from(e.unwrap_or([None; 3]).map(|x| x.unwrap_or(none)))
        };
        JointLimits::try_new(vector(r.lo, -inf), vector(r.hi, inf), vector(r.rate, inf))
    }
}

/// A [`DhChain`] as a file holds it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RawDhChain<T: Real> {
    /// Standard or modified DH.
    pub convention: DhConvention,
    /// The joints, base outwards.
    pub joints: [DhJoint<T>; 3],
    /// The tool point in frame 3 (m).
    pub tool: Vector3<T>,
}

impl<T: Real> From<DhChain<T>> for RawDhChain<T> {
    fn from(c: DhChain<T>) -> Self {
        Self {
            convention: c.convention(),
            joints: *c.joints(),
            tool: *c.tool(),
        }
    }
}

impl<T: Real> TryFrom<RawDhChain<T>> for DhChain<T> {
    type Error = ArmError;
    fn try_from(r: RawDhChain<T>) -> Result<Self, ArmError> {
        DhChain::try_new(r.convention, r.joints, r.tool)
    }
}

/// An [`Arm3`] as a file holds it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RawArm<T: Real> {
    /// The kinematic model.
    pub kinematics: Kinematics<T>,
    /// The base pose in the world frame: `rotation` a unit quaternion
    /// `[i, j, k, w]`, `translation` (m).
    pub base: Isometry3<T>,
    /// The joint limits; none when left out.
    #[serde(default = "JointLimits::unbounded")]
    pub limits: JointLimits<T>,
}

impl<T: Real> From<Arm3<T>> for RawArm<T> {
    fn from(a: Arm3<T>) -> Self {
        Self {
            kinematics: *a.kinematics(),
            base: *a.base(),
            limits: *a.limits(),
        }
    }
}

impl<T: Real> TryFrom<RawArm<T>> for Arm3<T> {
    type Error = ArmError;
    fn try_from(r: RawArm<T>) -> Result<Self, ArmError> {
        Arm3::try_new(r.kinematics, r.base, r.limits)
    }
}

/// An [`Impedance`] as a file holds it: the builder's inputs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RawImpedance<T: Real> {
    /// Sample period `T` (s).
    pub period: T,
    /// Derivative-filter cutoff `ω_c` (rad/s).
    pub cutoff: T,
    /// `M` (kg); zero when left out.
    #[serde(default = "Matrix3::zeros")]
    pub mass: Matrix3<T>,
    /// `D` (N·s/m); zero when left out.
    #[serde(default = "Matrix3::zeros")]
    pub damping: Matrix3<T>,
    /// `K` (N/m); zero when left out.
    #[serde(default = "Matrix3::zeros")]
    pub stiffness: Matrix3<T>,
    /// Force limit (N); none when left out.
    #[serde(default)]
    pub force_limit: Option<T>,
    /// Per-joint torque limits (N·m); none when left out.
    #[serde(default)]
    pub torque_limits: Option<Vector3<T>>,
    /// How the torque limits act.
    #[serde(default)]
    pub torque_limit_mode: TorqueLimitMode,
    /// Per-joint torque-rate limits (N·m/s); none when left out.
    #[serde(default)]
    pub torque_rate_limit: Option<Vector3<T>>,
    /// [`ImpedanceBuilder::require_passive`] on a device of this damping
    /// (N·s/m per axis): checked when the file is read, not stored in the
    /// [`Impedance`] (so written as none).
    #[serde(default)]
    pub require_passive: Option<Vector3<T>>,
}

impl<T: Real> From<Impedance<T>> for RawImpedance<T> {
    fn from(i: Impedance<T>) -> Self {
        Self {
            period: i.period(),
            cutoff: i.cutoff(),
            mass: *i.mass(),
            damping: *i.damping(),
            stiffness: *i.stiffness(),
            force_limit: i.force_limit(),
            torque_limits: i.torque_limits(),
            torque_limit_mode: i.torque_limit_mode(),
            torque_rate_limit: i.torque_rate_limit(),
            require_passive: None,
        }
    }
}

impl<T: Real> TryFrom<RawImpedance<T>> for Impedance<T> {
    type Error = ImpedanceError;
    fn try_from(r: RawImpedance<T>) -> Result<Self, ImpedanceError> {
        let mut b = ImpedanceBuilder::new(r.period, r.cutoff)
            .mass(r.mass)
            .damping(r.damping)
            .stiffness(r.stiffness)
            .torque_limit_mode(r.torque_limit_mode);
        if let Some(f) = r.force_limit {
            b = b.force_limit(f);
        }
        if let Some(t) = r.torque_limits {
            b = b.torque_limits(t);
        }
        if let Some(t) = r.torque_rate_limit {
            b = b.torque_rate_limit(t);
        }
        if let Some(d) = r.require_passive {
            b = b.require_passive(d);
        }
        b.build()
    }
}

/// [`HitlParams`] as a file holds them: the inputs of the
/// [`HitlBuilder`]'s parameter methods, each
/// named as its method, with the builder's defaults when left out.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RawHitlParams<T: Real> {
    /// The tick period `T` (s).
    pub period: T,
    /// The leak `k_c` (1/s); 0 when left out.
    #[serde(default = "T::zero")]
    pub leak: T,
    /// The followers' task-velocity limit (m/s); none when left out.
    #[serde(default)]
    pub speed_limit: Option<T>,
    /// The resolved-rate damping; [`RateOptions::default`] when left out.
    #[serde(default)]
    pub rate: RateOptions<T>,
    /// Staleness bound (ticks); 10 when left out.
    #[serde(default = "default_max_age")]
    pub max_age: u32,
    /// Master jump bound (m); `5 m/s · T` when left out.
    #[serde(default)]
    pub max_master_step: Option<T>,
    /// Follower jump bound (m); `5 m/s · T` when left out.
    #[serde(default)]
    pub max_follower_step: Option<T>,
    /// Freeze detection (ticks, 0 off); 50 when left out.
    #[serde(default = "default_freeze_ticks")]
    pub freeze_ticks: u32,
}

fn default_max_age() -> u32 {
    10
}

fn default_freeze_ticks() -> u32 {
    50
}

impl<T: Real> From<HitlParams<T>> for RawHitlParams<T> {
    fn from(p: HitlParams<T>) -> Self {
        Self {
            period: p.period(),
            leak: p.leak(),
            speed_limit: p.speed_limit(),
            rate: p.rate(),
            max_age: p.max_age(),
            max_master_step: Some(p.max_master_step()),
            max_follower_step: Some(p.max_follower_step()),
            freeze_ticks: p.freeze_ticks(),
        }
    }
}

/// A [`GravityModel`] as a file holds it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RawGravityModel<T: Real> {
    /// The three links' masses (kg) and centres of mass (m, link frames).
    pub links: [LinkMass<T>; 3],
    /// Gravity acceleration in the world frame (m/s²).
    pub g: Vector3<T>,
}

impl<T: Real> From<GravityModel<T>> for RawGravityModel<T> {
    fn from(m: GravityModel<T>) -> Self {
        Self {
            links: *m.links(),
            g: *m.gravity(),
        }
    }
}

impl<T: Real> TryFrom<RawGravityModel<T>> for GravityModel<T> {
    type Error = ArmError;
    fn try_from(r: RawGravityModel<T>) -> Result<Self, ArmError> {
        GravityModel::try_new(r.links, r.g)
    }
}

/// A [`Hitl`] loop as a file holds it: the builder's inputs. The parts are
/// checked as they are read (each by its constructor), the whole by
/// [`HitlBuilder::build`] (agent and follower counts, leaders, periods,
/// the sampled loop's stability).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RawHitl<T: Real, L, const N: usize> {
    /// The followers' formation law; agent 0, the master, its only leader.
    pub law: L,
    /// The master arm (agent 0).
    pub master: Arm3<T>,
    /// The follower arms, agent `i` at index `i − 1`.
    pub followers: Vec<Arm3<T>, N>,
    /// The impedance law (13) of the haptic feedback.
    pub impedance: Impedance<T>,
    /// Gravity compensation of the master; none when left out.
    #[serde(default)]
    pub gravity: Option<GravityModel<T>>,
    /// The loop's parameters.
    pub params: HitlParams<T>,
    /// [`HitlBuilder::allow_unstable`]; `false` when left out (a built
    /// loop does not record it, so it is written as `false`).
    #[serde(default)]
    pub allow_unstable: bool,
}

impl<T: Real, L: Clone, const N: usize, const E: usize> From<Hitl<T, L, N, E>> for RawHitl<T, L, N>
where
    L: FormationLaw<T, 3> + AsRef<Formation<T, N, E>>,
{
    fn from(h: Hitl<T, L, N, E>) -> Self {
        Self {
            followers: collect(h.followers()),
            law: h.law().clone(),
            master: *h.master(),
            impedance: *h.impedance(),
            gravity: h.gravity().copied(),
            params: *h.params(),
            allow_unstable: false,
        }
    }
}

impl<T: Real, L, const N: usize, const E: usize> TryFrom<RawHitl<T, L, N>> for Hitl<T, L, N, E>
where
    L: FormationLaw<T, 3> + AsRef<Formation<T, N, E>>,
{
    type Error = HitlError;
    fn try_from(r: RawHitl<T, L, N>) -> Result<Self, HitlError> {
        let mut b: HitlBuilder<'_, T, L, N, E> =
            Hitl::builder(r.law, r.master, &r.followers, r.impedance).params(&r.params);
        if let Some(g) = r.gravity {
            b = b.gravity(g);
        }
        if r.allow_unstable {
            b = b.allow_unstable();
        }
        b.build()
    }
}

/// The values of a slice, into a vector of the same capacity.
fn collect<T: Copy, const E: usize>(xs: &[T]) -> Vec<T, E> {
    let mut v = Vec::new();
    for &x in xs {
        // The slices come from vectors of capacity E: the push fits.
        let _ = v.push(x);
    }
    v
}

/// The leader agents, at most the agent capacity `N`.
fn leaders<const N: usize>(agents: impl Iterator<Item = usize>) -> Vec<usize, N> {
    let mut v = Vec::new();
    for a in agents {
        // A law has at most N distinct leaders: the push fits.
        let _ = v.push(a);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An infinite limit is an empty entry and back; the largest finite
    /// value is a limit like any other; a vector of no limits is left out.
    fn joint_limits_map_infinity_to_empty<T: Real>() {
        let (inf, max) = (T::one() / T::zero(), T::max_value().unwrap());
        let one = T::one();
        let l = JointLimits::try_new(
            Vector3::new(-inf, -max, -one),
            Vector3::new(inf, max, one),
            Vector3::repeat(inf),
        )
        .unwrap();
        let r = RawJointLimits::from(l);
        assert_eq!(r.lo, Some([None, Some(-max), Some(-one)]));
        assert_eq!(r.hi, Some([None, Some(max), Some(one)]));
        assert_eq!(r.rate, None);
        assert_eq!(JointLimits::try_from(r), Ok(l));
        let none = RawJointLimits::from(JointLimits::<T>::unbounded());
        assert_eq!((none.lo, none.hi, none.rate), (None, None, None));
        assert_eq!(JointLimits::try_from(none), Ok(JointLimits::unbounded()));
    }

    #[test]
    fn joint_limits_map_infinity_to_empty_f32() {
        joint_limits_map_infinity_to_empty::<f32>();
    }

    #[test]
    fn joint_limits_map_infinity_to_empty_f64() {
        joint_limits_map_infinity_to_empty::<f64>();
    }

    /// A filter without a cutoff is the plain difference, and the opt-out
    /// of the stability check survives the file.
    #[test]
    fn difference_filter_forms() {
        let raw = DifferenceFilter::<f64>::raw(1e-3).unwrap().allow_unstable();
        let r = RawDifferenceFilter::from(raw);
        assert_eq!((r.cutoff, r.allow_unstable), (None, true));
        assert_eq!(DifferenceFilter::try_from(r), Ok(raw));
        let bad = RawDifferenceFilter { period: 0.0, cutoff: None, allow_unstable: false };
        assert_eq!(DifferenceFilter::try_from(bad), DifferenceFilter::raw(0.0));
    }
}
