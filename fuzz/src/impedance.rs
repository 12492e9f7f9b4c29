//! The impedance law (13): arbitrary builder parameters, then a sequence of
//! updates and steps on arbitrary errors, Jacobians and gravity torques,
//! with resets.
//!
//! Invariants: no panic; an accepted configuration holds only finite,
//! valid parameters; every output is finite; a fault gives zero force and
//! torque and latches until reset; a non-finite input always faults; the
//! force limit, the torque limits and the torque-rate limit hold.

use hitl_formation::Real;
use hitl_formation::impedance::{Fault, Impedance, ImpedanceState, TorqueLimitMode};
use nalgebra::{Matrix3, Vector3};

use crate::bytes::{Bytes, all_finite, norm64};

/// The harness.
pub fn run(data: &[u8]) {
    let mut b = Bytes::new(data);
    if b.bool() {
        run_typed::<f64>(&mut b);
    } else {
        run_typed::<f32>(&mut b);
    }
}

fn gain<T: Real>(b: &mut Bytes) -> Matrix3<T> {
    match b.below(4) {
        0 => b.mat3(),
        1 => Matrix3::zeros(),
        2 => {
            // Symmetric: A Aᵀ of a moderate A, sometimes scaled.
            let a = Matrix3::from_fn(|_, _| b.mostly_moderate::<T>());
            a * a.transpose() * b.positive::<T>(100.0)
        }
        _ => Matrix3::from_diagonal(&Vector3::from_fn(|_, _| {
            if b.below(8) == 0 {
                b.real()
            } else {
                b.positive(500.0)
            }
        })),
    }
}

fn opt3<T: Real>(b: &mut Bytes) -> Option<Vector3<T>> {
    match b.below(4) {
        0 => None,
        1 => Some(b.vec3()),
        _ => Some(Vector3::from_fn(|_, _| b.positive(20.0))),
    }
}

