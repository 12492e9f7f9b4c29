//! Formations (prescribed distances) and the laws (6) and (9), one call for
//! a whole stack of configurations.

use std::any::Any;

use hitl_formation::formation::{
    DifferenceFilter, ExactSolver, Formation as LibFormation, FormationLaw, GradientLaw as Lib6,
    LawInput, ModifiedLaw as Lib9, ModifiedState, RateSource,
};
use nalgebra::SVector;
use numpy::{PyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::arrays::{Shape, Stack, array, floats, points, points_mut, row, row_mut, values};
use crate::error::{arg, lib, lib_at};
use crate::graph::{DIMS, Graph, GraphT};
use crate::tier::{build, each_tier, map_tier, tiered};

type FormationOf<const N: usize, const E: usize> = LibFormation<f64, N, E>;
type Law6Of<const N: usize, const E: usize> = Lib6<f64, N, E>;
type Law9Of<const N: usize, const E: usize> = Lib9<f64, N, E>;
tiered!(
    /// A library formation in its capacity tier.
    FormationT = FormationOf
);
tiered!(
    /// A library law (6) in its capacity tier.
    Law6T = Law6Of
);
tiered!(
    /// A library law (9) in its capacity tier.
    Law9T = Law9Of
);

/// A formation: a graph with a prescribed distance `d_k` (m) per edge.
#[pyclass(module = "hitl_formation", frozen)]
pub(crate) struct Formation {
    inner: FormationT,
}

#[pymethods]
impl Formation {
    /// The formation of `graph` with the distances `distances` (m), one
    /// per edge in label order.
    #[new]
    fn new(py: Python<'_>, graph: &Bound<'_, Graph>, distances: Vec<f64>) -> PyResult<Self> {
        let inner = map_tier!(py, GraphT => FormationT, &graph.get().inner,
            g => LibFormation::from_distances((**g).clone(), &distances))?;
        Ok(Self {
            inner: inner.map_err(lib)?,
        })
    }

    /// The formation of `graph` whose distances are those of the reference
    /// configuration `x_ref` (m), `(n, 2)` or `(n, 3)`.
    #[staticmethod]
    fn from_reference(
        py: Python<'_>,
        graph: &Bound<'_, Graph>,
        x_ref: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let g = &graph.get().inner;
        let a = floats(x_ref)?;
        let s = Stack::of("x_ref", a.shape(), g.agent_count(), &DIMS)?;
        if s.batched {
            return Err(arg(
                "x_ref",
                format_args!(
                    "must be one configuration (n, d), got shape {}",
                    Shape(a.shape())
                ),
            ));
        }
        let x = values(&a)?;
        let inner = match s.d {
            2 => {
                let p = points::<2>(x)?;
                map_tier!(py, GraphT => FormationT, g, g => LibFormation::from_reference((**g).clone(), p))
            }
            _ => {
                let p = points::<3>(x)?;
                map_tier!(py, GraphT => FormationT, g, g => LibFormation::from_reference((**g).clone(), p))
            }
        }?;
        Ok(Self {
            inner: inner.map_err(lib)?,
        })
    }

    /// The same formation, accepted by the laws even if its graph is
    /// flexible.
    fn allow_flexible(&self, py: Python<'_>) -> PyResult<Self> {
        let inner = map_tier!(py, FormationT => FormationT, &self.inner,
            f => Ok::<_, PyErr>((**f).clone().allow_flexible()))?;
        Ok(Self { inner: inner? })
    }

    /// Whether the graph is flexible (not generically rigid in the plane).
    #[getter]
    fn is_flexible(&self) -> bool {
        each_tier!(FormationT, &self.inner, f => f.is_flexible())
    }

    /// The number of agents `n`.
    #[getter]
    fn n(&self) -> usize {
        each_tier!(FormationT, &self.inner, f => f.graph().agent_count())
    }

    /// The prescribed distances `d_k` (m), `(|E|,)`.
    #[getter]
    fn distances<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let d = each_tier!(FormationT, &self.inner, f => f.distances().to_vec());
        array(py, &[d.len()], d)
    }

    /// The errors `e_k = |z_k|² - d_k²` (eq. 7, m²) at `x`: `(|E|,)` for
    /// `x` of shape `(n, d)`, `(batch, |E|)` for `(batch, n, d)`.
    fn errors<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let a = floats(x)?;
        let s = Stack::of("x", a.shape(), self.n(), &DIMS)?;
        let m = each_tier!(FormationT, &self.inner, f => f.graph().edge_count());
        let mut out = vec![0.0; s.batch * m];
        let x = values(&a)?;
        for k in 0..s.batch {
            let (row, o) = (row(x, k, s.n * s.d)?, row_mut(&mut out, k, m)?);
            each_tier!(FormationT, &self.inner, f => match s.d {
                2 => f.errors(points::<2>(row)?, o),
                _ => f.errors(points::<3>(row)?, o),
            })
            .map_err(|e| lib_at("x", s.batched.then_some(k), e))?;
        }
        let shape = if s.batched { vec![s.batch, m] } else { vec![m] };
        array(py, &shape, out)
    }

    /// The potential `V = ¼ Σ e_k²` (eq. 8, m⁴) at `x`: a float for `(n, d)`,
    /// `(batch,)` for `(batch, n, d)`.
    fn potential<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<Py<PyAny>> {
        let a = floats(x)?;
        let s = Stack::of("x", a.shape(), self.n(), &DIMS)?;
        let mut out = Vec::with_capacity(s.batch);
        let x = values(&a)?;
        for k in 0..s.batch {
            let row = row(x, k, s.n * s.d)?;
            let v = each_tier!(FormationT, &self.inner, f => match s.d {
                2 => f.potential(points::<2>(row)?),
                _ => f.potential(points::<3>(row)?),
            })
            .map_err(|e| lib_at("x", s.batched.then_some(k), e))?;
            out.push(v);
        }
        if s.batched {
            Ok(array(py, &[s.batch], out)?.into_any().unbind())
        } else {
            Ok(out[0].into_pyobject(py)?.into_any().unbind())
        }
    }

    fn __repr__(&self) -> String {
        let m = each_tier!(FormationT, &self.inner, f => f.graph().edge_count());
        format!("Formation(n={}, edges={m})", self.n())
    }
}

