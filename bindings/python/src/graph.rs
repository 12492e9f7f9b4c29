//! Sensing graphs and frameworks with their rigidity (paper §II).

use hitl_formation::framework::{
    Framework as LibFramework, PebbleReport, RigidityReport, generic_rigidity, pebble_game_2d,
};
use hitl_formation::graph::Graph as LibGraph;
use numpy::PyArrayDyn;
use numpy::PyUntypedArrayMethods;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{Shape, Stack, array, floats, points, values};
use crate::error::{arg, lib};
use crate::tier::{Tier, each_tier, in_tier, tiered};

type GraphOf<const N: usize, const E: usize> = LibGraph<N, E>;
tiered!(
    /// A library graph in its capacity tier.
    #[derive(Clone)]
    GraphT = GraphOf
);

/// The largest `D·n` of a framework whose rigidity is computed: its
/// workspace is `(D n)²` floats (72 MiB at the limit) and its cost
/// `O((D n)³)`.
const MAX_RIGIDITY_COLUMNS: usize = 3072;

/// Dimensions of positions the package takes.
pub(crate) const DIMS: [usize; 2] = [2, 3];

/// A graph built by `$body`, where `$g` names the library's graph type of
/// the tier of `$n` agents and `$m` edges.
macro_rules! graph {
    ($py:expr, $n:expr, $m:expr, |$g:ident| $body:expr) => {{
        let tier = Tier::of($n, $m)?;
        let g = in_tier!($py, tier, GraphT, <N, E> => {
            type $g = LibGraph<N, E>;
            $body
        })?;
        g.map(|inner| Graph { inner }).map_err(lib)
    }};
}

impl GraphT {
    /// The number of agents `n`.
    pub(crate) fn agent_count(&self) -> usize {
        each_tier!(GraphT, self, g => g.agent_count())
    }

    /// The edges `(i, j)` in label order.
    pub(crate) fn edge_list(&self) -> Vec<(usize, usize)> {
        each_tier!(GraphT, self, g => g.edges().iter().map(|e| (e.i, e.j)).collect())
    }
}

/// An undirected sensing graph: agents `0..n`, edges `k = (i, j)` with
/// `i < j` labelled in the order given. No self-loops, no duplicates.
#[pyclass(module = "hitl_formation", frozen)]
pub(crate) struct Graph {
    pub(crate) inner: GraphT,
}

#[pymethods]
impl Graph {
    /// A graph of `n` agents with `edges` (pairs of agent indices).
    #[new]
    fn new(py: Python<'_>, n: usize, edges: Vec<(usize, usize)>) -> PyResult<Self> {
        graph!(py, n, edges.len(), |G| G::from_edges(n, &edges))
    }

    /// The complete graph `K_n`.
    #[staticmethod]
    fn complete(py: Python<'_>, n: usize) -> PyResult<Self> {
        graph!(py, n, n * n.saturating_sub(1) / 2, |G| G::complete(n))
    }

    /// The complete bipartite graph `K_{a,b}`.
    #[staticmethod]
    fn complete_bipartite(py: Python<'_>, a: usize, b: usize) -> PyResult<Self> {
        graph!(py, a + b, a * b, |G| G::complete_bipartite(a, b))
    }

    /// The cycle `C_n` (flexible for `n >= 4`).
    #[staticmethod]
    fn cycle(py: Python<'_>, n: usize) -> PyResult<Self> {
        graph!(py, n, n, |G| G::cycle(n))
    }

    /// The triangle `K_3`.
    #[staticmethod]
    fn triangle(py: Python<'_>) -> PyResult<Self> {
        graph!(py, 3, 3, |G| G::triangle())
    }

    /// The tetrahedron `K_4`.
    #[staticmethod]
    fn tetrahedron(py: Python<'_>) -> PyResult<Self> {
        graph!(py, 4, 6, |G| G::tetrahedron())
    }

    /// The square `0-1-2-3-0` with the diagonal `(0, 2)`.
    #[staticmethod]
    fn square_with_diagonal(py: Python<'_>) -> PyResult<Self> {
        graph!(py, 4, 5, |G| G::square_with_diagonal())
    }

    /// The triangulated strip: agent `i` joined to `i-1` and `i-2`
    /// (`2n - 3` edges, minimally rigid in the plane).
    #[staticmethod]
    fn triangulated_strip(py: Python<'_>, n: usize) -> PyResult<Self> {
        graph!(py, n, (2 * n).saturating_sub(3), |G| G::triangulated_strip(
            n
        ))
    }

    /// The tetrahedral strip: agent `i` joined to `i-1`, `i-2` and `i-3`
    /// (`3n - 6` edges, minimally rigid in space).
    #[staticmethod]
    fn tetrahedral_strip(py: Python<'_>, n: usize) -> PyResult<Self> {
        graph!(py, n, (3 * n).saturating_sub(6), |G| G::tetrahedral_strip(
            n
        ))
    }

