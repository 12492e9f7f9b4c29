//! Integration and property tests of the impedance law (13).
//!
//! Every check is a generic function run for `f32` and `f64` by the runners
//! of `tests/common` at the bottom, with looser tolerances for `f32`.
//! Measured figures are printed (`cargo test --test impedance -- --nocapture`).

mod common;

use common::{for_both_floats, prop_for_both_floats, t, to64, tol, v3};
use hitl_formation::Real;
use hitl_formation::impedance::{
    Fault, Impedance, ImpedanceError, ImpedanceState, Status, TorqueLimitMode,
};
use nalgebra::{Complex, Matrix3, Vector3};
use proptest::prelude::*;

/// The tolerance of the law's checks: the rounding of a few steps of the
/// law in the scalar type, relative to its outputs.
fn law_tol<T: Real>() -> f64 {
    tol::<T>(1e-4, 1e-9)
}

fn m3<T: Real>(a: [[f64; 3]; 3]) -> Matrix3<T> {
    Matrix3::from_fn(|i, j| t(a[i][j]))
}

// ---------------------------------------------------------------- bad input

/// A bad period or cut-off is an error naming it; the cut-off may reach
/// `2/T`.
fn bad_period_and_cutoff<T: Real>() {
    use ImpedanceError::*;
    let b = |p: f64, w: f64| Impedance::<T>::builder(t(p), t(w));
    assert_eq!(b(0.0, 10.0).build(), Err(NotPositive("period")));
    assert_eq!(b(-1e-3, 10.0).build(), Err(NotPositive("period")));
    assert_eq!(b(f64::NAN, 10.0).build(), Err(NonFinite("period")));
    assert_eq!(b(f64::INFINITY, 10.0).build(), Err(NonFinite("period")));
    assert_eq!(b(1e-3, 0.0).build(), Err(NotPositive("cutoff")));
    assert_eq!(b(1e-3, -5.0).build(), Err(NotPositive("cutoff")));
    assert_eq!(b(1e-3, f64::INFINITY).build(), Err(NonFinite("cutoff")));
    assert_eq!(b(1e-3, 3000.0).build(), Err(OutOfRange("cutoff")));
    assert!(b(1e-3, 2000.0).build().is_ok(), "cutoff = 2/T is allowed");
    assert!(b(1e-4, 2.0 / 1e-4).build().is_ok());
}

/// A builder with a valid period `p` and cut-off `1/p`.
fn ok<T: Real>(p: f64) -> hitl_formation::impedance::ImpedanceBuilder<T> {
    Impedance::<T>::builder(t(p), t(1.0 / p))
}

