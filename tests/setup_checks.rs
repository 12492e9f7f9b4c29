//! Set-up checks, both sides of each: distances no configuration meets,
//! distances met only by a degenerate (collinear) triangle, flexible graphs
//! used for a law, and a `Hitl` whose sampled loop is unstable at its tick
//! period (each refused by name, each with its opt-out where it has one).

use hitl_formation::formation::{
    DifferenceFilter, Formation, FormationError, FormationLaw, GradientLaw, LawError, ModifiedLaw,
    RateSource,
};
use hitl_formation::graph::Graph;
use hitl_formation::hitl::HitlError;
use hitl_formation::math::Real;
use hitl_formation::nalgebra::Vector2;
use hitl_workloads::PaperConfig;

fn triangle<T: Real>(d: [f64; 3]) -> Result<Formation<T, 3, 3>, FormationError> {
    let g = Graph::<3, 3>::triangle().unwrap();
    Formation::from_distances(g, &d.map(T::of_f64))
}

fn triangles<T: Real>() {
    let bad = Err(FormationError::ImpossibleTriangle { agents: [0, 1, 2] });
    assert_eq!(triangle::<T>([1.0, 1.0, 5.0]), bad);
    assert_eq!(triangle::<T>([5.0, 1.0, 1.0]), bad);
    assert_eq!(triangle::<T>([1.0, 1.0, 2.01]), bad);
    let flat = Err(FormationError::DegenerateTriangle { agents: [0, 1, 2] });
    assert_eq!(triangle::<T>([1.0, 2.0, 3.0]), flat);
    assert_eq!(triangle::<T>([3.0, 1.0, 2.0]), flat);
    // Just off the boundary on the realisable side: a thin but proper
    // triangle (height about 3% of its longest side).
    assert!(triangle::<T>([1.0, 2.0, 2.999]).is_ok());
    assert!(triangle::<T>([1.0, 1.0, 1.99]).is_ok());
    assert!(triangle::<T>([0.156, 0.156, 0.24]).is_ok());
    // The same from positions: a collinear reference is refused.
    let g = Graph::<3, 3>::triangle().unwrap();
    let f = T::of_f64;
    let line = [(0.0, 0.0), (1.0, 0.0), (3.0, 0.0)].map(|(a, b)| Vector2::new(f(a), f(b)));
    assert!(matches!(
        Formation::from_reference(g.clone(), &line),
        Err(FormationError::DegenerateTriangle { .. })
    ));
    let bent = [(0.0, 0.0), (1.0, 0.2), (3.0, 0.0)].map(|(a, b)| Vector2::new(f(a), f(b)));
    assert!(Formation::from_reference(g, &bent).is_ok());
}

#[test]
fn impossible_and_degenerate_triangles_f64() {
    triangles::<f64>();
}

#[test]
fn impossible_and_degenerate_triangles_f32() {
    triangles::<f32>();
}

/// `K_4` with unit distances from agent 0 and `s` between the others (the
/// edges of `Graph::complete(4)` in its label order).
fn tetrahedron<T: Real>(s: f64) -> Result<Formation<T, 4, 6>, FormationError> {
    let g = Graph::<4, 6>::complete(4).unwrap();
    let d: Vec<T> = g
        .edges()
        .iter()
        .map(|e| T::of_f64(if e.i == 0 || e.j == 0 { 1.0 } else { s }))
        .collect();
    Formation::from_distances(g, &d)
}

fn tetrahedra<T: Real>() {
    // Every face closes (1, 1, s and s, s, s with s < 2), but for
    // s > √3 the apex cannot reach: 288 V² < 0.
    for s in [1.8, 1.9, 1.99] {
        assert_eq!(
            tetrahedron::<T>(s),
            Err(FormationError::ImpossibleTetrahedron {
                agents: [0, 1, 2, 3]
            }),
            "s = {s}"
        );
    }
    // Realisable: a proper tetrahedron, and the regular one.
    for s in [1.0, 1.5, 1.7] {
        assert!(tetrahedron::<T>(s).is_ok(), "s = {s}");
    }
}

#[test]
fn cayley_menger_tetrahedra_f64() {
    tetrahedra::<f64>();
    // Flat (s = √3: agent 0 at the centre of the others' triangle), which
    // the plane requires: accepted.
    assert!(tetrahedron::<f64>(3f64.sqrt()).is_ok());
}

#[test]
fn cayley_menger_tetrahedra_f32() {
    tetrahedra::<f32>();
}

fn square<T: Real, const E: usize>(g: Graph<4, E>) -> Formation<T, 4, E> {
    let f = T::of_f64;
    let x = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)].map(|(a, b)| Vector2::new(f(a), f(b)));
    Formation::from_reference(g, &x).unwrap()
}

