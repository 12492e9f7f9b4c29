//! The paper's configuration (its §IV scenario), defined once: the arms,
//! the prescribed shape, the gains of laws (6) and (9), the impedance
//! law (13) and the HITL parameters. The firmware (`f32`), the counters,
//! the benches, the fuzz oracles and the simulation (`f64`) all build their
//! loop from [`PaperConfig`].

use hitl_formation::arm::ElbowDims;
use hitl_formation::formation::{DifferenceFilter, RateSource};
use hitl_formation::{
    Error, Real, arm::Arm3, arm::JointLimits, arm::Kinematics, formation::Formation,
    formation::FormationLaw, formation::GradientLaw, formation::ModifiedLaw, graph::Graph,
    hitl::Hitl, impedance::Impedance,
};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// The paper's tick period (s), 1 kHz. An `f64` constant too, so that
/// harnesses can derive time tables from it at compile time.
pub const PERIOD: f64 = 1e-3;

/// The HITL loop of the paper: three agents (the master, agent 0, and two
/// followers) on the three edges of a triangle, driven by the law `L`.
pub type PaperHitl<T, L> = Hitl<T, L, 3, 3>;

/// The paper's configuration. [`PaperConfig::paper`] gives the documented values;
/// every field can be changed (sweeps, tests), and the builders
/// ([`master`](PaperConfig::master), [`modified_law`](PaperConfig::modified_law),
/// [`hitl`](PaperConfig::hitl), ...) validate through the library's constructors.
///
/// ```
/// use hitl_workloads::PaperConfig;
///
/// let paper = PaperConfig::<f64>::paper();
/// let hitl = paper.hitl(paper.modified_law()?)?;
/// assert_eq!(hitl.followers().len(), 2);
/// # Ok::<(), hitl_formation::Error>(())
/// ```
///
/// With the `serde` feature it reads from a file through the same builders:
/// a file is accepted only if both laws and the loop build from it, and
/// the error is the library's (see `examples/configs/paper.toml`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        bound(
            serialize = "T: Real + serde::Serialize",
            deserialize = "T: Real + serde::Deserialize<'de>"
        ),
        try_from = "Unchecked<T>",
        into = "Unchecked<T>"
    )
)]
pub struct PaperConfig<T: Real> {
    /// Tick period `dt` (s).
    pub period: T,
    /// The master's start tip position and the leader's offset `x_offs`
    /// (m, world frame); the shape is placed at it.
    pub offset: Vector3<T>,
    /// Gain `δ` of every edge, laws (6) and (9) (1/(m²·s)).
    pub delta: T,
    /// Gain `η` of every edge, law (9) (1/m²).
    pub eta: T,
    /// Cutoff of the `ė` difference filter of law (9) (rad/s).
    pub rate_cutoff: T,
    /// The master's joint-rate limit (rad/s), the same for every joint.
    pub master_rate_limit: T,
    /// The followers' joint-rate limit (rad/s), the same for every joint.
    pub joint_rate_limit: T,
    /// Impedance stiffness `K` (N/m), per axis.
    pub stiffness: T,
    /// Impedance damping `D` (N·s/m), per axis.
    pub damping: T,
    /// Impedance mass `M` (kg), per axis.
    pub mass: T,
    /// The impedance's force limit (N).
    pub force_limit: T,
    /// Cutoff of the impedance's difference filters (rad/s).
    pub impedance_cutoff: T,
    /// Leak `k_c` of the master reference (1/s).
    pub leak: T,
    /// Largest master tip step per tick accepted as a reading (m).
    pub max_master_step: T,
}

impl<T: Real> PaperConfig<T> {
    /// The documented configuration: three anthropomorphic (elbow) arms
    /// (shoulder height `d1 = 0.1` m, links `a2 = a3 = 0.2` m) on bases at
    /// `(0, 0, 0)` (the master), `(0.45, ∓0.25, 0)` m (the followers); the
    /// master's tip at `x_offs = (0.2, 0, 0.2)` m and the followers' at
    /// `x_offs + (0.1, ∓0.12, 0)` m (a triangle of sides 0.156, 0.156 and
    /// 0.24 m), leader agent 0; `δ = 200`, `η = 60`, `ė` filter 50 rad/s;
    /// follower joint rates limited to 0.5 rad/s (the master's to
    /// 1000 rad/s, in effect none); impedance `K = 300` N/m, `D = 3` N·s/m,
    /// `M = 0`, force limit 10 N, filter 200 rad/s; leak 0.5 /s; master
    /// jump bound 0.05 m per tick; 1 kHz.
    pub fn paper() -> Self {
        let f = T::of_f64;
        Self {
            period: f(PERIOD),
            offset: Vector3::new(f(0.2), f(0.0), f(0.2)),
            delta: f(200.0),
            eta: f(60.0),
            rate_cutoff: f(50.0),
            master_rate_limit: f(1e3),
            joint_rate_limit: f(0.5),
            stiffness: f(300.0),
            damping: f(3.0),
            mass: f(0.0),
            force_limit: f(10.0),
            impedance_cutoff: f(200.0),
            leak: f(0.5),
            // The simulated hand can move fast; keep the jump check generous.
            max_master_step: f(0.05),
        }
    }

