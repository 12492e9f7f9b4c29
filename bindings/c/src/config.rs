//! The config structs of the C ABI, plain values with fixed-size arrays
//! and counts, and their conversion into the library's validated values.
//! Each conversion names the config field it refuses.

use core::ffi::CStr;

use hitl_formation::Real;
use hitl_formation::arm::{
    Arm3, CartesianDims, CylindricalDims, DhChain, DhConvention, DhJoint, ElbowDims, JointLimits,
    Kinematics, ScaraDims, SphericalDims,
};
use hitl_formation::formation::{
    DifferenceFilter, Formation, GradientLaw, ModifiedLaw, RateSource,
};
use hitl_formation::graph::Graph;
use hitl_formation::impedance::Impedance;
use hitl_formation::nalgebra::{Matrix4, Vector3};

use crate::status::{Failure, hitl_status::*};

/// Agents a loop, a formation or a law holds at most (the master is one).
pub const HITL_MAX_AGENTS: usize = 6;
/// Edges at most: every pair of [`HITL_MAX_AGENTS`] agents, so any graph
/// on them fits.
pub const HITL_MAX_EDGES: usize = 15;
/// Follower arms at most: [`HITL_MAX_AGENTS`] − 1.
pub const HITL_MAX_FOLLOWERS: usize = 5;

const _: () = assert!(HITL_MAX_FOLLOWERS == HITL_MAX_AGENTS - 1);
const _: () = assert!(HITL_MAX_EDGES == HITL_MAX_AGENTS * (HITL_MAX_AGENTS - 1) / 2);

/// The capacities of the library's types behind the handles.
pub(crate) const N: usize = HITL_MAX_AGENTS;
pub(crate) const E: usize = HITL_MAX_EDGES;

/// [`hitl_arm_config::kind`]: elbow (anthropomorphic RRR), `dims = {d1, a2, a3}` (m).
pub const HITL_ARM_ELBOW: u32 = 0;
/// SCARA (RRP), `dims = {d1, a1, a2}` (m).
pub const HITL_ARM_SCARA: u32 = 1;
/// Spherical (RRP), `dims = {d1, d2, unused}` (m).
pub const HITL_ARM_SPHERICAL: u32 = 2;
/// Cylindrical (RPP), `dims = {d1, unused, unused}` (m).
pub const HITL_ARM_CYLINDRICAL: u32 = 3;
/// Cartesian gantry (PPP), `dims` = the tool position at `q = 0` (m).
pub const HITL_ARM_CARTESIAN: u32 = 4;
/// A general DH table: `dh`, `dh_convention`, `tool`.
pub const HITL_ARM_DH: u32 = 5;

/// [`hitl_dh_joint::kind`]: revolute, `θ = q + offset` (`theta` unused).
pub const HITL_JOINT_REVOLUTE: u32 = 0;
/// Prismatic, `d = q + offset` (`d` unused).
pub const HITL_JOINT_PRISMATIC: u32 = 1;

/// [`hitl_arm_config::dh_convention`]: standard (distal) DH.
pub const HITL_DH_STANDARD: u32 = 0;
/// Modified (proximal, Craig) DH.
pub const HITL_DH_MODIFIED: u32 = 1;

/// [`hitl_formation_config::shape`]: the prescribed distances are `distances`.
pub const HITL_SHAPE_DISTANCES: u32 = 0;
/// The distances are those of the positions `reference`: `d_k = |x_i − x_j|`.
pub const HITL_SHAPE_REFERENCE: u32 = 1;

/// [`hitl_law_config::kind`]: law (6), `u_i = −Σ_j δ_k e_k z_ij`.
pub const HITL_LAW_GRADIENT: u32 = 6;
/// Law (9), `u_i = −Σ_j (δ_k e_k + η_k ė_k) z_ij`.
pub const HITL_LAW_MODIFIED: u32 = 9;

/// [`hitl_law_config::rate_source`] of law (9): `ė` from measured velocities.
pub const HITL_RATE_MEASURED: u32 = 0;
/// `ė` from a first-order filtered difference (`rate_period`, `rate_cutoff`).
pub const HITL_RATE_FILTERED: u32 = 1;
/// `ė` from the raw difference `(e_k − e_{k−1}) / T` (`rate_period`).
pub const HITL_RATE_DIFFERENCE: u32 = 2;

/// One joint of a DH table (lengths m, angles rad).
#[allow(non_camel_case_types)]
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct hitl_dh_joint<T> {
    /// `HITL_JOINT_REVOLUTE` or `HITL_JOINT_PRISMATIC`.
    pub kind: u32,
    /// Link length `a` along `x` (m).
    pub a: T,
    /// Link twist `α` about `x` (rad).
    pub alpha: T,
    /// Link offset `d` along `z` (m), revolute joints.
    pub d: T,
    /// Joint angle `θ` about `z` (rad), prismatic joints.
    pub theta: T,
    /// Offset of the joint variable: `θ = q + offset` (rad) or
    /// `d = q + offset` (m).
    pub offset: T,
}

