//! The HITL loop of Figs. 2–3: one tick from joint readings to follower
//! joint rates and master torques.

use std::any::Any;

use hitl_formation::formation::{Formation as LibFormation, FormationLaw};
use hitl_formation::hitl::{FollowerReading, Hitl as LibHitl, HitlFlags, HitlInput, HitlOutput};
use hitl_workloads::PaperConfig;
use nalgebra::Vector3;
use numpy::PyUntypedArrayMethods;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arm::Arm;
use crate::arrays::{Shape, array, floats, points, values, vec3};
use crate::error::{arg, lib};
use crate::formation::{GradientLaw, Law9T, ModifiedLaw};
use crate::impedance::Impedance;

/// One tick's readings, as the bindings take them.
struct Readings<'a> {
    q_master: Vector3<f64>,
    qd_master: Vector3<f64>,
    master_age: u32,
    followers: &'a [FollowerReading<f64>],
}

/// What the tick gives back, sliced to the loop's agents and edges.
struct Tick {
    rates: Vec<f64>,
    positions: Vec<f64>,
    task: Vec<f64>,
    distance_errors: Vec<f64>,
    torque: Vector3<f64>,
    force: Vector3<f64>,
    reference: Vector3<f64>,
    potential: f64,
    flags: HitlFlags,
}

