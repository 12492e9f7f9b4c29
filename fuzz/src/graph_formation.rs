//! Graph and formation construction from arbitrary bytes.
//!
//! Invariants: constructors never panic; an accepted graph has ordered,
//! in-range, distinct edges within capacity and consistent neighbour lists;
//! an error names the first offending edge as documented; an accepted
//! formation has finite, positive distances whose squares are finite and
//! positive; rigidity and the step bound never panic and report ranks in
//! range.

use hitl_formation::formation::{FormationError, GradientLaw, StepBound};
use hitl_formation::framework::full_rank;
use hitl_formation::{
    Real, formation::Formation, framework::Framework, framework::generic_rigidity,
    framework::pebble_game_2d, graph::Graph, graph::GraphError,
};
use nalgebra::SVector;

use crate::bytes::{Bytes, is_f32};

const N: usize = 8;
const E: usize = 16;

/// The harness.
pub fn run(data: &[u8]) {
    let mut b = Bytes::new(data);
    let Some(g) = graph(&mut b) else { return };
    check_graph(&g);
    match (b.bool(), b.bool()) {
        (false, false) => formation::<f32, 2>(&mut b, g),
        (false, true) => formation::<f32, 3>(&mut b, g),
        (true, false) => formation::<f64, 2>(&mut b, g),
        (true, true) => formation::<f64, 3>(&mut b, g),
    }
}

/// A graph from one of the constructors, checking each constructor's
/// documented errors.
fn graph(b: &mut Bytes) -> Option<Graph<N, E>> {
    let n = b.below(N + 3);
    let r = match b.below(9) {
        0 => Graph::new(n),
        1 => Graph::complete(n),
        2 => Graph::complete_bipartite(b.below(6), b.below(6)),
        3 => Graph::cycle(n),
        4 => Graph::triangulated_strip(n),
        5 => Graph::tetrahedral_strip(n),
        6 => Graph::square_with_diagonal(),
        7 => Graph::tetrahedron(),
        _ => {
            // Edge by edge, checking every rejection.
            let mut g = match Graph::<N, E>::new(n) {
                Ok(g) => g,
                Err(e) => {
                    assert!(n > N, "new({n}) failed: {e:?}");
                    return None;
                }
            };
            let edges = b.below(24);
            for _ in 0..edges {
                let (i, j) = (b.below(N + 2), b.below(N + 2));
                let before = g.clone();
                match g.add_edge(i, j) {
                    Ok(k) => {
                        assert_eq!(k + 1, g.edge_count());
                        let e = g.edge(k).expect("new edge");
                        assert_eq!((e.i, e.j), (i.min(j), i.max(j)));
                    }
                    Err(err) => {
                        assert_eq!(g, before, "graph changed on error {err:?}");
                        match err {
                            GraphError::AgentOutOfRange { agent, n: gn } => {
                                assert!(agent >= gn && (agent == i || agent == j));
                            }
                            GraphError::SelfLoop { agent } => {
                                assert!(i == j && agent == i && i < n)
                            }
                            GraphError::DuplicateEdge { .. } => {
                                assert!(before.edge_between(i, j).is_some())
                            }
                            GraphError::EdgeCapacity { capacity } => {
                                assert!(capacity == E && before.edge_count() == E)
                            }
                            other => panic!("unexpected add_edge error {other:?}"),
                        }
                    }
                }
            }
            Ok(g)
        }
    };
    match r {
        Ok(g) => Some(g),
        Err(e) => {
            match e {
                GraphError::AgentCapacity {
                    requested,
                    capacity,
                } => assert!(requested > capacity && capacity == N),
                GraphError::EdgeCapacity { capacity } => assert_eq!(capacity, E),
                GraphError::TooFewAgents {
                    requested, minimum, ..
                } => assert!(requested < minimum),
                other => panic!("unexpected constructor error {other:?}"),
            }
            None
        }
    }
}