fn flexible<T: Real>() {
    let one = T::one();
    let cycle = square::<T, 4>(Graph::cycle(4).unwrap());
    assert!(cycle.is_flexible());
    assert_eq!(
        GradientLaw::uniform(cycle.clone(), one).err(),
        Some(LawError::Flexible)
    );
    assert_eq!(
        GradientLaw::try_new(cycle.clone(), &[one; 4]).err(),
        Some(LawError::Flexible)
    );
    let rate = RateSource::Measured;
    assert_eq!(
        ModifiedLaw::uniform(cycle.clone(), one, one, rate).err(),
        Some(LawError::Flexible)
    );
    // Opted out: accepted.
    let allowed = cycle.allow_flexible();
    assert!(allowed.flexible_allowed());
    assert!(GradientLaw::uniform(allowed.clone(), one).is_ok());
    assert!(ModifiedLaw::uniform(allowed, one, one, rate).is_ok());
    // With the diagonal: rigid, accepted without opting out.
    let braced = square::<T, 5>(Graph::square_with_diagonal().unwrap());
    assert!(!braced.is_flexible());
    assert!(GradientLaw::uniform(braced.clone(), one).is_ok());
    assert!(ModifiedLaw::uniform(braced, one, one, rate).is_ok());
}

#[test]
fn flexible_graphs_refused_unless_opted_out_f64() {
    flexible::<f64>();
}

#[test]
fn flexible_graphs_refused_unless_opted_out_f32() {
    flexible::<f32>();
}

/// The paper's loop at rate cut-off `cutoff` (rad/s).
fn paper_hitl<T: Real>(cutoff: f64, opt_out: bool) -> Result<(), HitlError> {
    let cfg = PaperConfig::<T>::paper();
    let filter = DifferenceFilter::try_new(cfg.period, T::of_f64(cutoff))
        .unwrap()
        .allow_unstable();
    let law = ModifiedLaw::uniform(
        cfg.shape().unwrap(),
        cfg.delta,
        cfg.eta,
        RateSource::Filtered(filter),
    )
    .unwrap()
    .with_leaders(&[0])
    .unwrap();
    let followers = cfg.followers().unwrap();
    let b = hitl_formation::hitl::Hitl::builder(
        law,
        cfg.master().unwrap(),
        &followers,
        cfg.impedance().unwrap(),
    )
    .period(cfg.period);
    let b = if opt_out { b.allow_unstable() } else { b };
    b.build().map(|_| ())
}

fn hitl_refuses<T: Real>() {
    // The paper's own loop is certified stable and builds.
    let cfg = PaperConfig::<T>::paper();
    let law = cfg.modified_law().unwrap();
    assert_eq!(
        FormationLaw::<T, 3>::check_sampled(&law, cfg.period),
        Ok(())
    );
    assert!(cfg.hitl(law).is_ok());
    assert!(cfg.hitl(cfg.gradient_law().unwrap()).is_ok());
    assert_eq!(paper_hitl::<T>(50.0, false), Ok(()));
    // Well above the fast-mode bound (about 130 rad/s with the master
    // held): refused by name, unless opted out.
    for cutoff in [400.0, 1000.0] {
        match paper_hitl::<T>(cutoff, false) {
            Err(HitlError::Unstable { spectral_radius }) => {
                assert!(spectral_radius.get() > 1.0, "{cutoff}: {spectral_radius}");
            }
            other => panic!("cut-off {cutoff}: {other:?}"),
        }
        assert_eq!(paper_hitl::<T>(cutoff, true), Ok(()));
    }
}

#[test]
fn hitl_refuses_an_unstable_sampled_loop_f64() {
    hitl_refuses::<f64>();
}

#[test]
fn hitl_refuses_an_unstable_sampled_loop_f32() {
    hitl_refuses::<f32>();
}

/// The checks hold at any scale the type represents: a 1, 1, 5 triangle and
/// a collinear one are refused, and a proper one accepted, in millimetres
/// and in units of 10⁹ m (where `d⁴` would overflow `f32`).
fn scales<T: Real>() {
    for s in [1e-3, 1e9] {
        let tri = |d: [f64; 3]| triangle::<T>(d.map(|v| v * s));
        assert!(matches!(
            tri([1.0, 1.0, 5.0]),
            Err(FormationError::ImpossibleTriangle { .. })
        ));
        assert!(matches!(
            tri([1.0, 2.0, 3.0]),
            Err(FormationError::DegenerateTriangle { .. })
        ));
        assert!(tri([3.0, 4.0, 5.0]).is_ok(), "scale {s}");
    }
}

#[test]
fn checks_hold_at_every_scale_f64() {
    scales::<f64>();
}

#[test]
fn checks_hold_at_every_scale_f32() {
    scales::<f32>();
}