/// Gains from a scalar (every edge) or one per edge: `None` for a scalar.
fn gains(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<(f64, Option<Vec<f64>>)> {
    let a = floats(obj)?;
    let v = values(&a)?;
    match a.shape() {
        [] => Ok((v[0], None)),
        [_] => Ok((0.0, Some(v.to_vec()))),
        s => Err(arg(
            name,
            format_args!(
                "must be a scalar or one value per edge, got shape {}",
                Shape(s)
            ),
        )),
    }
}

/// Law (6) on each configuration of the stack `x` (flat, `rows` of `n`
/// agents in `D` coordinates), or law (9) with its state advanced row
/// after row, into `out`.
fn rows<L: FormationLaw<f64, D>, const D: usize>(
    law: &L,
    state: &mut L::State,
    (x, v): (&[f64], Option<&[f64]>),
    s: Stack,
    out: &mut [f64],
) -> PyResult<()> {
    let per = s.n * D;
    for k in 0..s.batch {
        let xk: &[SVector<f64, D>] = points(row(x, k, per)?)?;
        let input = match v {
            Some(v) => LawInput::with_velocities(xk, points(row(v, k, per)?)?),
            None => LawInput::positions(xk),
        };
        law.compute(state, input, points_mut(row_mut(out, k, per)?)?)
            .map_err(|e| lib_at("x", s.batched.then_some(k), e))?;
    }
    Ok(())
}

/// The gradient law (6): `u_i = -Σ_j δ_k e_k z_ij` (m/s), `δ` in
/// 1/(m²·s). A leader's entry is the law's output for it, which the
/// caller does not apply (the leader is moved from outside).
#[pyclass(module = "hitl_formation", frozen)]
pub(crate) struct GradientLaw {
    pub(crate) inner: Law6T,
}

#[pymethods]
impl GradientLaw {
    /// Law (6) on `formation` with gain `delta` (a scalar or one per edge,
    /// 1/(m²·s)) and the agents `leaders` held still.
    #[new]
    #[pyo3(signature = (formation, delta, leaders = Vec::new()))]
    fn new(
        py: Python<'_>,
        formation: &Bound<'_, Formation>,
        delta: &Bound<'_, PyAny>,
        leaders: Vec<usize>,
    ) -> PyResult<Self> {
        let (d, per_edge) = gains("delta", delta)?;
        let inner = map_tier!(py, FormationT => Law6T, &formation.get().inner, f => {
            let f = (**f).clone();
            match &per_edge {
                None => Lib6::uniform(f, d),
                Some(p) => Lib6::try_new(f, p),
            }
            .and_then(|l| l.with_leaders(&leaders))
        })?;
        Ok(Self {
            inner: inner.map_err(lib)?,
        })
    }

    /// The law's output `u` (m/s) at positions `x` (m): `(n, d)` or
    /// `(batch, n, d)` in, the same shape out, one call for the stack.
    fn compute<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let a = floats(x)?;
        let n = each_tier!(Law6T, &self.inner, l => FormationLaw::<f64, 3>::agent_count(&**l));
        let s = Stack::of("x", a.shape(), n, &DIMS)?;
        let x = values(&a)?;
        let mut out = vec![0.0; x.len()];
        py.detach(|| {
            each_tier!(Law6T, &self.inner, l => match s.d {
                2 => rows::<_, 2>(&**l, &mut (), (x, None), s, &mut out),
                _ => rows::<_, 3>(&**l, &mut (), (x, None), s, &mut out),
            })
        })?;
        array(py, a.shape(), out)
    }

    /// The number of agents `n`.
    #[getter]
    fn n(&self) -> usize {
        each_tier!(Law6T, &self.inner, l => FormationLaw::<f64, 3>::agent_count(&**l))
    }
}