/// A 3-DOF arm: its kinematics, its base pose and its joint limits.
#[allow(non_camel_case_types)]
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct hitl_arm_config<T> {
    /// `HITL_ARM_ELBOW`, ..., `HITL_ARM_DH`.
    pub kind: u32,
    /// The preset's dimensions (m), as its kind says; unused entries are
    /// ignored.
    pub dims: [T; 3],
    /// `HITL_DH_STANDARD` or `HITL_DH_MODIFIED` (`HITL_ARM_DH` only).
    pub dh_convention: u32,
    /// The DH table, base outwards (`HITL_ARM_DH` only).
    pub dh: [hitl_dh_joint<T>; 3],
    /// The tool point in frame 3 (m) (`HITL_ARM_DH` only).
    pub tool: [T; 3],
    /// The base origin in the world frame (m).
    pub base_position: [T; 3],
    /// The base orientation, a rotation matrix, row-major: `R[r][c]` at
    /// `3 r + c` (checked orthonormal).
    pub base_rotation: [T; 9],
    /// Joint position limits (rad or m), `q_min ≤ q_max`; `±INFINITY` for
    /// none.
    pub q_min: [T; 3],
    /// See `q_min`.
    pub q_max: [T; 3],
    /// Joint rate limits (rad/s or m/s), `> 0` (`INFINITY` for none).
    pub rate_max: [T; 3],
}

/// A formation: the sensing graph and its prescribed distances.
#[allow(non_camel_case_types)]
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct hitl_formation_config<T> {
    /// Agents, `≤ HITL_MAX_AGENTS`; agent 0 is the master in a loop.
    pub agent_count: u32,
    /// Edges, `≤ HITL_MAX_EDGES`.
    pub edge_count: u32,
    /// Edge `k` joins agents `edges[k][0]` and `edges[k][1]`.
    pub edges: [[u32; 2]; HITL_MAX_EDGES],
    /// `HITL_SHAPE_DISTANCES` or `HITL_SHAPE_REFERENCE`.
    pub shape: u32,
    /// Prescribed distance `d_k` of edge `k` (m), `HITL_SHAPE_DISTANCES`.
    pub distances: [T; HITL_MAX_EDGES],
    /// Reference position of agent `i` (m), `HITL_SHAPE_REFERENCE`.
    pub reference: [[T; 3]; HITL_MAX_AGENTS],
    /// Non-zero: accept a flexible (not rigid) graph.
    pub allow_flexible: u32,
}

/// A formation law, (6) or (9), on the formation it is built with.
#[allow(non_camel_case_types)]
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct hitl_law_config<T> {
    /// `HITL_LAW_GRADIENT` (6) or `HITL_LAW_MODIFIED` (9).
    pub kind: u32,
    /// Gain `δ_k` of edge `k` (1/(m²·s)), finite and `> 0`.
    pub delta: [T; HITL_MAX_EDGES],
    /// Gain `η_k` of edge `k` (1/m²), finite and `≥ 0`; law (9) only.
    pub eta: [T; HITL_MAX_EDGES],
    /// Where law (9) takes `ė` from: `HITL_RATE_MEASURED`,
    /// `HITL_RATE_FILTERED` or `HITL_RATE_DIFFERENCE`.
    pub rate_source: u32,
    /// Sample period of the `ė` difference (s), `> 0`; in a loop, the tick
    /// period.
    pub rate_period: T,
    /// Cutoff of the `ė` filter (rad/s), `HITL_RATE_FILTERED`.
    pub rate_cutoff: T,
    /// Leaders (their output is zero), `≤ HITL_MAX_AGENTS`; a loop needs
    /// exactly agent 0.
    pub leader_count: u32,
    /// The leaders' agent indices.
    pub leaders: [u32; HITL_MAX_AGENTS],
}

/// The impedance law (13) of the master, `F = M ë + D ė + K e`, diagonal
/// gains per Cartesian axis.
#[allow(non_camel_case_types)]
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct hitl_impedance_config<T> {
    /// Sample period `T` (s), `> 0`.
    pub period: T,
    /// Cutoff of the `ė`, `ë` difference filters (rad/s), `≤ 2/T`.
    pub cutoff: T,
    /// Stiffness `K` (N/m), `≥ 0`.
    pub stiffness: [T; 3],
    /// Damping `D` (N·s/m), `≥ 0`.
    pub damping: [T; 3],
    /// Mass `M` (kg), `≥ 0`.
    pub mass: [T; 3],
    /// Limit on `|F|` (N), `> 0`; 0 for none.
    pub force_limit: T,
}

