//! Arm kinematics on arbitrary dimensions, bases, limits, joints and
//! targets, for every preset and a general DH chain.
//!
//! Invariants: no panic; `try_fk_jacobian`, `ik`, `ik_dls`, `ik_nearest`,
//! `resolved_rate` and gravity torques return only finite values on
//! success, joint solutions within the limits, DLS residuals within the
//! tolerance, joint rates within the rate limits; singular values are
//! ordered, non-negative and finite for finite Jacobians of moderate size.

use hitl_formation::Real;
use hitl_formation::arm::{
    Arm3, ArmError, CartesianDims, CylindricalDims, DhChain, DhConvention, DhJoint, DlsOptions,
    ElbowDims, GravityModel, JointLimits, Kinematics, LinkMass, RateOptions, ScaraDims,
    SphericalDims, singular_values,
};
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use crate::bytes::{Bytes, all_finite, amax, is_f32, norm64};

/// The harness.
pub fn run(data: &[u8]) {
    let mut b = Bytes::new(data);
    if b.bool() {
        run_typed::<f64>(&mut b);
    } else {
        run_typed::<f32>(&mut b);
    }
}

pub(crate) fn dim<T: Real>(b: &mut Bytes) -> T {
    if b.below(8) == 0 {
        b.real()
    } else {
        b.positive(1.0)
    }
}

pub(crate) fn kinematics<T: Real>(b: &mut Bytes) -> Kinematics<T> {
    match b.below(6) {
        0 => Kinematics::Elbow(ElbowDims {
            d1: dim(b),
            a2: dim(b),
            a3: dim(b),
        }),
        1 => Kinematics::Scara(ScaraDims {
            d1: dim(b),
            a1: dim(b),
            a2: dim(b),
        }),
        2 => Kinematics::Spherical(SphericalDims {
            d1: dim(b),
            d2: dim(b),
        }),
        3 => Kinematics::Cylindrical(CylindricalDims { d1: dim(b) }),
        4 => Kinematics::Cartesian(CartesianDims {
            offset: Vector3::new(dim(b), dim(b), dim(b)),
        }),
        _ => {
            let joint = |b: &mut Bytes| {
                if b.bool() {
                    DhJoint::Revolute {
                        a: dim(b),
                        alpha: b.mostly_moderate(),
                        d: dim(b),
                        offset: b.mostly_moderate(),
                    }
                } else {
                    DhJoint::Prismatic {
                        a: dim(b),
                        alpha: b.mostly_moderate(),
                        theta: b.mostly_moderate(),
                        offset: dim(b),
                    }
                }
            };
            let convention = if b.bool() {
                DhConvention::Modified
            } else {
                DhConvention::Standard
            };
            let joints = [joint(b), joint(b), joint(b)];
            let tool = Vector3::new(dim(b), dim(b), dim(b));
            match DhChain::try_new(convention, joints, tool) {
                Ok(chain) => Kinematics::Dh(chain),
                Err(e) => {
                    // Named at construction; explore with a valid chain.
                    assert!(matches!(e, ArmError::NonFinite(_)), "{e:?}");
                    Kinematics::Dh(
                        ElbowDims {
                            d1: T::of_f64(0.3),
                            a2: T::of_f64(0.4),
                            a3: T::of_f64(0.35),
                        }
                        .dh(),
                    )
                }
            }
        }
    }
}

pub(crate) fn limits<T: Real>(b: &mut Bytes) -> JointLimits<T> {
    match b.below(4) {
        0 => JointLimits::unbounded(),
        1 => JointLimits::try_new(b.vec3(), b.vec3(), b.vec3()).unwrap_or(JointLimits::unbounded()),
        _ => {
            let lo: Vector3<T> = Vector3::from_fn(|_, _| -b.positive::<T>(4.0));
            let hi: Vector3<T> = Vector3::from_fn(|_, _| b.positive::<T>(4.0));
            let rate: Vector3<T> = Vector3::from_fn(|_, _| b.positive::<T>(10.0));
            JointLimits::try_new(lo, hi, rate).expect("ordered limits")
        }
    }
}

pub(crate) fn base<T: Real>(b: &mut Bytes) -> Isometry3<T> {
    if b.below(4) == 0 {
        return Isometry3::identity();
    }
    let t: Vector3<T> = if b.below(4) == 0 {
        b.vec3()
    } else {
        b.vector_moderate()
    };
    let axis: Vector3<T> = if b.below(4) == 0 {
        b.vec3()
    } else {
        b.vector_moderate()
    };
    Isometry3::from_parts(
        Translation3::from(t),
        UnitQuaternion::from_scaled_axis(axis),
    )
}

