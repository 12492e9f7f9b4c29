//! Integration and property tests of the arm module, run for `f32` and `f64`.
//!
//! Cross-checks use independent methods: closed forms against the general DH
//! product, analytic Jacobians against central finite differences, `J̇q̇`
//! against differences of `J` along `q̇`, gravity torques against differences
//! of the potential energy, IK round trips on every branch.

use core::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

mod common;

use common::{elbow_dims, for_both_floats, is_f32, prop_for_both_floats, t as r, to64, tol, v3};
use hitl_formation::Real;
use hitl_formation::arm::{
    Arm3, ArmError, CartesianDims, CylindricalDims, DhChain, DhConvention, DhJoint, DlsOptions,
    ElbowDims, GravityModel, JointKind, JointLimits, Kinematics, LinkMass, RateOptions, ScaraDims,
    Singularity, SphericalDims, singular_values,
};
use nalgebra::{Isometry3, Matrix3, Vector3};
use proptest::prelude::*;

// ---------------------------------------------------------------- helpers

/// A 3-vector from an array, in the scalar type under test.
fn v<T: Real>(a: [f64; 3]) -> Vector3<T> {
    v3(a[0], a[1], a[2])
}

fn base<T: Real>() -> Isometry3<T> {
    Isometry3::new(v([0.5, -0.3, 0.1]), v([0.2, -0.4, 0.7]))
}

fn kinematics<T: Real>() -> [Kinematics<T>; 5] {
    [
        Kinematics::Elbow(elbow_dims()),
        Kinematics::Scara(ScaraDims {
            d1: r(0.5),
            a1: r(0.35),
            a2: r(0.25),
        }),
        Kinematics::Spherical(SphericalDims {
            d1: r(0.4),
            d2: r(0.1),
        }),
        Kinematics::Cylindrical(CylindricalDims { d1: r(0.2) }),
        Kinematics::Cartesian(CartesianDims {
            offset: v([0.1, -0.2, 0.3]),
        }),
    ]
}

/// The five presets, on a tilted and shifted base, without limits.
fn presets<T: Real>() -> [Arm3<T>; 5] {
    kinematics::<T>().map(|k| Arm3::try_new(k, base(), JointLimits::unbounded()).unwrap())
}

/// A general chain in modified DH mixing joint kinds, with a tool point.
///
/// It is the chain of a standard-DH first joint `(a, α, d, θ) = (0.1, 0.9,
/// 0.2, q1 + 0.3)` followed by two modified-DH joints `(0.05, −0.6, q2 +
/// 0.3, 0.4)` (prismatic) and `(0.3, 0.2, −0.1, q3 − 0.5)`: `Tx` and `Rx`
/// commute, so the first joint's `Tx(a) Rx(α)` merges into the second's
/// `Rx(α) Tx(a)` (`a = 0.15`, `α = 0.3`).
fn mixed_chain<T: Real>() -> Arm3<T> {
    chain(DhConvention::Modified, [(0.0, 0.0), (0.15, 0.3)])
}

/// A general chain in standard DH mixing joint kinds, with a tool point.
fn standard_chain<T: Real>() -> Arm3<T> {
    chain(DhConvention::Standard, [(0.1, 0.9), (0.05, -0.6)])
}

/// The revolute-prismatic-revolute chain of the two above: `(a, α)` of the
/// first two joints given, `d = 0.2`, offset 0.3 (joint 1); `θ = 0.4`,
/// offset 0.3 (joint 2); `(0.3, 0.2, −0.1)`, offset −0.5 (joint 3).
fn chain<T: Real>(convention: DhConvention, a_alpha: [(f64, f64); 2]) -> Arm3<T> {
    let chain = DhChain::try_new(
        convention,
        [
            DhJoint::Revolute {
                a: r(a_alpha[0].0),
                alpha: r(a_alpha[0].1),
                d: r(0.2),
                offset: r(0.3),
            },
            DhJoint::Prismatic {
                a: r(a_alpha[1].0),
                alpha: r(a_alpha[1].1),
                theta: r(0.4),
                offset: r(0.3),
            },
            DhJoint::Revolute {
                a: r(0.3),
                alpha: r(0.2),
                d: r(-0.1),
                offset: r(-0.5),
            },
        ],
        v([0.05, -0.02, 0.1]),
    )
    .unwrap();
    Arm3::try_new(Kinematics::Dh(chain), base(), JointLimits::unbounded()).unwrap()
}

/// Maps `u ∈ [-1, 1]³` to joint values: ±3 rad revolute, ±0.6 m prismatic.
fn joints<T: Real>(arm: &Arm3<T>, u: [f64; 3]) -> Vector3<T> {
    let k = arm.kinematics().kinds();
    Vector3::from_fn(|i, _| {
        r(match k[i] {
            JointKind::Revolute => 3.0 * u[i],
            JointKind::Prismatic => 0.6 * u[i],
        })
    })
}

fn close(a: &Vector3<f64>, b: &Vector3<f64>, t: f64) -> Result<(), String> {
    let d = (a - b).amax();
    if d <= t {
        Ok(())
    } else {
        Err(format!("|{a:?} - {b:?}|∞ = {d:e} > {t:e}"))
    }
}

fn close_m(a: &Matrix3<f64>, b: &Matrix3<f64>, t: f64) -> Result<(), String> {
    let d = (a - b).amax();
    if d <= t {
        Ok(())
    } else {
        Err(format!("matrices differ by {d:e} > {t:e}: {a} vs {b}"))
    }
}

fn unit3() -> impl Strategy<Value = [f64; 3]> {
    prop::array::uniform3(-1.0f64..1.0)
}

/// Components in `[-1, 1]`, a quarter of them snapped to `0` or `π/6`
/// (revolute joint value `0` or `π/2` after [`joints`]): exactly singular
/// configurations (stretched elbow, stretched SCARA, an elbow pointing
/// straight up with the wrist over the base axis) and targets on the
/// workspace boundary come up often, not with probability zero.
fn unit3_singular() -> impl Strategy<Value = [f64; 3]> {
    prop::array::uniform3(prop_oneof![
        6 => -1.0f64..1.0,
        1 => Just(0.0),
        1 => Just(PI / 6.0),
    ])
}

// ------------------------------------------- closed form vs DH product

fn check_closed_vs_dh<T: Real>(u: [f64; 3], w: [f64; 3]) -> Result<(), String> {
    let t = tol::<T>(2e-5, 1e-12);
    for arm in presets::<T>() {
        let dh = arm.as_dh();
        let q = joints(&arm, u);
        let qd = v::<T>(w);
        let (p, j) = arm.fk_jacobian(&q);
        let (p2, j2) = dh.fk_jacobian(&q);
        close(&to64(&p), &to64(&p2), t)?;
        close(&to64(&arm.fk(&q)), &to64(&p2), t)?;
        close_m(&to64(&j), &to64(&j2), t)?;
        close_m(&to64(&arm.jacobian(&q)), &to64(&j2), t)?;
        close(
            &to64(&arm.jdot_qdot(&q, &qd)),
            &to64(&dh.jdot_qdot(&q, &qd)),
            t * 10.0,
        )?;
    }
    Ok(())
}
prop_for_both_floats!(closed_form_equals_dh_product, 256, (u in unit3_singular(), w in unit3()), check_closed_vs_dh);