/// A loop of any law and capacity, for the one Python class.
trait AnyHitl: Send + Sync {
    fn new_state(&self) -> Box<dyn Any + Send + Sync>;
    fn tick(&self, state: &mut (dyn Any + Send + Sync), r: &Readings<'_>) -> PyResult<Tick>;
    fn agents(&self) -> usize;
}

impl<L, const N: usize, const E: usize> AnyHitl for LibHitl<f64, L, N, E>
where
    L: FormationLaw<f64, 3> + AsRef<LibFormation<f64, N, E>> + Send + Sync,
    L::State: Send + Sync + 'static,
{
    fn new_state(&self) -> Box<dyn Any + Send + Sync> {
        Box::new(LibHitl::new_state(self))
    }

    fn tick(&self, state: &mut (dyn Any + Send + Sync), r: &Readings<'_>) -> PyResult<Tick> {
        let state = state
            .downcast_mut()
            .ok_or_else(|| arg("state", "belongs to another loop: use its new_state()"))?;
        let input = HitlInput {
            q_master: r.q_master,
            qd_master: r.qd_master,
            master_age: r.master_age,
            followers: r.followers,
        };
        let mut out = Box::new(HitlOutput::<f64, N, E>::new());
        self.tick_into(state, &input, &mut out);
        let n = self.agents();
        let m = self.law().as_ref().graph().edge_count();
        let flat = |v: &[Vector3<f64>]| v[..n].iter().flat_map(|x| <[f64; 3]>::from(*x)).collect();
        Ok(Tick {
            rates: flat(&out.follower_rates),
            positions: flat(&out.positions),
            task: flat(&out.task_velocities),
            distance_errors: out.distance_errors[..m].to_vec(),
            torque: out.torque,
            force: out.force,
            reference: out.reference,
            potential: out.potential,
            flags: out.flags,
        })
    }

    fn agents(&self) -> usize {
        self.followers().len() + 1
    }
}

/// The human-in-the-loop controller: agent 0 is the master (the human's
/// hand), agents `1..n` the followers. Each tick takes the joint readings
/// and gives the followers' joint-rate commands and the master torques.
#[pyclass(module = "hitl_formation", frozen)]
pub(crate) struct Hitl {
    inner: Box<dyn AnyHitl>,
}

/// The state of a [`Hitl`] loop: the master reference, the filters, the
/// followers' memory.
#[pyclass(module = "hitl_formation")]
pub(crate) struct HitlState {
    inner: Box<dyn Any + Send + Sync>,
}

/// Options of the loop's builder, by keyword.
#[derive(Clone, Copy, Default)]
struct Options {
    leak: Option<f64>,
    speed_limit: Option<f64>,
    max_age: Option<u32>,
    max_master_step: Option<f64>,
    max_follower_step: Option<f64>,
    freeze_ticks: Option<u32>,
    allow_unstable: bool,
}

/// The loop of `law` (capacities `N`, `E`) with `o`.
fn build<L, const N: usize, const E: usize>(
    law: L,
    master: &Arm,
    followers: &[Arm],
    imp: &Impedance,
    o: Options,
) -> PyResult<Box<dyn AnyHitl>>
where
    L: FormationLaw<f64, 3> + AsRef<LibFormation<f64, N, E>> + Send + Sync + 'static,
    L::State: Send + Sync + 'static,
{
    let arms: Vec<_> = followers.iter().map(|a| a.inner).collect();
    let mut b = LibHitl::<f64, L, N, E>::builder(law, master.inner, &arms, imp.inner);
    if let Some(v) = o.leak {
        b = b.leak(v);
    }
    if let Some(v) = o.speed_limit {
        b = b.speed_limit(v);
    }
    if let Some(v) = o.max_age {
        b = b.max_age(v);
    }
    if let Some(v) = o.max_master_step {
        b = b.max_master_step(v);
    }
    if let Some(v) = o.max_follower_step {
        b = b.max_follower_step(v);
    }
    if let Some(v) = o.freeze_ticks {
        b = b.freeze_ticks(v);
    }
    if o.allow_unstable {
        b = b.allow_unstable();
    }
    Ok(Box::new(b.build().map_err(lib)?))
}

/// The HITL loop takes laws of the small tier (the library's loop holds at
/// most 64 agents; the package compiles it for the small tier only).
fn small<T>(tier: Option<T>) -> PyResult<T> {
    let (n, m) = crate::tier::TIERS[0];
    tier.ok_or_else(|| {
        arg(
            "law",
            format_args!(
                "is on more than {n} agents or {m} edges: the HITL loop holds at most that here"
            ),
        )
    })
}

#[pymethods]
impl Hitl {
    /// The loop of `law` (a `GradientLaw` or `ModifiedLaw`, agent 0 its
    /// leader) with the `master` arm, `followers[i - 1]` for agent `i` and
    /// the `impedance` law; options as the library's builder names them.
    #[new]
    #[pyo3(signature = (law, master, followers, impedance, *, leak = None, speed_limit = None, max_age = None, max_master_step = None, max_follower_step = None, freeze_ticks = None, allow_unstable = false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        law: &Bound<'_, PyAny>,
        master: &Arm,
        followers: Vec<Arm>,
        impedance: &Impedance,
        leak: Option<f64>,
        speed_limit: Option<f64>,
        max_age: Option<u32>,
        max_master_step: Option<f64>,
        max_follower_step: Option<f64>,
        freeze_ticks: Option<u32>,
        allow_unstable: bool,
    ) -> PyResult<Self> {
        let o = Options {
            leak,
            speed_limit,
            max_age,
            max_master_step,
            max_follower_step,
            freeze_ticks,
            allow_unstable,
        };
        let inner = if let Ok(l) = law.cast::<GradientLaw>() {
            let l = small(l.get().small())?;
            build::<_, 16, 64>(l, master, &followers, impedance, o)?
        } else if let Ok(l) = law.cast::<ModifiedLaw>() {
            let l = small(match &l.get().inner {
                Law9T::S(l) => Some((**l).clone()),
                _ => None,
            })?;
            build::<_, 16, 64>(l, master, &followers, impedance, o)?
        } else {
            return Err(arg("law", "must be a GradientLaw or a ModifiedLaw"));
        };
        Ok(Self { inner })
    }

    /// The paper's loop (its documented configuration) under law
    /// `"modified"` (9) or `"gradient"` (6).
    #[staticmethod]
    #[pyo3(signature = (law = "modified"))]
    fn paper(law: &str) -> PyResult<Self> {
        let c = PaperConfig::<f64>::paper();
        let inner: Box<dyn AnyHitl> = match law {
            "modified" => Box::new(c.hitl(c.modified_law().map_err(lib)?).map_err(lib)?),
            "gradient" => Box::new(c.hitl(c.gradient_law().map_err(lib)?).map_err(lib)?),
            other => {
                return Err(arg(
                    "law",
                    format_args!("must be \"modified\" or \"gradient\", got {other:?}"),
                ));
            }
        };
        Ok(Self { inner })
    }

    /// A fresh state for this loop.
    fn new_state(&self) -> HitlState {
        HitlState {
            inner: self.inner.new_state(),
        }
    }

    /// The number of agents `n` (the master and the followers).
    #[getter]
    fn n(&self) -> usize {
        self.inner.agents()
    }

