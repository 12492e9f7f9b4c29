//! Shared helpers and strategies for the formation-law tests.
#![allow(dead_code)]

use hitl_formation::{Real, formation::Formation, graph::Graph};
use nalgebra::{Rotation3, SMatrix, SVector, Vector3};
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

/// To f64.
pub fn f64v<T: Real, const D: usize>(p: &SVector<T, D>) -> SVector<f64, D> {
    p.map(|a| a.as_f64())
}

/// Casts an f64 vector.
pub fn tv<T: Real, const D: usize>(p: &SVector<f64, D>) -> SVector<T, D> {
    p.map(T::of_f64)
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
            let z = f64v(&x[e.i]) - f64v(&x[e.j]);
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

/// The relative tolerance of the scalar type.
pub fn tol<T: Real>() -> f64 {
    if T::EPSILON.as_f64() < 1e-10 {
        1e-11
    } else {
        2e-5
    }
}

/// Largest coordinate difference between two lists (in f64).
pub fn max_diff<T: Real, const D: usize>(a: &[SVector<T, D>], b: &[SVector<T, D>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (f64v(p) - f64v(q)).amax())
        .fold(0.0, f64::max)
}
