//! The Euler step bound, the derivative filter, saturation, leaders, and
//! bad input for the formation laws. Each test runs for f32 and
//! f64.

mod common;

use common::{for_both_floats, is_f32, strip, t, tet_strip, triangle, v2};
use hitl_formation::error::{Limit, Value};
use hitl_formation::formation::*;
use hitl_formation::framework::FrameworkError;
use hitl_formation::{Real, formation::Formation, graph::Graph};
use nalgebra::{SVector, Vector2};

/// Runs `steps` Euler steps of (6) from `x` + a deterministic perturbation;
/// returns (V at start, V at end) — V at end is `inf` on divergence.
fn euler_run<T: Real, const D: usize, const N: usize, const E: usize>(
    law: &GradientLaw<T, N, E>,
    x: &[SVector<T, D>],
    period: T,
    steps: usize,
) -> (f64, f64) {
    let mut y: Vec<SVector<T, D>> = x
        .iter()
        .enumerate()
        .map(|(i, p)| {
            p + SVector::from_fn(|r, _| t::<T>(1e-3 * (((i * 7 + r * 3) % 5) as f64 - 2.0)))
        })
        .collect();
    let f = law.formation();
    let v0 = f.potential(&y).unwrap().as_f64();
    let mut u = vec![SVector::zeros(); y.len()];
    for _ in 0..steps {
        if law
            .compute(&mut (), LawInput::positions(&y), &mut u)
            .is_err()
        {
            return (v0, f64::INFINITY);
        }
        for (p, q) in y.iter_mut().zip(&u) {
            *p += q * period;
        }
        match f.potential(&y) {
            Ok(v) if v.as_f64() < 1e6 => {}
            _ => return (v0, f64::INFINITY),
        }
    }
    (v0, f.potential(&y).unwrap().as_f64())
}

fn check_bound_on<T: Real, const D: usize, const N: usize, const E: usize>(
    f: Formation<T, N, E>,
    x: &[SVector<T, D>],
    delta: f64,
) {
    let law = GradientLaw::uniform(f, t(delta)).unwrap();
    let n = x.len();
    let mut ws = vec![T::zero(); (D * n) * (D * n)];
    let b = StepBound::try_new(&law, x, &mut ws).unwrap();
    assert!(!b.conservative() && b.lambda_max() > T::zero());
    assert!(b.shape_residual().as_f64() < 1e-5);
    // The Gershgorin estimate is an upper bound.
    let est = StepBound::estimate(&law, x, &mut ws).unwrap();
    assert!(est.conservative() && est.lambda_max() >= b.lambda_max());
    // Uniform gains: (δT)_max = 1/λ_max(RᵀR) = δ · T_max.
    let dt = StepBound::max_delta_period(&law, x, &mut ws)
        .unwrap()
        .as_f64();
    let tmax = b.max_period().as_f64();
    assert!(
        (dt - delta * tmax).abs() <= 1e-4 * dt,
        "{dt} vs {}",
        delta * tmax
    );
    // Just below the bound: converges to the shape.
    let below = t::<T>(0.95 * tmax);
    assert!(b.check(below).stable && b.check(below).step_ratio < T::one());
    let (v0, v_end) = euler_run(&law, x, below, 4000);
    assert!(v_end < 1e-6 * v0, "below the bound: V {v0} -> {v_end}");
    // Well above it: diverges from the shape.
    let above = t::<T>(1.3 * tmax);
    let chk = b.check(above);
    assert!(!chk.stable && chk.gain_headroom < T::one());
    let (v0, v_end) = euler_run(&law, x, above, 400);
    assert!(v_end > 100.0 * v0, "above the bound: V {v0} -> {v_end}");
}

fn euler_bound<T: Real>() {
    let (f, x) = triangle::<T>();
    check_bound_on(f, &x, 2.0);
    let (f, x) = strip::<T>();
    check_bound_on(f, &x, 0.7);
    let (f, x) = tet_strip::<T>();
    check_bound_on(f, &x, 1.5);
}

for_both_floats!(euler_bound);

fn gain_check_answers<T: Real>() {
    let (f, x) = triangle::<T>();
    let law = GradientLaw::uniform(f, t(5.0)).unwrap();
    let mut ws = [T::zero(); 36];
    let b = StepBound::try_new(&law, &x, &mut ws).unwrap();
    // Equilateral unit triangle: λ_max(RᵀR) = 3, so λ_max = 2·5·3 = 30 /s.
    assert!(
        (b.lambda_max().as_f64() - 30.0).abs() < 1e-4,
        "{}",
        b.lambda_max()
    );
    assert!(b.check(t(1e-3)).stable);
    assert!((b.check(t(1e-3)).gain_headroom.as_f64() - 2.0 / 0.03).abs() < 1e-2);
    assert!(!b.check(t(0.1)).stable);
    assert!(!b.check(t(f64::NAN)).stable && !b.check(t(-1.0)).stable);
    assert!(matches!(
        StepBound::try_new(&law, &x, &mut ws[..35]),
        Err(LawError::Framework(FrameworkError::BufferTooSmall { .. }))
    ));
    let bad = [x[0], v2(f64::NAN, 0.0), x[2]];
    assert_eq!(
        StepBound::try_new(&law, &bad, &mut ws),
        Err(LawError::Framework(FrameworkError::NonFinitePosition {
            agent: 1
        }))
    );
    assert_eq!(
        StepBound::estimate(&law, &x[..2], &mut ws),
        Err(LawError::Framework(FrameworkError::PositionCount {
            expected: 3,
            got: 2
        }))
    );
}

for_both_floats!(gain_check_answers);

