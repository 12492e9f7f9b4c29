//! Seeded inputs shared by the benches and the host instruction counter.
//!
//! Everything is deterministic: a SplitMix64 generator with a fixed seed per
//! workload, so every run (and every machine) times the same data. The
//! pools and the formation cases are allocated (feature `std`); the arms
//! and the impedance are not.

use hitl_formation::arm::{CartesianDims, CylindricalDims, ElbowDims, ScaraDims, SphericalDims};
use hitl_formation::formation::{DifferenceFilter, ExactSolver, RateSource};
use hitl_formation::{Real, arm::Arm3, arm::JointLimits, arm::Kinematics, impedance::Impedance};
use nalgebra::{Isometry3, Vector3};

#[cfg(feature = "std")]
use alloc::{boxed::Box, vec, vec::Vec};
#[cfg(feature = "std")]
use hitl_formation::arm::JointKind;
#[cfg(feature = "std")]
use hitl_formation::formation::{GradientLaw, ModifiedLaw, ModifiedState};
#[cfg(feature = "std")]
use hitl_formation::{formation::Formation, graph::Graph};
#[cfg(feature = "std")]
use nalgebra::{Matrix3, SVector};

/// SplitMix64 (Steele, Lea, Flood 2014): tiny, fast, good enough for
/// benchmark inputs.
pub struct Rng(u64);

impl Rng {
    /// A generator with a fixed seed.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let unit = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * unit
    }
}

/// Converts an `f64` literal.
pub fn t<T: Real>(x: f64) -> T {
    T::of_f64(x)
}

/// Number of joint vectors (or error samples) the benches cycle through: a
/// power of two, small enough to stay in L1.
pub const POOL: usize = 256;

/// Seed of the joint pools of the host FK+J workloads (preset `i` of
/// [`arms`] draws from `FKJ_SEED + i`); the peer comparisons count the
/// elbow on the same pool.
pub const FKJ_SEED: u64 = 0xA5;

/// Dimensions of the anthropomorphic (elbow) arm used everywhere, m.
pub const ELBOW: (f64, f64, f64) = (0.3, 0.4, 0.35);

/// The base pose of every bench arm: translated and rotated about `z`, so
/// the world-frame fold of `R_b`, `t_b` is exercised.
pub fn base<T: Real>() -> Isometry3<T> {
    Isometry3::new(
        Vector3::new(t(1.0), t(0.5), t(0.0)),
        Vector3::new(t(0.0), t(0.0), t(0.3)),
    )
}

/// The anthropomorphic arm of [`ELBOW`] on [`base`].
pub fn elbow<T: Real>() -> Arm3<T> {
    let (d1, a2, a3) = ELBOW;
    arm(Kinematics::Elbow(ElbowDims {
        d1: t(d1),
        a2: t(a2),
        a3: t(a3),
    }))
}

fn arm<T: Real>(kin: Kinematics<T>) -> Arm3<T> {
    Arm3::try_new(kin, base(), JointLimits::unbounded()).expect("valid bench arm")
}

