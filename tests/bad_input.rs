//! The bad-input matrix (`docs/bad-input.md`): rows not already backed by
//! the module suites, and regression tests for the bugs the fuzz targets
//! found (each named `fuzz_*`, with the bug in its doc comment).
//!
//! Every test runs for `f32` and `f64`.

mod common;

use common::{elbow, for_both_floats, is_f32, t};
use hitl_formation::arm::{
    Arm3, ArmError, CartesianDims, CylindricalDims, DlsOptions, ElbowDims, GravityModel,
    JointLimits, Kinematics, LinkMass, RateOptions, SphericalDims, singular_values,
};
use hitl_formation::error::{Limit, Value};
use hitl_formation::formation::{
    AgentController, AgentRate, AgentState, ExactSolver, FormationLaw, GradientLaw, LawError,
    LawInput, ModifiedLaw, ModifiedState, NeighbourGains, NeighbourReading, RateSource, StepBound,
    VelocityLimit,
};
use hitl_formation::framework::FrameworkError;
use hitl_formation::impedance::{Fault, Impedance, ImpedanceError, ImpedanceState};
use hitl_formation::{Real, formation::Formation, formation::FormationError, graph::Graph};
use nalgebra::{Isometry3, Matrix3, Vector2, Vector3};

/// A value whose square overflows `T` but which is itself finite.
fn sq_overflow<T: Real>() -> T {
    t(if is_f32::<T>() { 1e20 } else { 1e160 })
}

/// A positive value whose square underflows to zero in `T`.
fn sq_underflow<T: Real>() -> T {
    t(if is_f32::<T>() { 1e-25 } else { 1e-170 })
}

fn triangle() -> Graph<3, 3> {
    Graph::triangle().unwrap()
}

// ------------------------------------------------------------ formations

/// Bug (fuzz `graph_formation`): a finite, positive distance whose square
/// overflowed (or underflowed to 0) was accepted, so the laws ran with
/// `d² = ∞` (every call failed with `NonFiniteOutput`) or `d² = 0` (a
/// collapsed target shape). Now refused at construction.
fn fuzz_distance_square_out_of_range<T: Real>() {
    let g = triangle();
    for bad in [sq_overflow::<T>(), sq_underflow::<T>()] {
        assert_eq!(
            Formation::from_distances(g.clone(), &[t(1.0), bad, t(1.0)]),
            Err(FormationError::DistanceOutOfRange {
                edge: 1,
                value: Value::of(bad)
            })
        );
        assert_eq!(
            NeighbourGains::try_new(1, 0, bad, t(1.0), t(0.0)),
            Err(LawError::Formation(FormationError::DistanceOutOfRange {
                edge: 0,
                value: Value::of(bad)
            }))
        );
    }
    // From a reference: agents far apart, or distinct but so close that
    // |z| underflows, are out of range, not "coincident".
    let far = [
        Vector2::new(t::<T>(0.0), t(0.0)),
        Vector2::new(sq_overflow::<T>(), t(0.0)),
        Vector2::new(t::<T>(0.0), t(1.0)),
    ];
    assert_eq!(
        Formation::<T, 3, 3>::from_reference(g.clone(), &far),
        Err(FormationError::DistanceOutOfRange {
            edge: 0,
            value: Value::new(f64::INFINITY)
        })
    );
    let close = [
        Vector2::new(t::<T>(0.0), t(0.0)),
        Vector2::new(sq_underflow::<T>() * sq_underflow::<T>(), t(0.0)),
        Vector2::new(t::<T>(0.0), t(1.0)),
    ];
    if close[1].x > T::zero() {
        assert_eq!(
            Formation::<T, 3, 3>::from_reference(g.clone(), &close),
            Err(FormationError::DistanceOutOfRange {
                edge: 0,
                value: Value::new(0.0)
            })
        );
    }
    let same = [close[0], close[0], far[2]];
    assert_eq!(
        Formation::<T, 3, 3>::from_reference(g, &same),
        Err(FormationError::ZeroLengthEdge { edge: 0 })
    );
}
for_both_floats!(fuzz_distance_square_out_of_range);

