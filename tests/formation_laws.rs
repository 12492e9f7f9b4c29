//! Property and integration tests of the formation laws (6) and (9):
//! invariants, per-robot agreement, step bound, bad input.

mod common;

use common::*;
use hitl_formation::formation::*;
use hitl_formation::framework::FrameworkError;
use hitl_formation::{Real, formation::Formation};
use nalgebra::{SMatrix, SVector};
use proptest::prelude::*;

type State<T, const D: usize> = ModifiedState<T, D, NC, EC>;

fn gradient<T: Real, const D: usize>(c: &Case) -> GradientLaw<T, NC, EC> {
    let f = formation::<T, D>(c);
    let m = f.graph().edge_count();
    let d: Vec<T> = c.delta[..m].iter().map(|&v| T::of_f64(v)).collect();
    GradientLaw::try_new(f, &d).unwrap()
}

fn modified<T: Real, const D: usize>(
    c: &Case,
    eta_scale: f64,
    rate: RateSource<T>,
) -> ModifiedLaw<T, NC, EC> {
    let f = formation::<T, D>(c);
    let m = f.graph().edge_count();
    let d: Vec<T> = c.delta[..m].iter().map(|&v| T::of_f64(v)).collect();
    let e: Vec<T> = c.eta[..m]
        .iter()
        .map(|&v| T::of_f64(v * eta_scale))
        .collect();
    // The cases draw shapes and gains at random, many of them unstable when
    // sampled with a filtered rate; these tests compare outputs, not
    // stability (tests/certificate.rs does that), so they opt out.
    let rate = match rate {
        RateSource::Filtered(f) => RateSource::Filtered(f.allow_unstable()),
        r => r,
    };
    ModifiedLaw::try_new(f, &d, &e, rate).unwrap()
}

fn zeros<T: Real, const D: usize>(n: usize) -> Vec<SVector<T, D>> {
    vec![SVector::zeros(); n]
}

// ---------------------------------------------------------------- checks

/// (6) equals −∇V_δ by central finite differences of V_δ in f64.
fn check_fd<T: Real, const D: usize>(c: &Case) -> Result<(), TestCaseError> {
    let law = gradient::<T, D>(c);
    let x = points::<T, D>(&c.x, c.n);
    let mut u = zeros::<T, D>(c.n);
    law.compute(&mut (), LawInput::positions(&x), &mut u)
        .unwrap();
    let g = law.formation().graph();
    let d2: Vec<f64> = law
        .formation()
        .distances_squared()
        .iter()
        .map(|v| v.as_f64())
        .collect();
    let delta: Vec<f64> = law.delta().iter().map(|v| v.as_f64()).collect();
    let mut xf: Vec<SVector<f64, D>> = x.iter().map(to64).collect();
    let h = 1e-5;
    let sc = scale(law.formation(), &delta, &x);
    for i in 0..c.n {
        for r in 0..D {
            let x0 = xf[i][r];
            xf[i][r] = x0 + h;
            let vp = potential_f64(g, &d2, &delta, &xf);
            xf[i][r] = x0 - h;
            let vm = potential_f64(g, &d2, &delta, &xf);
            xf[i][r] = x0;
            let fd = -(vp - vm) / (2.0 * h);
            let got = u[i][r].as_f64();
            prop_assert!(
                (got - fd).abs() <= 1e-6 * sc + 10.0 * rel_tol::<T>() * sc,
                "agent {i} axis {r}: u = {got}, -dV/dx = {fd}"
            );
        }
    }
    Ok(())
}

/// The torque-like sum `Σ x_i × u_i` (z only in 2D).
fn torque<const D: usize>(x: &[SVector<f64, D>], u: &[SVector<f64, D>]) -> [f64; 3] {
    let mut t = [0.0; 3];
    for (p, q) in x.iter().zip(u) {
        if D == 2 {
            t[2] += p[0] * q[1] - p[1] * q[0];
        } else {
            t[0] += p[1] * q[2] - p[2] * q[1];
            t[1] += p[2] * q[0] - p[0] * q[2];
            t[2] += p[0] * q[1] - p[1] * q[0];
        }
    }
    t
}