fn run_typed<T: Real>(b: &mut Bytes) {
    let kin = kinematics::<T>(b);
    let lim = limits::<T>(b);
    let arm = match Arm3::try_new(kin, base(b), lim) {
        Ok(a) => a,
        Err(e) => {
            assert!(matches!(
                e,
                ArmError::NonFinite(_)
                    | ArmError::InvalidParameter { .. }
                    | ArmError::InvalidLimits { .. }
            ));
            // Keep exploring the calls with a valid arm of the same kind.
            let k = match kin {
                Kinematics::Elbow(_) => Kinematics::Elbow(ElbowDims {
                    d1: T::of_f64(0.3),
                    a2: T::of_f64(0.4),
                    a3: T::of_f64(0.35),
                }),
                Kinematics::Scara(_) => Kinematics::Scara(ScaraDims {
                    d1: T::of_f64(0.3),
                    a1: T::of_f64(0.4),
                    a2: T::of_f64(0.3),
                }),
                Kinematics::Spherical(_) => Kinematics::Spherical(SphericalDims {
                    d1: T::of_f64(0.4),
                    d2: T::of_f64(0.1),
                }),
                Kinematics::Cylindrical(_) => {
                    Kinematics::Cylindrical(CylindricalDims { d1: T::of_f64(0.2) })
                }
                _ => Kinematics::Cartesian(CartesianDims {
                    offset: Vector3::repeat(T::of_f64(0.1)),
                }),
            };
            Arm3::try_new(k, Isometry3::identity(), JointLimits::unbounded()).expect("valid")
        }
    };
    for _ in 0..1 + b.below(3) {
        calls(b, &arm);
    }
}

fn joints<T: Real>(b: &mut Bytes) -> Vector3<T> {
    if b.below(4) == 0 {
        b.vec3()
    } else {
        b.vector_moderate()
    }
}