    /// The number of agents `n`.
    #[getter]
    fn n(&self) -> usize {
        self.inner.agent_count()
    }

    /// The number of edges `|E|`.
    #[getter]
    fn edge_count(&self) -> usize {
        each_tier!(GraphT, &self.inner, g => g.edge_count())
    }

    /// The edges as an `(|E|, 2)` int64 array, row `k` = `(i, j)`, `i < j`.
    #[getter]
    fn edges<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<i64>>> {
        let list = self.inner.edge_list();
        let flat = list
            .iter()
            .flat_map(|&(i, j)| [i as i64, j as i64])
            .collect();
        let a = Array2::from_shape_vec((list.len(), 2), flat).map_err(|e| arg("edges", e))?;
        Ok(a.into_pyarray(py))
    }

    /// The number of neighbours of agent `i` (0 when there is no agent `i`).
    fn degree(&self, i: usize) -> usize {
        each_tier!(GraphT, &self.inner, g => g.degree(i))
    }

    /// Whether every agent is reachable from every other.
    fn is_connected(&self) -> bool {
        each_tier!(GraphT, &self.inner, g => g.is_connected())
    }

    /// Generic rigidity in the plane by the (2,3) pebble game (Laman): a
    /// dict of `independent`, `redundant` (edge counts), `rigid` and
    /// `minimally_rigid`.
    fn pebble_game<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = crate::tier::build(
            py,
            || each_tier!(GraphT, &self.inner, g => pebble_game_2d(g)),
        )?;
        pebble_dict(py, &r)
    }

    /// Generic rigidity in `R^dim` from the rank of the rigidity matrix at
    /// seeded random positions (`tol` relative to `sigma_max`): the dict of
    /// `Framework.rigidity`.
    #[pyo3(signature = (dim = 3, seed = 1, tol = 1e-9))]
    fn generic_rigidity<'py>(
        &self,
        py: Python<'py>,
        dim: usize,
        seed: u64,
        tol: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = self.inner.agent_count();
        check_rigidity_size(n, dim)?;
        let mut ws = vec![0.0; (dim * n) * (dim * n)];
        let r = each_tier!(GraphT, &self.inner, g => match dim {
            2 => generic_rigidity::<2, _, _>(g, seed, tol, &mut ws),
            3 => generic_rigidity::<3, _, _>(g, seed, tol, &mut ws),
            _ => return Err(arg("dim", format_args!("must be 2 or 3, got {dim}"))),
        })
        .map_err(lib)?;
        rigidity_dict(py, &r)
    }

    fn __repr__(&self) -> String {
        format!("Graph(n={}, edges={})", self.n(), self.edge_count())
    }
}

/// The rigidity computations refuse frameworks whose workspace would not
/// be reasonable to allocate.
fn check_rigidity_size(n: usize, d: usize) -> PyResult<()> {
    if d * n > MAX_RIGIDITY_COLUMNS {
        return Err(arg(
            "graph",
            format_args!(
                "has D·n = {} columns in its rigidity matrix, rigidity is computed up to {MAX_RIGIDITY_COLUMNS}",
                d * n
            ),
        ));
    }
    Ok(())
}

fn pebble_dict<'py>(py: Python<'py>, r: &PebbleReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("independent", r.independent)?;
    d.set_item("redundant", r.redundant)?;
    d.set_item("rigid", r.rigid)?;
    d.set_item("minimally_rigid", r.minimally_rigid)?;
    Ok(d)
}

fn rigidity_dict<'py>(py: Python<'py>, r: &RigidityReport<f64>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("rank", r.rank)?;
    d.set_item("full_rank", r.full_rank)?;
    d.set_item("rigid", r.infinitesimally_rigid)?;
    d.set_item("minimally_rigid", r.minimally_rigid)?;
    d.set_item("margin", r.margin)?;
    d.set_item("lambda_max", r.lambda_max)?;
    Ok(d)
}

/// A framework `(G, x)`: a graph with a position per agent (m), in the
/// plane (`x` of shape `(n, 2)`) or in space (`(n, 3)`).
#[pyclass(module = "hitl_formation", frozen)]
pub(crate) struct Framework {
    graph: Py<Graph>,
    x: Vec<f64>,
    d: usize,
}

#[pymethods]
impl Framework {
    /// The framework of `graph` at positions `x` (m).
    #[new]
    fn new(graph: Bound<'_, Graph>, x: &Bound<'_, PyAny>) -> PyResult<Self> {
        let a = floats(x)?;
        let s = Stack::of("x", a.shape(), graph.get().inner.agent_count(), &DIMS)?;
        if s.batched {
            return Err(arg(
                "x",
                format_args!(
                    "must be one configuration (n, d), got shape {}",
                    Shape(a.shape())
                ),
            ));
        }
        let fw = Self {
            graph: graph.unbind(),
            x: values(&a)?.to_vec(),
            d: s.d,
        };
        fw.with(x.py(), |f| f.check())?;
        Ok(fw)
    }