    /// The elbow dimensions of every arm (m).
    pub fn elbow_dims() -> ElbowDims<T> {
        let f = T::of_f64;
        ElbowDims {
            d1: f(0.1),
            a2: f(0.2),
            a3: f(0.2),
        }
    }

    /// The base positions (m, world frame): master, follower 1, follower 2.
    pub fn bases() -> [Vector3<T>; 3] {
        let f = T::of_f64;
        [
            Vector3::zeros(),
            Vector3::new(f(0.45), f(-0.25), f(0.0)),
            Vector3::new(f(0.45), f(0.25), f(0.0)),
        ]
    }

    /// The follower tip positions of the prescribed shape relative to the
    /// master's, `p*_i − p*_0` (m).
    pub fn shape_offsets() -> [Vector3<T>; 2] {
        let f = T::of_f64;
        [
            Vector3::new(f(0.1), f(-0.12), f(0.0)),
            Vector3::new(f(0.1), f(0.12), f(0.0)),
        ]
    }

    /// The prescribed tip positions (m): the shape placed at
    /// [`offset`](PaperConfig::offset), master first.
    pub fn tips(&self) -> [Vector3<T>; 3] {
        let offs = Self::shape_offsets();
        [self.offset, self.offset + offs[0], self.offset + offs[1]]
    }

    /// An elbow arm of the paper's dimensions on a base at `base` (m), no
    /// joint position limits, joint rates limited to `rate` (rad/s).
    ///
    /// # Errors
    /// [`Error::Arm`] if `rate` is not positive.
    pub fn arm(base: Vector3<T>, rate: T) -> Result<Arm3<T>, Error> {
        let inf = T::of_f64(f64::INFINITY);
        let limits = JointLimits::try_new(
            Vector3::repeat(-inf),
            Vector3::repeat(inf),
            Vector3::repeat(rate),
        )?;
        let base = Isometry3::from_parts(Translation3::from(base), UnitQuaternion::identity());
        Ok(Arm3::try_new(
            Kinematics::Elbow(Self::elbow_dims()),
            base,
            limits,
        )?)
    }

    /// The master arm (agent 0).
    ///
    /// # Errors
    /// As [`PaperConfig::arm`], for [`master_rate_limit`](PaperConfig::master_rate_limit).
    pub fn master(&self) -> Result<Arm3<T>, Error> {
        Self::arm(Self::bases()[0], self.master_rate_limit)
    }

    /// The two follower arms (agents 1 and 2).
    ///
    /// # Errors
    /// As [`PaperConfig::arm`], for [`joint_rate_limit`](PaperConfig::joint_rate_limit).
    pub fn followers(&self) -> Result<[Arm3<T>; 2], Error> {
        let b = Self::bases();
        Ok([
            Self::arm(b[1], self.joint_rate_limit)?,
            Self::arm(b[2], self.joint_rate_limit)?,
        ])
    }

    /// The prescribed shape: the triangle graph with the distances of
    /// [`tips`](PaperConfig::tips).
    ///
    /// # Errors
    /// [`Error::Formation`] if the tips are not finite.
    pub fn shape(&self) -> Result<Formation<T, 3, 3>, Error> {
        Ok(Formation::from_reference(
            Graph::<3, 3>::triangle()?,
            &self.tips(),
        )?)
    }

    /// Law (6) on [`shape`](PaperConfig::shape), gain [`delta`](PaperConfig::delta),
    /// leader 0.
    ///
    /// # Errors
    /// [`Error::Law`] for a bad gain, or as [`PaperConfig::shape`].
    pub fn gradient_law(&self) -> Result<GradientLaw<T, 3, 3>, Error> {
        self.gradient_law_on(self.shape()?)
    }

    /// Law (6) with the paper's gain on another shape, leader 0.
    ///
    /// # Errors
    /// [`Error::Law`] for a bad gain.
    pub fn gradient_law_on(
        &self,
        shape: Formation<T, 3, 3>,
    ) -> Result<GradientLaw<T, 3, 3>, Error> {
        Ok(GradientLaw::uniform(shape, self.delta)?.with_leaders(&[0])?)
    }