fn check_graph(g: &Graph<N, E>) {
    let n = g.agent_count();
    assert!(n <= N && g.edge_count() <= E);
    for (k, e) in g.edges().iter().enumerate() {
        assert!(e.i < e.j && e.j < n, "edge {k} = {e:?} with n = {n}");
        assert_eq!(g.edge_between(e.j, e.i), Some(k), "duplicate edge {e:?}");
    }
    let degree_sum: usize = (0..n).map(|i| g.degree(i)).sum();
    assert_eq!(degree_sum, 2 * g.edge_count());
    for i in 0..n {
        for nb in g.neighbours(i) {
            let e = g.edge(nb.edge).expect("neighbour edge");
            assert_eq!(e.other(i), Some(nb.agent));
            assert_eq!(nb.sign == 1, e.i == i);
        }
    }
    assert_eq!(g.neighbours(n + 1).count(), 0);
    let _ = g.is_connected();
    let p = pebble_game_2d(g);
    let _ = p;
}

fn formation<T: Real, const D: usize>(b: &mut Bytes, g: Graph<N, E>) {
    let n = g.agent_count();
    let m = g.edge_count();
    let f = if b.bool() {
        // Distances, sometimes one too few or too many.
        let count = match b.below(8) {
            0 => m.saturating_sub(1),
            1 => m + 1,
            _ => m,
        };
        let d: Vec<T> = (0..count).map(|_| b.real()).collect();
        let r = Formation::<T, N, E>::from_distances(g.clone(), &d);
        check_distances(&d, m, &r);
        r
    } else {
        // A reference configuration, with coincident agents on request.
        let count = if b.below(8) == 0 { n + 1 } else { n };
        let mut x: Vec<SVector<T, D>> = Vec::new();
        for i in 0..count {
            let p = if i > 0 && b.below(4) == 0 {
                x[b.below(i)]
            } else {
                b.vector::<T, D>()
            };
            x.push(p);
        }
        let r = Formation::<T, N, E>::from_reference(g.clone(), &x);
        if count == n && x.iter().all(|p| p.iter().all(|v| v.finite())) {
            for (k, e) in g.edges().iter().enumerate() {
                if x[e.i] == x[e.j] {
                    // Coincident endpoints must be refused (this or an
                    // earlier edge).
                    match r {
                        Err(FormationError::ZeroLengthEdge { edge })
                        | Err(FormationError::DistanceOutOfRange { edge, .. })
                        | Err(FormationError::NonFiniteDistance { edge }) => assert!(edge <= k),
                        ref other => panic!("coincident edge {k} accepted: {other:?}"),
                    }
                    break;
                }
            }
        } else {
            assert!(r.is_err(), "bad reference accepted");
        }
        r
    };
    let Ok(f) = f else { return };
    for (&d, &d2) in f.distances().iter().zip(f.distances_squared()) {
        assert!(d.finite() && d > T::zero(), "distance {d}");
        assert!(
            d2.finite() && d2 > T::zero(),
            "squared distance {d2} of {d}"
        );
    }
    // Set-up analysis at arbitrary positions: no panic, ranks in range.
    let x: Vec<SVector<T, D>> = (0..n).map(|_| b.vector_moderate::<T, D>()).collect();
    if n <= 6 {
        if let Ok(fw) = Framework::try_new(f.graph(), &x) {
            let mut ws = vec![T::zero(); (D * n) * (D * n)];
            let rep = fw.rigidity(T::RANK_TOL, &mut ws).expect("workspace sized");
            assert!(rep.rank <= D * n);
            assert_eq!(rep.full_rank, full_rank(n, D));
            let short = fw.rigidity(T::RANK_TOL, &mut ws[..(D * n * D * n).saturating_sub(1)]);
            assert!(n == 0 || short.is_err());
        }
        if b.below(8) == 0 {
            let seed = u64::from(b.u8());
            let mut ws = vec![0.0f64; (D * n) * (D * n)];
            let rep = generic_rigidity::<D, N, E>(f.graph(), seed, 1e-9, &mut ws)
                .expect("workspace sized");
            assert!(rep.rank <= D * n);
        }
    }
    let delta: T = b.positive(4.0);
    if let Ok(law) = GradientLaw::uniform(f.clone(), delta) {
        let mut ws = vec![T::zero(); (D * n) * (D * n)];
        if n <= 6 {
            if let Ok(sb) = StepBound::try_new(&law, &x, &mut ws) {
                check_lambda_bracket(&law, &x, sb.lambda_max());
                let period: T = b.real();
                let _ = sb.check(period);
            }
        }
        let _ = StepBound::estimate(&law, &x, &mut ws);
    }
}