fn filter_behaviour<T: Real>() {
    // First call: no derivative kick (equals (6)); a ramp in e is then
    // tracked: with the raw difference exactly, filtered asymptotically.
    let g = Graph::<2, 1>::from_edges(2, &[(0, 1)]).unwrap();
    let f = Formation::from_distances(g, &[t::<T>(1.0)]).unwrap();
    let period = 0.01;
    for (filt, settle) in [
        (DifferenceFilter::raw(t(period)).unwrap(), 2),
        (DifferenceFilter::try_new(t(period), t(200.0)).unwrap(), 60),
    ] {
        // The loop closed at these settings is unstable (2ημ = 4 > 2 for the
        // raw difference); this checks the filter on a prescribed ramp, with
        // no loop closed, so it opts out of the construction check.
        let rate = RateSource::Filtered(filt.allow_unstable());
        let m = ModifiedLaw::uniform(f.clone(), t(1.0), t(0.5), rate).unwrap();
        let g6 = GradientLaw::uniform(f.clone(), t(1.0)).unwrap();
        let mut st = ModifiedState::<T, 2, 2, 1>::new();
        let (mut u, mut u6) = ([Vector2::zeros(); 2], [Vector2::zeros(); 2]);
        for n in 0..settle + 1 {
            // |z|² = 2 + 0.5 t: ė = 0.5 m²/s.
            let len = (2.0 + 0.5 * n as f64 * period).sqrt();
            let x = [v2::<T>(0.0, 0.0), v2(len, 0.0)];
            m.compute(&mut st, LawInput::positions(&x), &mut u).unwrap();
            g6.compute(&mut (), LawInput::positions(&x), &mut u6)
                .unwrap();
            if n == 0 {
                assert_eq!(u, u6, "derivative kick on the first call");
                assert_eq!(st.filtered_rates()[0], T::zero());
            }
        }
        let r = st.filtered_rates()[0].as_f64();
        assert!(
            (r - 0.5).abs() < 2e-3 * if is_f32::<T>() { 10.0 } else { 1.0 },
            "rate {r}"
        );
        // After reset, the next call primes again.
        st.reset();
        let x = [v2::<T>(0.0, 0.0), v2(3.0, 0.0)];
        m.compute(&mut st, LawInput::positions(&x), &mut u).unwrap();
        g6.compute(&mut (), LawInput::positions(&x), &mut u6)
            .unwrap();
        assert_eq!(u, u6);
    }
    assert!(filter_alpha_ok::<T>());
}

fn filter_alpha_ok<T: Real>() -> bool {
    let f = DifferenceFilter::try_new(t::<T>(0.001), t(1000.0)).unwrap();
    (f.alpha().as_f64() - 0.5).abs() < 1e-6 && f.cutoff().is_some()
}

for_both_floats!(filter_behaviour);

fn saturation<T: Real>() {
    let lim = VelocityLimit::try_new(t::<T>(0.5)).unwrap();
    let mut u = [
        v2::<T>(3.0, -4.0),
        v2(0.1, 0.2),
        v2(0.0, -0.6),
        v2(f64::NAN, 0.0),
    ];
    let before = u;
    let mut flags = [true; 4];
    let rep = lim.apply(&mut u, Some(&mut flags)).unwrap();
    assert!(rep.active());
    assert_eq!((rep.count, rep.first), (3, Some(0)));
    assert_eq!(flags, [true, false, true, true]);
    for i in [0, 2] {
        assert!((u[i].norm().as_f64() - 0.5).abs() < 1e-6);
        // Same direction.
        let cos = u[i].dot(&before[i]).as_f64() / (u[i].norm() * before[i].norm()).as_f64();
        assert!((cos - 1.0).abs() < 1e-6);
    }
    assert_eq!(u[1], before[1]);
    assert_eq!(u[3], Vector2::zeros());
    assert!((rep.worst_ratio.as_f64() > 1e30) || is_f32::<T>());
    // |u|² overflows but u is finite: scaled through u / max|u_i|, same
    // direction, and the ratio is still |u| / v_max.
    let big = if is_f32::<T>() { 1e20 } else { 1e200 };
    let mut u = [v2::<T>(big, -big)];
    let rep = lim.apply(&mut u, None).unwrap();
    assert!(rep.active());
    assert!((u[0].norm().as_f64() - 0.5).abs() < 1e-6, "{}", u[0]);
    assert!((u[0].x.as_f64() + u[0].y.as_f64()).abs() < 1e-6);
    let want = big * 2f64.sqrt() / 0.5;
    assert!(
        (rep.worst_ratio.as_f64() / want - 1.0).abs() < 1e-5,
        "{}",
        rep.worst_ratio
    );
    // Nothing over the limit (the second at it exactly): nothing changed,
    // nothing reported.
    let mut slow = [v2::<T>(0.3, 0.4), v2(0.0, -0.5)];
    let rep = lim.apply(&mut slow, None).unwrap();
    assert!(!rep.active() && rep.count == 0 && rep.first.is_none());
    assert_eq!(slow, [v2::<T>(0.3, 0.4), v2(0.0, -0.5)]);
    // Only followers.
    let mut u = [v2::<T>(3.0, -4.0), v2(3.0, 0.0)];
    let rep = lim.apply_where(&mut u, None, |i| i != 0).unwrap();
    assert_eq!((rep.count, rep.first), (1, Some(1)));
    // |u_1| / v_max = 3 / 0.5.
    assert!(
        (rep.worst_ratio.as_f64() - 6.0).abs() < 1e-5,
        "{}",
        rep.worst_ratio
    );
    assert_eq!(lim.v_max(), t(0.5));
    assert_eq!(u[0], v2(3.0, -4.0));
    // A short flag buffer is refused with nothing changed: `u[0]` is over
    // the limit and stays as it was, and so does the flag.
    let before = u;
    let mut flags = [true; 1];
    assert_eq!(
        lim.apply(&mut u, Some(&mut flags)),
        Err(LawError::Framework(FrameworkError::BufferTooSmall {
            buffer: "flags",
            needed: 2,
            got: 1
        }))
    );
    assert_eq!((u, flags), (before, [true]));
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert_eq!(
            VelocityLimit::try_new(t::<T>(bad)),
            Err(LawError::InvalidParameter {
                parameter: "v_max",
                value: Value::of(t::<T>(bad)),
                limit: Limit::Positive,
            })
        );
    }
}

for_both_floats!(saturation);