    /// The rigidity matrix `R(x)`, `(|E|, D n)` (m): row `k` holds `z_k` in
    /// agent `i`'s columns and `-z_k` in agent `j`'s.
    fn rigidity_matrix<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (m, cols) = (self.edge_count(py), self.d * self.n(py));
        let mut out = vec![0.0; m * cols];
        self.with(py, |f| f.rigidity_matrix(&mut out))?;
        array(py, &[m, cols], out)
    }

    /// The edge vectors `z_k = x_i - x_j`, `(|E|, D)` (m).
    fn edge_vectors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let m = self.edge_count(py);
        let mut out = vec![0.0; m * self.d];
        self.with(py, |f| f.edge_vectors(&mut out))?;
        array(py, &[m, self.d], out)
    }

    /// Infinitesimal rigidity from the singular values of `R(x)`, `sigma`
    /// counting as non-zero above `tol * sigma_max` (default: the rounding
    /// floor `max(|E|, D n) * eps`): a dict of `rank`, `full_rank`
    /// (`D n - D(D+1)/2`), `rigid`, `minimally_rigid`, `margin` (the
    /// rigidity eigenvalue of `RᵀR`, m²) and `lambda_max` (m²).
    #[pyo3(signature = (tol = None))]
    fn rigidity<'py>(&self, py: Python<'py>, tol: Option<f64>) -> PyResult<Bound<'py, PyDict>> {
        check_rigidity_size(self.n(py), self.d)?;
        let r = self.with(py, |f| f.rigidity(tol))?;
        rigidity_dict(py, &r)
    }

    /// The rank of `R(x)` at `tol` (see `rigidity`).
    #[pyo3(signature = (tol = None))]
    fn rank(&self, py: Python<'_>, tol: Option<f64>) -> PyResult<usize> {
        check_rigidity_size(self.n(py), self.d)?;
        Ok(self.with(py, |f| f.rigidity(tol))?.rank)
    }

    /// The graph.
    #[getter]
    fn graph(&self, py: Python<'_>) -> Py<Graph> {
        self.graph.clone_ref(py)
    }

    /// The dimension `D` of the positions.
    #[getter]
    fn dim(&self) -> usize {
        self.d
    }
}

impl Framework {
    fn n(&self, py: Python<'_>) -> usize {
        self.graph.bind(py).get().inner.agent_count()
    }

    fn edge_count(&self, py: Python<'_>) -> usize {
        self.graph.bind(py).get().edge_count()
    }

    /// `f` on the library's framework of the tier and dimension at hand.
    fn with<R>(
        &self,
        py: Python<'_>,
        f: impl FnOnce(&dyn AnyFramework) -> PyResult<R>,
    ) -> PyResult<R> {
        let g = self.graph.bind(py).get();
        each_tier!(GraphT, &g.inner, g => match self.d {
            2 => f(&Fw::<2, _, _> { g, x: points::<2>(&self.x)? }),
            _ => f(&Fw::<3, _, _> { g, x: points::<3>(&self.x)? }),
        })
    }
}

/// What the methods of [`Framework`] ask of the library's framework, for
/// every tier and dimension.
trait AnyFramework {
    fn check(&self) -> PyResult<()>;
    fn rigidity_matrix(&self, out: &mut [f64]) -> PyResult<()>;
    fn edge_vectors(&self, out: &mut [f64]) -> PyResult<()>;
    fn rigidity(&self, tol: Option<f64>) -> PyResult<RigidityReport<f64>>;
}

struct Fw<'a, const D: usize, const N: usize, const E: usize> {
    g: &'a LibGraph<N, E>,
    x: &'a [nalgebra::SVector<f64, D>],
}

impl<const D: usize, const N: usize, const E: usize> Fw<'_, D, N, E> {
    fn lib(&self) -> PyResult<LibFramework<'_, f64, D, N, E>> {
        LibFramework::try_new(self.g, self.x).map_err(lib)
    }
}

impl<const D: usize, const N: usize, const E: usize> AnyFramework for Fw<'_, D, N, E> {
    fn check(&self) -> PyResult<()> {
        self.lib().map(|_| ())
    }

    fn rigidity_matrix(&self, out: &mut [f64]) -> PyResult<()> {
        self.lib()?.rigidity_matrix(out).map_err(lib)
    }

    fn edge_vectors(&self, out: &mut [f64]) -> PyResult<()> {
        for (o, z) in out.chunks_exact_mut(D).zip(self.lib()?.edge_vectors()) {
            o.copy_from_slice(z.as_slice());
        }
        Ok(())
    }

    fn rigidity(&self, tol: Option<f64>) -> PyResult<RigidityReport<f64>> {
        let f = self.lib()?;
        Ok(f.rigidity_report(tol.unwrap_or_else(|| f.default_tol())))
    }
}