/// Σu_i = 0 and Σ x_i × u_i = 0 for (6) and (9) (symmetric gains, no
/// leader).
fn check_sums<T: Real, const D: usize>(c: &Case) -> Result<(), TestCaseError> {
    let x = points::<T, D>(&c.x, c.n);
    let v = points::<T, D>(&c.v, c.n);
    let mut u = zeros::<T, D>(c.n);
    let g = gradient::<T, D>(c);
    let m = modified::<T, D>(c, 1.0, RateSource::Measured);
    let mut st = State::<T, D>::new();
    for pass in 0..2 {
        if pass == 0 {
            g.compute(&mut (), LawInput::positions(&x), &mut u).unwrap();
        } else {
            m.compute(&mut st, LawInput::with_velocities(&x, &v), &mut u)
                .unwrap();
        }
        let sc = scale(g.formation(), &c.delta, &x) * (1.0 + 10.0 * c.eta[0]);
        let sum: SVector<f64, D> = u.iter().map(to64).sum();
        prop_assert!(sum.amax() <= 20.0 * rel_tol::<T>() * sc, "Σu = {sum}");
        let xf: Vec<_> = x.iter().map(to64).collect();
        let uf: Vec<_> = u.iter().map(to64).collect();
        let t = torque(&xf, &uf);
        for a in t {
            prop_assert!(a.abs() <= 100.0 * rel_tol::<T>() * sc, "Σx×u = {t:?}");
        }
    }
    Ok(())
}

/// Rotating and translating the configuration rotates u (and (9)'s with
/// velocities rotated too).
fn check_equivariance<T: Real, const D: usize>(c: &Case) -> Result<(), TestCaseError> {
    let q = rotation::<D>(&c.rot);
    let t = SVector::<f64, D>::from_fn(|r, _| c.trans[r]);
    let x = points::<f64, D>(&c.x, c.n);
    let v = points::<f64, D>(&c.v, c.n);
    let xt: Vec<SVector<T, D>> = x.iter().map(from64).collect();
    let vt: Vec<SVector<T, D>> = v.iter().map(from64).collect();
    let xq: Vec<SVector<T, D>> = x.iter().map(|p| from64(&(q * p + t))).collect();
    let vq: Vec<SVector<T, D>> = v.iter().map(|p| from64(&(q * p))).collect();
    let g = gradient::<T, D>(c);
    let m = modified::<T, D>(c, 1.0, RateSource::Measured);
    let (mut u, mut uq) = (zeros::<T, D>(c.n), zeros::<T, D>(c.n));
    let mut st = State::<T, D>::new();
    let sc = scale(g.formation(), &c.delta, &xt) * (1.0 + 10.0 * c.eta[0]);
    // Translating by up to 5 m in f32 loses ~5·ε per coordinate.
    let tl = rel_tol::<T>() * (1.0 + 10.0 * c.trans.iter().fold(0.0f64, |a, b| a.max(b.abs())));
    for pass in 0..2 {
        if pass == 0 {
            g.compute(&mut (), LawInput::positions(&xt), &mut u)
                .unwrap();
            g.compute(&mut (), LawInput::positions(&xq), &mut uq)
                .unwrap();
        } else {
            m.compute(&mut st, LawInput::with_velocities(&xt, &vt), &mut u)
                .unwrap();
            m.compute(&mut st, LawInput::with_velocities(&xq, &vq), &mut uq)
                .unwrap();
        }
        for (a, b) in u.iter().zip(&uq) {
            let want = q * to64(a);
            prop_assert!(
                (want - to64(b)).amax() <= 100.0 * tl * sc,
                "Q u = {want}, u(Qx+t) = {}",
                to64(b)
            );
        }
    }
    Ok(())
}