fn leaders<T: Real>() {
    // Leader 0 of a triangle: its entry is (6)/(9) evaluated for it; the
    // followers' entries do not depend on whether 0 is a leader for (6).
    let (f, x) = triangle::<T>();
    let y = [x[0] + v2(0.3, 0.1), x[1], x[2]];
    let g = GradientLaw::uniform(f.clone(), t(1.0)).unwrap();
    let gl = g.clone().with_leaders(&[0]).unwrap();
    assert!(gl.leaders().eq([0]));
    assert!(FormationLaw::<T, 2>::is_leader(&gl, 0) && !FormationLaw::<T, 2>::is_leader(&gl, 1));
    let (mut u, mut ul) = ([Vector2::zeros(); 3], [Vector2::zeros(); 3]);
    g.compute(&mut (), LawInput::positions(&y), &mut u).unwrap();
    gl.compute(&mut (), LawInput::positions(&y), &mut ul)
        .unwrap();
    assert_eq!(u, ul);
    assert!(u[0].norm() > T::zero());
    // Exact (9) with a leader moving at v_L: followers react to the
    // leader's motion through the derivative term.
    let ex = ModifiedLaw::uniform(f, t(1.0), t(2.0), RateSource::Exact(ExactSolver::default()))
        .unwrap()
        .with_leaders(&[0])
        .unwrap();
    let mut st = ModifiedState::<T, 2, 3, 3>::new();
    let v_still = [Vector2::zeros(); 3];
    let v_move = [v2(1.0, 0.0), v2(9.0, 9.0), v2(-9.0, 9.0)];
    let (mut a, mut b) = ([Vector2::zeros(); 3], [Vector2::zeros(); 3]);
    ex.compute(&mut st, LawInput::with_velocities(&x, &v_still), &mut a)
        .unwrap();
    let rep = ex
        .compute(&mut st, LawInput::with_velocities(&x, &v_move), &mut b)
        .unwrap();
    assert!(rep.solver.unwrap().converged);
    assert!(a.iter().all(|p| p.norm().as_f64() < 1e-4));
    // Moving the leader along +x at the shape stretches edge (0,1)... and
    // the followers follow: agent 1 moves along +x too (follower entries of
    // v_move are not read).
    assert!(b[1].x > T::zero());
    assert_eq!(
        ex.compute(&mut st, LawInput::positions(&x), &mut b),
        Err(LawError::MissingVelocities)
    );
    assert!(b.iter().all(|p| *p == Vector2::zeros()));
    let bad_v = [v2(f64::NAN, 0.0), v2(0.0, 0.0), v2(0.0, 0.0)];
    assert_eq!(
        ex.compute(&mut st, LawInput::with_velocities(&x, &bad_v), &mut b),
        Err(LawError::NonFiniteVelocity { agent: 0 })
    );
    // Leader validation.
    assert_eq!(
        g.clone().with_leaders(&[3]).map(|_| ()),
        Err(LawError::LeaderOutOfRange { agent: 3, n: 3 })
    );
    assert_eq!(
        g.with_leaders(&[1, 1]).map(|_| ()),
        Err(LawError::DuplicateLeader { agent: 1 })
    );
}

for_both_floats!(leaders);

/// Gain counts and values are checked: δ > 0 and η ≥ 0, finite, each error
/// naming the gain and the edge.
fn bad_gains<T: Real>() {
    let (f, _) = triangle::<T>();
    let ok = [t::<T>(1.0); 3];
    let m = RateSource::Measured;
    assert_eq!(
        GradientLaw::try_new(f.clone(), &ok[..2]).map(|_| ()),
        Err(LawError::GainCount {
            gain: "delta",
            expected: 3,
            got: 2
        })
    );
    for (bad, err) in [f64::NAN, f64::INFINITY, 0.0, -1.0].map(|bad| {
        let err = LawError::InvalidGain {
            gain: "delta",
            edge: 1,
            value: Value::of(t::<T>(bad)),
            limit: Limit::Positive,
        };
        (bad, err)
    }) {
        let d = [t(1.0), t(bad), t(1.0)];
        assert_eq!(GradientLaw::try_new(f.clone(), &d).map(|_| ()), Err(err));
        assert_eq!(
            ModifiedLaw::try_new(f.clone(), &d, &ok, m).map(|_| ()),
            Err(err)
        );
    }
    for (bad, err) in [f64::NAN, -0.1].map(|bad| {
        let err = LawError::InvalidGain {
            gain: "eta",
            edge: 2,
            value: Value::of(t::<T>(bad)),
            limit: Limit::NonNegative,
        };
        (bad, err)
    }) {
        let e = [t(1.0), t(1.0), t(bad)];
        assert_eq!(
            ModifiedLaw::try_new(f.clone(), &ok, &e, m).map(|_| ()),
            Err(err)
        );
    }
}

for_both_floats!(bad_gains);

/// η = 0 is allowed; the uniform shortcuts validate too.
fn uniform_gains_are_checked<T: Real>() {
    let (f, _) = triangle::<T>();
    let m = RateSource::Measured;
    assert!(ModifiedLaw::uniform(f.clone(), t(1.0), t(0.0), m).is_ok());
    assert_eq!(
        ModifiedLaw::uniform(f.clone(), t(1.0), t(-1.0), m).map(|_| ()),
        Err(LawError::InvalidGain {
            gain: "eta",
            edge: 0,
            value: Value::new(-1.0),
            limit: Limit::NonNegative,
        })
    );
    assert_eq!(
        GradientLaw::uniform(f, t(f64::NAN)).map(|_| ()),
        Err(LawError::InvalidGain {
            gain: "delta",
            edge: 0,
            value: Value::of(t::<T>(f64::NAN)),
            limit: Limit::Positive,
        })
    );
}

for_both_floats!(uniform_gains_are_checked);

/// The filter's period and cut-off and the exact solver's tolerance and
/// iteration count are checked, each error naming its parameter.
fn bad_parameters<T: Real>() {
    // A subnormal period: its reciprocal overflows (every rate would be NaN).
    let tiny = T::MIN_POSITIVE * T::EPSILON;
    for filter in [
        DifferenceFilter::raw(tiny),
        DifferenceFilter::try_new(tiny, t(50.0)),
    ] {
        assert!(
            matches!(
                filter,
                Err(LawError::InvalidParameter {
                    parameter: "period",
                    value,
                    limit: Limit::Range { min, .. },
                }) if value == Value::of(tiny) && min.get() > tiny.as_f64()
            ),
            "{filter:?}"
        );
    }
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let invalid = |parameter| LawError::InvalidParameter {
            parameter,
            value: Value::of(t::<T>(bad)),
            limit: Limit::Positive,
        };
        assert_eq!(DifferenceFilter::raw(t::<T>(bad)), Err(invalid("period")));
        assert_eq!(
            DifferenceFilter::try_new(t::<T>(0.01), t(bad)),
            Err(invalid("cutoff"))
        );
        assert_eq!(
            ExactSolver::try_new(t::<T>(bad), 10),
            Err(invalid("rel_tol"))
        );
    }
    assert_eq!(
        ExactSolver::try_new(t::<T>(1e-6), 0),
        Err(LawError::InvalidParameter {
            parameter: "max_iterations",
            value: Value::new(0.0),
            limit: Limit::Range {
                min: Value::new(1.0),
                max: Value::new(usize::MAX as f64),
            },
        })
    );
}