    /// One tick: master joints `q_master` (rad or m) and rates `qd_master`,
    /// the followers' joints `q_followers` (`(n - 1, 3)`), their ages in
    /// ticks (`follower_ages`, default 0) and measured rates
    /// (`qd_followers`, optional). Returns a dict of `follower_rates`,
    /// `positions`, `task_velocities` (`(n, 3)`; rad/s, m, m/s),
    /// `distance_errors` (m, per edge), `torque` (N·m), `force` (N),
    /// `reference` (m), `potential` (m⁴) and `flags` (a dict).
    #[pyo3(signature = (state, q_master, qd_master, q_followers, *, master_age = 0, follower_ages = None, qd_followers = None))]
    #[allow(clippy::too_many_arguments)]
    fn tick<'py>(
        &self,
        py: Python<'py>,
        state: &mut HitlState,
        q_master: &Bound<'py, PyAny>,
        qd_master: &Bound<'py, PyAny>,
        q_followers: &Bound<'py, PyAny>,
        master_age: u32,
        follower_ages: Option<Vec<u32>>,
        qd_followers: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let followers = readings(self.n() - 1, q_followers, follower_ages, qd_followers)?;
        let r = Readings {
            q_master: vec3("q_master", q_master)?,
            qd_master: vec3("qd_master", qd_master)?,
            master_age,
            followers: &followers,
        };
        let t = self.inner.tick(&mut *state.inner, &r)?;
        tick_dict(py, t)
    }
}

/// The followers' readings from `(k, 3)` joints, ages and optional rates.
fn readings(
    k: usize,
    q: &Bound<'_, PyAny>,
    ages: Option<Vec<u32>>,
    qd: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vec<FollowerReading<f64>>> {
    let qa = floats(q)?;
    if qa.shape() != [k, 3] {
        return Err(arg(
            "q_followers",
            format_args!("must have shape ({k}, 3), got {}", Shape(qa.shape())),
        ));
    }
    let qs = points::<3>(values(&qa)?)?;
    let ages = ages.unwrap_or_else(|| vec![0; k]);
    if ages.len() != k {
        return Err(arg(
            "follower_ages",
            format_args!("must have {k} entries, got {}", ages.len()),
        ));
    }
    let qda = qd.map(floats).transpose()?;
    let qds = match &qda {
        Some(a) if a.shape() == [k, 3] => Some(points::<3>(values(a)?)?),
        Some(a) => {
            return Err(arg(
                "qd_followers",
                format_args!("must have shape ({k}, 3), got {}", Shape(a.shape())),
            ));
        }
        None => None,
    };
    Ok((0..k)
        .map(|i| FollowerReading {
            q: qs[i],
            qd: qds.map(|v| v[i]),
            age: ages[i],
        })
        .collect())
}

fn tick_dict(py: Python<'_>, t: Tick) -> PyResult<Bound<'_, PyDict>> {
    let n = t.positions.len() / 3;
    let m = t.distance_errors.len();
    let d = PyDict::new(py);
    d.set_item("follower_rates", array(py, &[n, 3], t.rates)?)?;
    d.set_item("positions", array(py, &[n, 3], t.positions)?)?;
    d.set_item("task_velocities", array(py, &[n, 3], t.task)?)?;
    d.set_item("distance_errors", array(py, &[m], t.distance_errors)?)?;
    d.set_item("torque", array(py, &[3], t.torque.as_slice().to_vec())?)?;
    d.set_item("force", array(py, &[3], t.force.as_slice().to_vec())?)?;
    d.set_item(
        "reference",
        array(py, &[3], t.reference.as_slice().to_vec())?,
    )?;
    d.set_item("potential", t.potential)?;
    let f = PyDict::new(py);
    f.set_item("nominal", t.flags.is_nominal())?;
    f.set_item("fault", t.flags.fault.map(|x| x.to_string()))?;
    f.set_item("stale", t.flags.stale)?;
    f.set_item("jumped", t.flags.jumped)?;
    f.set_item("rates_replaced", t.flags.rates_replaced)?;
    f.set_item("speed_limited", t.flags.speed_limited)?;
    f.set_item("rate_limited", t.flags.rate_limited)?;
    f.set_item("damped", t.flags.damped)?;
    f.set_item("collapsed_edges", t.flags.collapsed_edges)?;
    f.set_item("force_saturated", t.flags.impedance.force_saturated)?;
    d.set_item("flags", f)?;
    Ok(d)
}