    /// Law (9) on [`shape`](PaperConfig::shape), gains [`delta`](PaperConfig::delta) and
    /// [`eta`](PaperConfig::eta), `ė` from a difference filter of cutoff
    /// [`rate_cutoff`](PaperConfig::rate_cutoff), leader 0.
    ///
    /// # Errors
    /// [`Error::Law`] for bad gains or filter, or as [`PaperConfig::shape`].
    pub fn modified_law(&self) -> Result<ModifiedLaw<T, 3, 3>, Error> {
        self.modified_law_on(self.shape()?)
    }

    /// Law (9) with the paper's gains and filter on another shape,
    /// leader 0.
    ///
    /// # Errors
    /// [`Error::Law`] for bad gains or filter.
    pub fn modified_law_on(
        &self,
        shape: Formation<T, 3, 3>,
    ) -> Result<ModifiedLaw<T, 3, 3>, Error> {
        let filter = DifferenceFilter::try_new(self.period, self.rate_cutoff)?;
        Ok(
            ModifiedLaw::uniform(shape, self.delta, self.eta, RateSource::Filtered(filter))?
                .with_leaders(&[0])?,
        )
    }

    /// The impedance law (13): diagonal `K`, `D`, `M`, the force limit and
    /// the filters' cutoff.
    ///
    /// # Errors
    /// [`Error::Impedance`] for bad gains, limit, period or cutoff.
    pub fn impedance(&self) -> Result<Impedance<T>, Error> {
        Ok(Impedance::builder(self.period, self.impedance_cutoff)
            .stiffness_diagonal(Vector3::repeat(self.stiffness))
            .damping_diagonal(Vector3::repeat(self.damping))
            .mass_diagonal(Vector3::repeat(self.mass))
            .force_limit(self.force_limit)
            .build()?)
    }

    /// The HITL loop of the paper around `law`: the [`master`](PaperConfig::master),
    /// the [`followers`](PaperConfig::followers), the
    /// [`impedance`](PaperConfig::impedance), the period, the leak and the
    /// master jump bound (the library's defaults otherwise), no gravity
    /// compensation.
    ///
    /// # Errors
    /// As the builders above, and [`Error::Hitl`] if the loop refuses them.
    pub fn hitl<L>(&self, law: L) -> Result<PaperHitl<T, L>, Error>
    where
        L: FormationLaw<T, 3> + AsRef<Formation<T, 3, 3>>,
    {
        let followers = self.followers()?;
        Ok(
            Hitl::builder(law, self.master()?, &followers, self.impedance()?)
                .period(self.period)
                .leak(self.leak)
                .max_master_step(self.max_master_step)
                .build()?,
        )
    }
}

/// [`PaperConfig`]'s fields as a file holds them, before the builders have
/// checked them (the same names and units).
#[cfg(feature = "serde")]
#[derive(Clone, Copy, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Unchecked<T: Real> {
    period: T,
    offset: Vector3<T>,
    delta: T,
    eta: T,
    rate_cutoff: T,
    master_rate_limit: T,
    joint_rate_limit: T,
    stiffness: T,
    damping: T,
    mass: T,
    force_limit: T,
    impedance_cutoff: T,
    leak: T,
    max_master_step: T,
}

#[cfg(feature = "serde")]
impl<T: Real> From<PaperConfig<T>> for Unchecked<T> {
    fn from(c: PaperConfig<T>) -> Self {
        let PaperConfig {
            period,
            offset,
            delta,
            eta,
            rate_cutoff,
            master_rate_limit,
            joint_rate_limit,
            stiffness,
            damping,
            mass,
            force_limit,
            impedance_cutoff,
            leak,
            max_master_step,
        } = c;
        Self {
            period,
            offset,
            delta,
            eta,
            rate_cutoff,
            master_rate_limit,
            joint_rate_limit,
            stiffness,
            damping,
            mass,
            force_limit,
            impedance_cutoff,
            leak,
            max_master_step,
        }
    }
}

/// One validation path: the loop of each law must build, exactly as
/// [`PaperConfig::hitl`] builds it for a run.
#[cfg(feature = "serde")]
impl<T: Real> TryFrom<Unchecked<T>> for PaperConfig<T> {
    type Error = Error;
    fn try_from(u: Unchecked<T>) -> Result<Self, Error> {
        let c = Self {
            period: u.period,
            offset: u.offset,
            delta: u.delta,
            eta: u.eta,
            rate_cutoff: u.rate_cutoff,
            master_rate_limit: u.master_rate_limit,
            joint_rate_limit: u.joint_rate_limit,
            stiffness: u.stiffness,
            damping: u.damping,
            mass: u.mass,
            force_limit: u.force_limit,
            impedance_cutoff: u.impedance_cutoff,
            leak: u.leak,
            max_master_step: u.max_master_step,
        };
        c.hitl(c.gradient_law()?)?;
        c.hitl(c.modified_law()?)?;
        Ok(c)
    }
}
