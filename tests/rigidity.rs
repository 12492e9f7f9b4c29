//! Rigidity of graphs and frameworks: the classic cases, pebble game against
//! numeric rank, invariances, and the gradient of the potential.

mod common;

use common::{Rng, for_both_floats, from64, prop_for_both_floats, tol, v2, v3};
use hitl_formation::framework::{FrameworkError, full_rank, generic_rigidity_report};
use hitl_formation::{
    Real, formation::Formation, formation::FormationError, framework::Framework,
    framework::generic_rigidity, framework::pebble_game_2d, graph::Graph,
};
use nalgebra::{Rotation2, Rotation3, SVector, Vector2, Vector3};
use proptest::prelude::*;

fn report<T: Real, const D: usize, const N: usize, const E: usize>(
    g: &Graph<N, E>,
    x: &[SVector<T, D>],
) -> hitl_formation::framework::RigidityReport<T> {
    Framework::try_new(g, x)
        .unwrap()
        .rigidity_report(T::RANK_TOL)
}

fn generic<const D: usize, const N: usize, const E: usize>(
    g: &Graph<N, E>,
) -> hitl_formation::framework::RigidityReport<f64> {
    let m = D * g.agent_count();
    let mut ws = vec![0.0; m * m];
    generic_rigidity::<D, N, E>(g, 42, 1e-9, &mut ws).unwrap()
}

/// Distances (m) of `g` at random positions in `[0, 1.5]^D`: a shape that
/// some configuration meets (random distances on triangles and tetrahedra
/// would mostly be impossible and are refused by `Formation`).
fn realisable<const D: usize, const N: usize, const E: usize>(
    rng: &mut Rng,
    g: &Graph<N, E>,
) -> Vec<f64> {
    loop {
        let p: Vec<SVector<f64, D>> = (0..g.agent_count())
            .map(|_| SVector::from_fn(|_, _| 1.5 * rng.symmetric().abs()))
            .collect();
        // Accepted in f32 as well: a nearly flat triangle can pass the
        // set-up checks in f64 and be refused once its distances are
        // rounded to f32 (`DegenerateTriangle`), and the tests that draw
        // here run in both types.
        if let Ok(f) = Formation::from_reference(g.clone(), &p) {
            let d = f.distances().to_vec();
            let d32: Vec<f32> = d.iter().map(|&v| v as f32).collect();
            if Formation::<f32, N, E>::from_distances(g.clone(), &d32).is_ok() {
                return d;
            }
        }
    }
}

/// The 3D double banana: two 5-vertex bananas (K5 minus the hinge edge)
/// sharing the hinge poles 0 and 1. 8 agents, 18 = 3·8 − 6 edges, yet each
/// banana can turn about the axis through the poles.
fn double_banana() -> Graph<8, 18> {
    let mut edges = Vec::new();
    for banana in [[2, 3, 4], [5, 6, 7]] {
        let verts = [0, 1, banana[0], banana[1], banana[2]];
        for a in 0..5 {
            for b in (a + 1)..5 {
                if (verts[a], verts[b]) != (0, 1) {
                    edges.push((verts[a], verts[b]));
                }
            }
        }
    }
    Graph::from_edges(8, &edges).unwrap()
}