/// Zero, negative, NaN and infinite distances name the first bad edge.
fn distances_zero_negative_nonfinite<T: Real>() {
    let g = triangle();
    for (bad, want) in [
        (
            0.0,
            FormationError::NonPositiveDistance {
                edge: 2,
                value: Value::new(0.0),
            },
        ),
        (
            -1.0,
            FormationError::NonPositiveDistance {
                edge: 2,
                value: Value::new(-1.0),
            },
        ),
        (f64::NAN, FormationError::NonFiniteDistance { edge: 2 }),
        (f64::INFINITY, FormationError::NonFiniteDistance { edge: 2 }),
    ] {
        assert_eq!(
            Formation::from_distances(g.clone(), &[t(1.0), t(1.0), t::<T>(bad)]),
            Err(want)
        );
    }
}
for_both_floats!(distances_zero_negative_nonfinite);

// ------------------------------------------------------------ laws

fn law_fixture<T: Real>() -> (Formation<T, 3, 3>, [Vector2<T>; 3]) {
    let f = Formation::from_distances(triangle(), &[t(1.0); 3]).unwrap();
    let x = [
        Vector2::new(t(0.0), t(0.0)),
        Vector2::new(t(1.5), t(0.0)),
        Vector2::new(t(0.2), t(0.9)),
    ];
    (f, x)
}

/// Bug (fuzz `laws`): with a right-hand side whose squared norm overflows,
/// the exact closed loop stopped at iteration 0 and returned `u = 0` as
/// "converged" (with a NaN residual). The solve is now done on `b / max|b_i|`.
fn fuzz_exact_solver_large_rhs<T: Real>() {
    let (f, _) = law_fixture::<T>();
    // Edges ~s long with d = 1: e ~ s², b ~ s³ with |b|² beyond the range.
    let s: T = t(if is_f32::<T>() { 1e8 } else { 1e70 });
    let x = [
        Vector2::new(t(0.0), t(0.0)),
        Vector2::new(s, t(0.0)),
        Vector2::new(t(0.0), s),
    ];
    let g6 = GradientLaw::uniform(f.clone(), t(1.0)).unwrap();
    let mut u6 = [Vector2::zeros(); 3];
    g6.compute(&mut (), LawInput::positions(&x), &mut u6)
        .unwrap();
    assert!(u6.iter().all(|p| p.iter().all(|c| c.finite())));
    // η = 0: the exact loop is law (6) itself.
    let law =
        ModifiedLaw::uniform(f, t(1.0), t(0.0), RateSource::Exact(ExactSolver::default())).unwrap();
    let mut st = ModifiedState::<T, 2, 3, 3>::new();
    let mut u = [Vector2::zeros(); 3];
    let rep = law
        .compute(&mut st, LawInput::positions(&x), &mut u)
        .unwrap();
    let sol = rep.solver.unwrap();
    assert!(sol.converged && sol.relative_residual.finite(), "{sol:?}");
    for (a, b) in u.iter().zip(&u6) {
        let scale = b.amax();
        assert!((a - b).amax() <= scale * t(1e-5), "{a} vs {b}");
    }
}
for_both_floats!(fuzz_exact_solver_large_rhs);

/// The exact closed loop always reports a finite residual, even when the
/// system is too ill-conditioned for the type.
fn exact_solver_report_finite<T: Real>() {
    let (f, x) = law_fixture::<T>();
    for eta in [1e3, 1e15, 1e30, 1e300] {
        let eta: T = t(eta);
        if !eta.finite() {
            continue;
        }
        let law = ModifiedLaw::uniform(
            f.clone(),
            t(1.0),
            eta,
            RateSource::Exact(ExactSolver::default()),
        )
        .unwrap();
        let mut st = ModifiedState::<T, 2, 3, 3>::new();
        let mut u = [Vector2::zeros(); 3];
        let rep = law
            .compute(&mut st, LawInput::positions(&x), &mut u)
            .unwrap();
        let s = rep.solver.unwrap();
        assert!(s.relative_residual.finite(), "{s:?}");
        assert!(u.iter().all(|p| p.iter().all(|c| c.finite())));
    }
}
for_both_floats!(exact_solver_report_finite);