for_both_floats!(bad_parameters);

/// Every law, every bad position: an error naming the agent, output zeroed,
/// never a panic or NaN.
fn bad_positions<T: Real>() {
    let (laws, g6, good) = isolated_agent::<T>();
    let vel = [Vector2::zeros(); 4];
    for agent in 0..4 {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut x = good;
            x[agent].y = t(bad);
            let want = Err(LawError::Framework(FrameworkError::NonFinitePosition {
                agent,
            }));
            let mut u = [v2::<T>(7.0, 7.0); 4];
            assert_eq!(g6.compute(&mut (), LawInput::positions(&x), &mut u), want);
            assert!(u.iter().all(|p| *p == Vector2::zeros()));
            for law in &laws {
                let mut st = ModifiedState::<T, 2, 4, 3>::new();
                let mut u = [v2::<T>(7.0, 7.0); 4];
                assert_eq!(
                    law.compute(&mut st, LawInput::with_velocities(&x, &vel), &mut u),
                    want,
                    "{:?}",
                    law.rate()
                );
                assert!(u.iter().all(|p| *p == Vector2::zeros()));
            }
        }
        let mut v = vel;
        v[agent].x = t(f64::NAN);
        let mut st = ModifiedState::<T, 2, 4, 3>::new();
        let mut u = [Vector2::zeros(); 4];
        assert_eq!(
            laws[0].compute(&mut st, LawInput::with_velocities(&good, &v), &mut u),
            Err(LawError::NonFiniteVelocity { agent })
        );
    }
}

for_both_floats!(bad_positions);

/// A triangle and an isolated agent 3 (its NaN would not reach any output
/// by itself): law (9) with each rate source, law (6), and positions.
fn isolated_agent<T: Real>() -> (
    [ModifiedLaw<T, 4, 3>; 3],
    GradientLaw<T, 4, 3>,
    [Vector2<T>; 4],
) {
    let g = Graph::<4, 3>::from_edges(4, &[(0, 1), (1, 2), (0, 2)]).unwrap();
    // Flexible on purpose (agent 3 is free): opted out.
    let f = Formation::from_distances(g, &[t::<T>(1.0); 3])
        .unwrap()
        .allow_flexible();
    let filt = DifferenceFilter::try_new(t(0.01), t(50.0)).unwrap();
    let laws = [
        RateSource::Measured,
        RateSource::Filtered(filt),
        RateSource::Exact(ExactSolver::default()),
    ]
    .map(|r| ModifiedLaw::uniform(f.clone(), t(1.0), t(0.5), r).unwrap());
    let g6 = GradientLaw::uniform(f, t(1.0)).unwrap();
    let good = [v2::<T>(0.0, 0.0), v2(1.0, 0.0), v2(0.0, 1.0), v2(5.0, 5.0)];
    (laws, g6, good)
}

/// Wrong position and velocity counts, a short output buffer and missing
/// velocities are errors.
fn bad_counts_and_buffers<T: Real>() {
    let (laws, g6, good) = isolated_agent::<T>();
    let vel = [Vector2::<T>::zeros(); 4];
    let mut u = [Vector2::zeros(); 4];
    assert_eq!(
        g6.compute(&mut (), LawInput::positions(&good[..3]), &mut u),
        Err(LawError::Framework(FrameworkError::PositionCount {
            expected: 4,
            got: 3
        }))
    );
    assert!(matches!(
        g6.compute(&mut (), LawInput::positions(&good), &mut u[..3]),
        Err(LawError::Framework(FrameworkError::BufferTooSmall {
            needed: 4,
            got: 3,
            ..
        }))
    ));
    let mut st = ModifiedState::<T, 2, 4, 3>::new();
    assert_eq!(
        laws[0].compute(&mut st, LawInput::positions(&good), &mut u),
        Err(LawError::MissingVelocities)
    );
    assert_eq!(
        laws[0].compute(&mut st, LawInput::with_velocities(&good, &vel[..2]), &mut u),
        Err(LawError::VelocityCount {
            expected: 4,
            got: 2
        })
    );
}

for_both_floats!(bad_counts_and_buffers);

/// Overflowing but finite positions: an error or a finite output.
fn overflowing_positions<T: Real>() {
    let (_, g6, _) = isolated_agent::<T>();
    let mut u = [Vector2::zeros(); 4];
    let huge = [
        v2::<T>(0.0, 0.0),
        v2(1e200, 0.0),
        v2(0.0, -1e200),
        v2(0.0, 0.0),
    ];
    match g6.compute(&mut (), LawInput::positions(&huge), &mut u) {
        Ok(_) => assert!(u.iter().all(|p| p.iter().all(|c| c.finite()))),
        Err(e) => {
            assert!(matches!(
                e,
                LawError::NonFiniteOutput { .. }
                    | LawError::Framework(FrameworkError::NonFinitePosition { .. })
            ));
            assert!(u.iter().all(|p| *p == Vector2::zeros()));
        }
    }
}

for_both_floats!(overflowing_positions);

/// The filter restarts after an error: no kick from the bad sample.
fn filter_restarts_after_error<T: Real>() {
    let (laws, g6, good) = isolated_agent::<T>();
    let mut u = [Vector2::zeros(); 4];
    let mut st = ModifiedState::<T, 2, 4, 3>::new();
    let far = [v2::<T>(0.0, 0.0), v2(2.0, 0.0), v2(0.0, 2.0), v2(5.0, 5.0)];
    laws[1]
        .compute(&mut st, LawInput::positions(&good), &mut u)
        .unwrap();
    let mut x = good;
    x[1].x = t(f64::NAN);
    assert!(
        laws[1]
            .compute(&mut st, LawInput::positions(&x), &mut u)
            .is_err()
    );
    laws[1]
        .compute(&mut st, LawInput::positions(&far), &mut u)
        .unwrap();
    let mut u6 = [Vector2::zeros(); 4];
    g6.compute(&mut (), LawInput::positions(&far), &mut u6)
        .unwrap();
    assert_eq!(u, u6);
}