/// The whole HITL loop: formation and law (agent 0 the master, its only
/// leader), master and follower arms, impedance, and the loop's
/// parameters. A zero in a parameter marked so takes the library's default.
#[allow(non_camel_case_types)]
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct hitl_config<T> {
    /// The formation.
    pub formation: hitl_formation_config<T>,
    /// The law on it.
    pub law: hitl_law_config<T>,
    /// The master arm (agent 0).
    pub master: hitl_arm_config<T>,
    /// Follower arms, `agent_count − 1` of them.
    pub follower_count: u32,
    /// Follower `i` is agent `i + 1`.
    pub followers: [hitl_arm_config<T>; HITL_MAX_FOLLOWERS],
    /// The master's impedance.
    pub impedance: hitl_impedance_config<T>,
    /// Tick period (s); 0: the impedance's.
    pub period: T,
    /// Leak `k_c ≥ 0` of the master reference towards the hand (1/s).
    pub leak: T,
    /// Norm limit on the followers' task velocities (m/s); 0: none.
    pub speed_limit: T,
    /// Readings older than this many ticks are stale.
    pub max_age: u32,
    /// Largest plausible hand motion in one tick (m); 0: `5 m/s · T`.
    pub max_master_step: T,
    /// Largest plausible follower tip motion between fresh readings (m);
    /// 0: `5 m/s · T`.
    pub max_follower_step: T,
    /// Ticks of frozen master positions with non-zero rates that make a
    /// fault; 0 disables the check.
    pub freeze_ticks: u32,
    /// Resolved-rate damping threshold `σ0` (m/rad); 0: the library's.
    pub rate_sigma0: T,
    /// Resolved-rate damping at a singularity `λ_max` (m/rad); 0: the
    /// library's.
    pub rate_lambda_max: T,
    /// Non-zero: accept a law whose sampled loop is unstable at the tick
    /// period.
    pub allow_unstable: u32,
}

pub(crate) fn v3<T: Real>(a: &[T; 3]) -> Vector3<T> {
    Vector3::new(a[0], a[1], a[2])
}

impl<T: Real> hitl_dh_joint<T> {
    fn to_joint(self, field: &'static CStr) -> Result<DhJoint<T>, Failure> {
        let Self {
            a, alpha, offset, ..
        } = self;
        match self.kind {
            HITL_JOINT_REVOLUTE => Ok(DhJoint::Revolute {
                a,
                alpha,
                d: self.d,
                offset,
            }),
            HITL_JOINT_PRISMATIC => Ok(DhJoint::Prismatic {
                a,
                alpha,
                theta: self.theta,
                offset,
            }),
            _ => Err(Failure::new(HITL_ERR_KIND, field)),
        }
    }
}

impl<T: Real> hitl_arm_config<T> {
    /// The arm, refused as `field`.
    pub(crate) fn build_arm(&self, field: &'static CStr) -> Result<Arm3<T>, Failure> {
        let lib = |e: hitl_formation::arm::ArmError| Failure::library(field, e);
        let limits = JointLimits::try_new(v3(&self.q_min), v3(&self.q_max), v3(&self.rate_max))
            .map_err(lib)?;
        let r = &self.base_rotation;
        let p = &self.base_position;
        let (o, l) = (T::zero(), T::one());
        #[rustfmt::skip]
        let base = Matrix4::new(
            r[0], r[1], r[2], p[0],
            r[3], r[4], r[5], p[1],
            r[6], r[7], r[8], p[2],
            o, o, o, l,
        );
        Arm3::try_from_homogeneous(self.kinematics(field)?, &base, limits).map_err(lib)
    }

    fn kinematics(&self, field: &'static CStr) -> Result<Kinematics<T>, Failure> {
        let [d0, d1, d2] = self.dims;
        Ok(match self.kind {
            HITL_ARM_ELBOW => Kinematics::Elbow(ElbowDims {
                d1: d0,
                a2: d1,
                a3: d2,
            }),
            HITL_ARM_SCARA => Kinematics::Scara(ScaraDims {
                d1: d0,
                a1: d1,
                a2: d2,
            }),
            HITL_ARM_SPHERICAL => Kinematics::Spherical(SphericalDims { d1: d0, d2: d1 }),
            HITL_ARM_CYLINDRICAL => Kinematics::Cylindrical(CylindricalDims { d1: d0 }),
            HITL_ARM_CARTESIAN => Kinematics::Cartesian(CartesianDims {
                offset: v3(&self.dims),
            }),
            HITL_ARM_DH => {
                let convention = match self.dh_convention {
                    HITL_DH_STANDARD => DhConvention::Standard,
                    HITL_DH_MODIFIED => DhConvention::Modified,
                    _ => return Err(Failure::new(HITL_ERR_KIND, field)),
                };
                let [j0, j1, j2] = self.dh;
                let joints = [
                    j0.to_joint(field)?,
                    j1.to_joint(field)?,
                    j2.to_joint(field)?,
                ];
                let chain = DhChain::try_new(convention, joints, v3(&self.tool));
                Kinematics::Dh(chain.map_err(|e| Failure::library(field, e))?)
            }
            _ => return Err(Failure::new(HITL_ERR_KIND, field)),
        })
    }
}