/// A solve that truly runs out of iterations is `Ok`, reported as not
/// converged (so the report is not clean), with the last iterate: one CG
/// step on a 6-unknown system leaves a residual far above the tolerance.
fn exact_solver_out_of_iterations<T: Real>() {
    let (f, x) = law_fixture::<T>();
    let run = |max_iterations: usize| {
        let solver = ExactSolver::try_new(t(1e-6), max_iterations).unwrap();
        let law =
            ModifiedLaw::uniform(f.clone(), t(1.0), t(0.5), RateSource::Exact(solver)).unwrap();
        let mut st = ModifiedState::<T, 2, 3, 3>::new();
        let mut u = [Vector2::zeros(); 3];
        let rep = law
            .compute(&mut st, LawInput::positions(&x), &mut u)
            .unwrap();
        (rep, u)
    };
    let (short, u1) = run(1);
    let s = short.solver.unwrap();
    assert!(!s.converged && s.iterations == 1, "{s:?}");
    assert!(s.relative_residual > t(1e-3), "{s:?}");
    assert!(!short.is_clean());
    let (full, u) = run(500);
    let s = full.solver.unwrap();
    assert!(s.converged && s.relative_residual <= t(1e-6), "{s:?}");
    assert!(full.is_clean());
    // The short solve returned its one-step iterate, not the solution.
    let gap = u1
        .iter()
        .zip(&u)
        .map(|(a, b)| (a - b).amax())
        .fold(T::zero(), T::max);
    assert!(gap > t(1e-3) && u1.iter().all(|p| p.iter().all(|c| c.finite())));
}
for_both_floats!(exact_solver_out_of_iterations);

/// Bug (fuzz `laws`): `VelocityLimit::try_new` accepted a `v_max` whose
/// square overflowed, so `|u|² ≤ v_max²` held for every vector, infinite
/// ones included (an infinite input passed through unsaturated); and a
/// finite vector whose `|u|²` overflowed was zeroed instead of scaled.
fn fuzz_velocity_limit_range<T: Real>() {
    for bad in [sq_overflow::<T>(), sq_underflow::<T>()] {
        let e = VelocityLimit::try_new(bad);
        assert!(
            matches!(
                e,
                Err(LawError::InvalidParameter {
                    parameter: "v_max",
                    value,
                    limit: Limit::Range { min, max },
                }) if value == Value::of(bad) && min.get() > 0.0 && max.get() < f64::INFINITY
            ),
            "{e:?}"
        );
    }
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(VelocityLimit::try_new(t::<T>(bad)).is_err());
    }
    let lim = VelocityLimit::try_new(t::<T>(2.0)).unwrap();
    // Finite but |u|² overflows: scaled, direction kept.
    let big = sq_overflow::<T>();
    let mut u = Vector2::new(big * t(3.0), big * t(-4.0));
    let ratio = lim.clamp(&mut u).unwrap();
    assert!((u - Vector2::new(t(1.2), t(-1.6))).amax() < t(1e-5), "{u}");
    assert!(ratio > t(1.0) && ratio.finite());
    // Non-finite: zeroed and flagged.
    let mut u = Vector2::new(t::<T>(f64::INFINITY), t(0.0));
    assert!(lim.clamp(&mut u).is_some());
    assert_eq!(u, Vector2::zeros());
}
for_both_floats!(fuzz_velocity_limit_range);