/// The five presets and the general DH chain (the elbow arm evaluated by the
/// DH product), with their bench names.
pub fn arms<T: Real>() -> [(&'static str, Arm3<T>); 6] {
    let e = elbow::<T>();
    [
        ("elbow", e),
        (
            "scara",
            arm(Kinematics::Scara(ScaraDims {
                d1: t(0.4),
                a1: t(0.35),
                a2: t(0.3),
            })),
        ),
        (
            "spherical",
            arm(Kinematics::Spherical(SphericalDims {
                d1: t(0.3),
                d2: t(0.1),
            })),
        ),
        (
            "cylindrical",
            arm(Kinematics::Cylindrical(CylindricalDims { d1: t(0.2) })),
        ),
        (
            "cartesian",
            arm(Kinematics::Cartesian(CartesianDims {
                offset: Vector3::new(t(0.1), t(0.2), t(0.3)),
            })),
        ),
        ("dh", e.as_dh()),
    ]
}

/// [`POOL`] seeded joint vectors for `arm`: revolute joints uniform in
/// `[−π, π)` rad, prismatic in `[0.05, 0.5)` m.
#[cfg(feature = "std")]
pub fn joint_pool<T: Real>(arm: &Arm3<T>, seed: u64) -> Vec<Vector3<T>> {
    let kinds = arm.kinematics().kinds();
    let mut rng = Rng::new(seed);
    (0..POOL)
        .map(|_| {
            Vector3::from_fn(|i, _| match kinds[i] {
                JointKind::Revolute => {
                    t(rng.uniform(-core::f64::consts::PI, core::f64::consts::PI))
                }
                JointKind::Prismatic => t(rng.uniform(0.05, 0.5)),
            })
        })
        .collect()
}

/// The rigid test formation of `n` agents in dimension `D`: a tetrahedral
/// strip (3D, `3n − 6` edges) or a triangulated strip (2D, `2n − 3` edges),
/// its reference shape a seeded walk (generic, so the strip is rigid, and
/// with edges of order 1 m), and two seeded position sets near it.
#[cfg(feature = "std")]
pub struct FormationCase<T: Real, const D: usize, const N: usize, const E: usize> {
    /// The formation.
    pub formation: Box<Formation<T, N, E>>,
    /// Two configurations to alternate between (m).
    pub x: [Vec<SVector<T, D>>; 2],
    /// Velocities (m/s) for the measured-rate law.
    pub v: Vec<SVector<T, D>>,
}

#[cfg(feature = "std")]
impl<T: Real, const D: usize, const N: usize, const E: usize> FormationCase<T, D, N, E> {
    /// Builds the case (on the heap; call on a thread with a large stack
    /// for big capacities: the constructors return by value).
    pub fn new(n: usize, seed: u64) -> Self {
        let mut rng = Rng::new(seed);
        let graph = Box::new(
            if D == 2 {
                Graph::<N, E>::triangulated_strip(n)
            } else {
                Graph::<N, E>::tetrahedral_strip(n)
            }
            .expect("capacity"),
        );
        // Reference: agent i at roughly i·0.5 m along x, jittered in every
        // coordinate, so each window of D+1 consecutive agents is generic.
        let xref: Vec<SVector<T, D>> = (0..n)
            .map(|i| {
                SVector::from_fn(|c, _| {
                    let along = if c == 0 { 0.5 * i as f64 } else { 0.0 };
                    t(along + rng.uniform(-0.5, 0.5))
                })
            })
            .collect();
        let formation = Box::new(Formation::from_reference(*graph, &xref).expect("formation"));
        let mut near = |s: f64| -> Vec<SVector<T, D>> {
            xref.iter()
                .map(|p| p + SVector::from_fn(|_, _| t(rng.uniform(-s, s))))
                .collect()
        };
        let x = [near(0.1), near(0.1)];
        let v = (0..n)
            .map(|_| SVector::from_fn(|_, _| t(rng.uniform(-0.2, 0.2))))
            .collect();
        Self { formation, x, v }
    }

    /// The number of edges.
    pub fn edges(&self) -> usize {
        self.formation.graph().edge_count()
    }

    /// Law (6), `δ = 1`.
    pub fn gradient(&self) -> Box<GradientLaw<T, N, E>> {
        Box::new(GradientLaw::uniform((*self.formation).clone(), t(1.0)).expect("law"))
    }

    /// Law (9), `δ = 1`, `η = 0.5`, with the given rate source.
    pub fn modified(&self, rate: RateSource<T>) -> Box<ModifiedLaw<T, N, E>> {
        Box::new(
            ModifiedLaw::uniform((*self.formation).clone(), t(1.0), t(0.5), rate).expect("law"),
        )
    }

    /// A fresh boxed state for law (9).
    pub fn state(&self) -> Box<ModifiedState<T, D, N, E>> {
        Box::new(ModifiedState::new())
    }

    /// An output buffer.
    pub fn output(&self) -> Vec<SVector<T, D>> {
        vec![SVector::zeros(); self.x[0].len()]
    }
}

/// The filtered rate source of the benches: 1 kHz, 50 rad/s cutoff.
pub fn filtered<T: Real>() -> RateSource<T> {
    RateSource::Filtered(DifferenceFilter::try_new(t(1e-3), t(50.0)).expect("filter"))
}

/// The exact rate source with default solver settings.
pub fn exact<T: Real>() -> RateSource<T> {
    RateSource::Exact(ExactSolver::default())
}

/// A realistic haptic impedance: 1 kHz, 200 Hz filters, `M = 0.1 kg`,
/// `D = 5 N·s/m`, `K = 300 N/m`, 10 N force limit, 2 N·m torque limits, a
/// torque-rate limit of 500 N·m/s.
pub fn impedance<T: Real>() -> Impedance<T> {
    Impedance::builder(t(1e-3), t(2.0 * core::f64::consts::PI * 200.0))
        .mass_diagonal(Vector3::repeat(t(0.1)))
        .damping_diagonal(Vector3::repeat(t(5.0)))
        .stiffness_diagonal(Vector3::repeat(t(300.0)))
        .force_limit(t(10.0))
        .torque_limits(Vector3::repeat(t(2.0)))
        .torque_rate_limit(Vector3::repeat(t(500.0)))
        .build()
        .expect("impedance")
}

/// [`POOL`] seeded position errors `e = x_m − x_h` (m, a slowly varying
/// signal of a few cm, so the filters see realistic increments) and master
/// Jacobians (of the elbow arm at seeded joint vectors).
#[cfg(feature = "std")]
pub fn impedance_inputs<T: Real>(seed: u64) -> (Vec<Vector3<T>>, Vec<Matrix3<T>>) {
    let mut rng = Rng::new(seed);
    let mut e = Vector3::<f64>::zeros();
    let errors = (0..POOL)
        .map(|_| {
            e += Vector3::from_fn(|_, _| rng.uniform(-1e-3, 1e-3));
            e = e.map(|x| x.clamp(-0.03, 0.03));
            e.map(t)
        })
        .collect();
    let arm = elbow::<T>();
    let jacobians = joint_pool(&arm, seed ^ 0x5A5A)
        .iter()
        .map(|q| arm.jacobian(q))
        .collect();
    (errors, jacobians)
}