/// The classic frameworks at positions: triangle, square with and without
/// a diagonal, tetrahedron, K3,3.
fn classic_cases<T: Real>() {
    // Triangle, 2D and 3D: rigid and minimally rigid.
    let tri = Graph::<3, 3>::triangle().unwrap();
    let r = report(&tri, &[v2::<T>(0., 0.), v2(1., 0.), v2(0.3, 0.8)]);
    assert!(r.infinitesimally_rigid && r.minimally_rigid, "{r:?}");
    let r = report(
        &tri,
        &[v3::<T>(0., 0., 0.), v3(1., 0., 0.2), v3(0.3, 0.8, -0.1)],
    );
    assert!(r.infinitesimally_rigid && r.minimally_rigid, "{r:?}");
    assert_eq!((r.rank, r.full_rank), (3, 3));

    // 4-cycle: flexible; with a diagonal: rigid.
    let sq = [v2::<T>(0., 0.), v2(1., 0.), v2(1., 1.), v2(0., 1.)];
    let c4 = Graph::<4, 4>::cycle(4).unwrap();
    let r = report(&c4, &sq);
    assert!(!r.infinitesimally_rigid, "{r:?}");
    assert_eq!(r.rank, 4);
    assert!(r.margin.as_f64() < 1e-3 * r.lambda_max.as_f64());
    let c4d = Graph::<4, 5>::square_with_diagonal().unwrap();
    let r = report(&c4d, &sq);
    assert!(r.infinitesimally_rigid && r.minimally_rigid, "{r:?}");
    assert!(r.margin.as_f64() > 0.1);

    // K4 in 3D at a tetrahedron.
    let k4 = Graph::<4, 6>::tetrahedron().unwrap();
    let tet = [
        v3::<T>(0., 0., 0.),
        v3(1., 0., 0.),
        v3(0.5, 0.9, 0.),
        v3(0.5, 0.3, 0.8),
    ];
    let r = report(&k4, &tet);
    assert!(r.infinitesimally_rigid && r.minimally_rigid, "{r:?}");

    // K3,3 in 2D at generic positions: minimally rigid (9 = 2·6 − 3 edges).
    let k33 = Graph::<6, 9>::complete_bipartite(3, 3).unwrap();
    let mut rng = Rng(3);
    let x: Vec<Vector2<T>> = (0..6)
        .map(|_| v2(rng.symmetric(), rng.symmetric()))
        .collect();
    let r = report(&k33, &x);
    assert!(r.infinitesimally_rigid && r.minimally_rigid, "{r:?}");
}

for_both_floats!(classic_cases);

/// Where the count misleads: the double banana, a collinear triangle, a
/// planar strip in space; and the strips minimally rigid in their own
/// dimension.
fn degenerate_and_generic_cases<T: Real>() {
    let tri = Graph::<3, 3>::triangle().unwrap();
    // Double banana: the right count for 3D, not rigid, generically or here.
    let db = double_banana();
    assert_eq!(db.edge_count(), full_rank(8, 3));
    let r = generic::<3, 8, 18>(&db);
    assert!(!r.infinitesimally_rigid, "{r:?}");
    assert_eq!(r.rank, 17);

    // Collinear triangle: generically rigid, not infinitesimally rigid there.
    let r = report(&tri, &[v2::<T>(0., 0.), v2(1., 0.), v2(2.5, 0.)]);
    assert!(!r.infinitesimally_rigid, "{r:?}");
    assert_eq!(r.rank, 2);
    assert!(pebble_game_2d(&tri).rigid);
    assert!(generic::<2, 3, 3>(&tri).infinitesimally_rigid);
    assert!(generic::<3, 3, 3>(&tri).infinitesimally_rigid);

    // Strips: minimally rigid in their dimension; the planar strip is not
    // rigid in space.
    let s2 = Graph::<12, 21>::triangulated_strip(12).unwrap();
    assert!(generic::<2, 12, 21>(&s2).minimally_rigid);
    assert!(!generic::<3, 12, 21>(&s2).infinitesimally_rigid);
    let s3 = Graph::<12, 30>::tetrahedral_strip(12).unwrap();
    assert!(generic::<3, 12, 30>(&s3).minimally_rigid);
}

for_both_floats!(degenerate_and_generic_cases);

#[test]
fn k33_counts() {
    let p = pebble_game_2d(&Graph::<6, 9>::complete_bipartite(3, 3).unwrap());
    // 9 edges, 2·6 − 3 = 9 needed: K3,3 is minimally rigid in the plane.
    assert_eq!(p.independent, 9);
    assert_eq!(p.redundant, 0);
    assert!(p.minimally_rigid);
}