/// Per-robot controller: stale (old, negative or NaN age), missing and
/// non-finite readings are dropped, and the output stays finite.
fn agent_stale_and_bad_readings<T: Real>() {
    let nb = |agent| NeighbourGains::try_new(agent, agent, t(1.0), t(1.0), t(0.5)).unwrap();
    let ctl = AgentController::<T, 4>::try_new(
        &[nb(0), nb(1), nb(2), nb(3)],
        AgentRate::Measured,
        t(0.05),
    )
    .unwrap();
    let r = |age: f64, off: f64| {
        Some(NeighbourReading {
            offset: Vector2::new(t::<T>(off), t(0.0)),
            velocity: Some(Vector2::new(t(f64::NAN), t(0.0))),
            age: t(age),
        })
    };
    let out = ctl
        .compute(
            &mut AgentState::new(),
            &[
                r(0.5, 2.0),
                r(-1.0, 2.0),
                r(f64::NAN, 2.0),
                r(0.0, f64::INFINITY),
            ],
        )
        .unwrap();
    assert_eq!(out.dropped, 0b1111);
    assert_eq!(out.rejected, 0b1000);
    assert_eq!(out.u, Vector2::zeros());
    let out = ctl
        .compute(&mut AgentState::new(), &[r(0.0, 2.0), None, None, None])
        .unwrap();
    // Non-finite relative velocity: proportional term only, flagged.
    assert_eq!((out.used, out.rate_missing), (1, 0b1));
    assert!(out.u.iter().all(|c| c.finite()));
    // Huge but finite offsets: the contribution overflows and is rejected.
    let huge = sq_overflow::<T>();
    let out = ctl
        .compute(
            &mut AgentState::new(),
            &[r(0.0, huge.as_f64()), None, None, None],
        )
        .unwrap();
    assert_eq!(out.rejected, 0b1);
    assert_eq!(out.u, Vector2::zeros());
    // Wrong number of readings.
    assert_eq!(
        ctl.compute::<2>(&mut AgentState::new(), &[None]),
        Err(LawError::ReadingCount {
            expected: 4,
            got: 1
        })
    );
}
for_both_floats!(agent_stale_and_bad_readings);

/// Step bound: non-finite positions, short workspaces, non-finite periods.
fn step_bound_bad_inputs<T: Real>() {
    let (f, x) = law_fixture::<T>();
    let law = GradientLaw::uniform(f, t(1.0)).unwrap();
    let mut ws = [T::zero(); 36];
    let mut bad = x;
    bad[2].x = t(f64::NAN);
    assert_eq!(
        StepBound::try_new(&law, &bad, &mut ws),
        Err(LawError::Framework(FrameworkError::NonFinitePosition {
            agent: 2
        }))
    );
    assert!(matches!(
        StepBound::try_new(&law, &x, &mut ws[..10]),
        Err(LawError::Framework(FrameworkError::BufferTooSmall { .. }))
    ));
    // The conservative estimate checks the same things first.
    assert_eq!(
        StepBound::estimate(&law, &bad, &mut ws),
        Err(LawError::Framework(FrameworkError::NonFinitePosition {
            agent: 2
        }))
    );
    assert!(matches!(
        StepBound::estimate(&law, &x, &mut ws[..2]),
        Err(LawError::Framework(FrameworkError::BufferTooSmall {
            needed: 3,
            got: 2,
            ..
        }))
    ));
    assert!(StepBound::estimate(&law, &x, &mut ws[..3]).is_ok());
    let b = StepBound::try_new(&law, &x, &mut ws).unwrap();
    for p in [f64::NAN, f64::INFINITY, 0.0, -1.0] {
        assert!(!b.check(t(p)).stable, "period {p}");
    }
}
for_both_floats!(step_bound_bad_inputs);

// ------------------------------------------------------------ arm

/// Bug (fuzz `arm`): `singular_values` formed `JᵀJ`, which overflowed for
/// entries beyond `√max` (NaN values, NaN damping in resolved rate) and
/// underflowed to zero for tiny ones; the closed form could also return
/// `σ1 < σ2` by an ulp. `J` is now scaled by its largest entry and the
/// values sorted.
fn fuzz_singular_values_scaled<T: Real>() {
    let d = Matrix3::from_diagonal(&Vector3::new(t::<T>(3.0), t(-2.0), t(1.0)));
    for s in [sq_overflow::<T>(), sq_underflow::<T>(), t(1.0)] {
        let sv = singular_values(&(d * s));
        let want = Vector3::new(t::<T>(3.0), t(2.0), t(1.0)) * s;
        for i in 0..3 {
            let rel = ((sv[i] - want[i]) / want[i]).abs();
            assert!(rel < t(1e-4), "scale {s}: {sv} vs {want}");
        }
    }
    let z = singular_values(&Matrix3::<T>::zeros());
    assert_eq!(z, Vector3::zeros());
}
for_both_floats!(fuzz_singular_values_scaled);