// ------------------------------------------ base rotation classes

/// Bases of every class `Arm3` distinguishes: translation only (identity
/// rotation, exact or from a zero axis-angle), turns about `+z` and `−z`
/// (a negative quaternion part), a half turn, a turn of `−θ`, and general
/// rotations (about `x`, and tilted).
fn class_bases<T: Real>(angle: f64) -> [Isometry3<T>; 8] {
    use nalgebra::{Translation3, UnitQuaternion};
    let t = v([0.4, -0.7, 0.25]);
    let about = |axis: [f64; 3], a: f64| Isometry3::new(t, v::<T>(axis) * r::<T>(a));
    [
        Isometry3::from_parts(Translation3::from(t), UnitQuaternion::identity()),
        about([0.0, 0.0, 1.0], 0.0),
        about([0.0, 0.0, 1.0], angle),
        about([0.0, 0.0, -1.0], angle),
        about([0.0, 0.0, 1.0], PI),
        about([0.0, 0.0, 1.0], -angle),
        about([1.0, 0.0, 0.0], angle),
        about([0.3, -0.5, 0.8], angle),
    ]
}

/// Every arm on every class of base gives what the full product
/// `(R_b p + t_b, R_b J, R_b J̇q̇)` of its base-frame outputs gives, up to
/// rounding.
fn check_base_classes<T: Real>(u: [f64; 3], w: [f64; 3], angle: f64) -> Result<(), String> {
    let t = tol::<T>(4e-6, 1e-14);
    for arm in all_arms::<T>() {
        let local = arm.with_base(Isometry3::identity()).unwrap();
        let q = joints(&arm, u);
        let qd = v::<T>(w);
        let (p0, j0) = local.fk_jacobian(&q);
        let a0 = local.jdot_qdot(&q, &qd);
        for base in class_bases::<T>(angle) {
            let world = arm.with_base(base).unwrap();
            let rb = to64(world.base_rotation());
            let tb = to64(&base.translation.vector);
            let (p, j) = world.fk_jacobian(&q);
            let p_want = rb * to64(&p0) + tb;
            let j_want = rb * to64(&j0);
            close(&to64(&p), &p_want, t)?;
            close(&to64(&world.fk(&q)), &p_want, t)?;
            close_m(&to64(&j), &j_want, t)?;
            close_m(&to64(&world.jacobian(&q)), &j_want, t)?;
            close(
                &to64(&world.jdot_qdot(&q, &qd)),
                &(rb * to64(&a0)),
                t * 10.0,
            )?;
        }
    }
    Ok(())
}
prop_for_both_floats!(
    base_classes_equal_full_rotation,
    64,
    (u in unit3_singular(), w in unit3(), angle in -6.5f64..6.5),
    check_base_classes
);

// ------------------------------------------------ J vs finite differences

fn all_arms<T: Real>() -> [Arm3<T>; 8] {
    let [a, b, c, d, e] = presets::<T>();
    [a.as_dh(), a, b, c, d, e, mixed_chain(), standard_chain()]
}

fn check_jacobian_fd<T: Real>(u: [f64; 3]) -> Result<(), String> {
    // f32: step 3e-3 balances rounding (ε/h) against truncation (h²).
    let h = tol::<T>(3e-3, 1e-6);
    let t = tol::<T>(5e-3, 1e-8);
    for arm in all_arms::<T>() {
        let q = joints(&arm, u);
        let j = arm.jacobian(&q);
        for k in 0..3 {
            let mut qp = q;
            let mut qm = q;
            qp[k] += r(h);
            qm[k] -= r(h);
            let fd = (to64(&arm.fk(&qp)) - to64(&arm.fk(&qm))) / (2.0 * h);
            close(&to64(&j.column(k).into_owned()), &fd, t)?;
        }
    }
    Ok(())
}
prop_for_both_floats!(jacobian_matches_central_differences, 128, (u in unit3_singular()), check_jacobian_fd);

/// `fk_jacobian_into` stores exactly what `fk_jacobian` returns (the same
/// bits), for every kind of arm, over whatever the slots held before.
fn check_fk_jacobian_into<T: Real>(u: [f64; 3]) -> Result<(), String> {
    for arm in all_arms::<T>() {
        let q = joints(&arm, u);
        let (p, j) = arm.fk_jacobian(&q);
        let (mut pi, mut ji) = (Vector3::repeat(r::<T>(7.0)), Matrix3::repeat(r::<T>(-7.0)));
        arm.fk_jacobian_into(&q, &mut pi, &mut ji);
        let bits = |x: &[T]| x.iter().map(|v| v.as_f64().to_bits()).collect::<Vec<_>>();
        if bits(pi.as_slice()) != bits(p.as_slice()) || bits(ji.as_slice()) != bits(j.as_slice()) {
            return Err(format!(
                "{arm:?} at {q:?}: into ({pi:?}, {ji:?}) != ({p:?}, {j:?})"
            ));
        }
    }
    Ok(())
}
prop_for_both_floats!(fk_jacobian_into_equals_fk_jacobian, 64, (u in unit3_singular()), check_fk_jacobian_into);

fn check_jdot_fd<T: Real>(u: [f64; 3], w: [f64; 3]) -> Result<(), String> {
    let h = tol::<T>(3e-3, 1e-6);
    let t = tol::<T>(1e-2, 1e-7);
    for arm in all_arms::<T>() {
        let q = joints(&arm, u);
        let qd = v::<T>(w);
        let step = qd * r::<T>(h);
        let dj = (to64(&arm.jacobian(&(q + step))) - to64(&arm.jacobian(&(q - step)))) / (2.0 * h);
        close(&to64(&arm.jdot_qdot(&q, &qd)), &(dj * to64(&qd)), t)?;
    }
    Ok(())
}
prop_for_both_floats!(jdot_qdot_matches_differences_of_j, 128, (u in unit3_singular(), w in unit3()), check_jdot_fd);

// -------------------------------------------- documented DH table values