#[test]
fn pebble_game_finds_redundancy() {
    // K4 in the plane: 6 edges, rank 5, one redundant.
    let p = pebble_game_2d(&Graph::<4, 6>::complete(4).unwrap());
    assert_eq!((p.independent, p.redundant), (5, 1));
    assert!(p.rigid && !p.minimally_rigid);
    // Two triangles sharing only a vertex: flexible (4 + ... rank 6 < 7).
    let g =
        Graph::<5, 6>::from_edges(5, &[(0, 1), (1, 2), (0, 2), (2, 3), (3, 4), (2, 4)]).unwrap();
    let p = pebble_game_2d(&g);
    assert_eq!(p.independent, 6);
    assert!(!p.rigid);
    // A K4 with a dangling vertex of degree two: rank 5 + 2 = 7 = 2·5 − 3.
    let g = Graph::<5, 8>::from_edges(
        5,
        &[
            (0, 1),
            (0, 2),
            (0, 3),
            (1, 2),
            (1, 3),
            (2, 3),
            (3, 4),
            (2, 4),
        ],
    )
    .unwrap();
    let p = pebble_game_2d(&g);
    assert_eq!((p.independent, p.redundant), (7, 1));
    assert!(p.rigid);
}

#[test]
fn workspace_errors() {
    let g = Graph::<3, 3>::triangle().unwrap();
    let x = [v2::<f64>(0., 0.), v2(1., 0.), v2(0., 1.)];
    let f = Framework::try_new(&g, &x).unwrap();
    let mut ws = [0.0; 35];
    assert_eq!(
        f.rigidity(1e-9, &mut ws),
        Err(FrameworkError::BufferTooSmall {
            buffer: "workspace",
            needed: 36,
            got: 35
        })
    );
    assert_eq!(
        generic_rigidity::<2, 3, 3>(&g, 1, 1e-9, &mut ws),
        Err(FrameworkError::BufferTooSmall {
            buffer: "workspace",
            needed: 36,
            got: 35
        })
    );
    assert_eq!(
        Framework::try_new(&g, &x[..2]).err(),
        Some(FrameworkError::PositionCount {
            expected: 3,
            got: 2
        })
    );
    let bad = [v2::<f64>(0., 0.), v2(1., f64::INFINITY), v2(0., 1.)];
    assert_eq!(
        Framework::try_new(&g, &bad).err(),
        Some(FrameworkError::NonFinitePosition { agent: 1 })
    );
    let mut ef = [0.0; 2];
    assert!(matches!(
        f.edge_function(&mut ef),
        Err(FrameworkError::BufferTooSmall { .. })
    ));
    let mut ef = [0.0; 3];
    f.edge_function(&mut ef).unwrap();
    assert_eq!(ef, [1.0, 1.0, 2.0]);
}