impl GradientLaw {
    /// The law, if it is in the small tier.
    pub(crate) fn small(&self) -> Option<Lib6<f64, 16, 64>> {
        match &self.inner {
            Law6T::S(l) => Some((**l).clone()),
            _ => None,
        }
    }
}

/// The memory of a law (9) between calls: the derivative filter's per
/// edge (`rate="filtered"`) and the solver's scratch. Made for one law and
/// one dimension by its first `compute`.
#[pyclass(module = "hitl_formation")]
pub(crate) struct LawState {
    inner: Option<Box<dyn Any + Send + Sync>>,
}

#[pymethods]
impl LawState {
    /// A fresh state (filters un-primed).
    #[new]
    fn new() -> Self {
        Self { inner: None }
    }

    /// Forgets everything (filters un-primed again).
    fn reset(&mut self) {
        self.inner = None;
    }
}

impl LawState {
    /// The library's state of a law (9) of capacities `N`, `E` in `D`
    /// dimensions, made on first use.
    fn get<const D: usize, const N: usize, const E: usize>(
        &mut self,
        py: Python<'_>,
    ) -> PyResult<&mut ModifiedState<f64, D, N, E>> {
        if self.inner.is_none() {
            self.inner = Some(build(py, || {
                Box::new(ModifiedState::<f64, D, N, E>::new()) as Box<dyn Any + Send + Sync>
            })?);
        }
        self.inner
            .as_mut()
            .and_then(|b| b.downcast_mut())
            .ok_or_else(|| {
                arg(
                    "state",
                    "belongs to a law of another size or dimension: use a fresh LawState",
                )
            })
    }
}

/// The rate source of law (9) named `rate`.
fn rate_source(
    rate: &str,
    period: Option<f64>,
    cutoff: Option<f64>,
    allow_unstable: bool,
) -> PyResult<RateSource<f64>> {
    match (rate, period) {
        ("measured", _) => Ok(RateSource::Measured),
        ("exact", _) => Ok(RateSource::Exact(ExactSolver::default())),
        ("filtered", Some(t)) => {
            let f = match cutoff {
                Some(w) => DifferenceFilter::try_new(t, w),
                None => DifferenceFilter::raw(t),
            }
            .map_err(lib)?;
            Ok(RateSource::Filtered(if allow_unstable {
                f.allow_unstable()
            } else {
                f
            }))
        }
        ("filtered", None) => Err(arg(
            "period",
            "is needed by rate=\"filtered\" (the sample period, s)",
        )),
        (other, _) => Err(arg(
            "rate",
            format_args!("must be \"filtered\", \"measured\" or \"exact\", got {other:?}"),
        )),
    }
}