/// Siciliano, Sciavicco, Villani, Oriolo, *Robotics: Modelling, Planning and
/// Control*, Springer 2009, §2.9.4, Table 2.3 (anthropomorphic arm):
///
/// | link | a_i | α_i | d_i | θ_i |
/// |------|-----|-----|-----|-----|
/// | 1    | 0   | π/2 | d1  | θ1  |
/// | 2    | a2  | 0   | 0   | θ2  |
/// | 3    | a3  | 0   | 0   | θ3  |
///
/// with eq. (2.66) `p = (c1 (a2 c2 + a3 c23), s1 (a2 c2 + a3 c23), d1 + a2 s2
/// + a3 s23)` (the book has `d1 = 0`). Values below by hand for
/// `d1 = 0.3`, `a2 = 0.5`, `a3 = 0.4`.
fn textbook_anthropomorphic<T: Real>() {
    let dh = revolutes::<T>(
        DhConvention::Standard,
        [(0.0, FRAC_PI_2, 0.3), (0.5, 0.0, 0.0), (0.4, 0.0, 0.0)],
        [0.0; 3],
    );
    let closed = anthropomorphic_closed::<T>();
    let t = tol::<T>(1e-6, 1e-14);
    for (q, p) in anthropomorphic_cases() {
        close(&to64(&dh.fk(&v(q))), &Vector3::from(p), t).unwrap();
        close(&to64(&closed.fk(&v(q))), &Vector3::from(p), t).unwrap();
    }
}

for_both_floats!(textbook_anthropomorphic);

/// The arm of Table 2.3 in modified DH (Craig): `(α_{i-1}, a_{i-1}, d_i,
/// θ_i)` = `(0, 0, d1, θ1)`, `(π/2, 0, 0, θ2)`, `(0, a2, 0, θ3)`, tool
/// `(a3, 0, 0)`: the same positions, and the closed form's Jacobian.
fn textbook_anthropomorphic_craig<T: Real>() {
    let craig = revolutes::<T>(
        DhConvention::Modified,
        [(0.0, 0.0, 0.3), (0.0, FRAC_PI_2, 0.0), (0.5, 0.0, 0.0)],
        [0.4, 0.0, 0.0],
    );
    let closed = anthropomorphic_closed::<T>();
    let t = tol::<T>(1e-6, 1e-14);
    for (q, p) in anthropomorphic_cases() {
        close(&to64(&craig.fk(&v(q))), &Vector3::from(p), t).unwrap();
        close_m(
            &to64(&craig.jacobian(&v(q))),
            &to64(&closed.jacobian(&v(q))),
            t,
        )
        .unwrap();
    }
}

for_both_floats!(textbook_anthropomorphic_craig);

/// A chain of three revolute joints `(a, α, d)` without offsets, with a
/// tool point, on the identity base, without limits.
fn revolutes<T: Real>(
    convention: DhConvention,
    joints: [(f64, f64, f64); 3],
    tool: [f64; 3],
) -> Arm3<T> {
    let chain = DhChain::<T>::try_new(
        convention,
        joints.map(|(a, alpha, d)| DhJoint::Revolute {
            a: r(a),
            alpha: r(alpha),
            d: r(d),
            offset: r(0.0),
        }),
        v(tool),
    )
    .unwrap();
    Arm3::try_new(
        Kinematics::Dh(chain),
        Isometry3::identity(),
        JointLimits::unbounded(),
    )
    .unwrap()
}

/// The closed-form elbow of Table 2.3: `d1 = 0.3`, `a2 = 0.5`, `a3 = 0.4`.
fn anthropomorphic_closed<T: Real>() -> Arm3<T> {
    Arm3::<T>::try_new(
        Kinematics::Elbow(ElbowDims {
            d1: r(0.3),
            a2: r(0.5),
            a3: r(0.4),
        }),
        Isometry3::identity(),
        JointLimits::unbounded(),
    )
    .unwrap()
}

/// Joints and tool positions of the arm of Table 2.3, by hand from (2.66).
fn anthropomorphic_cases() -> [([f64; 3], [f64; 3]); 4] {
    let s = FRAC_PI_4.sin(); // √2/2
    [
        // stretched horizontally along x0
        ([0.0, 0.0, 0.0], [0.9, 0.0, 0.3]),
        // straight up
        ([0.0, FRAC_PI_2, 0.0], [0.0, 0.0, 1.2]),
        // θ1 = 90°, θ2 = 45°, θ3 = −90°: r = 0.9·√2/2, z = 0.3 + 0.1·√2/2
        (
            [FRAC_PI_2, FRAC_PI_4, -FRAC_PI_2],
            [0.0, 0.9 * s, 0.3 + 0.1 * s],
        ),
        // θ2 = 0, θ3 = 90°: forearm vertical
        ([PI, 0.0, FRAC_PI_2], [-0.5, 0.0, 0.7]),
    ]
}

/// Siciliano et al. (2009) §2.9.3, Table 2.4 (spherical arm, `d1` added):
/// `(0, −π/2, d1, θ1)`, `(0, π/2, d2, θ2)`, `(0, 0, d3, 0)`, eq. (2.65)
/// `p = (c1 s2 d3 − s1 d2, s1 s2 d3 + c1 d2, d1 + c2 d3)`.
/// Spong et al. (2006) §3.3: cylindrical `p = (−s1 d3, c1 d3, d1 + d2)`.
fn textbook_spherical_cylindrical<T: Real>() {
    let id = Isometry3::<T>::identity;
    let sph = Arm3::try_new(
        Kinematics::Spherical(SphericalDims {
            d1: r(0.4),
            d2: r(0.1),
        }),
        id(),
        JointLimits::unbounded(),
    )
    .unwrap();
    let cyl = Arm3::try_new(
        Kinematics::Cylindrical(CylindricalDims { d1: r(0.2) }),
        id(),
        JointLimits::unbounded(),
    )
    .unwrap();
    let t = tol::<T>(1e-6, 1e-14);
    for arm in [sph, sph.as_dh()] {
        // θ2 = 90°: horizontal extension 0.5 along x0, offset 0.1 along y0
        close(
            &to64(&arm.fk(&v([0.0, FRAC_PI_2, 0.5]))),
            &Vector3::new(0.5, 0.1, 0.4),
            t,
        )
        .unwrap();
        // θ1 = 90°, θ2 = 0: straight up, offset now along −x0
        close(
            &to64(&arm.fk(&v([FRAC_PI_2, 0.0, 0.5]))),
            &Vector3::new(-0.1, 0.0, 0.9),
            t,
        )
        .unwrap();
    }
    for arm in [cyl, cyl.as_dh()] {
        close(
            &to64(&arm.fk(&v([0.0, 0.3, 0.5]))),
            &Vector3::new(0.0, 0.5, 0.5),
            t,
        )
        .unwrap();
        close(
            &to64(&arm.fk(&v([FRAC_PI_2, 0.0, 0.5]))),
            &Vector3::new(-0.5, 0.0, 0.2),
            t,
        )
        .unwrap();
    }
}
for_both_floats!(textbook_spherical_cylindrical);

// ------------------------------------------------------- analytic IK

fn angle_eq(a: f64, b: f64, t: f64) -> bool {
    let d = (a - b).rem_euclid(2.0 * PI);
    d <= t || 2.0 * PI - d <= t
}