for_both_floats!(filter_restarts_after_error);

/// Every agent has an edge, so the final check sums the output alone: a
/// non-finite position or velocity must still reach it, whatever the gains
/// (`η = 0` included), and also across a collapsed edge (`z = 0`).
fn bad_inputs_every_agent_linked<T: Real>() {
    // A triangle and a pendant agent 3 on agent 0.
    let g = Graph::<4, 4>::from_edges(4, &[(0, 1), (1, 2), (0, 2), (0, 3)]).unwrap();
    // Flexible on purpose (agent 3 swings about agent 0): opted out.
    let f = Formation::from_distances(g, &[t::<T>(1.0); 4])
        .unwrap()
        .allow_flexible();
    let filt = DifferenceFilter::try_new(t(0.01), t(50.0)).unwrap();
    let good = [v2::<T>(0.0, 0.0), v2(1.0, 0.0), v2(0.0, 1.0), v2(-1.0, 0.0)];
    // Agents 1 and 2 coincide: edge (1, 2) has z = 0.
    let coincident = [v2::<T>(0.0, 0.0), v2(1.0, 0.0), v2(1.0, 0.0), v2(-1.0, 0.0)];
    let vel = [v2::<T>(0.1, 0.0), v2(0.0, 0.2), v2(-0.1, 0.0), v2(0.0, 0.0)];
    let g6 = GradientLaw::uniform(f.clone(), t(1.0)).unwrap();
    for eta in [0.0, 0.5] {
        let m = ModifiedLaw::uniform(f.clone(), t(1.0), t(eta), RateSource::Measured).unwrap();
        let mf =
            ModifiedLaw::uniform(f.clone(), t(1.0), t(eta), RateSource::Filtered(filt)).unwrap();
        for base in [good, coincident] {
            for agent in 0..4 {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    for axis in 0..2 {
                        let mut x = base;
                        x[agent][axis] = t(bad);
                        let want = Err(LawError::Framework(FrameworkError::NonFinitePosition {
                            agent,
                        }));
                        let mut u = [v2::<T>(7.0, 7.0); 4];
                        assert_eq!(g6.compute(&mut (), LawInput::positions(&x), &mut u), want);
                        assert!(u.iter().all(|p| *p == Vector2::zeros()));
                        let mut st = ModifiedState::<T, 2, 4, 4>::new();
                        let input = LawInput::with_velocities(&x, &vel);
                        assert_eq!(m.compute(&mut st, input, &mut u), want, "eta {eta}");
                        // Filtered, unprimed and primed.
                        let mut st = ModifiedState::<T, 2, 4, 4>::new();
                        assert_eq!(mf.compute(&mut st, input, &mut u), want, "eta {eta}");
                        mf.compute(&mut st, LawInput::positions(&base), &mut u)
                            .unwrap();
                        assert_eq!(mf.compute(&mut st, input, &mut u), want, "eta {eta}");
                        // A non-finite velocity reaches the measured law's output.
                        let mut v = vel;
                        v[agent][axis] = t(bad);
                        let input = LawInput::with_velocities(&base, &v);
                        let mut st = ModifiedState::<T, 2, 4, 4>::new();
                        assert_eq!(
                            m.compute(&mut st, input, &mut u),
                            Err(LawError::NonFiniteVelocity { agent }),
                            "eta {eta}, agent {agent}, axis {axis}, {bad}"
                        );
                        assert!(u.iter().all(|p| *p == Vector2::zeros()));
                    }
                }
            }
        }
    }
}

for_both_floats!(bad_inputs_every_agent_linked);

/// Coincident agents: the collapsed edge is flagged and adds nothing, and
/// the other edges still act. Agents 1 and 2 coincide 1.5 m from agent 0
/// (edge 2 collapsed; edges 0 and 1 too long, `e = 1.25 m²`), so (6) gives
/// `u_0 = −Σ e z = (3.75, 0)` and `u_1 = u_2 = (−1.875, 0)` m/s. With every
/// agent coincident, every edge is collapsed and `u = 0` is all that is
/// left to check: finite, flagged.
fn coincident<T: Real>() {
    let (f, _) = triangle::<T>();
    let x = [v2::<T>(0.0, 0.0), v2(1.5, 0.0), v2(1.5, 0.0)];
    let g6 = GradientLaw::uniform(f.clone(), t(1.0)).unwrap();
    let mut u = [Vector2::zeros(); 3];
    let rep = g6
        .compute(&mut (), LawInput::positions(&x), &mut u)
        .unwrap();
    assert_eq!((rep.collapsed_edges, rep.first_collapsed), (1, Some(2)));
    assert!(!rep.is_clean());
    let want = [v2::<T>(3.75, 0.0), v2(-1.875, 0.0), v2(-1.875, 0.0)];
    for (a, b) in u.iter().zip(&want) {
        assert!((a - b).amax() <= t(1e-6), "{a} vs {b}");
    }
    let x_all = [v2::<T>(0.5, 0.5); 3];
    for r in [
        RateSource::Measured,
        RateSource::Exact(ExactSolver::default()),
    ] {
        let m = ModifiedLaw::uniform(f.clone(), t(1.0), t(1.0), r).unwrap();
        let mut st = ModifiedState::<T, 2, 3, 3>::new();
        let vel = [Vector2::zeros(); 3];
        let rep = m
            .compute(&mut st, LawInput::with_velocities(&x_all, &vel), &mut u)
            .unwrap();
        assert_eq!((rep.collapsed_edges, rep.first_collapsed), (3, Some(0)));
        assert!(u.iter().all(|p| *p == Vector2::zeros()));
    }
}

for_both_floats!(coincident);