/// Bug (fuzz `arm`): `resolved_rate` did not validate its `RateOptions`
/// (public fields): NaN or negative `sigma0`/`lambda_max` were used as
/// given. It also returned `Ok` with a NaN or infinite rate when finite
/// inputs overflowed, and a zero rate (scale underflowed to 0) for a huge
/// `q̇*` against a small limit.
fn fuzz_resolved_rate_checks<T: Real>() {
    let arm = elbow::<T>();
    let q = Vector3::new(t(0.1), t(0.5), t(-0.8));
    let xd = Vector3::new(t(0.1), t(0.0), t(0.0));
    for (s0, lm) in [
        (f64::NAN, 0.05),
        (0.02, -1.0),
        (0.0, 0.05),
        (0.02, f64::INFINITY),
    ] {
        let o = RateOptions {
            sigma0: t::<T>(s0),
            lambda_max: t::<T>(lm),
        };
        assert!(arm.resolved_rate(&q, &xd, &o).is_err(), "{o:?}");
    }
    // A tiny, well-conditioned J is inverted (its determinant underflows,
    // so an unscaled inverse would fail and fall back to full damping) …
    let tiny = sq_underflow::<T>();
    let j = Matrix3::identity() * tiny;
    let o = RateOptions {
        sigma0: tiny * t(0.5),
        lambda_max: t(0.05),
    };
    let (v, rep) = arm.resolved_rate_with_jacobian(&j, &xd, &o).unwrap();
    assert!(!rep.damped, "{rep:?}");
    assert!((v.x / (xd.x / tiny) - t(1.0)).abs() < t(1e-5), "{v}");
    // … and when the undamped inverse overflows, that is an error, not
    // Ok(inf).
    let o = RateOptions {
        sigma0: tiny * t(0.5),
        lambda_max: t(0.05),
    };
    let big = Vector3::new(sq_overflow::<T>(), t(0.0), t(0.0));
    assert_eq!(
        arm.resolved_rate_with_jacobian(&j, &big, &o),
        Err(ArmError::NonFinite("qd"))
    );
    // Scale underflow: q̇* = (h, h, 0) against limits of `l`, h/l beyond
    // the range. The direction is kept, within the limits.
    let h = if is_f32::<T>() { 1e30 } else { 1e300 };
    let l = if is_f32::<T>() { 1e-20 } else { 1e-100 };
    let lim = JointLimits::try_new(
        Vector3::repeat(t(f64::NEG_INFINITY)),
        Vector3::repeat(t(f64::INFINITY)),
        Vector3::repeat(t(l)),
    )
    .unwrap();
    let arm = arm.with_limits(lim).unwrap();
    let (v, rep) = arm
        .resolved_rate_with_jacobian(
            &Matrix3::identity(),
            &Vector3::new(t(h), t(-h), t(0.0)),
            &RateOptions::default(),
        )
        .unwrap();
    assert!(rep.saturated);
    assert_eq!(v, Vector3::new(t(l), t(-l), t(0.0)));
}
for_both_floats!(fuzz_resolved_rate_checks);