fn check_ik_roundtrip<T: Real>(u: [f64; 3]) -> Result<(), String> {
    let t = tol::<T>(2e-4, 1e-9);
    let expected = [4usize, 2, 4, 2, 1];
    for (arm, n) in presets::<T>().into_iter().zip(expected) {
        let q = joints(&arm, u);
        let target = arm.fk(&q);
        let sols = arm.ik(&target).map_err(|e| format!("{e} for q = {q:?}"))?;
        // Generic configurations (away from singular sets) have every branch.
        let sing = Singularity::of(&arm.jacobian(&q));
        if sing.sigma_min.as_f64() > 1e-2 && sols.len() != n {
            return Err(format!("{} branches, expected {n}", sols.len()));
        }
        for s in sols.iter() {
            close(&to64(&arm.fk(s)), &to64(&target), t)?;
        }
        // The configuration we started from is one of the branches.
        if sing.sigma_min.as_f64() > 1e-2 {
            let kinds = arm.kinematics().kinds();
            let found = sols.iter().any(|s| {
                (0..3).all(|i| match kinds[i] {
                    JointKind::Revolute => angle_eq(s[i].as_f64(), q[i].as_f64(), 1e3 * t),
                    JointKind::Prismatic => (s[i] - q[i]).as_f64().abs() <= 1e3 * t,
                })
            });
            if !found {
                return Err(format!("q = {q:?} not among {:?}", sols.as_slice()));
            }
        }
    }
    Ok(())
}
prop_for_both_floats!(analytic_ik_round_trip_every_branch, 256, (u in unit3_singular()), check_ik_roundtrip);

fn ik_respects_and_wraps_limits<T: Real>() {
    let lim = JointLimits::try_new(
        v([0.0, -PI, -PI]),
        v([2.0 * PI, PI, 0.0]),
        Vector3::repeat(r(1.0)),
    )
    .unwrap();
    let arm = Arm3::try_new(Kinematics::Elbow(elbow_dims()), Isometry3::identity(), lim).unwrap();
    // Needs q1 = −π/2 (or +π/2 from behind): wrapped to 3π/2 inside [0, 2π].
    let q = v::<T>([-FRAC_PI_2, 0.4, -0.9]);
    let target = arm.fk(&q);
    let sols = arm.ik(&target).unwrap();
    assert_eq!(sols.len(), 2, "q3 ≤ 0 keeps one elbow per shoulder");
    for s in sols.iter() {
        assert!(arm.limits().contains(s));
        close(&to64(&arm.fk(s)), &to64(&target), tol::<T>(1e-4, 1e-10)).unwrap();
    }
    assert!(sols.iter().any(|s| angle_eq(s[0].as_f64(), 1.5 * PI, 1e-5)));
    // The nearest branch to the generating configuration is that one.
    let near = arm
        .ik_nearest(&target, &(q + v([2.0 * PI, 0.0, 0.0])))
        .unwrap();
    close(
        &to64(&near),
        &(to64(&q) + Vector3::new(2.0 * PI, 0.0, 0.0)),
        1e-3,
    )
    .unwrap();
    // A SCARA quill that cannot go that low: reachable, but not within limits.
    let scara = Arm3::try_new(
        kinematics::<T>()[1],
        Isometry3::identity(),
        JointLimits::try_new(
            v([-3.0, -3.0, 0.0]),
            v([3.0, 3.0, 0.2]),
            Vector3::repeat(r(1.0)),
        )
        .unwrap(),
    )
    .unwrap();
    assert_eq!(scara.ik(&v([0.3, 0.2, 0.0])), Err(ArmError::OutOfLimits));
}
for_both_floats!(ik_respects_and_wraps_limits);

// -------------------------------------------------- damped least squares

/// What [`Arm3::ik_dls`] promises: a returned solution is within `tol`. What
/// this test adds: for the elbow and SCARA arms without limits (whose
/// residual has no local minimum besides the solutions) every reachable
/// target is solved from every seed, singular seeds and boundary targets
/// included, within 200 steps. The mixed chain carries no such guarantee in
/// general; it is held to the same standard here because no spurious
/// minimum of its residual is known.
fn check_dls_converges<T: Real>(u: [f64; 3], s: [f64; 3]) -> Result<(), String> {
    let opts = DlsOptions {
        max_iter: 200,
        ..DlsOptions::default()
    };
    for arm in [
        presets::<T>()[0].as_dh(),
        presets::<T>()[1].as_dh(),
        mixed_chain(),
    ] {
        let target = arm.fk(&joints(&arm, u));
        let sol = arm
            .ik_dls(&target, &joints(&arm, s), &opts)
            .map_err(|e| format!("{e}"))?;
        if sol.residual > opts.tol {
            return Err("residual above tol".into());
        }
        // Independent check of the claim.
        let res = (to64(&arm.fk(&sol.q)) - to64(&target)).norm();
        if res > opts.tol.as_f64() * 1.01 {
            return Err(format!("residual {res:e}"));
        }
    }
    Ok(())
}
prop_for_both_floats!(dls_ik_converges_on_reachable_targets, 128,
    (u in unit3_singular(), s in unit3_singular()), check_dls_converges);

/// Inputs on which an earlier damped least squares (no step acceptance, no
/// escape) stalled: the iteration ping-ponged across the folded SCARA elbow
/// (`q2 = ±π`), or sat on a saddle (stretched arm pointing at a closer
/// target), or, in `f32`, on the wrist-over-the-base-axis line with `q1`
/// turned 90° away from a target just off that line.
fn dls_hard_cases<T: Real>() {
    let opts = DlsOptions::default();
    let [elbow, scara, ..] = presets::<T>().map(|a| a.as_dh());
    let cases = [
        (
            scara,
            [-0.5965591586300742, 0.7336450554578602, -0.6171282480129974],
            [0.536500138365622, 0.6891269216958278, -0.7992165331038716],
        ),
        (
            scara,
            [
                -0.7433496483624402,
                -0.14302463455472414,
                -0.9274784901222797,
            ],
            [0.0476064964135432, 0.857277269734432, -0.586498860286987],
        ),
        (
            elbow,
            [
                -0.12273059664732511,
                0.22020798103787853,
                0.9751496921631835,
            ],
            [
                -0.5912336521315482,
                -0.11908300027419716,
                -0.5827690146107634,
            ],
        ),
        (
            elbow,
            [
                -0.21270668334269605,
                0.7367456761581703,
                -0.4630621624571041,
            ],
            [-0.7383185402241648, 0.8465438498182571, -0.8004022988110031],
        ),
    ];
    for (arm, u, s) in cases {
        let target = arm.fk(&joints(&arm, u));
        let sol = arm.ik_dls(&target, &joints(&arm, s), &opts).unwrap();
        assert!(sol.residual <= opts.tol, "{sol:?}");
    }
}
for_both_floats!(dls_hard_cases);