/// The exact `λ_max = 2δ λ_max(RᵀR)` lies between two bounds computed here
/// in f64 from the edges alone: `4δ max_k |z_k|²` below (a diagonal entry
/// of `RRᵀ` is `2|z_k|²`, and `λ_max(RᵀR) = λ_max(RRᵀ)`), and the
/// conservative `4δ max_i Σ_{k∋i} |z_k|²` above (Gershgorin on `RᵀR`), each
/// widened by the rounding of the type. Only for moderate positions, where
/// nothing overflows.
fn check_lambda_bracket<T: Real, const D: usize>(
    law: &GradientLaw<T, N, E>,
    x: &[SVector<T, D>],
    lambda: T,
) {
    if !x.iter().all(|p| p.iter().all(|v| v.as_f64().abs() < 1e3)) {
        return;
    }
    let g = law.formation().graph();
    // Uniform gains: one δ for every edge (none without edges: λ_max = 0).
    let delta = law.delta().first().map_or(0.0, |d| d.as_f64());
    let mut row = vec![0.0f64; g.agent_count()];
    let mut edge_max = 0.0f64;
    for e in g.edges() {
        let z2: f64 = (0..D)
            .map(|r| (x[e.i][r].as_f64() - x[e.j][r].as_f64()).powi(2))
            .sum();
        edge_max = edge_max.max(z2);
        row[e.i] += z2;
        row[e.j] += z2;
    }
    let (lo, hi) = (
        4.0 * delta * edge_max,
        4.0 * delta * row.iter().fold(0.0f64, |a, &b| a.max(b)),
    );
    let eps = if is_f32::<T>() { 1e-4 } else { 1e-10 };
    let l = lambda.as_f64();
    assert!(l.is_finite(), "λ_max {l}");
    assert!(
        l >= lo * (1.0 - eps) - 1e-30 && l <= hi * (1.0 + eps) + 1e-30,
        "λ_max {l} outside [{lo}, {hi}]"
    );
}

/// The documented errors of [`Formation::from_distances`].
fn check_distances<T: Real>(d: &[T], m: usize, r: &Result<Formation<T, N, E>, FormationError>) {
    if d.len() != m {
        assert_eq!(
            *r,
            Err(FormationError::DistanceCount {
                expected: m,
                got: d.len()
            })
        );
        return;
    }
    let first_bad = d
        .iter()
        .position(|&v| !v.finite() || v <= T::zero() || !(v * v).finite() || v * v <= T::zero());
    match (first_bad, r) {
        (None, Ok(_)) => {}
        // Each distance is fine by itself but a triangle or tetrahedron of
        // them is impossible or collinear: named by ascending agents.
        (
            None,
            Err(
                FormationError::ImpossibleTriangle { agents: [i, j, k] }
                | FormationError::DegenerateTriangle { agents: [i, j, k] },
            ),
        ) => assert!(i < j && j < k),
        (
            None,
            Err(FormationError::ImpossibleTetrahedron {
                agents: [i, j, k, l],
            }),
        ) => {
            assert!(i < j && j < k && k < l)
        }
        (Some(k), Err(FormationError::NonFiniteDistance { edge })) => {
            assert_eq!(*edge, k);
            assert!(!d[k].finite());
        }
        (Some(k), Err(FormationError::NonPositiveDistance { edge, .. })) => {
            assert_eq!(*edge, k);
            assert!(d[k] <= T::zero());
        }
        (Some(k), Err(FormationError::DistanceOutOfRange { edge, .. })) => {
            assert_eq!(*edge, k);
        }
        (fb, r) => panic!("distances {d:?}: first bad {fb:?}, got {r:?}"),
    }
}