/// Review findings on the adjugate solves: `J⁻¹ẋ` representable but an
/// intermediate beyond the type's range. (a) `adj(J) ẋ` overflows on the
/// fast path (`J = s·I` with `s² · |ẋ|` beyond the range, `q̇* = ẋ/s`
/// moderate): the scaled slow path answers, no `NonFinite("qd")`. (b) `J`
/// with entries near the type's maximum on the scaled path, where forming
/// `det(J/m) · m` overflowed and gave a silent zero rate.
fn adjugate_intermediates_do_not_overflow<T: Real>() {
    let arm = elbow::<T>();
    let opts = RateOptions::default();
    let big = |f32v: f64, f64v: f64| t::<T>(if is_f32::<T>() { f32v } else { f64v });
    // (a) s = 5e12, ẋ = 2e13 (f32: s² ẋ = 5e38); s = 1e100, ẋ = 1e109
    // (f64: s² ẋ = 1e309). q̇* = ẋ / s, 4 and 1e9 (the arm's rate limit
    // scales it; the direction and the scale say it was found).
    let (s, x) = (big(5e12, 1e100), big(2e13, 1e109));
    let j = Matrix3::identity() * s;
    let xd = Vector3::new(x, t(0.0), t(0.0));
    let (qd, rep) = arm.resolved_rate_with_jacobian(&j, &xd, &opts).unwrap();
    let free = qd.x / rep.scale;
    assert!((free / (x / s) - t(1.0)).abs() < t(1e-5), "{qd} {rep:?}");
    assert!(qd.y == t(0.0) && qd.z == t(0.0), "{qd}");
    // (b) J = 1e38 · M (f32) / 1e307 · M (f64), M with det −4 and σ = 1, 2, 2.
    let m = big(1e38, 1e307);
    #[rustfmt::skip]
    let j = Matrix3::new(
        t(1.0), t(1.0), t(-1.0),
        t(1.0), t(-1.0), t(1.0),
        t(-1.0), t(1.0), t(1.0),
    ) * m;
    let xd = Vector3::new(m, t(0.0), t(0.0));
    let (qd, _) = arm.resolved_rate_with_jacobian(&j, &xd, &opts).unwrap();
    // J⁻¹ = M⁻¹ / m, M⁻¹ e_x = (0.5, 0.5, 0).
    assert!(
        (qd - Vector3::new(t(0.5), t(0.5), t(0.0))).amax() < t(1e-5),
        "{qd}"
    );
}
for_both_floats!(adjugate_intermediates_do_not_overflow);

/// Bug (fuzz `arm`): analytic IK returned `Ok` with infinite joint values
/// for far targets on arms with prismatic joints (`x² + y²` overflowed in
/// the cylindrical and spherical closed forms). Now `Unreachable`.
fn fuzz_ik_far_target<T: Real>() {
    let far = sq_overflow::<T>();
    let target = Vector3::new(far, far, t(0.0));
    let unbounded = JointLimits::unbounded();
    let arms = [
        Kinematics::Cylindrical(CylindricalDims { d1: t(0.2) }),
        Kinematics::Spherical(SphericalDims {
            d1: t(0.4),
            d2: t(0.1),
        }),
        Kinematics::Elbow(ElbowDims {
            d1: t(0.3),
            a2: t(0.4),
            a3: t(0.35),
        }),
        Kinematics::Cartesian(CartesianDims {
            offset: Vector3::zeros(),
        }),
    ];
    for k in arms {
        let arm = Arm3::try_new(k, Isometry3::identity(), unbounded).unwrap();
        assert_eq!(arm.ik(&target), Err(ArmError::Unreachable), "{k:?}");
        // Within √max / 4, prismatic arms still reach far targets.
        if k.kinds()
            .contains(&hitl_formation::arm::JointKind::Prismatic)
        {
            let ok = Vector3::new(t(1e6), t(-2e6), t(3e5));
            let sols = arm.ik(&ok).unwrap();
            for q in sols.iter() {
                assert!(q.iter().all(|c| c.finite()));
                assert!((arm.fk(q) - ok).amax() < t(1.0), "{k:?}: {q}");
            }
        }
    }
    // A base translation that makes `target − t_b` overflow.
    let max: T = t(if is_f32::<T>() { 3e38 } else { 1.7e308 });
    let shifted = Arm3::try_new(
        arms[3],
        Isometry3::translation(-max, t(0.0), t(0.0)),
        unbounded,
    )
    .unwrap();
    assert_eq!(
        shifted.ik(&Vector3::new(max, t(0.0), t(0.0))),
        Err(ArmError::Unreachable)
    );
}
for_both_floats!(fuzz_ik_far_target);