/// An exact saddle: the stretched elbow pointing at a target 0.5 m from the
/// shoulder on its own line (0.75 m when stretched). There `Jᵀe = 0` exactly
/// and no damped step moves; the null-direction escape does.
fn dls_escapes_an_exact_saddle<T: Real>() {
    let opts = DlsOptions::default();
    let elbow = presets::<T>()[0].as_dh();
    let q0 = v::<T>([0.4, 0.3, 0.0]);
    let shoulder =
        elbow.fk(&v([0.0, FRAC_PI_2, 0.0])) - elbow.base_rotation() * v([0.0, 0.0, 0.75]);
    let target = shoulder + (elbow.fk(&q0) - shoulder) * r::<T>(0.5 / 0.75);
    let sol = elbow.ik_dls(&target, &q0, &opts).unwrap();
    assert!(sol.residual <= opts.tol, "{sol:?}");
    close(
        &to64(&elbow.fk(&sol.q)),
        &to64(&target),
        1.01 * opts.tol.as_f64(),
    )
    .unwrap();
}
for_both_floats!(dls_escapes_an_exact_saddle);

fn dls_reports_unreachable<T: Real>() {
    let arm = presets::<T>()[0].as_dh();
    let o = arm.base().translation.vector;
    let opts = DlsOptions::default();
    // Beyond the reach bound: rejected before iterating.
    let far = o + v([2.0, 0.0, 0.0]);
    assert_eq!(
        arm.ik_dls(&far, &Vector3::zeros(), &opts),
        Err(ArmError::Unreachable)
    );
    // Inside the reach bound (measured from the base origin) but outside the
    // workspace sphere about the shoulder: the iteration stalls on the
    // stretched arm and says so.
    let shoulder = arm.fk(&v([0.0, FRAC_PI_2, 0.0])) - arm.base_rotation() * v([0.0, 0.0, 0.75]);
    let dir = arm.base_rotation() * v([1.0, 0.0, 0.0]);
    let beyond = shoulder + dir * r::<T>(0.8);
    assert!((beyond - o).norm() < arm.reach());
    match arm.ik_dls(&beyond, &v([0.1, 0.2, 0.3]), &opts) {
        Err(ArmError::LocalMinimum { .. } | ArmError::NoConvergence { .. }) => {}
        other => panic!("expected a stall, got {other:?}"),
    }
    // The analytic solver knows exactly.
    assert_eq!(presets::<T>()[0].ik(&beyond), Err(ArmError::Unreachable));
    // Bad options are rejected, not looped on.
    let bad = DlsOptions {
        max_iter: 0,
        ..opts
    };
    assert!(matches!(
        arm.ik_dls(&o, &Vector3::zeros(), &bad),
        Err(ArmError::InvalidParameter { .. })
    ));
}
for_both_floats!(dls_reports_unreachable);

// ------------------------------------------------------- resolved rate

fn check_resolved_rate<T: Real>(u: [f64; 3], x: [f64; 3], lim: f64) -> Result<(), String> {
    let opts = RateOptions::default();
    for free in presets::<T>() {
        let limited = free
            .with_limits(
                JointLimits::try_new(
                    Vector3::repeat(r(-10.0)),
                    Vector3::repeat(r(10.0)),
                    v([lim, 2.0 * lim, 0.5 * lim]),
                )
                .unwrap(),
            )
            .unwrap();
        let q = joints(&free, u);
        let xd = v::<T>(x);
        let (qd0, rep0) = free
            .resolved_rate(&q, &xd, &opts)
            .map_err(|e| e.to_string())?;
        let (qd, rep) = limited
            .resolved_rate(&q, &xd, &opts)
            .map_err(|e| e.to_string())?;
        if rep0.scale != T::one() || rep0.saturated {
            return Err("unbounded arm scaled".into());
        }
        // Limits hold.
        for i in 0..3 {
            if qd[i].abs() > limited.limits().rate[i] * r(1.0 + 1e-6) {
                return Err(format!("rate {i} over limit: {qd:?}"));
            }
        }
        // Direction kept: q̇ = s q̇_free with the reported scale.
        let t = tol::<T>(1e-4, 1e-10) * (1.0 + to64(&qd0).amax());
        close(&to64(&qd), &(to64(&qd0) * rep.scale.as_f64()), t)?;
        if rep.saturated != (rep.scale < T::one()) {
            return Err("saturated flag".into());
        }
        // Away from singularities the task velocity is realised exactly
        // (scaled).
        if !rep.damped {
            let j = free.jacobian(&q);
            close(&to64(&(j * qd)), &(to64(&xd) * rep.scale.as_f64()), t)?;
        } else if rep.sigma_min_bound >= opts.sigma0 {
            return Err("damped away from singularity".into());
        }
    }
    Ok(())
}
prop_for_both_floats!(resolved_rate_respects_limits_and_keeps_direction, 128,
    (u in unit3_singular(), x in unit3(), lim in 0.05f64..3.0), check_resolved_rate);

/// The cheap bound that lets the resolved rate skip the singular values,
/// against the singular values themselves (one-sided Jacobi, an
/// independent method): `sigma_min_bound ≤ σ3` always, equal to `σ3`
/// whenever it is below `σ0`, and the damping decision is the one `σ3`
/// gives (up to rounding at the threshold). On random matrices with graded
/// spectra, so both paths (bound clears / SVD decides) are taken.
fn check_sigma_bound<T: Real>(
    a: [f64; 3],
    b: [f64; 3],
    spectrum: [f64; 3],
    x: [f64; 3],
) -> Result<(), String> {
    // J = U diag(σ) Vᵀ with rotations U, V from the two axis-angle vectors;
    // σ3 from nalgebra's SVD in f64 of the rounded matrix.
    let rot =
        |w: [f64; 3]| *nalgebra::Rotation3::new(nalgebra::Vector3::new(w[0], w[1], w[2])).matrix();
    let j64 = rot(a)
        * nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::from(spectrum))
        * rot(b).transpose();
    let j = j64.map(T::of_f64);
    let arm = presets::<T>()[0];
    let opts = RateOptions::<T>::default();
    let xd = v::<T>(x);
    let (qd, rep) = arm
        .resolved_rate_with_jacobian(&j, &xd, &opts)
        .map_err(|e| e.to_string())?;
    let s3 = to64(&j).singular_values().min();
    let bound = rep.sigma_min_bound.as_f64();
    let tol = 64.0 * T::EPSILON.as_f64() * spectrum[0].max(spectrum[1]).max(spectrum[2]);
    if bound > s3 + tol {
        return Err(format!("bound {bound} above sigma3 {s3}"));
    }
    let s0 = opts.sigma0.as_f64();
    if bound < s0 && (bound - s3).abs() > tol {
        return Err(format!("bound {bound} below sigma0 but not sigma3 {s3}"));
    }
    if (s3 - s0).abs() > tol && rep.damped != (s3 < s0) {
        return Err(format!("damped = {} with sigma3 {s3}", rep.damped));
    }
    // Undamped and unscaled: J q̇ = ẋ.
    if !rep.damped && !rep.saturated {
        let r = to64(&(j * qd)) - to64(&xd);
        let cond = spectrum[0].max(spectrum[1]).max(spectrum[2]) / s3.max(1e-300);
        if r.amax() > 64.0 * T::EPSILON.as_f64() * cond {
            return Err(format!("residual {r:?}"));
        }
    }
    Ok(())
}
prop_for_both_floats!(resolved_rate_sigma_bound, 512,
    (a in unit3(), b in unit3(), spectrum in prop::array::uniform3(prop_oneof![
        3 => 0.05f64..0.5,
        1 => 0.0f64..0.04,
        1 => Just(0.0),
    ]), x in unit3()), check_sigma_bound);