/// u = 0 on any realisation of the shape (the reference, moved rigidly),
/// for (6) and every rate source of (9) at rest.
fn check_zero_on_shape<T: Real, const D: usize>(c: &Case) -> Result<(), TestCaseError> {
    let q = rotation::<D>(&c.rot);
    let t = SVector::<f64, D>::from_fn(|r, _| c.trans[r]);
    let xr = points::<f64, D>(&c.xref, c.n);
    let x: Vec<SVector<T, D>> = xr.iter().map(|p| from64(&(q * p + t))).collect();
    let vel = zeros::<T, D>(c.n);
    let g = gradient::<T, D>(c);
    let sc = scale(g.formation(), &c.delta, &x) * (1.0 + 10.0 * c.eta[0]);
    let tl = rel_tol::<T>() * 100.0;
    let mut u = zeros::<T, D>(c.n);
    let rep = g.compute(&mut (), LawInput::positions(&x), &mut u).unwrap();
    prop_assert!(rep.is_clean());
    prop_assert!(u.iter().all(|p| to64(p).amax() <= tl * sc));
    for rate in [
        RateSource::Measured,
        RateSource::Filtered(DifferenceFilter::try_new(T::of_f64(1e-3), T::of_f64(50.0)).unwrap()),
        RateSource::Exact(ExactSolver::default()),
    ] {
        let m = modified::<T, D>(c, 1.0, rate);
        let mut st = State::<T, D>::new();
        for _ in 0..2 {
            m.compute(&mut st, LawInput::with_velocities(&x, &vel), &mut u)
                .unwrap();
            prop_assert!(u.iter().all(|p| to64(p).amax() <= tl * sc), "{u:?}");
        }
    }
    Ok(())
}

/// (9) with η = 0 equals (6), for every rate source.
fn check_eta_zero<T: Real, const D: usize>(c: &Case) -> Result<(), TestCaseError> {
    let x = points::<T, D>(&c.x, c.n);
    let x2: Vec<SVector<T, D>> = x
        .iter()
        .zip(points::<T, D>(&c.v, c.n))
        .map(|(p, w)| p + w * T::of_f64(0.01))
        .collect();
    let v = points::<T, D>(&c.v, c.n);
    let g = gradient::<T, D>(c);
    let sc = scale(g.formation(), &c.delta, &x);
    let (mut u6, mut u9) = (zeros::<T, D>(c.n), zeros::<T, D>(c.n));
    for rate in [
        RateSource::Measured,
        RateSource::Filtered(DifferenceFilter::raw(T::of_f64(1e-2)).unwrap()),
        RateSource::Exact(ExactSolver::default()),
    ] {
        let m = modified::<T, D>(c, 0.0, rate);
        let mut st = State::<T, D>::new();
        for xs in [&x, &x2] {
            g.compute(&mut (), LawInput::positions(xs), &mut u6)
                .unwrap();
            m.compute(&mut st, LawInput::with_velocities(xs, &v), &mut u9)
                .unwrap();
            prop_assert!(max_diff(&u6, &u9) <= 10.0 * rel_tol::<T>() * sc);
        }
    }
    Ok(())
}

/// A step size at which an Euler step cannot increase V: 0.1 / (local
/// Lipschitz bound of ∇V_δ).
fn safe_step<const D: usize>(f: &Formation<f64, NC, EC>, delta: f64, x: &[SVector<f64, D>]) -> f64 {
    let mut s = [0.0f64; NC];
    for (k, e) in f.graph().edges().iter().enumerate() {
        let z = x[e.i] - x[e.j];
        let ek = (z.norm_squared() - f.distances_squared()[k]).abs();
        let w = delta * (2.0 * z.norm_squared() + ek);
        s[e.i] += w;
        s[e.j] += w;
    }
    0.1 / (2.0 * s.iter().fold(1e-12f64, |a, &b| a.max(b)))
}