/// Negative, non-finite, asymmetric or indefinite gain matrices are errors
/// naming the matrix; rank-deficient PSD and near-symmetric ones are taken.
fn bad_gain_matrices<T: Real>() {
    use ImpedanceError::*;
    let ok = ok::<T>;
    let neg = ok(1e-3).stiffness_diagonal(v3(100.0, -1.0, 100.0)).build();
    assert_eq!(neg, Err(Negative("stiffness")));
    let neg = ok(1e-3).damping_diagonal(v3(-0.1, 0.0, 0.0)).build();
    assert_eq!(neg, Err(Negative("damping")));
    let neg = ok(1e-3).mass_diagonal(v3(0.0, 0.0, -2.0)).build();
    assert_eq!(neg, Err(Negative("mass")));
    let nan = ok(1e-3).damping_diagonal(v3(1.0, f64::NAN, 1.0)).build();
    assert_eq!(nan, Err(NonFinite("damping")));
    let inf = ok(1e-3).mass_diagonal(v3(f64::INFINITY, 0.0, 0.0)).build();
    assert_eq!(inf, Err(NonFinite("mass")));
    let inf = ok(1e-3)
        .stiffness_diagonal(v3(0.0, f64::NEG_INFINITY, 0.0))
        .build();
    assert_eq!(inf, Err(NonFinite("stiffness")));

    let asym = m3::<T>([[10.0, 1.0, 0.0], [0.0, 10.0, 0.0], [0.0, 0.0, 10.0]]);
    assert_eq!(
        ok(1e-3).stiffness(asym).build(),
        Err(Asymmetric("stiffness"))
    );
    // Positive diagonal, eigenvalues −1, 3, 1: indefinite.
    let indef = m3::<T>([[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    assert_eq!(
        ok(1e-3).stiffness(indef).build(),
        Err(NotPositiveSemidefinite("stiffness"))
    );
    assert_eq!(
        ok(1e-3).mass(indef).build(),
        Err(NotPositiveSemidefinite("mass"))
    );
    // Rank-deficient PSD (eigenvalues 2, 0, 1) is accepted.
    let psd = m3::<T>([[1.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    assert!(ok(1e-3).damping(psd).build().is_ok());
    // Tiny asymmetry within tolerance is accepted and symmetrised.
    let mut near = psd;
    near[(0, 1)] += t::<T>(1e-12);
    let cfg = ok(1e-3).damping(near).build().expect("near-symmetric");
    assert_eq!(cfg.damping()[(0, 1)], cfg.damping()[(1, 0)]);
    // try_new is the same validation.
    assert_eq!(
        Impedance::try_new(t(1e-3), t(100.0), Matrix3::zeros(), Matrix3::zeros(), indef),
        Err(NotPositiveSemidefinite("stiffness"))
    );
}

/// Bad force, torque, torque-rate and passivity limits are errors naming
/// the limit; errors display the parameter's name.
fn bad_limits<T: Real>() {
    use ImpedanceError::*;
    let ok = ok::<T>;
    assert_eq!(
        ok(1e-3).force_limit(t(0.0)).build(),
        Err(NotPositive("force_limit"))
    );
    assert_eq!(
        ok(1e-3).force_limit(t(f64::NAN)).build(),
        Err(NonFinite("force_limit"))
    );
    assert_eq!(
        ok(1e-3).torque_limits(v3(1.0, -1.0, 1.0)).build(),
        Err(NotPositive("torque_limits"))
    );
    assert_eq!(
        ok(1e-3).torque_rate_limit(v3(1.0, 1.0, f64::NAN)).build(),
        Err(NonFinite("torque_rate_limit"))
    );
    assert_eq!(
        ok(1e-3).require_passive(v3(1.0, -1.0, 1.0)).build(),
        Err(Negative("device_damping"))
    );
    assert_eq!(
        ok(1e-3).require_passive(v3(1.0, f64::NAN, 1.0)).build(),
        Err(NonFinite("device_damping"))
    );
    // Display names the parameter.
    assert!(NotPositive("period").to_string().contains("period"));
    assert!(Fault::NonFiniteInput("error").to_string().contains("error"));
}

// ---------------------------------------------------------------- faults

/// The law of the fault tests: 1 ms, 200 rad/s, `K` = 100 N/m, `D` =
/// 1 N·s/m on each axis.
fn fault_cfg<T: Real>() -> Impedance<T> {
    Impedance::<T>::builder(t(1e-3), t(200.0))
        .stiffness_diagonal(v3(100.0, 100.0, 100.0))
        .damping_diagonal(v3(1.0, 1.0, 1.0))
        .build()
        .expect("valid")
}

/// A non-finite error: zero force and torque, a latched fault until reset,
/// then no derivative kick.
fn faults_and_recovery<T: Real>() {
    let cfg = fault_cfg::<T>();
    let j = Matrix3::<T>::identity();
    let mut st = ImpedanceState::new();
    let good = v3::<T>(0.01, 0.0, -0.02);
    assert!(cfg.update(&mut st, &good).status.is_nominal());

    // NaN error: zero force, fault, latched.
    let bad = v3::<T>(f64::NAN, 0.0, 0.0);
    let out = cfg.update(&mut st, &bad);
    assert_eq!(out.force, Vector3::zeros());
    assert_eq!(out.status.fault, Some(Fault::NonFiniteInput("error")));
    let out = cfg.step(&mut st, &good, &j, None);
    assert_eq!(out.status.fault, Some(Fault::NonFiniteInput("error")));
    assert_eq!(out.torque, Vector3::zeros());
    assert_eq!(st.fault(), Some(Fault::NonFiniteInput("error")));
    // Reset recovers; the first update has no derivative kick: F = K e.
    st.reset();
    let out = cfg.step(&mut st, &good, &j, None);
    assert!(out.status.is_nominal());
    assert!((to64(&out.force) - to64(&(cfg.stiffness() * good))).norm() < 1e-6);

    // Infinite error.
    let out = cfg.step(&mut st, &v3(0.0, f64::NEG_INFINITY, 0.0), &j, None);
    assert_eq!(out.status.fault, Some(Fault::NonFiniteInput("error")));
    assert_eq!(
        (out.force, out.torque),
        (Vector3::zeros(), Vector3::zeros())
    );
}

/// A non-finite Jacobian or gravity torque: a fault naming the input.
fn non_finite_jacobian_and_gravity<T: Real>() {
    let cfg = fault_cfg::<T>();
    let j = Matrix3::<T>::identity();
    let mut st = ImpedanceState::new();
    let good = v3::<T>(0.01, 0.0, -0.02);
    let mut jn = j;
    jn[(2, 1)] = t(f64::NAN);
    let out = cfg.step(&mut st, &good, &jn, None);
    assert_eq!(out.status.fault, Some(Fault::NonFiniteInput("jacobian")));
    assert_eq!(
        (out.force, out.torque),
        (Vector3::zeros(), Vector3::zeros())
    );
    st.reset();
    let g = v3::<T>(0.0, f64::INFINITY, 0.0);
    let out = cfg.step(&mut st, &good, &j, Some(&g));
    assert_eq!(out.status.fault, Some(Fault::NonFiniteInput("gravity")));
}

/// Finite inputs whose force or torque overflows: a fault naming the
/// output; reset recovers.
fn overflow_faults<T: Real>() {
    let cfg = fault_cfg::<T>();
    let j = Matrix3::<T>::identity();
    let mut st = ImpedanceState::new();
    let good = v3::<T>(0.01, 0.0, -0.02);
    // Finite but overflowing: K e = inf.
    let big = v3::<T>(1e300, 0.0, 0.0);
    let huge = if big.x.finite() {
        big
    } else {
        v3(1e37, 0.0, 0.0)
    };
    let cfg_k = Impedance::<T>::builder(t(1e-3), t(200.0))
        .stiffness_diagonal(v3(1e10, 1e10, 1e10))
        .build()
        .expect("valid");
    let out = cfg_k.step(&mut st, &huge, &j, None);
    assert_eq!(out.status.fault, Some(Fault::NonFiniteOutput("force")));
    st.reset();
    // Finite force, overflowing torque (huge Jacobian).
    let big_j = if t::<T>(1e300).finite() { 1e300 } else { 1e37 };
    let jh = j * t::<T>(big_j);
    let out = cfg.step(&mut st, &v3(1e10, 1e10, 1e10), &jh, None);
    assert_eq!(out.status.fault, Some(Fault::NonFiniteOutput("torque")));
    st.reset();
    assert!(cfg.step(&mut st, &good, &j, None).status.is_nominal());
}

// ---------------------------------------------------------------- steady state

fn steady_state_is_k_e<T: Real>() {
    let tol = law_tol::<T>();
    // Full SPD matrices.
    let k = m3::<T>([
        [300.0, 50.0, 0.0],
        [50.0, 200.0, -20.0],
        [0.0, -20.0, 100.0],
    ]);
    let d = m3::<T>([[5.0, 1.0, 0.0], [1.0, 4.0, 0.0], [0.0, 0.0, 3.0]]);
    let m = m3::<T>([[0.2, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.3]]);
    let cfg = Impedance::try_new(t(1e-3), t(100.0), m, d, k).expect("valid");
    let mut st = ImpedanceState::new();
    // A ramp, then a hold: after the hold F = K e.
    let e_end = v3::<T>(0.02, -0.01, 0.005);
    for i in 0..200 {
        let e = e_end * t::<T>(i as f64 / 200.0);
        cfg.update(&mut st, &e);
    }
    let mut f = Vector3::zeros();
    for _ in 0..1000 {
        f = cfg.update(&mut st, &e_end).force;
    }
    let ke = to64(&(k * e_end));
    let err = (to64(&f) - ke).norm() / ke.norm();
    println!(
        "steady state {}: |F − K e|/|K e| = {err:.2e}",
        core::any::type_name::<T>()
    );
    assert!(err < tol, "{err}");
    assert!(st.velocity().norm().as_f64() < 1e-6);
}

// ---------------------------------------------------------------- convergence

/// Renders the impedance implicitly against a prescribed force `F(t)`:
/// at each sample, solves `F_law(e_k) = F(t_k)` for `e_k` (the law is
/// affine in `e_k` with slope `feedthrough()`), i.e. a massless probe
/// pushed by `F` against the rendered impedance. Returns the trajectory.
fn render_implicit<T: Real>(
    cfg: &Impedance<T>,
    force: impl Fn(f64) -> f64,
    steps: usize,
) -> Vec<f64> {
    let a = cfg.feedthrough().map(|x| x.as_f64());
    let a_inv = a.try_inverse().expect("invertible feedthrough");
    let mut st = ImpedanceState::new();
    cfg.update(&mut st, &Vector3::zeros()); // e_0 = 0 primes the filters
    let mut out = vec![0.0];
    for k in 1..=steps {
        let tk = k as f64 * cfg.period().as_f64();
        let mut probe = st;
        let b = to64(&cfg.update(&mut probe, &Vector3::zeros()).force);
        let target = Vector3::new(force(tk), 0.0, 0.0);
        let e = (a_inv * (target - b)).map(T::of_f64);
        cfg.update(&mut st, &e);
        out.push(e.x.as_f64());
    }
    out
}

/// RK4 solution of `m ë + d ė + k e = F(t)`, `e(0) = ė(0) = 0`, sampled
/// every `dt` (with `sub` RK4 sub-steps per sample).
fn rk4_msd(
    m: f64,
    d: f64,
    k: f64,
    force: impl Fn(f64) -> f64,
    dt: f64,
    samples: usize,
    sub: usize,
) -> Vec<f64> {
    let f = |t: f64, x: [f64; 2]| [x[1], (force(t) - d * x[1] - k * x[0]) / m];
    let h = dt / sub as f64;
    let mut x = [0.0, 0.0];
    let mut out = vec![0.0];
    for i in 0..samples {
        for s in 0..sub {
            let t0 = i as f64 * dt + s as f64 * h;
            let k1 = f(t0, x);
            let k2 = f(
                t0 + h / 2.0,
                [x[0] + h / 2.0 * k1[0], x[1] + h / 2.0 * k1[1]],
            );
            let k3 = f(
                t0 + h / 2.0,
                [x[0] + h / 2.0 * k2[0], x[1] + h / 2.0 * k2[1]],
            );
            let k4 = f(t0 + h, [x[0] + h * k3[0], x[1] + h * k3[1]]);
            for j in 0..2 {
                x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
        }
        out.push(x[0]);
    }
    out
}

/// With `ω_c = 2/T` the filters are backward differences and the implicit
/// rendering is the backward-Euler scheme of `m ë + d ė + k e = F`: first
/// order. Stated bound: `max_t |e_k − e(t_k)| ≤ c_bound · (T / 1 s) · F0/k`
/// over 1 s (measured ≈ 14 T for the step and ≈ 33 T for the sine; the
/// tests use `c_bound = 40`), and halving `T` must cut the error by > 40 %.
fn convergence_to_continuous<T: Real>() {
    let (c_bound, periods): (f64, &[f64]) = (40.0, &[2e-3, 1e-3, 5e-4, 2.5e-4]);
    // m ë + d ė + k e = F: ω_n = 20 rad/s, ζ = 0.25, over 1 s.
    let (m, d, k): (f64, f64, f64) = (0.5, 5.0, 200.0);
    let (wn, zeta) = ((k / m).sqrt(), d / (2.0 * (k * m).sqrt()));
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let f0 = 1.0;
    let step_exact = |t: f64| {
        f0 / k
            * (1.0
                - (-zeta * wn * t).exp()
                    * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin()))
    };
    let sine = |t: f64| f0 * (15.0 * t).sin();
    let peak = f0 / k;
    let mut prev: Option<(f64, f64)> = None;
    for &p in periods {
        let cfg = Impedance::<T>::builder(t(p), t(2.0 / p))
            .mass_diagonal(v3(m, m, m))
            .damping_diagonal(v3(d, d, d))
            .stiffness_diagonal(v3(k, k, k))
            .build()
            .expect("valid");
        let n = (1.0 / p).round() as usize;
        let step = render_implicit(&cfg, |_| f0, n);
        let e_step = step
            .iter()
            .enumerate()
            .map(|(i, e)| (e - step_exact(i as f64 * p)).abs())
            .fold(0.0, f64::max)
            / peak;
        let sin_d = render_implicit(&cfg, sine, n);
        let sin_ref = rk4_msd(m, d, k, sine, p, n, 20);
        let e_sin = sin_d
            .iter()
            .zip(&sin_ref)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            / peak;
        println!(
            "convergence {} T = {p:.1e} s: max|e − e_ref|/(F0/k): step {e_step:.3e}, sine {e_sin:.3e}",
            core::any::type_name::<T>()
        );
        // Stated bound: relative error ≤ c_bound · T/(1 s).
        assert!(e_step <= c_bound * p, "step {e_step} at T = {p}");
        assert!(e_sin <= c_bound * p, "sine {e_sin} at T = {p}");
        if let Some((ps, pn)) = prev {
            // First order: halving T roughly halves the error.
            assert!(
                e_step < 0.6 * ps && e_sin < 0.6 * pn,
                "{e_step} {ps} {e_sin} {pn}"
            );
        }
        prev = Some((e_step, e_sin));
    }
}

/// Fixed cutoff: the sampled law's force for a sinusoidal error converges
/// to the continuous filtered law `K e + D h e + M h² s e` as T shrinks
/// (Tustin: second order), after the transients die out.
fn fixed_cutoff_sine<T: Real>() {
    let tol_scale = 1e-2;
    let (m, d, k, wc, om) = (0.2, 4.0, 300.0, 200.0, 30.0);
    let amp = 0.01;
    let mut prev = None;
    for p in [1e-3, 5e-4, 2.5e-4] {
        let cfg = Impedance::<T>::builder(t(p), t(wc))
            .mass_diagonal(v3(m, 0.0, 0.0))
            .damping_diagonal(v3(d, 0.0, 0.0))
            .stiffness_diagonal(v3(k, 0.0, 0.0))
            .build()
            .expect("valid");
        let mut st = ImpedanceState::new();
        let s = Complex::new(0.0, om);
        let h = s * wc / (s + wc);
        let resp = Complex::new(k, 0.0) + h * d + h * h * m; // F/e at jω
        let n = (0.5 / p).round() as usize;
        let mut err: f64 = 0.0;
        for i in 0..=n {
            let ti = i as f64 * p;
            // e starts at zero slope-consistent phase: e = A sin(ω t).
            let e = amp * (om * ti).sin();
            let f = cfg.update(&mut st, &v3(e, 0.0, 0.0)).force.x.as_f64();
            if ti > 0.1 {
                // Continuous steady state: Im{resp · A e^{jωt}}.
                let fc = (resp * Complex::new(0.0, om * ti).exp() * amp).im;
                err = err.max((f - fc).abs());
            }
        }
        let rel = err / (resp.norm() * amp);
        println!(
            "fixed cutoff {} T = {p:.1e} s: max|F − F_cont|/|F| = {rel:.3e}",
            core::any::type_name::<T>()
        );
        assert!(rel < tol_scale * (p / 1e-3).powi(2), "{rel} at {p}");
        if let Some(pr) = prev {
            assert!(rel < 0.35 * pr + 1e-5, "second order: {rel} vs {pr}");
        }
        prev = Some(rel);
    }
}

// ---------------------------------------------------------------- virtual wall

struct WallRun {
    e_start: f64,
    e_end: f64,
    bounce_energies: Vec<f64>,
}

/// 1-DOF sampled virtual wall at `x = 0` (occupying `x > 0`): device mass
/// `mass` (kg) and damping `b` (N·s/m), pushed into the wall by a constant
/// hand force `push` (N), starting at `x0 < 0` at rest. The law sees
/// `e = x_m − x_h = −max(x, 0)` at each sample; its force is held (ZOH)
/// and the device integrated with 40 RK4 sub-steps per sample. Energy
/// `E = ½ m v² + ½ K max(x,0)² − push·x` (kinetic + wall spring + hand
/// potential). Records `E` at each exit from the wall.
fn wall<T: Real>(cfg: &Impedance<T>, mass: f64, b: f64, push: f64, x0: f64, dur: f64) -> WallRun {
    let p = cfg.period().as_f64();
    let kw = cfg.stiffness()[(0, 0)].as_f64();
    let energy = |x: f64, v: f64| 0.5 * mass * v * v + 0.5 * kw * x.max(0.0).powi(2) - push * x;
    let (mut x, mut v) = (x0, 0.0);
    let mut st = ImpedanceState::new();
    let e_start = energy(x, v);
    let mut in_contact = false;
    let mut bounce_energies = Vec::new();
    let sub = 40;
    let h = p / sub as f64;
    for _ in 0..(dur / p) as usize {
        let e = v3::<T>(-x.max(0.0), 0.0, 0.0);
        let f = cfg.update(&mut st, &e).force.x.as_f64();
        if x > 0.0 {
            in_contact = true;
        } else if in_contact && f == 0.0 {
            in_contact = false;
            bounce_energies.push(energy(x, v));
        }
        let acc = |v: f64| (f + push - b * v) / mass;
        for _ in 0..sub {
            // RK4 on (x, v) with the held force.
            let (k1x, k1v) = (v, acc(v));
            let (k2x, k2v) = (v + h / 2.0 * k1v, acc(v + h / 2.0 * k1v));
            let (k3x, k3v) = (v + h / 2.0 * k2v, acc(v + h / 2.0 * k2v));
            let (k4x, k4v) = (v + h * k3v, acc(v + h * k3v));
            x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
            v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        }
    }
    WallRun {
        e_start,
        e_end: energy(x, v),
        bounce_energies,
    }
}

/// The passivity margin `b − K T/2 − D` decides: the builder takes device
/// damping above it and refuses the one below.
fn virtual_wall_passivity<T: Real>() {
    let (p, kw, dw, _) = WALL;
    let build = wall_cfg::<T>;
    let cfg = build(None).expect("valid");
    let (b_ok, b_bad) = WALL_DEVICE_DAMPING;
    // The margin is exactly b − K T/2 − D here (ω_c = 2/T, M = 0).
    let rep = cfg.passivity(v3(b_ok, 1.0, 1.0));
    assert!((rep.margin.x.as_f64() - (b_ok - kw * p / 2.0 - dw)).abs() < 1e-3);
    assert!(rep.is_passive() && rep.matrix_margin > T::zero());
    assert!(build(Some(b_ok)).is_ok());
    assert!(!cfg.passivity(v3(b_bad, 1.0, 1.0)).is_passive());
    assert_eq!(build(Some(b_bad)), Err(ImpedanceError::NotPassive("x")));
}

/// The wall: period `T` = 1 ms, stiffness `K` = 20 kN/m (`K T/2` =
/// 10 N·s/m), damping 0.5 N·s/m, and a hand of 0.5 kg.
const WALL: (f64, f64, f64, f64) = (1e-3, 2.0e4, 0.5, 0.5);

/// Device damping (N·s/m) above and below `K T/2 + D`.
const WALL_DEVICE_DAMPING: (f64, f64) = (11.0, 1.0);

/// The wall's law along x, checked passive for the device damping `b` if
/// given.
fn wall_cfg<T: Real>(b: Option<f64>) -> Result<Impedance<T>, ImpedanceError> {
    let (p, kw, dw, _) = WALL;
    let mut bld = Impedance::<T>::builder(t(p), t(2.0 / p))
        .stiffness_diagonal(v3(kw, 0.0, 0.0))
        .damping_diagonal(v3(dw, 0.0, 0.0));
    if let Some(b) = b {
        bld = bld.require_passive(v3(b, 1.0, 1.0));
    }
    bld.build()
}

/// A hand leaning with 5 N, starting 5 mm in front of the wall, bounces:
/// with enough device damping it never leaves with more energy than it
/// came in with; without, every bounce gains energy.
fn virtual_wall_energy<T: Real>() {
    let (_, _, _, mass) = WALL;
    let cfg = wall_cfg::<T>(None).expect("valid");
    let (b_ok, b_bad) = WALL_DEVICE_DAMPING;
    let (push, x0, dur) = (5.0, -0.005, 1.0);
    let good = wall(&cfg, mass, b_ok, push, x0, dur);
    let bad = wall(&cfg, mass, b_bad, push, x0, dur);
    println!(
        "wall {} passive (b = {b_ok}): E0 = {:.4} J, E_end = {:.4} J, exits {:?}",
        core::any::type_name::<T>(),
        good.e_start,
        good.e_end,
        good.bounce_energies
            .iter()
            .map(|e| format!("{e:.4}"))
            .collect::<Vec<_>>()
    );
    println!(
        "wall {} active  (b = {b_bad}): E0 = {:.4} J, E_end = {:.4} J, first exits {:?}",
        core::any::type_name::<T>(),
        bad.e_start,
        bad.e_end,
        bad.bounce_energies
            .iter()
            .take(6)
            .map(|e| format!("{e:.4}"))
            .collect::<Vec<_>>()
    );
    // Passive: never more energy at an exit than at the start, and
    // each exit no more than the one before.
    assert!(good.e_end <= good.e_start);
    let mut last = good.e_start;
    for &e in &good.bounce_energies {
        assert!(e <= last + 1e-9, "{e} > {last}");
        last = e;
    }
    // Active: every bounce leaves with more energy than it came in with.
    assert!(bad.bounce_energies.len() >= 3);
    assert!(bad.bounce_energies[0] > bad.e_start);
    for w in bad.bounce_energies.windows(2) {
        assert!(w[1] > w[0], "{:?}", bad.bounce_energies);
    }
    assert!(bad.e_end > 2.0 * bad.e_start.abs());
}

/// The passivity report rests on `g_D`, `g_M` peaking at `ωT = π`: check
/// the Colgate–Schenkel integrand on a dense grid for several `ω_c T`,
/// with the filter coefficients `(β, γ)` the library computed, which must
/// be Tustin's `β = (2 − ω_cT)/(2 + ω_cT)`, `γ = 2ω_c/(2 + ω_cT)`.
fn passivity_peak_at_nyquist() {
    let p = 1e-3;
    for wt in [0.01, 0.2, 0.7, 1.0, 1.5, 1.9, 2.0] {
        let wc = wt / p;
        let cfg = Impedance::<f64>::builder(p, wc).build().expect("valid");
        let (beta, gamma) = cfg.filter_coefficients();
        assert!(
            (beta - (2.0 - wt) / (2.0 + wt)).abs() <= 1e-15,
            "β {beta} at {wt}"
        );
        assert!(
            (gamma - 2.0 * wc / (2.0 + wt)).abs() <= 1e-12 * gamma,
            "γ {gamma} at {wt}"
        );
        let n = 4000;
        for i in 1..=n {
            let th = core::f64::consts::PI * i as f64 / n as f64;
            let zi = Complex::new(0.0, -th).exp();
            let one = Complex::new(1.0, 0.0);
            let h1 = (one - zi) * gamma / (one - zi * beta);
            let c = p / 2.0 / (1.0 - th.cos());
            let gd = c * ((one - zi) * h1).re;
            let gm = c * ((one - zi) * h1 * h1).re;
            assert!(gd <= wc * p / 2.0 * (1.0 + 1e-9), "g_D at {th} for {wt}");
            assert!(
                gm <= wc * wc * p / 2.0 * (1.0 + 1e-9),
                "g_M at {th} for {wt}"
            );
        }
    }
}

fn passivity_matrix_margin<T: Real>() {
    let k = m3::<T>([[1000.0, 200.0, 0.0], [200.0, 800.0, 0.0], [0.0, 0.0, 500.0]]);
    let cfg = Impedance::<T>::builder(t(1e-3), t(100.0))
        .stiffness(k)
        .damping_diagonal(v3(1.0, 1.0, 1.0))
        .mass_diagonal(v3(0.01, 0.01, 0.01))
        .build()
        .expect("valid");
    let b = v3::<T>(3.0, 3.0, 3.0);
    let r = cfg.passivity(b);
    // S = (T/2)(K + ω_c D + ω_c² M): row sums (T/2)(1200 + 100 + 100), …
    let req = [0.7, 0.6, 0.35];
    for (i, want) in req.iter().enumerate() {
        assert!(
            (r.required_damping[i].as_f64() - want).abs() < 1e-5,
            "{}",
            r.required_damping
        );
        assert!((r.margin[i].as_f64() - (3.0 - want)).abs() < 1e-5);
    }
    // Gershgorin is conservative: λ_min(P) ≥ min margin.
    assert!(r.matrix_margin.as_f64() >= r.margin.min().as_f64() - 1e-6);
    assert!(r.is_passive());
}

// ---------------------------------------------------------------- bumpless

fn bumpless_gain_change<T: Real>() {
    let tol = 10.0 * law_tol::<T>();
    let base = Impedance::<T>::builder(t(1e-3), t(150.0))
        .stiffness_diagonal(v3(200.0, 200.0, 200.0))
        .damping_diagonal(v3(2.0, 2.0, 2.0))
        .mass_diagonal(v3(0.05, 0.05, 0.05))
        .torque_rate_limit(v3(50.0, 50.0, 50.0));
    let cfg1 = base.build().expect("valid");
    let k2 = m3::<T>([[400.0, 30.0, 0.0], [30.0, 250.0, 0.0], [0.0, 0.0, 100.0]]);
    let cfg2 = cfg1
        .to_builder()
        .stiffness(k2)
        .damping_diagonal(v3(6.0, 1.0, 2.0))
        .mass_diagonal(v3(0.1, 0.0, 0.05))
        .build()
        .expect("valid");
    let j = m3::<T>([[0.3, 0.1, 0.0], [0.0, 0.25, 0.1], [0.1, 0.0, 0.2]]);
    let e_at = |i: usize| {
        let s = i as f64 * 1e-3;
        v3::<T>(0.02 * (5.0 * s).sin(), 0.01 * (3.0 * s).cos(), 0.005 * s)
    };
    let mut st = ImpedanceState::new();
    let mut last = None;
    for i in 0..500 {
        last = Some(cfg1.step(&mut st, &e_at(i), &j, None));
    }
    let last = last.expect("ran");
    let mut cont = st;
    let f1 = cfg1.update(&mut cont, &e_at(500)).force;
    let mut sw = st;
    let out2 = cfg2.step(&mut sw, &e_at(500), &j, None);
    // Filter state is preserved: identical ė, ë estimates.
    assert_eq!(sw.velocity(), cont.velocity());
    assert_eq!(sw.acceleration(), cont.acceleration());
    // The force jumps by exactly what the gain change implies.
    let implied = (cfg2.stiffness() - cfg1.stiffness()) * e_at(500)
        + (cfg2.damping() - cfg1.damping()) * sw.velocity()
        + (cfg2.mass() - cfg1.mass()) * sw.acceleration();
    let gap = (to64(&out2.force) - to64(&f1) - to64(&implied)).norm();
    println!(
        "bumpless {}: |F₂ − F₁ − ΔK e − ΔD ė − ΔM ë| = {gap:.2e} N (jump {:.3} N)",
        core::any::type_name::<T>(),
        to64(&implied).norm()
    );
    assert!(gap < tol, "{gap}");
    // The torque moves by no more than the rate limit allows.
    let dtau = to64(&(out2.torque - last.torque)).amax();
    assert!(dtau <= 50.0 * 1e-3 * (1.0 + 1e-5), "{dtau}");
}

// ---------------------------------------------------------------- torque

fn torque_modes<T: Real>() {
    let cfg = Impedance::<T>::builder(t(1e-3), t(100.0))
        .stiffness_diagonal(v3(1000.0, 1000.0, 1000.0))
        .torque_limits(v3(1.0, 2.0, 0.5))
        .build()
        .expect("valid");
    let j = m3::<T>([[0.4, 0.0, 0.1], [0.0, 0.3, 0.0], [0.2, 0.1, 0.3]]);
    let e = v3::<T>(0.01, 0.02, 0.01);
    let mut st = ImpedanceState::new();
    let out = cfg.step(&mut st, &e, &j, None);
    let full = j.transpose() * out.force;
    // Scaled uniformly: parallel to Jᵀ F and one joint exactly at its limit.
    let s = out.torque.norm() / full.norm();
    assert!((to64(&(full * s)) - to64(&out.torque)).norm() < 1e-5);
    let lim = v3::<T>(1.0, 2.0, 0.5);
    let at_limit: Vec<bool> = (0..3)
        .map(|i| (out.torque[i].abs() - lim[i]).abs().as_f64() < 1e-5)
        .collect();
    assert_eq!(out.status.torque_limited.to_vec(), at_limit);
    assert!(at_limit.iter().any(|&b| b));
    // With gravity compensation: g applied in full, the haptic part scaled.
    let g = v3::<T>(0.3, -1.0, 0.1);
    st.reset();
    let out = cfg.step(&mut st, &e, &j, Some(&g));
    let hap = out.torque - g;
    let s = hap.norm() / full.norm();
    assert!((to64(&(full * s)) - to64(&hap)).norm() < 1e-5);
    assert!(out.status.torque_limited.iter().any(|&b| b));
    // Gravity beyond a limit: clamped, no haptic torque.
    let g_big = v3::<T>(0.3, -3.0, 0.1);
    st.reset();
    let out = cfg.step(&mut st, &e, &j, Some(&g_big));
    assert!(out.status.gravity_clamped);
    assert_eq!(out.status.torque_limited, [false, true, false]);
    assert_eq!(
        to64(&out.torque),
        Vector3::new(0.3, -2.0, 0.1).map(|x| T::of_f64(x).as_f64())
    );
    // Per-joint clamping.
    let cfg_c = cfg
        .to_builder()
        .torque_limit_mode(TorqueLimitMode::ClampPerJoint)
        .build()
        .expect("valid");
    st.reset();
    let out = cfg_c.step(&mut st, &e, &j, None);
    for i in 0..3 {
        let expect = full[i].as_f64().clamp(-lim[i].as_f64(), lim[i].as_f64());
        assert!((out.torque[i].as_f64() - expect).abs() < 1e-6);
        assert_eq!(out.status.torque_limited[i], full[i].abs() > lim[i]);
    }
}

/// Force saturation keeps the force's direction.
fn force_saturation<T: Real>() {
    let e = v3::<T>(0.01, 0.02, 0.01);
    let mut st = ImpedanceState::new();
    let cfg_f = Impedance::<T>::builder(t(1e-3), t(100.0))
        .stiffness_diagonal(v3(1000.0, 500.0, 100.0))
        .force_limit(t(5.0))
        .build()
        .expect("valid");
    st.reset();
    let out = cfg_f.update(&mut st, &e);
    let raw = to64(&(cfg_f.stiffness() * e));
    assert!(out.status.force_saturated);
    assert!((to64(&out.force) - raw * (5.0 / raw.norm())).norm() < 1e-5);
    assert!(Status::default().is_nominal());
}

// ---------------------------------------------------------------- proptest

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -10.0..10.0f64,
        2 => -1e6..1e6f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => Just(1e300),
    ]
}

fn any_vec() -> impl Strategy<Value = [f64; 3]> {
    [any_f64(), any_f64(), any_f64()]
}

/// The bounded law's force limit (N).
const LIMITS_FORCE: f64 = 7.0;
/// The bounded law's period (s).
const LIMITS_PERIOD: f64 = 1e-3;

/// The bounded law's torque limits (N·m) and torque-rate limits (N·m/s).
fn limits_torque<T: Real>() -> (Vector3<T>, Vector3<T>) {
    (v3(1.5, 0.8, 2.0), v3(200.0, 100.0, 400.0))
}

/// The law with every limit, torques clamped per joint or scaled.
fn limits_cfg<T: Real>(clamp_mode: bool) -> Impedance<T> {
    let (f_max, p) = (LIMITS_FORCE, LIMITS_PERIOD);
    let (tau_max, rho) = limits_torque::<T>();
    let mode = if clamp_mode {
        TorqueLimitMode::ClampPerJoint
    } else {
        TorqueLimitMode::ScaleUniform
    };
    Impedance::<T>::builder(t(p), t(300.0))
        .stiffness(m3([
            [500.0, 100.0, 0.0],
            [100.0, 300.0, 0.0],
            [0.0, 0.0, 200.0],
        ]))
        .damping_diagonal(v3(3.0, 2.0, 1.0))
        .mass_diagonal(v3(0.05, 0.05, 0.05))
        .force_limit(t(f_max))
        .torque_limits(tau_max)
        .torque_limit_mode(mode)
        .torque_rate_limit(rho)
        .build()
        .expect("valid")
}

/// Whatever the error, Jacobian and gravity torque, the force, torque and
/// torque-rate limits hold, the outputs stay finite and a fault zeroes them.
fn limits_always_hold<T: Real>(
    steps: &[([f64; 3], [f64; 9], [f64; 3])],
    clamp_mode: bool,
) -> Result<(), TestCaseError> {
    let (f_max, p) = (LIMITS_FORCE, LIMITS_PERIOD);
    let (tau_max, rho) = limits_torque::<T>();
    let cfg = limits_cfg::<T>(clamp_mode);
    let mut st = ImpedanceState::new();
    let mut prev = Vector3::<T>::zeros();
    let eps = T::EPSILON.as_f64();
    for (k, (e, jf, g)) in steps.iter().enumerate() {
        let e = v3::<T>(e[0], e[1], e[2]);
        let j = Matrix3::from_fn(|r, c| t::<T>(jf[3 * r + c] * 0.5));
        let g = v3::<T>(g[0] * 0.1, g[1] * 0.1, g[2] * 0.1);
        let gravity = if k % 2 == 0 { Some(&g) } else { None };
        let out = cfg.step(&mut st, &e, &j, gravity);
        prop_assert!(out.force.iter().all(|x| x.finite()));
        prop_assert!(out.torque.iter().all(|x| x.finite()));
        prop_assert!(out.force.norm().as_f64() <= f_max * (1.0 + 8.0 * eps));
        for i in 0..3 {
            prop_assert!(
                out.torque[i].abs() <= tau_max[i],
                "joint {} {}",
                i,
                out.torque[i]
            );
        }
        if let Some(f) = out.status.fault {
            prop_assert_eq!(out.force, Vector3::zeros());
            prop_assert_eq!(out.torque, Vector3::zeros());
            prop_assert_eq!(st.fault(), Some(f));
            st.reset();
        } else {
            for i in 0..3 {
                let d = (out.torque[i] - prev[i]).abs().as_f64();
                let bound = rho[i].as_f64() * p * (1.0 + 8.0 * eps)
                    + 4.0 * eps * (out.torque[i].abs() + prev[i].abs()).as_f64();
                prop_assert!(d <= bound, "rate joint {}: {} > {}", i, d, bound);
            }
        }
        prev = out.torque;
    }
    Ok(())
}

fn virtual_work<T: Real>(
    e: [f64; 3],
    jf: [f64; 9],
    qd: [f64; 3],
    tol: f64,
) -> Result<(), TestCaseError> {
    let cfg = Impedance::<T>::builder(t(1e-3), t(100.0))
        .stiffness_diagonal(v3(300.0, 200.0, 100.0))
        .build()
        .expect("valid");
    let mut st = ImpedanceState::new();
    let j = Matrix3::from_fn(|r, c| t::<T>(jf[3 * r + c]));
    let out = cfg.step(&mut st, &v3(e[0], e[1], e[2]), &j, None);
    let qd = v3::<T>(qd[0], qd[1], qd[2]);
    let lhs = out.torque.dot(&qd).as_f64();
    let rhs = out.force.dot(&(j * qd)).as_f64();
    let scale = to64(&out.force).norm() * j.map(|x| x.as_f64()).norm() * to64(&qd).norm() + 1e-12;
    prop_assert!((lhs - rhs).abs() <= tol * scale, "{} vs {}", lhs, rhs);
    Ok(())
}

for_both_floats!(
    bad_period_and_cutoff,
    bad_gain_matrices,
    bad_limits,
    faults_and_recovery,
    non_finite_jacobian_and_gravity,
    overflow_faults,
    steady_state_is_k_e,
    convergence_to_continuous,
    fixed_cutoff_sine,
    virtual_wall_passivity,
    virtual_wall_energy,
    passivity_matrix_margin,
    bumpless_gain_change,
    torque_modes,
    force_saturation,
);

prop_for_both_floats!(
    limits_always_hold_scaled,
    192,
    (
        steps in proptest::collection::vec(
            (
                any_vec(),
                [
                    any_f64(), any_f64(), any_f64(), any_f64(), any_f64(), any_f64(), any_f64(),
                    any_f64(), any_f64(),
                ],
                any_vec(),
            ),
            1..12,
        ),
        clamp in any::<bool>(),
    ),
    limits_always_hold::<T>(&steps, clamp)
);

prop_for_both_floats!(
    torque_is_jt_f_by_virtual_work,
    192,
    (
        e in [-0.05..0.05f64, -0.05..0.05f64, -0.05..0.05f64],
        jf in [
            -1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64,
            -1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64,
        ],
        qd in [-3.0..3.0f64, -3.0..3.0f64, -3.0..3.0f64],
    ),
    virtual_work::<T>(e, jf, qd, law_tol::<T>())
);

#[test]
fn colgate_schenkel_integrand_peaks_at_nyquist() {
    passivity_peak_at_nyquist();
}