/// A random graph on `n ≤ 8` agents: either a Henneberg construction
/// (Laman, minimally rigid), one with extra edges, or edges drawn
/// independently (usually not Laman).
fn random_graph(seed: u64, n: usize, kind: u8) -> Graph<8, 28> {
    let mut rng = Rng(seed);
    let mut g = Graph::<8, 28>::new(n).unwrap();
    match kind {
        0 | 1 => {
            let _ = g.add_edge(0, 1);
            for v in 2..n {
                // Henneberg type II needs an edge to split.
                let split = rng.below(2) == 1 && g.edge_count() > 0 && v >= 3;
                if split {
                    let k = rng.below(g.edge_count());
                    let e = g.edge(k).unwrap();
                    let mut edges: Vec<(usize, usize)> = g
                        .edges()
                        .iter()
                        .enumerate()
                        .filter(|&(kk, _)| kk != k)
                        .map(|(_, e)| (e.i, e.j))
                        .collect();
                    let mut third = rng.below(v);
                    while third == e.i || third == e.j {
                        third = rng.below(v);
                    }
                    edges.extend([(e.i, v), (e.j, v), (third, v)]);
                    g = Graph::from_edges(n, &edges).unwrap();
                } else {
                    let a = rng.below(v);
                    let mut b = rng.below(v);
                    while b == a {
                        b = rng.below(v);
                    }
                    g.add_edge(a, v).unwrap();
                    g.add_edge(b, v).unwrap();
                }
            }
            if kind == 1 {
                for _ in 0..3 {
                    let (a, b) = (rng.below(n), rng.below(n));
                    let _ = g.add_edge(a, b);
                }
            }
        }
        _ => {
            for a in 0..n {
                for b in (a + 1)..n {
                    if rng.below(100) < 45 {
                        g.add_edge(a, b).unwrap();
                    }
                }
            }
        }
    }
    g
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// The pebble game's independent-edge count equals the numeric rank of
    /// R at random positions, on Laman and non-Laman graphs.
    #[test]
    fn pebble_game_equals_numeric_rank(seed in any::<u64>(), n in 2usize..=8, kind in 0u8..3) {
        let g = random_graph(seed, n, kind);
        let p = pebble_game_2d(&g);
        let r = generic::<2, 8, 28>(&g);
        prop_assert_eq!(p.independent, r.rank, "graph {:?}", g.edges());
        prop_assert_eq!(p.rigid, r.infinitesimally_rigid);
        prop_assert_eq!(p.minimally_rigid, r.minimally_rigid);
        if kind == 0 {
            prop_assert!(p.minimally_rigid, "Henneberg graph not Laman: {:?}", g.edges());
        }
        // Another seed, through the allocating wrapper, agrees.
        prop_assert_eq!(p.independent, generic_rigidity_report::<2, 8, 28>(&g).rank);
    }
}

/// A random graph on `n ≤ 24` agents: `m` distinct random pairs (labels
/// in random order), from sparse (flexible, several components) to dense
/// (rigid, many redundant edges), so that the pebble game records rigid
/// sets, attaches agents to them and refuses edges inside them.
fn random_larger_graph(seed: u64, n: usize, m: usize) -> Graph<24, 96> {
    let mut rng = Rng(seed);
    let mut g = Graph::<24, 96>::new(n).unwrap();
    while g.edge_count() < m.min(n * (n - 1) / 2) {
        let _ = g.add_edge(rng.below(n), rng.below(n));
    }
    g
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// As above, on graphs of up to 24 agents and 96 edges, where rigid
    /// sets grow and overlap: the count of independent edges is the rank.
    #[test]
    fn pebble_game_equals_numeric_rank_larger(seed in any::<u64>(), n in 9usize..=24, density in 1usize..=4) {
        let g = random_larger_graph(seed, n, density * n);
        let p = pebble_game_2d(&g);
        let r = generic::<2, 24, 96>(&g);
        prop_assert_eq!(p.independent, r.rank, "graph {:?}", g.edges());
        prop_assert_eq!(p.rigid, r.infinitesimally_rigid);
    }
}

/// Runs `f` on a thread with a stack for 10,000-agent graphs (built by
/// value, and the pebble game's fixed storage).
fn with_large_stack(f: impl FnOnce() + Send + 'static) {
    std::thread::Builder::new()
        .stack_size(256 << 20)
        .spawn(f)
        .unwrap()
        .join()
        .unwrap();
}