fn resolved_rate_at_singularities<T: Real>() {
    let arm = presets::<T>()[0];
    let opts = RateOptions::default();
    let e = elbow_dims::<f64>();
    // Stretched arm (q3 = 0) and wrist over the base axis (r = 0).
    let c23 = -e.a2 * 0.7f64.cos() / e.a3;
    let q3 = c23.acos() - 0.7;
    for q in [v::<T>([0.3, 0.4, 0.0]), v([0.3, 0.7, q3])] {
        let j = arm.jacobian(&q);
        assert!(
            Singularity::of(&j).sigma_min.as_f64() < 1e-3,
            "{q:?} not singular"
        );
        let (qd, rep) = arm.resolved_rate(&q, &v([0.1, -0.2, 0.05]), &opts).unwrap();
        assert!(rep.damped && rep.damping > T::zero());
        assert!(qd.iter().all(|x| x.finite()));
        // Damped least squares bounds the rates by |ẋ| / (2 λ).
        assert!(qd.norm().as_f64() <= 0.25 / (2.0 * rep.damping.as_f64()) + 1e-3);
    }
}
for_both_floats!(resolved_rate_at_singularities);

// ------------------------------------------------- singularity measures

/// The error bound [`singular_values`] documents, `32 ε σ1` (the scalar
/// type's ε).
fn sv_tol<T: Real>(sigma1: f64) -> f64 {
    32.0 * T::EPSILON.as_f64() * sigma1
}

/// Against nalgebra's SVD in `f64` of the same matrix. For `f32` that
/// reference is exact to far below the bound; for `f64` it is not: on a
/// near-double singular value it was measured `3e3 ε` off, so `f64` is held
/// to `1e-11 σ1` here and to the documented bound by
/// `singular_values_of_known_spectra`.
fn check_singular_values<T: Real>(u: [f64; 3]) -> Result<(), String> {
    for arm in all_arms::<T>() {
        let q = joints(&arm, u);
        let j = arm.jacobian(&q);
        let s = to64(&singular_values(&j));
        let mut reference: Vec<f64> = to64(&j)
            .svd(false, false)
            .singular_values
            .iter()
            .copied()
            .collect();
        reference.sort_by(|a, b| b.total_cmp(a));
        let s1 = reference[0];
        let t = if is_f32::<T>() {
            sv_tol::<T>(s1)
        } else {
            1e-11 * s1
        };
        close(&s, &Vector3::from_vec(reference.clone()), t)
            .map_err(|e| format!("{e} at q = {q:?}"))?;
        let m = Singularity::of(&j);
        // |det J| = σ1 σ2 σ3, both sides to a few ε σ1³.
        let t = 64.0 * T::EPSILON.as_f64() * s1.powi(3) + 1e-11 * s1.powi(3);
        if (m.manipulability.as_f64() - reference.iter().product::<f64>()).abs() > t {
            return Err("manipulability".into());
        }
        let ic = m.inverse_condition.as_f64();
        if !(0.0..=1.0 + 1e-6).contains(&ic) {
            return Err(format!("inverse condition {ic}"));
        }
    }
    Ok(())
}
prop_for_both_floats!(singular_values_match_svd, 128, (u in unit3_singular()), check_singular_values);

/// `U diag(d) Vᵀ` with random rotations and spectra that are hard for
/// eigenvalue routes: a zero value, a near-double value, two tiny equal
/// values, graded values. Built in `f64`, the matrix has exact singular
/// values within a few `ε64 σ1` of `d` (rounded to `f32`, within about
/// `ε32 σ1`), well inside the bound.
fn check_known_spectra<T: Real>(
    a: [f64; 3],
    b: [f64; 3],
    d: [f64; 3],
    kind: u8,
) -> Result<(), String> {
    let rot = |w: [f64; 3]| *nalgebra::Rotation3::new(Vector3::from(w) * PI).matrix();
    let mut d = d.map(f64::abs);
    match kind {
        0 => {}
        1 => d[2] = 0.0,
        2 => d[1] = d[0] * (1.0 + 1e-7 * d[2]),
        3 => {
            d[1] *= 1e-3;
            d[2] = d[1];
        }
        _ => {
            d[1] *= 1e-2;
            d[2] *= 1e-6;
        }
    }
    let m = rot(a) * Matrix3::from_diagonal(&Vector3::from(d)) * rot(b).transpose();
    let s = to64(&singular_values(&m.map(r::<T>)));
    d.sort_by(|x, y| y.total_cmp(x));
    close(&s, &Vector3::from(d), sv_tol::<T>(d[0]))
}
prop_for_both_floats!(singular_values_of_known_spectra, 256,
    (a in unit3(), b in unit3(), d in unit3(), kind in 0u8..5), check_known_spectra);

fn elbow_manipulability_formula<T: Real>() {
    let arm = presets::<T>()[0];
    let e = elbow_dims::<f64>();
    for q in [[0.1f64, 0.2, 0.3], [-2.0, 1.0, -1.5], [0.0, 0.5, 2.5]] {
        let (c2, s3) = (q[1].cos(), q[2].sin());
        let rr = e.a2 * c2 + e.a3 * (q[1] + q[2]).cos();
        let w = Singularity::of(&arm.jacobian(&v(q)))
            .manipulability
            .as_f64();
        assert!((w - e.a2 * e.a3 * s3.abs() * rr.abs()).abs() < tol::<T>(1e-5, 1e-13));
    }
    // Small singular value stays accurate near the stretched arm: σ3 ∝ |s3|.
    let s_a = Singularity::of(&arm.jacobian(&v([0.2, 0.3, 1e-3])))
        .sigma_min
        .as_f64();
    let s_b = Singularity::of(&arm.jacobian(&v([0.2, 0.3, 2e-3])))
        .sigma_min
        .as_f64();
    assert!(
        (s_b / s_a - 2.0).abs() < tol::<T>(2e-2, 1e-4),
        "{s_a} {s_b}"
    );
}
for_both_floats!(elbow_manipulability_formula);

// ------------------------------------------------------- gravity torques

fn check_gravity_fd<T: Real>(u: [f64; 3], m: [f64; 3], c: [f64; 3]) -> Result<(), String> {
    let links = [0, 1, 2].map(|i| LinkMass {
        mass: r::<T>(1.0 + m[i]),
        com: v([0.1 * c[i], -0.05 * c[(i + 1) % 3], 0.08 * c[(i + 2) % 3]]),
    });
    let g = GravityModel::try_with_standard_gravity(links).map_err(|e| e.to_string())?;
    let h = tol::<T>(3e-3, 1e-6);
    let t = tol::<T>(5e-2, 1e-6);
    for arm in all_arms::<T>() {
        let q = joints(&arm, u);
        let tau = to64(&g.torques(&arm, &q).map_err(|e| e.to_string())?);
        let mut fd = Vector3::zeros();
        for k in 0..3 {
            let mut qp = q;
            let mut qm = q;
            qp[k] += r(h);
            qm[k] -= r(h);
            fd[k] = (g.potential(&arm, &qp).unwrap().as_f64()
                - g.potential(&arm, &qm).unwrap().as_f64())
                / (2.0 * h);
        }
        close(&tau, &fd, t)?;
    }
    Ok(())
}
prop_for_both_floats!(gravity_torques_match_potential_differences, 128,
    (u in unit3_singular(), m in unit3(), c in unit3()), check_gravity_fd);