/// Bug (fuzz `arm`): gravity torques returned `Ok` with infinite torques
/// when a finite model overflowed. Now `NonFinite("torques")`.
fn fuzz_gravity_overflow<T: Real>() {
    let arm = elbow::<T>();
    let big = sq_overflow::<T>();
    let link = LinkMass {
        mass: big,
        com: Vector3::new(t(0.1), t(0.0), t(0.0)),
    };
    let g = GravityModel::try_new([link; 3], Vector3::new(t(0.0), t(0.0), -big)).unwrap();
    let q = Vector3::new(t(0.0), t(0.3), t(0.2));
    assert_eq!(g.torques(&arm, &q), Err(ArmError::NonFinite("torques")));
    assert_eq!(g.potential(&arm, &q), Err(ArmError::NonFinite("potential")));
}
for_both_floats!(fuzz_gravity_overflow);

/// IK and DLS on singular and out-of-range targets: errors, never panics.
fn ik_bad_targets<T: Real>() {
    let arm = elbow::<T>();
    for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let target = Vector3::new(t(v), t(0.0), t(0.0));
        assert_eq!(arm.ik(&target), Err(ArmError::NonFinite("target")));
    }
    // Zero and negative DLS options.
    let target = Vector3::new(t(0.4), t(0.0), t(0.5));
    let zero_tol = DlsOptions::<T> {
        tol: t(0.0),
        ..Default::default()
    };
    let neg_step = DlsOptions::<T> {
        max_step: t(-1.0),
        ..Default::default()
    };
    for o in [zero_tol, neg_step] {
        assert!(matches!(
            arm.ik_dls(&target, &Vector3::zeros(), &o),
            Err(ArmError::InvalidParameter { .. })
        ));
    }
}
for_both_floats!(ik_bad_targets);

// ------------------------------------------------------------ impedance

/// Bug (fuzz `impedance`): the builder accepted configurations that fault
/// on every update or hold infinite gains: a subnormal period with a huge
/// cutoff (filter gain `γ = ∞`), a cutoff so low that the filter pole `β`
/// rounds to 1 (the dirty derivatives become accumulators), and gain
/// entries near the type's maximum (the symmetrisation `(A + Aᵀ)/2`
/// overflowed to `∞`).
fn fuzz_impedance_builder_range<T: Real>() {
    let sub: T = t(if is_f32::<T>() { 1e-40 } else { 1e-310 });
    let huge: T = t(if is_f32::<T>() { 3e38 } else { 1.7e308 });
    assert_eq!(
        Impedance::<T>::builder(sub, huge).build(),
        Err(ImpedanceError::OutOfRange("cutoff"))
    );
    assert_eq!(
        Impedance::<T>::builder(t(1e-3), t(1e-20)).build(),
        Err(ImpedanceError::OutOfRange("cutoff"))
    );
    let cfg = Impedance::<T>::builder(t(1e-3), t(100.0))
        .stiffness_diagonal(Vector3::repeat(huge))
        .build()
        .unwrap();
    assert!(cfg.stiffness().iter().all(|x| x.finite()));
    assert_eq!(cfg.stiffness()[(0, 0)], huge);
}
for_both_floats!(fuzz_impedance_builder_range);

/// Bug (fuzz `impedance`): force saturation broke for extreme forces: a
/// force with `|F|` beyond the type's range was scaled to zero (`F / ∞`),
/// and a tiny force whose `|F|²` underflowed counted as `|F| = 0`, passing
/// unsaturated above a tiny limit.
fn fuzz_force_saturation_extremes<T: Real>() {
    let huge: T = t(if is_f32::<T>() { 3e38 } else { 1.7e308 });
    let cfg = Impedance::<T>::builder(t(1e-3), t(100.0))
        .stiffness_diagonal(Vector3::repeat(huge))
        .force_limit(t(10.0))
        .build()
        .unwrap();
    let mut st = ImpedanceState::new();
    let out = cfg.update(&mut st, &Vector3::repeat(t(1.0)));
    assert!(out.status.force_saturated && out.status.fault.is_none());
    assert!(
        (out.force.norm() - t(10.0)).abs() < t(1e-4),
        "{}",
        out.force
    );
    // |F|² of F = (s, s, s) underflows to zero; the limit is below |F|.
    let tiny = sq_underflow::<T>();
    let cfg = Impedance::<T>::builder(t(1e-3), t(100.0))
        .stiffness_diagonal(Vector3::repeat(t(1.0)))
        .force_limit(tiny * t(0.1))
        .build()
        .unwrap();
    let mut st = ImpedanceState::new();
    let out = cfg.update(&mut st, &Vector3::repeat(tiny));
    assert!(out.status.force_saturated, "{out:?}");
    assert!(out.force.amax() <= tiny * t(0.1));
}
for_both_floats!(fuzz_force_saturation_extremes);