/// V never increases along small Euler steps of (6) and of exact (9).
fn check_descent<T: Real, const D: usize>(c: &Case) -> Result<(), TestCaseError> {
    let mut cu = c.clone();
    let d0 = c.delta[0];
    cu.delta.iter_mut().for_each(|d| *d = d0);
    let g = gradient::<T, D>(&cu);
    let m = modified::<T, D>(&cu, 1.0, RateSource::Exact(ExactSolver::default()));
    let f64f = formation::<f64, D>(&cu);
    for pass in 0..2 {
        let mut x = points::<T, D>(&c.x, c.n);
        let mut u = zeros::<T, D>(c.n);
        let mut st = State::<T, D>::new();
        let v0 = g.formation().potential(&x).unwrap().as_f64();
        let mut v_prev = v0;
        for _ in 0..20 {
            let xf: Vec<SVector<f64, D>> = x.iter().map(to64).collect();
            let h = T::of_f64(safe_step(&f64f, d0, &xf));
            if pass == 0 {
                g.compute(&mut (), LawInput::positions(&x), &mut u).unwrap();
            } else {
                let rep = m.compute(&mut st, LawInput::positions(&x), &mut u).unwrap();
                prop_assert!(rep.solver.unwrap().converged);
            }
            for (p, q) in x.iter_mut().zip(&u) {
                *p += q * h;
            }
            let v = g.formation().potential(&x).unwrap().as_f64();
            prop_assert!(
                v <= v_prev * (1.0 + 10.0 * rel_tol::<T>()) + 10.0 * rel_tol::<T>() * v0,
                "V rose from {v_prev} to {v} (pass {pass})"
            );
            v_prev = v;
        }
    }
    Ok(())
}

/// The exact closed loop satisfies (9) with ė = 2R u: feeding u back as the
/// measured velocities reproduces u up to the CG residual; with a leader
/// moving at v_L the followers satisfy it with the leader's true rate and
/// the leader's entry is (9) evaluated with those rates.
fn check_exact<T: Real, const D: usize>(c: &Case) -> Result<(), TestCaseError> {
    let x = points::<T, D>(&c.x, c.n);
    let v = points::<T, D>(&c.v, c.n);
    let g = gradient::<T, D>(c);
    let sc = scale(g.formation(), &c.delta, &x) * (1.0 + 20.0 * c.eta[0]);
    for leaders in [&[][..], &[0usize][..]] {
        let ex = modified::<T, D>(c, 1.0, RateSource::Exact(ExactSolver::default()))
            .with_leaders(leaders)
            .unwrap();
        let me = modified::<T, D>(c, 1.0, RateSource::Measured);
        let mut st = State::<T, D>::new();
        let mut u = zeros::<T, D>(c.n);
        let rep = ex
            .compute(&mut st, LawInput::with_velocities(&x, &v), &mut u)
            .unwrap();
        let s = rep.solver.unwrap();
        prop_assert!(s.converged, "{s:?}");
        let w: Vec<SVector<T, D>> = (0..c.n)
            .map(|i| if leaders.contains(&i) { v[i] } else { u[i] })
            .collect();
        let mut u2 = zeros::<T, D>(c.n);
        me.compute(&mut st, LawInput::with_velocities(&x, &w), &mut u2)
            .unwrap();
        let mut ug = zeros::<T, D>(c.n);
        g.compute(&mut (), LawInput::positions(&x), &mut ug)
            .unwrap();
        let bnorm: f64 = ug
            .iter()
            .map(|p| to64(p).norm_squared())
            .sum::<f64>()
            .sqrt();
        let err = max_diff(&u, &u2);
        prop_assert!(
            err <= 10.0 * ExactSolver::<T>::default().rel_tol().as_f64() * bnorm
                + 1e3 * rel_tol::<T>() * sc,
            "u vs (9)(u): {err}, |b| = {bnorm}, {s:?}"
        );
    }
    Ok(())
}

