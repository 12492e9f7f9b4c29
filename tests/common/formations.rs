//! Formation cases: the random rigid cases of the property tests and the
//! fixed formations of the example-based tests.

use super::{t, to64, v2};
use hitl_formation::{Real, formation::Formation, graph::Graph};
use nalgebra::{Rotation3, SMatrix, SVector, Vector2, Vector3};
use proptest::prelude::*;

/// Agent capacity of the test formations.
pub const NC: usize = 8;
/// Edge capacity of the test formations.
pub const EC: usize = 24;

/// A random test case: `n` agents, positions, reference positions (the
/// shape), per-edge gains, a rotation and a translation.
#[derive(Clone, Debug)]
pub struct Case {
    pub n: usize,
    pub x: Vec<f64>,
    pub v: Vec<f64>,
    pub xref: Vec<f64>,
    pub delta: Vec<f64>,
    pub eta: Vec<f64>,
    pub rot: Vec<f64>,
    pub trans: Vec<f64>,
}

/// Cases in dimension `d`: 2D triangulated strips of 3..=7 agents, 3D
/// tetrahedral strips of 4..=7 agents (both rigid).
pub fn case(d: usize) -> impl Strategy<Value = Case> {
    let lo = if d == 2 { 3 } else { 4 };
    (
        lo..=7usize,
        prop::collection::vec(-2.0..2.0f64, NC * 3),
        prop::collection::vec(-1.0..1.0f64, NC * 3),
        prop::collection::vec(-2.0..2.0f64, NC * 3),
        prop::collection::vec(0.2..3.0f64, EC),
        prop::collection::vec(0.0..2.0f64, EC),
        prop::collection::vec(-3.0..3.0f64, 3),
        prop::collection::vec(-5.0..5.0f64, 3),
    )
        .prop_map(|(n, x, v, xref, delta, eta, rot, trans)| Case {
            n,
            x,
            v,
            xref,
            delta,
            eta,
            rot,
            trans,
        })
        // `Formation` refuses a reference with a collinear triangle (to the
        // rounding of the type): such draws are no shape to test against.
        .prop_filter("a reference with no collinear triangle", move |c| {
            if d == 2 {
                proper::<2>(c)
            } else {
                proper::<3>(c)
            }
        })
}

/// The case's reference is accepted in both float types.
fn proper<const D: usize>(c: &Case) -> bool {
    let g = graph::<D>(c.n);
    Formation::<f32, NC, EC>::from_reference(g.clone(), &points::<f32, D>(&c.xref, c.n)).is_ok()
        && Formation::<f64, NC, EC>::from_reference(g, &points::<f64, D>(&c.xref, c.n)).is_ok()
}

/// The rigid test graph of `n` agents in dimension `D`.
pub fn graph<const D: usize>(n: usize) -> Graph<NC, EC> {
    if D == 2 {
        Graph::triangulated_strip(n).unwrap()
    } else {
        Graph::tetrahedral_strip(n).unwrap()
    }
}

/// `n` points of dimension `D` from a flat list.
pub fn points<T: Real, const D: usize>(flat: &[f64], n: usize) -> Vec<SVector<T, D>> {
    (0..n)
        .map(|i| SVector::<T, D>::from_fn(|r, _| T::of_f64(flat[i * 3 + r])))
        .collect()
}

/// A rotation of dimension `D` from 3 parameters (angle in 2D, scaled axis
/// in 3D).
pub fn rotation<const D: usize>(p: &[f64]) -> SMatrix<f64, D, D> {
    if D == 2 {
        let (s, c) = p[0].sin_cos();
        SMatrix::<f64, D, D>::from_fn(|r, k| match (r, k) {
            (0, 0) | (1, 1) => c,
            (0, 1) => -s,
            _ => s,
        })
    } else {
        let q = Rotation3::new(Vector3::new(p[0], p[1], p[2]));
        SMatrix::<f64, D, D>::from_fn(|r, k| q[(r, k)])
    }
}

/// The case's formation: shape from the reference positions.
pub fn formation<T: Real, const D: usize>(c: &Case) -> Formation<T, NC, EC> {
    let xr = points::<T, D>(&c.xref, c.n);
    Formation::from_reference(graph::<D>(c.n), &xr).unwrap()
}

/// `Σ_k δ_k (|z_k|² + d_k²) |z_k|`, a scale for the rounding error of `u`.
pub fn scale<T: Real, const D: usize>(
    f: &Formation<T, NC, EC>,
    delta: &[f64],
    x: &[SVector<T, D>],
) -> f64 {
    f.graph()
        .edges()
        .iter()
        .enumerate()
        .map(|(k, e)| {
            let z = to64(&x[e.i]) - to64(&x[e.j]);
            let d2 = f.distances_squared()[k].as_f64();
            delta[k] * (z.norm_squared() + d2) * z.norm()
        })
        .sum::<f64>()
        + 1e-30
}

/// The gain-weighted potential `V_δ = ¼ Σ δ_k e_k²` in f64.
pub fn potential_f64<const D: usize>(
    g: &Graph<NC, EC>,
    d2: &[f64],
    delta: &[f64],
    x: &[SVector<f64, D>],
) -> f64 {
    g.edges()
        .iter()
        .enumerate()
        .map(|(k, e)| {
            let ek = (x[e.i] - x[e.j]).norm_squared() - d2[k];
            0.25 * delta[k] * ek * ek
        })
        .sum()
}

/// The equilateral triangle of unit side in 2D, as a formation and its
/// reference positions.
pub fn triangle<T: Real>() -> (Formation<T, 3, 3>, [Vector2<T>; 3]) {
    let h = 3f64.sqrt() / 2.0;
    let x = [v2(0.0, 0.0), v2(1.0, 0.0), v2(0.5, h)];
    let f = Formation::from_reference(Graph::triangle().unwrap(), &x).unwrap();
    (f, x)
}

/// A rigid strip of 8 agents in 2D (a zig-zag of near-equilateral
/// triangles, 13 edges).
pub fn strip<T: Real>() -> (Formation<T, 8, 13>, Vec<Vector2<T>>) {
    let x: Vec<Vector2<T>> = (0..8)
        .map(|i| {
            v2(
                0.5 * i as f64 + 0.03 * (i * i % 5) as f64,
                if i % 2 == 0 { 0.0 } else { 0.9 },
            )
        })
        .collect();
    let f = Formation::from_reference(Graph::triangulated_strip(8).unwrap(), &x).unwrap();
    (f, x)
}

/// A rigid tetrahedral strip of 6 agents in 3D.
pub fn tet_strip<T: Real>() -> (Formation<T, 6, 12>, Vec<Vector3<T>>) {
    let p = [
        [0.0, 0.0, 0.0],
        [1.0, 0.1, 0.0],
        [0.4, 0.9, 0.1],
        [0.5, 0.4, 0.8],
        [1.3, 0.9, 0.7],
        [0.9, 1.2, -0.3],
    ];
    let x: Vec<Vector3<T>> = p
        .iter()
        .map(|q| Vector3::new(t(q[0]), t(q[1]), t(q[2])))
        .collect();
    let f = Formation::from_reference(Graph::tetrahedral_strip(6).unwrap(), &x).unwrap();
    (f, x)
}