/// The per-robot controller: stale, missing, NaN neighbours are dropped and
/// flagged; u stays finite; a re-acquired neighbour gets no derivative kick.
fn per_robot_faults<T: Real>() {
    let (_, x, _, ctl) = agent_zero::<T>();
    assert_eq!(ctl.neighbour_count(), 2);
    assert!(ctl.slots().eq([(1, 0), (2, 1)]));
    let mut st = AgentState::new();
    let reading = |j: usize, age: f64| reading_of(&x, j, age);
    let both = ctl
        .compute(&mut st, &[reading(1, 0.0), reading(2, 0.0)])
        .unwrap();
    assert!(both.is_clean() && both.used == 2);
    for (readings, dropped, rejected) in [
        ([reading(1, 0.0), None], 0b10, 0),
        ([reading(1, 0.0), reading(2, 0.5)], 0b10, 0),
        ([reading(1, 0.0), reading(2, f64::NAN)], 0b10, 0),
        ([reading(1, 0.0), reading(2, -1.0)], 0b10, 0),
        (
            [
                reading(1, 0.0),
                Some(NeighbourReading {
                    offset: v2(f64::NAN, 0.0),
                    velocity: None,
                    age: t(0.0),
                }),
            ],
            0b10,
            0b10,
        ),
        (
            [
                Some(NeighbourReading {
                    offset: v2(f64::INFINITY, 0.0),
                    velocity: None,
                    age: t(0.0),
                }),
                None,
            ],
            0b11,
            0b01,
        ),
    ] {
        let out = ctl.compute(&mut st, &readings).unwrap();
        assert_eq!((out.dropped, out.rejected), (dropped, rejected));
        assert!(out.u.iter().all(|c| c.finite()));
        assert!(!out.is_clean());
    }
}

for_both_floats!(per_robot_faults);

/// The per-robot fixture: law (9) on the unit triangle with the difference
/// filter, and the controller of agent 0 (readings at most 20 ms old).
fn agent_zero<T: Real>() -> (
    Formation<T, 3, 3>,
    [Vector2<T>; 3],
    ModifiedLaw<T, 3, 3>,
    AgentController<T, 4>,
) {
    let (f, x) = triangle::<T>();
    let filt = DifferenceFilter::try_new(t(0.01), t(50.0)).unwrap();
    let m = ModifiedLaw::uniform(f.clone(), t(1.0), t(0.5), RateSource::Filtered(filt)).unwrap();
    let ctl = AgentController::<T, 4>::from_modified(&m, 0, t(0.02)).unwrap();
    (f, x, m, ctl)
}

/// Agent 0's reading of neighbour `j` (positions `x`), 0.1 m off the shape
/// along x, `age` s old, without a velocity.
fn reading_of<T: Real>(x: &[Vector2<T>; 3], j: usize, age: f64) -> Option<NeighbourReading<T, 2>> {
    Some(NeighbourReading {
        offset: x[j] - x[0] + v2(0.1, 0.0),
        velocity: None,
        age: t::<T>(age),
    })
}

/// A neighbour that comes back gets no derivative kick (its filter
/// restarted); with measured rates a missing velocity leaves the
/// proportional term alone, flagged.
fn per_robot_reacquires_without_kick<T: Real>() {
    let (f, x, _, ctl) = agent_zero::<T>();
    let reading = |j: usize, age: f64| reading_of(&x, j, age);
    // Neighbour 1 alone, after neighbour 2 vanished: u only from neighbour 1.
    let mut st = AgentState::new();
    let only1 = ctl.compute(&mut st, &[reading(1, 0.0), None]).unwrap();
    assert_eq!(only1.used, 1);
    // Neighbour 2 comes back far away: no derivative kick (its filter
    // restarted), so its contribution is the proportional term only.
    let back = ctl
        .compute(
            &mut st,
            &[
                reading(1, 0.0),
                Some(NeighbourReading {
                    offset: v2(0.0, 3.0),
                    velocity: None,
                    age: t(0.0),
                }),
            ],
        )
        .unwrap();
    let p = v2::<T>(0.0, 3.0);
    let prop2 = p * (p.norm_squared() - t(1.0));
    let again1 = ctl
        .compute(&mut AgentState::new(), &[reading(1, 0.0), None])
        .unwrap();
    assert!(((back.u - again1.u) - prop2).norm().as_f64() < 1e-4);
    // Measured rates with a missing velocity: proportional term only, flagged.
    let mm = ModifiedLaw::uniform(f, t(1.0), t(0.5), RateSource::Measured).unwrap();
    let cm = AgentController::<T, 4>::from_modified(&mm, 0, t(0.02)).unwrap();
    let out = cm
        .compute(&mut AgentState::new(), &[reading(1, 0.0), reading(2, 0.0)])
        .unwrap();
    assert_eq!((out.rate_missing, out.dropped), (0b11, 0));
}

for_both_floats!(per_robot_reacquires_without_kick);

/// A neighbour whose filter was primed, then dropped for a tick, comes back
/// with no derivative kick: dropping it restarts its filter, so the first
/// tick back is the proportional term alone, exactly as for a neighbour
/// never seen. (Keeping the old filter memory would difference the error
/// across the gap: `ė ≈ (9 − 0.2)/0.01 ≈ 900 m²/s`, a kick of hundreds.)
fn per_robot_reacquires_a_primed_neighbour_without_kick<T: Real>() {
    let (_, x, _, ctl) = agent_zero::<T>();
    let reading = |j: usize, age: f64| reading_of(&x, j, age);
    let far = Some(NeighbourReading {
        offset: v2::<T>(0.0, 3.0),
        velocity: None,
        age: t(0.0),
    });
    // Prime both filters over a few ticks, then lose neighbour 2.
    let mut st = AgentState::new();
    for _ in 0..3 {
        ctl.compute(&mut st, &[reading(1, 0.0), reading(2, 0.0)])
            .unwrap();
    }
    let gap = ctl.compute(&mut st, &[reading(1, 0.0), None]).unwrap();
    assert_eq!((gap.used, gap.dropped), (1, 0b10));
    let back = ctl.compute(&mut st, &[reading(1, 0.0), far]).unwrap();
    // The same tick from memory where neighbour 2 was never seen.
    let mut fresh2 = AgentState::new();
    for _ in 0..4 {
        ctl.compute(&mut fresh2, &[reading(1, 0.0), None]).unwrap();
    }
    let want = ctl.compute(&mut fresh2, &[reading(1, 0.0), far]).unwrap();
    assert_eq!(back.u, want.u);
    // The proportional term of neighbour 2 is what changed; no more.
    let p = v2::<T>(0.0, 3.0);
    let prop2 = p * (p.norm_squared() - t(1.0));
    let only1 = ctl
        .compute(&mut AgentState::new(), &[reading(1, 0.0), None])
        .unwrap();
    assert!(((back.u - only1.u) - prop2).norm().as_f64() < 1e-3);
}