/// The per-robot controller, fed each agent's neighbours in its own rotated
/// frame, agrees with the whole-formation call: (6), (9) measured, and (9)
/// filtered over several ticks of a moving formation.
/// The per-robot controllers of `n` agents, of law (6) `g` in mode 0 and
/// of law (9) `m` otherwise, taking readings up to 0.1 s old.
fn controllers<T: Real>(
    n: usize,
    mode: usize,
    g: &GradientLaw<T, NC, EC>,
    m: &ModifiedLaw<T, NC, EC>,
) -> Vec<AgentController<T, NC>> {
    (0..n)
        .map(|i| {
            if mode == 0 {
                AgentController::from_gradient(g, i, T::of_f64(0.1)).unwrap()
            } else {
                AgentController::from_modified(m, i, T::of_f64(0.1)).unwrap()
            }
        })
        .collect()
}

/// Agent `i`'s fresh readings of its neighbours, in its own frame turned
/// by `q` from the world's: offsets `qᵀ (x_j − x_i)`, velocities
/// `qᵀ (v_j − v_i)`.
fn local_readings<T: Real, const D: usize>(
    ctl: &AgentController<T, NC>,
    q: &SMatrix<f64, D, D>,
    xs: &[SVector<f64, D>],
    vel: &[SVector<f64, D>],
    i: usize,
) -> Vec<Option<NeighbourReading<T, D>>> {
    ctl.slots()
        .map(|(j, _)| {
            Some(NeighbourReading {
                offset: from64(&(q.transpose() * (xs[j] - xs[i]))),
                velocity: Some(from64(&(q.transpose() * (vel[j] - vel[i])))),
                age: T::zero(),
            })
        })
        .collect()
}

/// Each agent's frame: the case's rotation, its parameters shifted by
/// 0.7 rad per agent.
fn agent_frames<const D: usize>(c: &Case) -> Vec<SMatrix<f64, D, D>> {
    (0..c.n)
        .map(|i| {
            let p: Vec<f64> = c.rot.iter().map(|a| a + 0.7 * i as f64).collect();
            rotation::<D>(&p)
        })
        .collect()
}

fn check_per_robot<T: Real, const D: usize>(c: &Case) -> Result<(), TestCaseError> {
    let x0 = points::<f64, D>(&c.x, c.n);
    let vel = points::<f64, D>(&c.v, c.n);
    let rots = agent_frames::<D>(c);
    let period = 0.01;
    let filt = DifferenceFilter::try_new(T::of_f64(period), T::of_f64(30.0)).unwrap();
    let g = gradient::<T, D>(c);
    let sc = scale(g.formation(), &c.delta, &points::<T, D>(&c.x, c.n)) * (1.0 + 30.0 * c.eta[0]);
    for mode in 0..3 {
        let m = modified::<T, D>(
            c,
            1.0,
            if mode == 2 {
                RateSource::Filtered(filt)
            } else {
                RateSource::Measured
            },
        );
        let ctls = controllers(c.n, mode, &g, &m);
        let mut agent_states: Vec<AgentState<T, NC>> =
            (0..c.n).map(|_| AgentState::new()).collect();
        let mut st = State::<T, D>::new();
        let mut u = zeros::<T, D>(c.n);
        for tick in 0..4 {
            let xs: Vec<SVector<f64, D>> = x0
                .iter()
                .zip(&vel)
                .map(|(p, w)| p + w * (tick as f64 * period))
                .collect();
            let xt: Vec<SVector<T, D>> = xs.iter().map(from64).collect();
            let vt: Vec<SVector<T, D>> = vel.iter().map(from64).collect();
            match mode {
                0 => g
                    .compute(&mut (), LawInput::positions(&xt), &mut u)
                    .map(|_| ()),
                _ => m
                    .compute(&mut st, LawInput::with_velocities(&xt, &vt), &mut u)
                    .map(|_| ()),
            }
            .unwrap();
            for i in 0..c.n {
                let q = rots[i];
                let readings = local_readings(&ctls[i], &q, &xs, &vel, i);
                let out = ctls[i].compute(&mut agent_states[i], &readings).unwrap();
                prop_assert_eq!(out.dropped, 0);
                let mine = q * to64(&out.u);
                // The filtered rate divides e differences by T: rounding of e
                // is amplified by 1/T (f32 only matters here).
                let amp = if mode == 2 { 1.0 / period } else { 1.0 };
                prop_assert!(
                    (mine - to64(&u[i])).amax() <= 100.0 * amp * rel_tol::<T>() * sc,
                    "mode {mode} tick {tick} agent {i}: {mine} vs {}",
                    to64(&u[i])
                );
            }
        }
    }
    Ok(())
}