/// Known answers on 10,000 agents (the edge-list pebble game took minutes
/// here): the triangulated strip is minimally rigid in the plane and one
/// edge fewer leaves it flexible; the tetrahedral strip (`3n − 6` edges)
/// has rank `2n − 3` in the plane, so `n − 3` redundant edges.
#[test]
fn pebble_game_on_long_strips() {
    with_large_stack(|| {
        const N: usize = 10_000;
        let strip = Box::new(Graph::<N, { 3 * N }>::triangulated_strip(N).unwrap());
        let p = pebble_game_2d(&strip);
        assert!(p.rigid && p.minimally_rigid, "{p:?}");
        assert_eq!((p.independent, p.redundant), (2 * N - 3, 0));
        // Without the middle edge of agent N/2's two: flexible, one short.
        let cut = strip.edge_between(N / 2 - 1, N / 2).unwrap();
        let mut less = Box::new(Graph::<N, { 3 * N }>::new(N).unwrap());
        for (k, e) in strip.edges().iter().enumerate() {
            if k != cut {
                less.add_edge(e.i, e.j).unwrap();
            }
        }
        let p = pebble_game_2d(&less);
        assert!(!p.rigid && !p.minimally_rigid, "{p:?}");
        assert_eq!((p.independent, p.redundant), (2 * N - 4, 0));
        let tet = Box::new(Graph::<N, { 3 * N }>::tetrahedral_strip(N).unwrap());
        let p = pebble_game_2d(&tet);
        assert!(p.rigid && !p.minimally_rigid, "{p:?}");
        assert_eq!((p.independent, p.redundant), (2 * N - 3, N - 3));
    });
}

/// A 10,000-agent tetrahedral strip of unit distances (regular tetrahedra
/// face to face, which space holds) is a rigid formation; one edge
/// `(i − 1, i)` stretched to 2.5 m is refused on the first tetrahedron of
/// the scan that holds it (edges by label, then the third agent, then the
/// fourth): agents `i − 3 … i`, found from their edge `(i − 3, i − 2)`,
/// which comes before every edge of a triangle on the stretched edge.
#[test]
fn long_strip_formation() {
    with_large_stack(|| {
        const N: usize = 10_000;
        let strip = Box::new(Graph::<N, { 3 * N }>::tetrahedral_strip(N).unwrap());
        let mut d = vec![1.0; strip.edge_count()];
        let f =
            Box::new(Formation::<f64, N, { 3 * N }>::from_distances((*strip).clone(), &d).unwrap());
        assert!(!f.is_flexible());
        let i = N / 2;
        d[strip.edge_between(i - 1, i).unwrap()] = 2.5;
        let err = Formation::<f64, N, { 3 * N }>::from_distances((*strip).clone(), &d).map(|_| ());
        assert_eq!(
            err,
            Err(FormationError::ImpossibleTetrahedron {
                agents: [i - 3, i - 2, i - 1, i]
            })
        );
    });
}

fn rotation3(axis: [f64; 3], angle: f64) -> Rotation3<f64> {
    let a = Vector3::new(axis[0], axis[1], axis[2]);
    if a.norm() < 1e-3 {
        Rotation3::identity()
    } else {
        Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(a), angle)
    }
}

fn invariance<T: Real>(
    seed: u64,
    axis: [f64; 3],
    angle: f64,
    shift: [f64; 3],
    tol: f64,
) -> Result<(), TestCaseError> {
    let mut rng = Rng(seed);
    let g = Graph::<7, 15>::tetrahedral_strip(7).unwrap();
    let d: Vec<T> = realisable::<3, 7, 15>(&mut rng, &g)
        .into_iter()
        .map(T::of_f64)
        .collect();
    let f = Formation::from_distances(g.clone(), &d).unwrap();
    let x64: Vec<Vector3<f64>> = (0..7)
        .map(|_| Vector3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()))
        .collect();
    let rot = rotation3(axis, angle);
    let t = Vector3::new(shift[0], shift[1], shift[2]);
    let y64: Vec<Vector3<f64>> = x64.iter().map(|p| rot * p + t).collect();
    let x: Vec<Vector3<T>> = x64.iter().map(from64).collect();
    let y: Vec<Vector3<T>> = y64.iter().map(from64).collect();
    let (mut ex, mut ey) = (vec![T::zero(); 15], vec![T::zero(); 15]);
    f.errors(&x, &mut ex).unwrap();
    f.errors(&y, &mut ey).unwrap();
    for (a, b) in ex.iter().zip(&ey) {
        prop_assert!((a.as_f64() - b.as_f64()).abs() <= tol * (1.0 + a.as_f64().abs()));
    }
    let (vx, vy) = (
        f.potential(&x).unwrap().as_f64(),
        f.potential(&y).unwrap().as_f64(),
    );
    prop_assert!((vx - vy).abs() <= tol * (1.0 + vx));
    let (rx, ry) = (report(&g, &x), report(&g, &y));
    // The rank is invariant whenever the decision is clear-cut: random
    // positions can put an eigenvalue near the threshold `tol · λ_max`,
    // where rounding (in f32 above all) decides either way.
    let threshold = T::RANK_TOL.as_f64() * rx.lambda_max.as_f64();
    if rx.margin.as_f64() > 100.0 * threshold {
        prop_assert_eq!(rx.rank, ry.rank);
    }
    prop_assert!(
        (rx.margin.as_f64() - ry.margin.as_f64()).abs()
            <= 1e3 * tol * (1.0 + rx.lambda_max.as_f64())
    );
    Ok(())
}