for_both_floats!(per_robot_reacquires_a_primed_neighbour_without_kick);

/// The controller's `max_age` (20 ms here) is inclusive: a reading exactly
/// that old is used, the next representable age above it is stale.
fn per_robot_age_limit_is_inclusive<T: Real>() {
    let (_, x, _, ctl) = agent_zero::<T>();
    let limit = t::<T>(0.02);
    let above = if is_f32::<T>() {
        T::of_f64(f64::from(0.02f32.next_up()))
    } else {
        T::of_f64(0.02f64.next_up())
    };
    assert!(above > limit);
    for (age, dropped) in [(limit, 0), (above, 0b10)] {
        let r2 = reading_of(&x, 2, 0.0).map(|r| NeighbourReading { age, ..r });
        let out = ctl
            .compute(&mut AgentState::new(), &[reading_of(&x, 1, 0.0), r2])
            .unwrap();
        assert_eq!(out.dropped, dropped, "age {age:?}");
        assert_eq!(out.used, if dropped == 0 { 2 } else { 1 });
    }
}

for_both_floats!(per_robot_age_limit_is_inclusive);

/// `NeighbourGains` keeps what it was given, and `AgentState::reset`
/// restarts every filter: after a reset, the tick is the tick of fresh
/// memory (no derivative from the samples before it).
fn neighbour_gains_and_reset<T: Real>() {
    let g = NeighbourGains::try_new(3, 7, t::<T>(0.25), t(2.0), t(0.5)).unwrap();
    assert_eq!((g.agent(), g.edge()), (3, 7));
    assert_eq!(
        (g.distance(), g.delta(), g.eta()),
        (t(0.25), t(2.0), t(0.5))
    );
    let (_, x, _, ctl) = agent_zero::<T>();
    let shifted = |j: usize, s: f64| {
        reading_of(&x, j, 0.0).map(|r| NeighbourReading {
            offset: r.offset + v2(s, 0.0),
            ..r
        })
    };
    let mut st = AgentState::new();
    for k in 0..3 {
        let s = 0.05 * k as f64;
        ctl.compute(&mut st, &[shifted(1, s), shifted(2, s)])
            .unwrap();
    }
    let now = [shifted(1, 0.3), shifted(2, 0.3)];
    let mut kept = st.clone();
    st.reset();
    let after = ctl.compute(&mut st, &now).unwrap();
    let fresh = ctl.compute(&mut AgentState::new(), &now).unwrap();
    assert_eq!(after.u, fresh.u);
    // Without the reset the filters difference across the jump: not equal.
    let primed = ctl.compute(&mut kept, &now).unwrap();
    assert!(
        (primed.u - fresh.u).norm() > t(1.0),
        "{} vs {}",
        primed.u,
        fresh.u
    );
}

for_both_floats!(neighbour_gains_and_reset);

/// A neighbour is flagged collapsed below `COLLAPSED_LENGTH_RATIO · d`
/// (here 2 mm for `d = 2 m`), on both sides of the threshold, and not at
/// half the prescribed distance. A contribution that overflows is dropped
/// and rejected, and the other neighbour still counts.
fn per_robot_collapse_threshold<T: Real>() {
    let gains = [
        NeighbourGains::try_new(1, 0, t::<T>(2.0), t(1.0), t(0.0)).unwrap(),
        NeighbourGains::try_new(2, 1, t::<T>(2.0), t(1.0), t(0.0)).unwrap(),
    ];
    let ctl = AgentController::<T, 4>::try_new(&gains, AgentRate::Proportional, t(0.02)).unwrap();
    let at = |len: f64| {
        Some(NeighbourReading {
            offset: v2::<T>(len, 0.0),
            velocity: None,
            age: t(0.0),
        })
    };
    let rho = COLLAPSED_LENGTH_RATIO;
    for (len, collapsed) in [(1.8 * rho, 0b10), (2.2 * rho, 0), (1.0, 0)] {
        let out = ctl
            .compute(&mut AgentState::new(), &[at(2.0), at(len)])
            .unwrap();
        assert_eq!(out.collapsed, collapsed, "|p| = {len} m");
        assert_eq!((out.used, out.dropped), (2, 0));
    }
    // |p| finite, |p|² finite, but p (δ e) overflows.
    let huge = if is_f32::<T>() { 1e13 } else { 1e120 };
    let out = ctl
        .compute(&mut AgentState::new(), &[at(2.0), at(huge)])
        .unwrap();
    assert_eq!((out.used, out.dropped, out.rejected), (1, 0b10, 0b10));
    assert!(out.u.iter().all(|v| v.finite()));
}

for_both_floats!(per_robot_collapse_threshold);

/// The collapse test is strict, `|p|² < ρ² d²`: an offset whose square is
/// the threshold to the last bit is not collapsed, the next one below is.
/// `d = 1.5 m` is a distance for which such an offset exists in both
/// `f32` and `f64` (found by stepping through the floats around the root).
fn per_robot_collapse_boundary_is_strict<T: Real>() {
    let d = t::<T>(1.5);
    let gains = [NeighbourGains::try_new(1, 0, d, t(1.0), t(0.0)).unwrap()];
    let ctl = AgentController::<T, 2>::try_new(&gains, AgentRate::Proportional, t(0.02)).unwrap();
    let thr = t::<T>(COLLAPSED_LENGTH_RATIO * COLLAPSED_LENGTH_RATIO) * (d * d);
    let (on, below) = if is_f32::<T>() {
        let (on, below) = boundary_f32(thr.as_f64() as f32);
        (f64::from(on), f64::from(below))
    } else {
        boundary_f64(thr.as_f64())
    };
    for (len, collapsed) in [(on, 0), (below, 0b1)] {
        let p = v2::<T>(len, 0.0);
        let reading = Some(NeighbourReading {
            offset: p,
            velocity: None,
            age: t(0.0),
        });
        let out = ctl.compute(&mut AgentState::new(), &[reading]).unwrap();
        assert_eq!(
            out.collapsed,
            collapsed,
            "|p| = {len:e} m, |p|² = {:e}",
            p.norm_squared().as_f64()
        );
    }
}