/// `compute_agent` is entry `a` of `compute`, bit for bit, for every agent
/// and every law: (6), (9) measured, (9) filtered over several ticks of a
/// moving formation (the per-agent calls keeping a state of their own), and
/// (9) exact (the provided implementation, through the scratch buffer).
fn check_agent_output<T: Real, const D: usize>(c: &Case) -> Result<(), TestCaseError> {
    let x0 = points::<T, D>(&c.x, c.n);
    let v = points::<T, D>(&c.v, c.n);
    let filt = DifferenceFilter::try_new(T::of_f64(0.01), T::of_f64(30.0)).unwrap();
    let g = gradient::<T, D>(c);
    let laws = [
        modified::<T, D>(c, 1.0, RateSource::Measured),
        modified::<T, D>(c, 1.0, RateSource::Filtered(filt)),
        modified::<T, D>(c, 1.0, RateSource::Exact(ExactSolver::default())),
    ];
    let mut u = zeros::<T, D>(c.n);
    let mut scratch = zeros::<T, D>(c.n);
    for a in 0..c.n {
        let mut st_all: Vec<State<T, D>> = laws.iter().map(|_| State::new()).collect();
        let mut st_one: Vec<State<T, D>> = laws.iter().map(|_| State::new()).collect();
        for tick in 0..4 {
            let x: Vec<SVector<T, D>> = x0
                .iter()
                .zip(&v)
                .map(|(p, w)| p + w * T::of_f64(0.01 * tick as f64))
                .collect();
            let input = LawInput::with_velocities(&x, &v);
            g.compute(&mut (), input, &mut u).unwrap();
            let one = g.compute_agent(&mut (), input, a, &mut scratch).unwrap();
            prop_assert_eq!(one, u[a], "(6), agent {}", a);
            for (k, law) in laws.iter().enumerate() {
                law.compute(&mut st_all[k], input, &mut u).unwrap();
                let one = law
                    .compute_agent(&mut st_one[k], input, a, &mut scratch)
                    .unwrap();
                prop_assert_eq!(one, u[a], "(9) source {}, agent {}, tick {}", k, a, tick);
            }
        }
    }
    // Out of range, and a non-finite neighbour named.
    let input = LawInput::with_velocities(&x0, &v);
    prop_assert_eq!(
        g.compute_agent(&mut (), input, c.n, &mut scratch),
        Err(LawError::AgentOutOfRange { agent: c.n, n: c.n })
    );
    let e = g.formation().graph().edges()[0];
    let mut bad = x0.clone();
    bad[e.j][0] = T::of_f64(f64::NAN);
    prop_assert_eq!(
        g.compute_agent(&mut (), LawInput::positions(&bad), e.i, &mut scratch),
        Err(LawError::Framework(FrameworkError::NonFinitePosition {
            agent: e.j
        }))
    );
    Ok(())
}