fn calls<T: Real>(b: &mut Bytes, arm: &Arm3<T>) {
    let lim = *arm.limits();
    let q = joints::<T>(b);
    let qd = joints::<T>(b);
    let (p, j) = arm.fk_jacobian(&q);
    let _ = arm.fk(&q);
    let _ = arm.jacobian(&q);
    let _ = arm.jdot_qdot(&q, &qd);
    match arm.try_fk_jacobian(&q) {
        Ok((p2, j2)) => {
            assert!(all_finite(&p2) && all_finite(&j2));
            assert_eq!((p2, j2), (p, j));
        }
        Err(e) => assert!(matches!(e, ArmError::NonFinite(_))),
    }
    // Singularity measures of the arm's J and of an arbitrary matrix.
    check_singular(&j);
    let m: Matrix3<T> = if b.bool() { b.mat3() } else { j };
    check_singular(&m);
    let _ = arm.singularity(&m);

    // Analytic IK.
    let target: Vector3<T> = match b.below(4) {
        0 => b.vec3(),
        1 => p,
        _ => arm.base().translation.vector + b.vector_moderate::<T, 3>() * T::of_f64(0.5),
    };
    match arm.ik(&target) {
        Ok(sols) => {
            assert!(!sols.is_empty() && sols.len() <= 4);
            for s in sols.iter() {
                assert!(all_finite(s), "ik solution {s} for {target}");
                assert!(lim.contains(s), "ik solution {s} outside the limits");
                roundtrip(arm, s, &target);
            }
            let _ = sols.nearest(&q);
        }
        Err(e) => {
            assert!(
                matches!(
                    e,
                    ArmError::NonFinite("target")
                        | ArmError::Unreachable
                        | ArmError::OutOfLimits
                        | ArmError::NoClosedForm
                ),
                "{e:?}"
            );
            if matches!(e, ArmError::NonFinite(_)) {
                assert!(!all_finite(&target));
            }
            if all_finite(&target) {
                assert!(!matches!(e, ArmError::NonFinite(_)));
            }
        }
    }
    if let Ok(s) = arm.ik_nearest(&target, &q) {
        assert!(all_finite(&s) && lim.contains(&s), "ik_nearest {s}");
    }

    // DLS IK with default or arbitrary options.
    let opts = if b.bool() {
        DlsOptions::default()
    } else {
        DlsOptions {
            tol: b.real(),
            max_iter: u32::from(b.u8() % 64),
            max_step: b.real(),
            damping: RateOptions {
                sigma0: b.real(),
                lambda_max: b.real(),
            },
        }
    };
    let seed = joints::<T>(b);
    match arm.ik_dls(&target, &seed, &opts) {
        Ok(sol) => {
            assert!(all_finite(&sol.q), "dls q {}", sol.q);
            assert!(lim.contains(&sol.q), "dls q {} outside the limits", sol.q);
            assert!(sol.residual.finite() && sol.residual <= opts.tol, "{sol:?}");
            assert!(sol.iterations <= opts.max_iter);
            // `fk` and `fk_jacobian` round differently: allow 16ε of the
            // problem's scale beyond the tolerance.
            let r = norm64(&(arm.fk(&sol.q) - target));
            let scale = norm64(&target) + arm.reach().as_f64().min(1e300);
            let slack = 16.0 * T::EPSILON.as_f64() * scale;
            assert!(
                r <= opts.tol.as_f64() + slack,
                "dls residual {r} vs {sol:?}"
            );
        }
        Err(e) => {
            assert!(
                matches!(
                    e,
                    ArmError::NonFinite(_)
                        | ArmError::InvalidParameter { .. }
                        | ArmError::Unreachable
                        | ArmError::LocalMinimum { .. }
                        | ArmError::NoConvergence { .. }
                ),
                "{e:?}"
            );
        }
    }

    // Resolved rate.
    let xd: Vector3<T> = if b.below(4) == 0 {
        b.vec3()
    } else {
        b.vector_moderate()
    };
    let ropts = if b.bool() {
        RateOptions::default()
    } else {
        RateOptions {
            sigma0: b.real(),
            lambda_max: b.real(),
        }
    };
    let ropts_ok = RateOptions::try_new(ropts.sigma0, ropts.lambda_max).is_ok();
    // `resolved_rate` names a non-finite `q` first; after it, and for the
    // call with the Jacobian given, invalid options come before the rest.
    let q_ok = all_finite(&q);
    for (r, options_first) in [
        (arm.resolved_rate(&q, &xd, &ropts), q_ok),
        (arm.resolved_rate_with_jacobian(&m, &xd, &ropts), true),
    ] {
        match r {
            Ok((v, rep)) => {
                assert!(ropts_ok, "invalid rate options accepted: {ropts:?}");
                assert!(all_finite(&v), "resolved rate {v} ({rep:?})");
                assert!(rep.scale >= T::zero() && rep.scale <= T::one(), "{rep:?}");
                assert!(
                    rep.damping.finite() && rep.sigma_min_bound.finite(),
                    "{rep:?}"
                );
                for i in 0..3 {
                    let l = lim.rate[i].as_f64();
                    let a = v[i].as_f64().abs();
                    assert!(a <= l, "rate {i}: {a} > {l}");
                }
            }
            Err(e) => {
                assert!(
                    matches!(
                        e,
                        ArmError::NonFinite(_) | ArmError::InvalidParameter { .. }
                    ),
                    "{e:?}"
                );
                // Invalid options are named first, as `try_new` names them
                // (the fast path tests only their signs up front).
                if let (true, Err(want)) = (
                    options_first,
                    RateOptions::try_new(ropts.sigma0, ropts.lambda_max),
                ) {
                    assert_eq!(e, want, "options {ropts:?}");
                }
            }
        }
    }

    // Gravity.
    let links = [0, 1, 2].map(|_| LinkMass {
        mass: if b.below(8) == 0 {
            b.real()
        } else {
            b.positive(5.0)
        },
        com: if b.below(8) == 0 {
            b.vec3()
        } else {
            b.vector_moderate()
        },
    });
    let gm = if b.bool() {
        GravityModel::try_with_standard_gravity(links)
    } else {
        GravityModel::try_new(links, b.vec3())
    };
    if let Ok(gm) = gm {
        match gm.torques(arm, &q) {
            Ok(t) => assert!(all_finite(&t), "gravity torques {t}"),
            Err(e) => assert!(matches!(e, ArmError::NonFinite(_)), "{e:?}"),
        }
        if let Ok(u) = gm.potential(arm, &q) {
            let _ = u;
        }
    }
}

/// `fk(q) ≈ target` for moderate `f64` problems (the analytic solution on
/// a workspace boundary is accepted within a `4√ε` slack on cosines, which
/// moves the tool by at most about `3·10⁻⁴` of the arm's size).
fn roundtrip<T: Real>(arm: &Arm3<T>, q: &Vector3<T>, target: &Vector3<T>) {
    if is_f32::<T>() {
        return;
    }
    let scale = arm.reach().as_f64() + norm64(&arm.base().translation.vector) + norm64(target);
    if !(scale.is_finite() && scale < 1e3 && scale > 1e-3) {
        return;
    }
    let r = norm64(&(arm.fk(q) - target));
    assert!(
        r <= 1e-3 * scale,
        "ik round trip: |fk({q}) - {target}| = {r} (scale {scale})"
    );
}

fn check_singular<T: Real>(j: &Matrix3<T>) {
    let s = singular_values(j);
    let big = if is_f32::<T>() { 1e37 } else { 1e307 };
    if all_finite(j) && amax(j) < big {
        assert!(all_finite(&s), "singular values {s} of {j}");
        assert!(
            s.x >= s.y && s.y >= s.z && s.z >= T::zero(),
            "order {s} of {j}"
        );
    }
}