fn gravity_known_values<T: Real>() {
    // Elbow arm, identity base, point masses at the elbow (1 kg) and tool
    // (2 kg), arm stretched horizontally: τ2 = 9.81 (1·a2 + 2·(a2 + a3)),
    // τ3 = 9.81·2·a3, τ1 = 0. Sign: torque needed to hold the arm up.
    let e = elbow_dims::<f64>();
    let arm = Arm3::try_new(
        Kinematics::Elbow(elbow_dims::<T>()),
        Isometry3::identity(),
        JointLimits::unbounded(),
    )
    .unwrap();
    let links = [
        LinkMass {
            mass: r(0.0),
            com: Vector3::zeros(),
        },
        LinkMass {
            mass: r(1.0),
            com: Vector3::zeros(),
        },
        LinkMass {
            mass: r(2.0),
            com: Vector3::zeros(),
        },
    ];
    let g = GravityModel::try_with_standard_gravity(links).unwrap();
    let tau = to64(&g.torques(&arm, &Vector3::zeros()).unwrap());
    let want = Vector3::new(0.0, 9.81 * (e.a2 + 2.0 * (e.a2 + e.a3)), 9.81 * 2.0 * e.a3);
    close(&tau, &want, tol::<T>(1e-4, 1e-12)).unwrap();
    // Straight up: no gravity torque.
    let up = to64(&g.torques(&arm, &v([0.4, FRAC_PI_2, 0.0])).unwrap());
    close(&up, &Vector3::zeros(), tol::<T>(1e-5, 1e-12)).unwrap();
}
for_both_floats!(gravity_known_values);

// ----------------------------------------------------------- bad input

fn non_finite_inputs<T: Real>() {
    let bad = [r::<T>(f64::NAN), r(f64::INFINITY), r(f64::NEG_INFINITY)];
    let g = GravityModel::try_with_standard_gravity(
        [LinkMass {
            mass: r::<T>(1.0),
            com: Vector3::zeros(),
        }; 3],
    )
    .unwrap();
    for arm in all_arms::<T>() {
        for b in bad {
            for k in 0..3 {
                let mut q = v::<T>([0.1, 0.2, 0.3]);
                q[k] = b;
                // Total functions: no panic, non-finite position out.
                let (p, _) = arm.fk_jacobian(&q);
                let _ = (arm.fk(&q), arm.jacobian(&q), arm.jdot_qdot(&q, &q));
                assert!(!p.iter().all(|x| x.finite()), "{q:?} gave {p:?}");
                assert_eq!(arm.try_fk_jacobian(&q), Err(ArmError::NonFinite("q")));
                assert_eq!(
                    arm.resolved_rate(&q, &Vector3::zeros(), &RateOptions::default()),
                    Err(ArmError::NonFinite("q"))
                );
                assert_eq!(g.torques(&arm, &q), Err(ArmError::NonFinite("q")));
                let ok = v::<T>([0.1, 0.2, 0.3]);
                assert_eq!(
                    arm.resolved_rate(&ok, &q, &RateOptions::default()),
                    Err(ArmError::NonFinite("xd"))
                );
                assert_eq!(arm.ik(&q), Err(ArmError::NonFinite("target")));
                assert_eq!(
                    arm.ik_dls(&q, &ok, &DlsOptions::default()),
                    Err(ArmError::NonFinite("target"))
                );
                assert_eq!(
                    arm.ik_dls(&ok, &q, &DlsOptions::default()),
                    Err(ArmError::NonFinite("seed"))
                );
            }
        }
    }
}
for_both_floats!(non_finite_inputs);

/// Bad dimensions of a preset and a bad DH parameter are errors naming
/// the parameter.
fn dims_name_the_bad_parameter<T: Real>() {
    let elbow = |d1: f64, a2: f64, a3: f64| {
        Arm3::<T>::try_new(
            Kinematics::Elbow(ElbowDims {
                d1: r(d1),
                a2: r(a2),
                a3: r(a3),
            }),
            Isometry3::identity(),
            JointLimits::unbounded(),
        )
    };
    assert_eq!(
        elbow(f64::NAN, 0.4, 0.3).unwrap_err(),
        ArmError::NonFinite("d1")
    );
    assert_eq!(
        elbow(0.3, f64::INFINITY, 0.3).unwrap_err(),
        ArmError::NonFinite("a2")
    );
    assert_eq!(
        elbow(0.3, 0.4, 0.0).unwrap_err(),
        ArmError::InvalidParameter {
            name: "a3",
            limit: "> 0"
        }
    );
    let chain = presets::<T>()[0].kinematics().to_dh();
    let mut joints = *chain.joints();
    joints[1] = DhJoint::Revolute {
        a: joints[1].a(),
        alpha: r(f64::NAN),
        d: r(0.0),
        offset: r(0.0),
    };
    assert_eq!(
        DhChain::try_new(chain.convention(), joints, *chain.tool()).unwrap_err(),
        ArmError::NonFinite("joints[1].alpha")
    );
}
for_both_floats!(dims_name_the_bad_parameter);

/// Bad joint limits are errors naming the entry; rate-only limits leave
/// the positions unbounded.
fn limits_name_the_bad_entry<T: Real>() {
    let lim = JointLimits::<T>::unbounded;
    let one = Vector3::repeat(r::<T>(1.0));
    assert_eq!(
        JointLimits::try_new(v([0.0, 1.0, 0.0]), v([1.0, 0.5, 1.0]), one).unwrap_err(),
        ArmError::InvalidLimits {
            name: "lo[1]",
            limit: "<= hi[1] and < +inf"
        }
    );
    assert!(matches!(
        JointLimits::try_new(v([0.0, f64::NAN, 0.0]), one, one),
        Err(ArmError::InvalidLimits { .. })
    ));
    assert_eq!(
        JointLimits::try_new(-one, one, v([1.0, 1.0, 0.0])).unwrap_err(),
        ArmError::InvalidLimits {
            name: "rate[2]",
            limit: "> 0"
        }
    );
    assert_eq!(
        JointLimits::rates(v::<T>([1.0, 1.0, 0.0])).unwrap_err(),
        ArmError::InvalidLimits {
            name: "rate[2]",
            limit: "> 0"
        }
    );
    let rates = JointLimits::rates(v::<T>([1.0, 2.0, 3.0])).unwrap();
    assert_eq!(rates.rate, v([1.0, 2.0, 3.0]));
    assert_eq!((rates.lo, rates.hi), (lim().lo, lim().hi));
}
for_both_floats!(limits_name_the_bad_entry);