/// The modified law (9): `u_i = -Σ_j (δ_k e_k + η_k ė_k) z_ij` (m/s), `δ`
/// in 1/(m²·s), `η` in 1/m², `ė` measured, filtered or exact.
#[pyclass(module = "hitl_formation", frozen)]
pub(crate) struct ModifiedLaw {
    pub(crate) inner: Law9T,
}

#[pymethods]
impl ModifiedLaw {
    /// Law (9) on `formation` with gains `delta` and `eta` (scalars or one
    /// per edge). `rate`: `"filtered"` (a backward difference of `e` at
    /// `period` s, low-passed at `cutoff` rad/s, raw without), `"measured"`
    /// (from the velocities given to `compute`) or `"exact"` (the closed
    /// loop of single integrators, solved). A filtered law whose sampled
    /// loop is unstable is refused unless `allow_unstable`.
    #[new]
    #[pyo3(signature = (formation, delta, eta, rate = "filtered", period = None, cutoff = None, leaders = Vec::new(), allow_unstable = false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        formation: &Bound<'_, Formation>,
        delta: &Bound<'_, PyAny>,
        eta: &Bound<'_, PyAny>,
        rate: &str,
        period: Option<f64>,
        cutoff: Option<f64>,
        leaders: Vec<usize>,
        allow_unstable: bool,
    ) -> PyResult<Self> {
        let source = rate_source(rate, period, cutoff, allow_unstable)?;
        let (d, d_edges) = gains("delta", delta)?;
        let (h, h_edges) = gains("eta", eta)?;
        if let FormationT::L(f) = &formation.get().inner {
            return Err(arg(
                "formation",
                format_args!(
                    "has {} agents and {} edges: law (9) holds at most {} and {} here (its certificate works on E × E matrices)",
                    f.graph().agent_count(),
                    f.graph().edge_count(),
                    crate::tier::TIERS[1].0,
                    crate::tier::TIERS[1].1
                ),
            ));
        }
        let inner = map_tier!(py, FormationT => Law9T, &formation.get().inner, f => {
            let f = (**f).clone();
            let m = f.graph().edge_count();
            match (&d_edges, &h_edges) {
                (None, None) => Lib9::uniform(f, d, h, source),
                _ => {
                    let dv = d_edges.clone().unwrap_or_else(|| vec![d; m]);
                    let hv = h_edges.clone().unwrap_or_else(|| vec![h; m]);
                    Lib9::try_new(f, &dv, &hv, source)
                }
            }
            .and_then(|l| l.with_leaders(&leaders))
        })?;
        Ok(Self {
            inner: inner.map_err(lib)?,
        })
    }

    /// The law's output `u` (m/s) at positions `x` (m), with velocities
    /// `v` (m/s, same shape; needed by `rate="measured"`): `(n, d)` or
    /// `(batch, n, d)` in, the same shape out. The rows of a stack are
    /// consecutive samples: the state (a fresh one if `None`) advances
    /// from row to row.
    #[pyo3(signature = (x, v = None, state = None))]
    fn compute<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        v: Option<&Bound<'py, PyAny>>,
        state: Option<&Bound<'py, LawState>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let a = floats(x)?;
        let s = Stack::of("x", a.shape(), self.n(), &DIMS)?;
        let va = v.map(floats).transpose()?;
        if let Some(va) = &va
            && va.shape() != a.shape()
        {
            return Err(arg(
                "v",
                format_args!(
                    "must have the shape of x, {}, got {}",
                    Shape(a.shape()),
                    Shape(va.shape())
                ),
            ));
        }
        let x = values(&a)?;
        let v = va.as_ref().map(values).transpose()?;
        let mut fresh = LawState::new();
        let mut held = state.map(|s| s.borrow_mut());
        let st = match held.as_mut() {
            Some(h) => &mut **h,
            None => &mut fresh,
        };
        let mut out = vec![0.0; x.len()];
        each_tier!(Law9T, &self.inner, l => match s.d {
            2 => rows::<_, 2>(&**l, st.get(py)?, (x, v), s, &mut out),
            _ => rows::<_, 3>(&**l, st.get(py)?, (x, v), s, &mut out),
        })?;
        array(py, a.shape(), out)
    }

    /// The number of agents `n`.
    #[getter]
    fn n(&self) -> usize {
        each_tier!(Law9T, &self.inner, l => FormationLaw::<f64, 3>::agent_count(&**l))
    }
}
