//! numpy arrays in and out: float64, C order, shapes checked with the
//! parameter's name. Inputs that are not C-contiguous float64 arrays (lists,
//! float32, strided views) are converted once by numpy.

use nalgebra::{Matrix3, SVector, Vector3};
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::error::arg;

/// `obj` as a C-contiguous float64 array (converted by numpy if needed).
pub(crate) fn floats<'py>(obj: &Bound<'py, PyAny>) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'py, f64>>()
        && a.is_c_contiguous()
    {
        return Ok(a);
    }
    let numpy = obj.py().import("numpy")?;
    let c = numpy.call_method1("require", (obj, "float64", "C"))?;
    Ok(c.extract::<PyReadonlyArrayDyn<'py, f64>>()?)
}

/// The values of a C-contiguous array, in C order.
pub(crate) fn values<'a>(a: &'a PyReadonlyArrayDyn<'_, f64>) -> PyResult<&'a [f64]> {
    a.as_slice().map_err(|e| arg("array", e))
}

/// Row `k` of a flat buffer of rows of `per` values (empty rows for
/// `per = 0`, where `chunks_exact` would panic).
pub(crate) fn row(flat: &[f64], k: usize, per: usize) -> PyResult<&[f64]> {
    flat.get(k * per..(k + 1) * per)
        .ok_or_else(|| arg("array", format_args!("has no row {k}")))
}

/// [`row`] of an output buffer.
pub(crate) fn row_mut(flat: &mut [f64], k: usize, per: usize) -> PyResult<&mut [f64]> {
    flat.get_mut(k * per..(k + 1) * per)
        .ok_or_else(|| arg("output", format_args!("has no row {k}")))
}

/// A flat buffer of `D`-vectors as a slice of them, without copying.
pub(crate) fn points<const D: usize>(flat: &[f64]) -> PyResult<&[SVector<f64, D>]> {
    bytemuck::try_cast_slice(flat).map_err(|e| arg("array", format_args!("{e:?}")))
}

/// [`points`] for an output buffer.
pub(crate) fn points_mut<const D: usize>(flat: &mut [f64]) -> PyResult<&mut [SVector<f64, D>]> {
    bytemuck::try_cast_slice_mut(flat).map_err(|e| arg("array", format_args!("{e:?}")))
}

/// A float64 array for Python.
pub(crate) type Array<'py> = Bound<'py, PyArrayDyn<f64>>;

/// A new float64 array of `shape` holding `data` (C order), without copying.
pub(crate) fn array<'py>(
    py: Python<'py>,
    shape: &[usize],
    data: Vec<f64>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let a = ArrayD::from_shape_vec(IxDyn(shape), data).map_err(|e| arg("output", e))?;
    Ok(a.into_pyarray(py))
}

/// The shape of a stack of per-agent vectors: `(n, d)` or `(batch, n, d)`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Stack {
    /// Configurations in the stack (1 for a 2-D array).
    pub(crate) batch: usize,
    /// Agents per configuration.
    pub(crate) n: usize,
    /// Coordinates per agent.
    pub(crate) d: usize,
    /// The input had a batch axis.
    pub(crate) batched: bool,
}

impl Stack {
    /// Reads `(n, d)` or `(batch, n, d)` from `shape`, with `n` agents and
    /// `d` in `dims`; `name` is the parameter the error names.
    pub(crate) fn of(name: &str, shape: &[usize], n: usize, dims: &[usize]) -> PyResult<Self> {
        let (batch, rows, d, batched) = match *shape {
            [rows, d] => (1, rows, d, false),
            [batch, rows, d] => (batch, rows, d, true),
            _ => {
                return Err(arg(
                    name,
                    format_args!(
                        "must be (n, d) or (batch, n, d), got shape {}",
                        Shape(shape)
                    ),
                ));
            }
        };
        if rows != n || !dims.contains(&d) {
            return Err(arg(
                name,
                format_args!(
                    "must have n = {n} rows of d = {} coordinates, got shape {}",
                    dims.iter()
                        .map(usize::to_string)
                        .collect::<Vec<_>>()
                        .join(" or "),
                    Shape(shape)
                ),
            ));
        }
        Ok(Self {
            batch,
            n,
            d,
            batched,
        })
    }
}

/// A shape as Python writes it: `(5, 3)`, `(3,)`, `()`.
pub(crate) struct Shape<'a>(pub(crate) &'a [usize]);

impl core::fmt::Display for Shape<'_> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self.0 {
            [one] => write!(f, "({one},)"),
            s => {
                let inner: Vec<String> = s.iter().map(usize::to_string).collect();
                write!(f, "({})", inner.join(", "))
            }
        }
    }
}

/// A stack of 3-vectors: `(3,)` (one, `None` returned as the batch) or
/// `(m, 3)`.
pub(crate) fn vec3s(
    name: &str,
    a: &PyReadonlyArrayDyn<'_, f64>,
) -> PyResult<(Option<usize>, Vec<Vector3<f64>>)> {
    let v = values(a)?;
    let batch = match *a.shape() {
        [3] => None,
        [m, 3] => Some(m),
        ref s => {
            return Err(arg(
                name,
                format_args!("must have shape (3,) or (m, 3), got {}", Shape(s)),
            ));
        }
    };
    Ok((batch, points::<3>(v)?.to_vec()))
}

/// One 3-vector from a `(3,)` array-like.
pub(crate) fn vec3(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vector3<f64>> {
    let a = floats(obj)?;
    match (a.shape(), values(&a)?) {
        ([3], v) => Ok(Vector3::new(v[0], v[1], v[2])),
        (s, _) => Err(arg(
            name,
            format_args!("must have shape (3,), got {}", Shape(s)),
        )),
    }
}

/// A 3×3 matrix or its diagonal: `(3, 3)`, `(3,)` or a scalar.
pub(crate) fn mat3_or_diag(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Matrix3<f64>> {
    let a = floats(obj)?;
    match (a.shape(), values(&a)?) {
        ([3, 3], v) => Ok(Matrix3::from_row_slice(v)),
        ([3], v) => Ok(Matrix3::from_diagonal(&Vector3::new(v[0], v[1], v[2]))),
        ([], v) => Ok(Matrix3::from_diagonal_element(v[0])),
        (s, _) => Err(arg(
            name,
            format_args!("must be a scalar, (3,) or (3, 3), got shape {}", Shape(s)),
        )),
    }
}

/// The rows of a 3×3 matrix, for numpy (C order).
pub(crate) fn rows(m: &Matrix3<f64>) -> [f64; 9] {
    let t = m.transpose();
    let mut out = [0.0; 9];
    out.copy_from_slice(t.as_slice());
    out
}