/// A bad base, link mass or rate option is an error naming it; errors
/// display a message naming the culprit.
fn constructors_name_the_bad_parameter<T: Real>() {
    let mut b = base::<T>();
    b.rotation = nalgebra::UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(
        r(2.0),
        r(0.0),
        r(0.0),
        r(0.0),
    ));
    assert_eq!(
        presets::<T>()[0].with_base(b).unwrap_err(),
        ArmError::InvalidParameter {
            name: "base rotation",
            limit: "a unit quaternion"
        }
    );
    b.translation.vector.x = r(f64::NAN);
    assert_eq!(
        presets::<T>()[0].with_base(b).unwrap_err(),
        ArmError::NonFinite("base")
    );
    assert_eq!(
        GravityModel::try_with_standard_gravity(
            [LinkMass {
                mass: r::<T>(-1.0),
                com: Vector3::zeros(),
            }; 3]
        )
        .unwrap_err(),
        ArmError::InvalidParameter {
            name: "links[0].mass",
            limit: ">= 0"
        }
    );
    assert!(RateOptions::<T>::try_new(r(0.0), r(0.1)).is_err());
    // Errors display a message naming the culprit.
    assert!(ArmError::NonFinite("a2").to_string().contains("a2"));
    let _: &dyn core::error::Error = &ArmError::Unreachable;
}
for_both_floats!(constructors_name_the_bad_parameter);

fn ik_outside_workspace_is_unreachable<T: Real>() {
    let [elbow, scara, sph, _, _] = presets::<T>();
    let o = elbow.base().translation.vector;
    let up = elbow.base_rotation() * v([0.0, 0.0, 1.0]);
    // Beyond the stretched elbow (shoulder at d1 = 0.3, reach 0.75).
    assert_eq!(
        elbow.ik(&(o + up * r::<T>(1.1))),
        Err(ArmError::Unreachable)
    );
    // Inside the inner hole of the elbow (|a2 − a3| = 0.05 about the shoulder).
    assert_eq!(
        elbow.ik(&(o + up * r::<T>(0.31))),
        Err(ArmError::Unreachable)
    );
    // SCARA: horizontally beyond a1 + a2 = 0.6.
    let x = scara.base_rotation() * v([1.0, 0.0, 0.0]);
    assert_eq!(scara.ik(&(o + x * r::<T>(0.7))), Err(ArmError::Unreachable));
    // Spherical: inside the cylinder of radius |d2| = 0.1 about the base axis.
    assert_eq!(sph.ik(&(o + x * r::<T>(0.05))), Err(ArmError::Unreachable));
}
for_both_floats!(ik_outside_workspace_is_unreachable);

fn ik_at_singular_targets<T: Real>() {
    let elbow = presets::<T>()[0];
    let t = tol::<T>(1e-4, 1e-9);
    // Stretched arm: the target on the workspace boundary gives the two
    // shoulder branches, each with one (merged) elbow branch.
    let q = v::<T>([0.4, 0.3, 0.0]);
    let target = elbow.fk(&q);
    let sols = elbow.ik(&target).unwrap();
    assert_eq!(sols.len(), 2, "{:?}", sols.as_slice());
    for s in sols.iter() {
        close(&to64(&elbow.fk(s)), &to64(&target), t).unwrap();
    }
    // Wrist over the base axis: q1 is free, flagged, solutions set it to 0.
    let o = elbow.base().translation.vector;
    let up = elbow.base_rotation() * v([0.0, 0.0, 1.0]);
    let over = o + up * r::<T>(0.8);
    let sols = elbow.ik(&over).unwrap();
    assert_eq!(sols.free_joint(), Some(0));
    assert_eq!(sols.len(), 2);
    for s in sols.iter() {
        assert_eq!(s[0], T::zero());
        close(&to64(&elbow.fk(s)), &to64(&over), t).unwrap();
        // The configuration is singular and the measures say so.
        let m = Singularity::of(&elbow.jacobian(s));
        assert!(m.sigma_min.as_f64() < 1e-5 && m.condition().as_f64() > 1e4);
    }
    // Cylindrical arm with the tool on the column axis: q1 free.
    let cyl = presets::<T>()[3];
    let sols = cyl.ik(&(o + up * r::<T>(0.5))).unwrap();
    assert_eq!((sols.len(), sols.free_joint()), (1, Some(0)));
    // Cartesian: never singular.
    let cart = presets::<T>()[4];
    let m = Singularity::of(&cart.jacobian(&Vector3::zeros()));
    assert!((m.manipulability.as_f64() - 1.0).abs() < 1e-6);
}
for_both_floats!(ik_at_singular_targets);

/// Fuzz regression (`fuzz/src/arm.rs`): an `f32` elbow arm of 10⁻³⁷ m links,
/// whose squared lengths and residuals underflow. Its reach was 0 and the
/// DLS solver reported convergence (residual 0 at iteration 0) with the
/// tool 1.7·10⁻³⁶ m from the target, 3× the tolerance: the norms are now
/// scaled, so the reach is the links' and the residual is the true one.
#[test]
fn tiny_arm_norms_do_not_underflow() {
    let arm = Arm3::try_new(
        Kinematics::Elbow(ElbowDims::<f32> {
            d1: 0.0,
            a2: 9.1488e-41,
            a3: 9.38748e-37,
        }),
        Isometry3::identity(),
        JointLimits::unbounded(),
    )
    .unwrap();
    assert!(arm.reach() >= 9.38748e-37, "reach {}", arm.reach());
    let target = Vector3::new(-2.527_845_2e-38, 0.0, 9.384_472e-37);
    let seed = Vector3::repeat(5.082_275_4f32);
    let opts = DlsOptions {
        tol: 5.363_049e-37,
        max_iter: 63,
        max_step: 5.082_275_4,
        damping: RateOptions {
            sigma0: 5.082_275_4,
            lambda_max: 5.082_275_4,
        },
    };
    match arm.ik_dls(&target, &seed, &opts) {
        Ok(sol) => {
            let r = f64::from((arm.fk(&sol.q) - target).norm());
            let r_scaled = {
                let d = arm.fk(&sol.q) - target;
                let m = d.amax();
                if m == 0.0 {
                    0.0
                } else {
                    f64::from((d / m).norm() * m)
                }
            };
            assert!(sol.residual <= opts.tol, "{sol:?}");
            assert!(
                r_scaled <= f64::from(opts.tol) * 1.01,
                "converged at {sol:?} but the tool is {r_scaled:e} m away ({r:e} unscaled)"
            );
        }
        Err(e) => assert!(
            matches!(
                e,
                ArmError::Unreachable
                    | ArmError::LocalMinimum { .. }
                    | ArmError::NoConvergence { .. }
            ),
            "{e:?}"
        ),
    }
}