// Errors, potential, rank and margin do not change when the whole
// configuration is rotated and translated.
prop_for_both_floats!(
    invariant_under_rigid_motions,
    128,
    (
        seed in any::<u64>(),
        axis in prop::array::uniform3(-1.0..1.0f64),
        angle in -3.2..3.2f64,
        shift in prop::array::uniform3(-5.0..5.0f64),
    ),
    invariance::<T>(seed, axis, angle, shift, tol::<T>(2e-4, 1e-9))
);

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// Errors, potential, rank and margin do not change when the plane
    /// configuration is rotated and translated.
    #[test]
    fn invariant_under_rigid_motions_2d(seed in any::<u64>(), angle in -3.2..3.2f64,
        shift in prop::array::uniform2(-5.0..5.0f64)) {
        let mut rng = Rng(seed);
        let g = Graph::<6, 9>::triangulated_strip(6).unwrap();
        let d = realisable::<2, 6, 9>(&mut rng, &g);
        let f = Formation::from_distances(g.clone(), &d).unwrap();
        let x: Vec<Vector2<f64>> = (0..6).map(|_| Vector2::new(rng.symmetric(), rng.symmetric())).collect();
        let rot = Rotation2::new(angle);
        let y: Vec<Vector2<f64>> = x.iter().map(|p| rot * p + Vector2::new(shift[0], shift[1])).collect();
        let (vx, vy) = (f.potential(&x).unwrap(), f.potential(&y).unwrap());
        prop_assert!((vx - vy).abs() <= 1e-9 * (1.0 + vx));
        prop_assert_eq!(report(&g, &x).rank, report(&g, &y).rank);
    }

    /// ∇V = Rᵀe agrees with central finite differences of V.
    #[test]
    fn gradient_matches_finite_differences(seed in any::<u64>()) {
        let mut rng = Rng(seed);
        let g = Graph::<6, 12>::tetrahedral_strip(6).unwrap();
        let d = realisable::<3, 6, 12>(&mut rng, &g);
        let f = Formation::from_distances(g, &d).unwrap();
        let x: Vec<Vector3<f64>> = (0..6).map(|_| Vector3::new(rng.symmetric(), rng.symmetric(), rng.symmetric())).collect();
        let mut grad = vec![Vector3::zeros(); 6];
        f.gradient(&x, &mut grad).unwrap();
        let h = 1e-5;
        for a in 0..6 {
            for r in 0..3 {
                let mut xp = x.clone();
                let mut xm = x.clone();
                xp[a][r] += h;
                xm[a][r] -= h;
                let fd = (f.potential(&xp).unwrap() - f.potential(&xm).unwrap()) / (2.0 * h);
                prop_assert!((fd - grad[a][r]).abs() < 1e-6 * (1.0 + fd.abs()), "agent {a} axis {r}: {fd} vs {}", grad[a][r]);
            }
        }
    }

    /// The rigidity matrix is the Jacobian of the edge function, halved.
    #[test]
    fn rigidity_matrix_is_half_edge_function_jacobian(seed in any::<u64>()) {
        let mut rng = Rng(seed);
        let g = Graph::<5, 7>::triangulated_strip(5).unwrap();
        let x: Vec<Vector2<f64>> = (0..5).map(|_| Vector2::new(rng.symmetric(), rng.symmetric())).collect();
        let fw = Framework::try_new(&g, &x).unwrap();
        let mut r = vec![0.0; 7 * 10];
        fw.rigidity_matrix(&mut r).unwrap();
        let h = 1e-6;
        for a in 0..5 {
            for c in 0..2 {
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[a][c] += h;
                xm[a][c] -= h;
                let (mut fp, mut fm) = (vec![0.0; 7], vec![0.0; 7]);
                Framework::try_new(&g, &xp).unwrap().edge_function(&mut fp).unwrap();
                Framework::try_new(&g, &xm).unwrap().edge_function(&mut fm).unwrap();
                for k in 0..7 {
                    let fd = (fp[k] - fm[k]) / (2.0 * h);
                    prop_assert!((fd - 2.0 * r[k * 10 + 2 * a + c]).abs() < 1e-6);
                }
            }
        }
    }
}