impl<T: Real> hitl_formation_config<T> {
    /// The formation.
    pub(crate) fn build_formation(&self) -> Result<Formation<T, N, E>, Failure> {
        let n = self.agent_count as usize;
        let m = self.edge_count as usize;
        if n > N {
            return Err(Failure::new(HITL_ERR_LENGTH, c"formation.agent_count"));
        }
        if m > E {
            return Err(Failure::new(HITL_ERR_LENGTH, c"formation.edge_count"));
        }
        let edges = |e| Failure::library(c"formation.edges", e);
        let mut graph = Graph::<N, E>::new(n).map_err(edges)?;
        for &[i, j] in self.edges.iter().take(m) {
            graph.add_edge(i as usize, j as usize).map_err(edges)?;
        }
        let shape = match self.shape {
            HITL_SHAPE_DISTANCES => {
                let d = self.distances.get(..m).unwrap_or_default();
                Formation::from_distances(graph, d)
                    .map_err(|e| Failure::library(c"formation.distances", e))
            }
            HITL_SHAPE_REFERENCE => {
                let x: [Vector3<T>; N] = core::array::from_fn(|i| v3(&self.reference[i]));
                Formation::from_reference(graph, x.get(..n).unwrap_or_default())
                    .map_err(|e| Failure::library(c"formation.reference", e))
            }
            _ => Err(Failure::new(HITL_ERR_KIND, c"formation.shape")),
        }?;
        Ok(if self.allow_flexible != 0 {
            shape.allow_flexible()
        } else {
            shape
        })
    }
}

/// Law (6) or (9) on the capacities of the handles.
#[derive(Clone, Debug)]
pub(crate) enum Law<T: Real> {
    /// Law (6).
    Gradient(GradientLaw<T, N, E>),
    /// Law (9).
    Modified(ModifiedLaw<T, N, E>),
}

impl<T: Real> hitl_law_config<T> {
    /// The law on `formation`.
    pub(crate) fn build_law(&self, formation: Formation<T, N, E>) -> Result<Law<T>, Failure> {
        let m = formation.graph().edge_count();
        let count = self.leader_count as usize;
        if count > N {
            return Err(Failure::new(HITL_ERR_LENGTH, c"law.leader_count"));
        }
        let leaders: [usize; N] = core::array::from_fn(|i| self.leaders[i] as usize);
        let leaders = leaders.get(..count).unwrap_or_default();
        let delta = self.delta.get(..m).unwrap_or_default();
        let lib = |e| Failure::library(c"law", e);
        match self.kind {
            HITL_LAW_GRADIENT => GradientLaw::try_new(formation, delta)
                .and_then(|l| l.with_leaders(leaders))
                .map(Law::Gradient)
                .map_err(lib),
            HITL_LAW_MODIFIED => {
                let eta = self.eta.get(..m).unwrap_or_default();
                ModifiedLaw::try_new(formation, delta, eta, self.rate()?)
                    .and_then(|l| l.with_leaders(leaders))
                    .map(Law::Modified)
                    .map_err(lib)
            }
            _ => Err(Failure::new(HITL_ERR_KIND, c"law.kind")),
        }
    }

    fn rate(&self) -> Result<RateSource<T>, Failure> {
        let filter = |r| Failure::library(c"law.rate_period", r);
        match self.rate_source {
            HITL_RATE_MEASURED => Ok(RateSource::Measured),
            HITL_RATE_FILTERED => DifferenceFilter::try_new(self.rate_period, self.rate_cutoff)
                .map(RateSource::Filtered)
                .map_err(filter),
            HITL_RATE_DIFFERENCE => DifferenceFilter::raw(self.rate_period)
                .map(RateSource::Filtered)
                .map_err(filter),
            _ => Err(Failure::new(HITL_ERR_KIND, c"law.rate_source")),
        }
    }
}

impl<T: Real> hitl_impedance_config<T> {
    /// The impedance.
    pub(crate) fn build_impedance(&self) -> Result<Impedance<T>, Failure> {
        let mut b = Impedance::builder(self.period, self.cutoff)
            .stiffness_diagonal(v3(&self.stiffness))
            .damping_diagonal(v3(&self.damping))
            .mass_diagonal(v3(&self.mass));
        if self.force_limit != T::zero() {
            b = b.force_limit(self.force_limit);
        }
        b.build().map_err(|e| Failure::library(c"impedance", e))
    }
}