/// Non-finite input of every kind faults to zero force and torque and
/// latches; a non-finite state faults too (unit test in src).
fn impedance_nonfinite_faults<T: Real>() {
    let cfg = Impedance::<T>::builder(t(1e-3), t(100.0))
        .stiffness_diagonal(Vector3::repeat(t(100.0)))
        .torque_limits(Vector3::repeat(t(1.0)))
        .build()
        .unwrap();
    let j = Matrix3::<T>::identity();
    let e = Vector3::repeat(t(0.01));
    let nan = Vector3::new(t(f64::NAN), t(0.0), t(0.0));
    type Case<T> = (Vector3<T>, Matrix3<T>, Option<Vector3<T>>, Fault);
    let jnan = Matrix3::from_diagonal(&nan);
    let inf = Vector3::repeat(t(f64::INFINITY));
    let huge = Vector3::repeat(t(if is_f32::<T>() { 1e37 } else { 1e306 }));
    let cases: [Case<T>; 6] = [
        (nan, j, None, Fault::NonFiniteInput("error")),
        // Several bad at once: the documented order (Jacobian, gravity,
        // then the error; an overflowing force after a bad Jacobian).
        (nan, jnan, None, Fault::NonFiniteInput("jacobian")),
        (nan, j, Some(inf), Fault::NonFiniteInput("gravity")),
        (huge, jnan, None, Fault::NonFiniteInput("jacobian")),
        (
            e,
            j * t::<T>(f64::INFINITY),
            None,
            Fault::NonFiniteInput("jacobian"),
        ),
        (e, j, Some(nan), Fault::NonFiniteInput("gravity")),
    ];
    for (e_in, j_in, g, f) in cases {
        let mut st = ImpedanceState::new();
        let out = cfg.step(&mut st, &e_in, &j_in, g.as_ref());
        assert_eq!(out.status.fault, Some(f));
        assert_eq!(
            (out.force, out.torque),
            (Vector3::zeros(), Vector3::zeros())
        );
        // Latched: good input still gives zero until reset.
        let out = cfg.step(&mut st, &e, &j, None);
        assert_eq!(out.status.fault, Some(f));
        st.reset();
        assert!(cfg.step(&mut st, &e, &j, None).status.fault.is_none());
    }
    // Zero Jacobian (singular master): zero torque, no fault.
    let mut st = ImpedanceState::new();
    let out = cfg.step(&mut st, &e, &Matrix3::zeros(), None);
    assert_eq!((out.torque, out.status.fault), (Vector3::zeros(), None));
}
for_both_floats!(impedance_nonfinite_faults);

/// A general DH chain has no closed-form IK; a coincident neighbour is used
/// but flagged as collapsed.
fn no_closed_form_and_collapsed_neighbour<T: Real>() {
    let dh = elbow::<T>().as_dh();
    assert_eq!(
        dh.ik(&Vector3::new(t(0.3), t(0.0), t(0.5))),
        Err(ArmError::NoClosedForm)
    );
    let nb = NeighbourGains::try_new(1, 0, t(1.0), t(1.0), t(0.0)).unwrap();
    let ctl = AgentController::<T, 2>::try_new(&[nb], AgentRate::Proportional, t(0.1)).unwrap();
    let r = NeighbourReading {
        offset: Vector2::new(T::zero(), T::zero()),
        velocity: None,
        age: T::zero(),
    };
    let out = ctl.compute(&mut AgentState::new(), &[Some(r)]).unwrap();
    assert_eq!((out.used, out.collapsed, out.dropped), (1, 0b1, 0));
    assert_eq!(out.u, Vector2::zeros());
}
for_both_floats!(no_closed_form_and_collapsed_neighbour);
