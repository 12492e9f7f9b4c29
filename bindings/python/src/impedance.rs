//! The impedance law (13) of the master, on sequences of samples.

use hitl_formation::impedance::{Impedance as LibImpedance, ImpedanceState as LibState};
use nalgebra::Matrix3;
use numpy::{PyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{Shape, array, floats, mat3_or_diag, points, rows, values, vec3, vec3s};
use crate::error::{arg, lib};

/// The impedance law (13) in discrete time: `F = M ë + D ė + K e` (N) of
/// the error `e = x_m - x_h` (m), saturated, mapped to master torques
/// `τ = Jᵀ F (+ g)` (N·m).
#[pyclass(module = "hitl_formation", frozen, from_py_object)]
#[derive(Clone)]
pub(crate) struct Impedance {
    pub(crate) inner: LibImpedance<f64>,
}

/// The memory of the impedance law: its filters, last torque and latched
/// fault.
#[pyclass(module = "hitl_formation")]
pub(crate) struct ImpedanceState {
    inner: LibState<f64>,
}

#[pymethods]
impl ImpedanceState {
    /// A fresh state.
    #[new]
    fn new() -> Self {
        Self {
            inner: LibState::new(),
        }
    }

    /// Clears the filters and a latched fault.
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// The latched fault, if any, as the library words it.
    #[getter]
    fn fault(&self) -> Option<String> {
        self.inner.fault().map(|f| f.to_string())
    }
}

#[pymethods]
impl Impedance {
    /// The law at sample `period` (s) with filter `cutoff` (rad/s); `mass`
    /// (kg), `damping` (N·s/m), `stiffness` (N/m): scalars, diagonals `(3,)`
    /// or `(3, 3)`; `force_limit` (N), `torque_limits` (N·m, `(3,)`),
    /// `torque_rate_limit` (N·m/s, `(3,)`).
    #[new]
    #[pyo3(signature = (period, cutoff, *, mass = None, damping = None, stiffness = None, force_limit = None, torque_limits = None, torque_rate_limit = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        period: f64,
        cutoff: f64,
        mass: Option<&Bound<'_, PyAny>>,
        damping: Option<&Bound<'_, PyAny>>,
        stiffness: Option<&Bound<'_, PyAny>>,
        force_limit: Option<f64>,
        torque_limits: Option<&Bound<'_, PyAny>>,
        torque_rate_limit: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let m = |o: Option<&Bound<'_, PyAny>>, name| {
            o.map_or(Ok(Matrix3::zeros()), |o| mat3_or_diag(name, o))
        };
        let mut b = LibImpedance::builder(period, cutoff)
            .mass(m(mass, "mass")?)
            .damping(m(damping, "damping")?)
            .stiffness(m(stiffness, "stiffness")?);
        if let Some(f) = force_limit {
            b = b.force_limit(f);
        }
        if let Some(t) = torque_limits {
            b = b.torque_limits(vec3("torque_limits", t)?);
        }
        if let Some(r) = torque_rate_limit {
            b = b.torque_rate_limit(vec3("torque_rate_limit", r)?);
        }
        Ok(Self {
            inner: b.build().map_err(lib)?,
        })
    }

    /// The force `F` (N) for the errors `e` (m): `(3,)`, or `(T, 3)` for
    /// consecutive samples, advancing `state`.
    fn update<'py>(
        &self,
        py: Python<'py>,
        state: &mut ImpedanceState,
        e: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let a = floats(e)?;
        let (batch, es) = vec3s("e", &a)?;
        let out = es
            .iter()
            .flat_map(|e| <[f64; 3]>::from(self.inner.update(&mut state.inner, e).force))
            .collect();
        array(py, &batch.map_or(vec![3], |t| vec![t, 3]), out)
    }

    /// Law (13) with the torque mapping for errors `e` (m, `(T, 3)`) and
    /// master Jacobians `jacobian` (`(3, 3)` for all samples or
    /// `(T, 3, 3)`), with gravity torques `gravity` (N·m, `(T, 3)`) if
    /// given: a dict of `force` (N) and `torque` (N·m), `(T, 3)`, and per
    /// sample `saturated` (the force limit was active) and `faulted`.
    #[pyo3(signature = (state, e, jacobian, gravity = None))]
    fn step<'py>(
        &self,
        py: Python<'py>,
        state: &mut ImpedanceState,
        e: &Bound<'py, PyAny>,
        jacobian: &Bound<'py, PyAny>,
        gravity: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let ea = floats(e)?;
        let (_, es) = vec3s("e", &ea)?;
        let t = es.len();
        let ja = floats(jacobian)?;
        let jv = values(&ja)?;
        let jacobians: Vec<Matrix3<f64>> = match ja.shape() {
            [3, 3] => vec![Matrix3::from_row_slice(jv); t],
            [k, 3, 3] if *k == t => jv.chunks_exact(9).map(Matrix3::from_row_slice).collect(),
            s => {
                return Err(arg(
                    "jacobian",
                    format_args!("must have shape (3, 3) or ({t}, 3, 3), got {}", Shape(s)),
                ));
            }
        };
        let ga = gravity.map(floats).transpose()?;
        let gs = match &ga {
            Some(g) if g.shape() == [t, 3] => Some(points::<3>(values(g)?)?),
            Some(g) => {
                return Err(arg(
                    "gravity",
                    format_args!("must have shape ({t}, 3), got {}", Shape(g.shape())),
                ));
            }
            None => None,
        };
        let (mut force, mut torque) = (Vec::with_capacity(3 * t), Vec::with_capacity(3 * t));
        let (mut saturated, mut faulted) = (Vec::with_capacity(t), Vec::with_capacity(t));
        for (k, (e, j)) in es.iter().zip(&jacobians).enumerate() {
            let o = self.inner.step(&mut state.inner, e, j, gs.map(|g| &g[k]));
            force.extend_from_slice(o.force.as_slice());
            torque.extend_from_slice(o.torque.as_slice());
            saturated.push(o.status.force_saturated);
            faulted.push(o.status.fault.is_some());
        }
        let d = PyDict::new(py);
        d.set_item("force", array(py, &[t, 3], force)?)?;
        d.set_item("torque", array(py, &[t, 3], torque)?)?;
        d.set_item("saturated", numpy::PyArray1::from_vec(py, saturated))?;
        d.set_item("faulted", numpy::PyArray1::from_vec(py, faulted))?;
        Ok(d)
    }

    /// The feed-through `∂F/∂e = K + γ D + γ² M` (N/m) of one sample,
    /// `(3, 3)`.
    fn feedthrough<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        array(py, &[3, 3], rows(&self.inner.feedthrough()).to_vec())
    }

    /// The sample period (s).
    #[getter]
    fn period(&self) -> f64 {
        self.inner.period()
    }
}