/// The labelled reference set: 75 random graphs on 2 to 8 agents
/// (Henneberg, Henneberg with extra edges, independent edges), labelled by
/// the pebble game (exact), at seeded positions in the unit square (generic
/// with probability one, so the label is also the rank there). Returns how
/// many of them `T` gets right at the default tolerance: rank, rigid and
/// minimally rigid all equal to the label.
fn reference_set_right<T: Real>() -> usize {
    let mut right = 0;
    for k in 0..75u64 {
        let n = 2 + (k as usize % 7);
        let g = random_graph(0xF3A1 ^ k, n, (k % 3) as u8);
        let label = pebble_game_2d(&g);
        let mut rng = Rng(0x5EED ^ k);
        let x: Vec<Vector2<T>> = (0..n)
            .map(|_| v2(rng.symmetric(), rng.symmetric()))
            .collect();
        let fw = Framework::try_new(&g, &x).unwrap();
        let r = fw.rigidity_report(fw.default_tol());
        if r.rank == label.independent
            && r.infinitesimally_rigid == label.rigid
            && r.minimally_rigid == label.minimally_rigid
        {
            right += 1;
        }
    }
    right
}

/// `f64` decides every reference framework; `f32` at least the measured
/// count (see the `framework` module docs for what limits it).
#[test]
fn reference_set_at_the_default_tolerance() {
    assert_eq!(reference_set_right::<f64>(), 75);
    let f32_right = reference_set_right::<f32>();
    eprintln!("f32: {f32_right} of 75 reference frameworks right");
    assert!(f32_right >= 75, "f32: {f32_right} of 75");
}

/// The tolerance has one meaning, relative to `σ_max`: a collinear
/// triangle is rank 2 at the default, and a scaled copy (metres to
/// kilometres) has the same rank and margin ratio.
#[test]
fn default_tolerance_is_relative_to_sigma_max() {
    let tri = Graph::<3, 3>::triangle().unwrap();
    for s in [1e-3, 1.0, 1e3] {
        let line = [v2::<f64>(0., 0.), v2(s, 0.), v2(2.5 * s, 0.)];
        let fw = Framework::try_new(&tri, &line).unwrap();
        assert_eq!(fw.rigidity_report(fw.default_tol()).rank, 2);
        let bent = [v2::<f64>(0., 0.), v2(s, 1e-6 * s), v2(2.5 * s, 0.)];
        let fw = Framework::try_new(&tri, &bent).unwrap();
        let r = fw.rigidity_report(fw.default_tol());
        assert_eq!(r.rank, 3, "scale {s}");
        assert!(r.margin / r.lambda_max < 1e-11 && r.margin / r.lambda_max > 1e-14);
    }
    assert_eq!(
        hitl_formation::framework::default_rank_tol::<f64>(3, 6),
        6.0 * f64::EPSILON
    );
}