/// Law (9) with the filtered rate, over five ticks of a moving formation,
/// against an `f64` oracle written from the formulas and fed the same
/// (rounded) inputs:
/// `u_i = −Σ_{k=(i,j)} (δ_k e_k + η_k r_k)(x_i − x_j)` (and `+` at `j`),
/// `e_k = |x_i − x_j|² − d_k²`, `r_n = r_{n−1} + α((e_n − e_{n−1})/T − r_{n−1})`,
/// `α = ω_c T/(1 + ω_c T)`, `r = 0` on the priming tick. The tolerance is
/// the rounding of each term, a few units `ε` of the type: on the
/// proportional term, and on the rate `ε |e|` amplified by the difference's
/// `2/T`, times `η |z|`. So it sees an error of a few per cent in the rate
/// term in `f32` as well as in `f64`.
fn check_filtered_reference<T: Real, const D: usize>(c: &Case) -> Result<(), TestCaseError> {
    let (period, cutoff) = (0.01, 30.0);
    let filt = DifferenceFilter::try_new(T::of_f64(period), T::of_f64(cutoff)).unwrap();
    let m = modified::<T, D>(c, 1.0, RateSource::Filtered(filt));
    let g = m.formation().graph();
    let rounded = |v: f64| T::of_f64(v).as_f64();
    let delta: Vec<f64> = c.delta.iter().map(|&v| rounded(v)).collect();
    let eta: Vec<f64> = c.eta.iter().map(|&v| rounded(v)).collect();
    let d2: Vec<f64> = m
        .formation()
        .distances_squared()
        .iter()
        .map(|v| v.as_f64())
        .collect();
    let alpha = cutoff * period / (1.0 + cutoff * period);
    let x0 = points::<f64, D>(&c.x, c.n);
    let vel = points::<f64, D>(&c.v, c.n);
    let (mut e_prev, mut r) = (vec![0.0; g.edge_count()], vec![0.0; g.edge_count()]);
    let mut st = State::<T, D>::new();
    let mut u = zeros::<T, D>(c.n);
    for tick in 0..5 {
        let xt: Vec<SVector<T, D>> = x0
            .iter()
            .zip(&vel)
            .map(|(p, w)| from64(&(p + w * (tick as f64 * period))))
            .collect();
        m.compute(&mut st, LawInput::positions(&xt), &mut u)
            .unwrap();
        let x: Vec<SVector<f64, D>> = xt.iter().map(to64).collect();
        let mut want = zeros::<f64, D>(c.n);
        let mut tol = vec![0.0; c.n];
        for (k, ed) in g.edges().iter().enumerate() {
            let z = x[ed.i] - x[ed.j];
            let e = z.norm_squared() - d2[k];
            r[k] = if tick == 0 {
                0.0
            } else {
                r[k] + alpha * ((e - e_prev[k]) / period - r[k])
            };
            e_prev[k] = e;
            let term = z * (delta[k] * e + eta[k] * r[k]);
            want[ed.i] -= term;
            want[ed.j] += term;
            let size = (z.norm_squared() + d2[k]) * z.norm();
            let t = delta[k] * size + eta[k] * (r[k].abs() * z.norm() + 2.0 / period * size);
            tol[ed.i] += t;
            tol[ed.j] += t;
        }
        for i in 0..c.n {
            let err = (to64(&u[i]) - want[i]).amax();
            prop_assert!(
                err <= 16.0 * T::EPSILON.as_f64() * tol[i] + 1e-30,
                "tick {tick} agent {i}: {} vs {want:?}, error {err}, tolerance scale {}",
                to64(&u[i]),
                tol[i]
            );
        }
    }
    Ok(())
}

/// Runs a property check in 2D and 3D, each for `f32` and `f64`.
macro_rules! prop_all {
    ($name:ident, $check:ident, $cases:expr) => {
        mod $name {
            use super::*;
            prop_for_both_floats!(d2, $cases, (c in case(2)), $check::<T, 2>(&c));
            prop_for_both_floats!(d3, $cases, (c in case(3)), $check::<T, 3>(&c));
        }
    };
}

prop_all!(gradient_is_minus_grad_v, check_fd, 64);
prop_all!(sums_and_torques_vanish, check_sums, 64);
prop_all!(rotation_translation_equivariance, check_equivariance, 64);
prop_all!(zero_on_realisations, check_zero_on_shape, 64);
prop_all!(eta_zero_equals_gradient, check_eta_zero, 64);
prop_all!(potential_never_increases, check_descent, 32);
prop_all!(exact_closed_loop_solves_nine, check_exact, 64);
prop_all!(per_robot_matches_whole_formation, check_per_robot, 32);
prop_all!(
    filtered_law_matches_f64_oracle,
    check_filtered_reference,
    64
);
prop_all!(agent_output_is_entry_of_whole_call, check_agent_output, 32);