fn run_typed<T: Real>(b: &mut Bytes) {
    let period: T = if b.below(8) == 0 {
        b.real()
    } else {
        b.positive(0.01)
    };
    let cutoff: T = if b.below(8) == 0 {
        b.real()
    } else {
        // Up to the largest allowed cutoff 2/T.
        T::of_f64(2.0 * f64::from(b.u8()) / 255.0) / period
    };
    let mut builder = Impedance::builder(period, cutoff)
        .mass(gain(b))
        .damping(gain(b))
        .stiffness(gain(b));
    if b.bool() {
        builder = builder.force_limit(if b.bool() { b.real() } else { b.positive(50.0) });
    }
    if let Some(t) = opt3(b) {
        builder = builder.torque_limits(t);
    }
    if b.bool() {
        builder = builder.torque_limit_mode(TorqueLimitMode::ClampPerJoint);
    }
    if let Some(r) = opt3(b) {
        builder = builder.torque_rate_limit(r);
    }
    if b.below(4) == 0 {
        builder = builder.require_passive(opt3(b).unwrap_or(Vector3::repeat(T::one())));
    }
    let cfg = match builder.build() {
        Ok(c) => c,
        Err(_) => return,
    };
    check_config(&cfg);
    let _ = cfg.passivity(opt3(b).unwrap_or(Vector3::zeros()));
    let _ = cfg.feedthrough();

    let mut st = ImpedanceState::<T>::new();
    let mut latched: Option<Fault> = None;
    for _ in 0..1 + b.below(12) {
        if b.below(16) == 0 {
            st.reset();
            latched = None;
        }
        let e: Vector3<T> = if b.below(8) == 0 {
            b.vec3()
        } else {
            b.vector_moderate::<T, 3>() * T::of_f64(0.01)
        };
        let j: Matrix3<T> = if b.below(8) == 0 {
            b.mat3()
        } else {
            Matrix3::from_fn(|_, _| b.mostly_moderate())
        };
        let g: Option<Vector3<T>> = match b.below(4) {
            0 => None,
            1 => Some(b.vec3()),
            _ => Some(b.vector_moderate()),
        };
        let tau_prev = st.last_torque();
        if b.below(4) == 0 {
            let out = cfg.update(&mut st, &e);
            assert!(all_finite(&out.force), "force {}", out.force);
            match out.status.fault {
                Some(f) => {
                    assert_eq!(out.force, Vector3::zeros());
                    assert_eq!(st.fault(), Some(f));
                    if let Some(l) = latched {
                        assert_eq!(f, l, "latched fault changed");
                    }
                    latched = Some(f);
                }
                None => {
                    assert!(latched.is_none(), "fault {latched:?} did not latch");
                    assert!(all_finite(&e), "non-finite error {e} did not fault");
                    check_force(&cfg, &out.force, out.status.force_saturated);
                }
            }
            continue;
        }
        let out = cfg.step(&mut st, &e, &j, g.as_ref());
        assert!(all_finite(&out.force) && all_finite(&out.torque), "{out:?}");
        match out.status.fault {
            Some(f) => {
                assert_eq!(
                    (out.force, out.torque),
                    (Vector3::zeros(), Vector3::zeros())
                );
                assert_eq!(st.fault(), Some(f));
                if let Some(l) = latched {
                    assert_eq!(f, l, "latched fault changed");
                }
                latched = Some(f);
            }
            None => {
                assert!(latched.is_none(), "fault {latched:?} did not latch");
                assert!(all_finite(&e), "non-finite error {e} did not fault");
                assert!(all_finite(&j), "non-finite jacobian did not fault");
                assert!(
                    g.is_none_or(|g| all_finite(&g)),
                    "non-finite gravity did not fault"
                );
                check_force(&cfg, &out.force, out.status.force_saturated);
                let eps = 8.0 * T::EPSILON.as_f64();
                if let Some(lim) = cfg.torque_limits() {
                    for i in 0..3 {
                        let (t, l) = (out.torque[i].as_f64(), lim[i].as_f64());
                        let tiny = 8.0 * T::MIN_POSITIVE.as_f64() * T::EPSILON.as_f64();
                        assert!(
                            t.abs() <= l * (1.0 + eps) + tiny,
                            "torque {i}: {t} beyond {l}"
                        );
                    }
                }
                if let Some(rho) = cfg.torque_rate_limit() {
                    for i in 0..3 {
                        let step = rho[i].as_f64() * cfg.period().as_f64();
                        let d = (out.torque[i].as_f64() - tau_prev[i].as_f64()).abs();
                        let slack = eps * (step + tau_prev[i].as_f64().abs() + 1.0);
                        assert!(
                            d <= step * (1.0 + eps) + slack,
                            "torque step {i}: {d} > {step}"
                        );
                    }
                }
                assert_eq!(st.last_torque(), out.torque);
            }
        }
    }
}

fn check_config<T: Real>(cfg: &Impedance<T>) {
    assert!(cfg.period().finite() && cfg.period() > T::zero());
    assert!(cfg.cutoff().finite() && cfg.cutoff() > T::zero());
    let (beta, gamma) = cfg.filter_coefficients();
    assert!(
        beta.finite() && gamma.finite(),
        "filter ({beta}, {gamma}) of {cfg:?}"
    );
    assert!(
        beta >= T::zero() && beta < T::one() && gamma > T::zero(),
        "{beta} {gamma}"
    );
    for m in [cfg.mass(), cfg.damping(), cfg.stiffness()] {
        assert!(all_finite(m), "gain {m}");
    }
    if let Some(f) = cfg.force_limit() {
        assert!(f.finite() && f > T::zero());
    }
    for v in [cfg.torque_limits(), cfg.torque_rate_limit()]
        .into_iter()
        .flatten()
    {
        assert!(all_finite(&v) && v.iter().all(|x| *x > T::zero()));
    }
}

fn check_force<T: Real>(cfg: &Impedance<T>, f: &Vector3<T>, saturated: bool) {
    assert!(all_finite(f));
    if let Some(fmax) = cfg.force_limit() {
        let n = norm64(f);
        let fm = fmax.as_f64();
        let eps = 8.0 * T::EPSILON.as_f64();
        // Relative 8ε, plus a few subnormal steps for a subnormal limit.
        let tiny = 8.0 * T::MIN_POSITIVE.as_f64() * T::EPSILON.as_f64();
        assert!(n <= fm * (1.0 + eps) + tiny, "|F| = {n} > {fm}");
        if saturated {
            assert!(n >= fm * (1.0 - eps) - tiny, "saturated |F| = {n} < {fm}");
        }
    } else {
        assert!(!saturated);
    }
}