for_both_floats!(per_robot_collapse_boundary_is_strict);

/// `fn $name(thr) -> (on, below)`: the offset whose square is `thr`
/// exactly, and the largest below it whose square is less, in `$f`.
macro_rules! boundary {
    ($name:ident, $f:ty) => {
        fn $name(thr: $f) -> ($f, $f) {
            let mut y = thr.sqrt();
            for _ in 0..60 {
                y = y.next_down();
            }
            let on = (0..120)
                .map(|k| (0..k).fold(y, |v, _| v.next_up()))
                .find(|v| v * v == thr)
                .expect("an exact root near sqrt(thr)");
            let mut below = on.next_down();
            while below * below >= thr {
                below = below.next_down();
            }
            (on, below)
        }
    };
}

boundary!(boundary_f64, f64);
boundary!(boundary_f32, f32);

/// The per-robot controller's errors: reading count, a centralised rate,
/// agent and capacity out of range, bad age limit and gains.
fn per_robot_errors<T: Real>() {
    let (_, x, m, ctl) = agent_zero::<T>();
    let reading = |j: usize, age: f64| reading_of(&x, j, age);
    let mut st = AgentState::new();
    assert_eq!(
        ctl.compute(&mut st, &[reading(1, 0.0)]).map(|_| ()),
        Err(LawError::ReadingCount {
            expected: 2,
            got: 1
        })
    );
    let ex = ModifiedLaw::uniform(
        triangle::<T>().0,
        t(1.0),
        t(0.5),
        RateSource::Exact(ExactSolver::default()),
    )
    .unwrap();
    assert_eq!(
        AgentController::<T, 4>::from_modified(&ex, 0, t(0.1)).map(|_| ()),
        Err(LawError::CentralisedRate)
    );
    assert_eq!(
        AgentController::<T, 4>::from_modified(&m, 3, t(0.1)).map(|_| ()),
        Err(LawError::AgentOutOfRange { agent: 3, n: 3 })
    );
    assert_eq!(
        AgentController::<T, 1>::from_modified(&m, 0, t(0.1)).map(|_| ()),
        Err(LawError::NeighbourCapacity {
            requested: 2,
            capacity: 1
        })
    );
    assert_eq!(
        AgentController::<T, 4>::from_modified(&m, 0, t(f64::NAN)).map(|_| ()),
        Err(LawError::InvalidParameter {
            parameter: "max_age",
            value: Value::of(t::<T>(f64::NAN)),
            limit: Limit::Range {
                min: Value::new(0.0),
                max: Value::new(f64::INFINITY),
            },
        })
    );
}

for_both_floats!(per_robot_errors);

/// A neighbour's gains are checked as the law's: η ≥ 0 and a positive
/// distance.
fn neighbour_gains_are_checked<T: Real>() {
    assert_eq!(
        NeighbourGains::try_new(1, 0, t::<T>(1.0), t(1.0), t(-1.0)).map(|_| ()),
        Err(LawError::InvalidGain {
            gain: "eta",
            edge: 0,
            value: Value::new(-1.0),
            limit: Limit::NonNegative,
        })
    );
    assert_eq!(
        NeighbourGains::try_new(1, 0, t::<T>(0.0), t(1.0), t(0.0)).map(|_| ()),
        Err(LawError::Formation(FormationError::NonPositiveDistance {
            edge: 0,
            value: Value::new(0.0),
        }))
    );
}

for_both_floats!(neighbour_gains_are_checked);

#[test]
fn errors_display_and_are_errors() {
    fn is_error<E: core::error::Error + Copy>(_: E) {}
    let e = LawError::InvalidGain {
        gain: "delta",
        edge: 4,
        value: Value::new(0.0),
        limit: Limit::Positive,
    };
    is_error(e);
    assert!(e.to_string().contains("edge 4"));
    assert!(
        LawError::InvalidGain {
            gain: "eta",
            edge: 2,
            value: Value::new(f64::NAN),
            limit: Limit::NonNegative,
        }
        .to_string()
        .contains("eta")
    );
}

/// The collapse threshold `|z_k| < ρ d_k` (`ρ` = `COLLAPSED_LENGTH_RATIO`)
/// is exact: the edge pass flags with a margin (`|z_k|² < 2ρ² d_k²`) and
/// the report counts exactly, so an edge just inside `ρ d_k` is counted,
/// one in the margin band (`ρ < |z_k|/d_k < √2 ρ`) is not and leaves the
/// report clean, and the flagged edge is named by its label.
fn collapse_threshold<T: Real>() {
    let rho = COLLAPSED_LENGTH_RATIO;
    let f =
        Formation::from_distances(Graph::<3, 3>::triangle().unwrap(), &[t::<T>(2.0); 3]).unwrap();
    // Agent 2 at distance s·d from agent 1 (edge 2 = (1, 2)), d = 2 m.
    for (s, counted) in [(0.9 * rho, true), (1.2 * rho, false), (1.5 * rho, false)] {
        let x = [v2::<T>(0.0, 0.0), v2(2.0, 0.0), v2(2.0 + 2.0 * s, 0.0)];
        let vel = [v2::<T>(0.1, 0.0), v2(0.0, 0.2), v2(-0.1, 0.0)];
        let want = if counted { (1, Some(2)) } else { (0, None) };
        let g6 = GradientLaw::uniform(f.clone(), t(1.0)).unwrap();
        let mut u = [Vector2::zeros(); 3];
        let rep = g6
            .compute(&mut (), LawInput::positions(&x), &mut u)
            .unwrap();
        assert_eq!((rep.collapsed_edges, rep.first_collapsed), want, "s = {s}");
        assert_eq!(rep.is_clean(), !counted);
        let filter = DifferenceFilter::try_new(t(1e-3), t(50.0)).unwrap();
        for r in [RateSource::Measured, RateSource::Filtered(filter)] {
            let m = ModifiedLaw::uniform(f.clone(), t(1.0), t(0.5), r).unwrap();
            let mut st = ModifiedState::<T, 2, 3, 3>::new();
            let rep = m
                .compute(&mut st, LawInput::with_velocities(&x, &vel), &mut u)
                .unwrap();
            assert_eq!((rep.collapsed_edges, rep.first_collapsed), want, "s = {s}");
        }
    }
}

for_both_floats!(collapse_threshold);
