//! The HITL tick (Figs. 2–3) and the paper's claims in the documented
//! scenario (§IV).

mod common;

use common::{for_both_floats, is_f32, rig_arms, rig_elbow, rig_law, v3};
use hitl_formation::arm::{CartesianDims, RateOptions};
use hitl_formation::formation::{DifferenceFilter, ModifiedLaw, ModifiedState, RateSource};
use hitl_formation::{
    Real, arm::Arm3, arm::JointLimits, arm::Kinematics, formation::Formation,
    formation::GradientLaw, graph::Graph, hitl::FollowerReading, hitl::Hitl, hitl::HitlError,
    hitl::HitlFault, hitl::HitlFlags, hitl::HitlInput, hitl::HitlParams, hitl::HitlState,
    impedance::Impedance,
};
use hitl_sim::{LawKind, PaperScenario, Summary};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

type Law<T> = ModifiedLaw<T, 3, 3>;

/// A small HITL set-up: master at the origin, followers on either side,
/// the shape taken from the arms' positions at `q0`.
struct Rig<T: Real> {
    hitl: Hitl<T, Law<T>, 3, 3>,
    q0: [Vector3<T>; 3],
}

fn rig<T: Real>() -> Rig<T> {
    let f = T::of_f64;
    let arms = rig_arms::<T>(f64::INFINITY);
    let law = rig_law(&arms);
    let period = f(1e-3);
    let imp = Impedance::builder(period, f(200.0))
        .stiffness_diagonal(Vector3::repeat(f(300.0)))
        .damping_diagonal(Vector3::repeat(f(3.0)))
        .force_limit(f(10.0))
        .build()
        .unwrap();
    let hitl = Hitl::builder(law, arms.master, &arms.followers, imp)
        .period(period)
        .leak(f(0.5))
        .build()
        .unwrap();
    Rig { hitl, q0: arms.q0 }
}

/// Fresh readings of both followers on the shape.
fn on_shape<T: Real>(r: &Rig<T>) -> [FollowerReading<T>; 2] {
    [
        FollowerReading::fresh(r.q0[1]),
        FollowerReading::fresh(r.q0[2]),
    ]
}

fn input<T: Real>(q_m: Vector3<T>, qd_m: Vector3<T>, f: &[FollowerReading<T>]) -> HitlInput<'_, T> {
    HitlInput {
        q_master: q_m,
        qd_master: qd_m,
        master_age: 0,
        followers: f,
    }
}

fn at_rest_on_shape<T: Real>() {
    let r = rig::<T>();
    let mut s = r.hitl.new_state();
    let fol = on_shape(&r);
    for _ in 0..100 {
        let out = r.hitl.tick(&mut s, &input(r.q0[0], Vector3::zeros(), &fol));
        assert!(out.flags.is_nominal(), "{:?}", out.flags);
        let tol = T::of_f64(1e-4);
        assert!(out.force.norm() < tol, "{}", out.force);
        for q in &out.follower_rates {
            assert!(q.norm() < tol, "{q}");
        }
        assert!(out.potential < tol);
        assert!((out.reference - out.positions[0]).norm() < tol);
    }
}

for_both_floats!(at_rest_on_shape);

/// When the leader moves and the followers stand still, the followers are
/// commanded after it, the reference lags the hand and the force pulls the
/// hand back towards the formation.
fn lagging_followers_pull_the_hand_back<T: Real>() {
    let r = rig::<T>();
    let mut s = r.hitl.new_state();
    let fol = on_shape(&r);
    let j = r.hitl.master().jacobian(&r.q0[0]);
    // Hand moving at 0.1 m/s along −x (away from the followers at +x).
    let xd = v3::<T>(-0.1, 0.0, 0.0);
    let qd = j.try_inverse().unwrap() * xd;
    let mut q = r.q0[0];
    let mut last = None;
    for _ in 0..200 {
        let out = r.hitl.tick(&mut s, &input(q, qd, &fol));
        assert!(out.flags.fault.is_none(), "{:?}", out.flags);
        q += qd * T::of_f64(1e-3);
        last = Some(out);
    }
    let out = last.unwrap();
    // The edges to the leader are too long: followers move along −x.
    for a in 1..3 {
        assert!(
            out.task_velocities[a].x < T::zero(),
            "{}",
            out.task_velocities[a]
        );
    }
    // The reference stays behind the hand (at larger x); the force points +x.
    assert!(out.reference.x > out.positions[0].x);
    assert!(out.force.x > T::zero(), "{}", out.force);
    // τ = Jᵀ F.
    let jq = r.hitl.master().jacobian(&q);
    let tau = jq.transpose() * out.force;
    assert!((tau - out.torque).norm() <= T::of_f64(1e-4) * (T::one() + tau.norm()));
}

for_both_floats!(lagging_followers_pull_the_hand_back);

/// The output of a faulted tick: no torque, force or follower rate.
fn safe<T: Real>(out: &hitl_formation::hitl::HitlOutput<T, 3, 3>) {
    assert!(out.torque == Vector3::zeros() && out.force == Vector3::zeros());
    assert!(out.follower_rates.iter().all(|q| *q == Vector3::zeros()));
}

/// A wrong reading count, a non-finite, stale or jumping master: the fault
/// and the safe output; good readings recover, a jump re-syncs.
fn faults<T: Real>() {
    let r = rig::<T>();
    let fol = on_shape(&r);
    let nan = T::of_f64(f64::NAN);

    // Wrong number of readings.
    let mut s = r.hitl.new_state();
    let out = r
        .hitl
        .tick(&mut s, &input(r.q0[0], Vector3::zeros(), &fol[..1]));
    assert_eq!(
        out.flags.fault,
        Some(HitlFault::FollowerCount {
            expected: 2,
            got: 1
        })
    );
    safe(&out);

    // Non-finite master reading.
    let out = r.hitl.tick(
        &mut s,
        &input(v3(0.0, f64::NAN, 0.0), Vector3::zeros(), &fol),
    );
    assert_eq!(out.flags.fault, Some(HitlFault::NonFiniteMaster));
    safe(&out);
    let out = r.hitl.tick(
        &mut s,
        &input(r.q0[0], Vector3::new(T::zero(), T::zero(), nan), &fol),
    );
    assert_eq!(out.flags.fault, Some(HitlFault::NonFiniteMaster));

    // Stale master.
    let mut inp = input(r.q0[0], Vector3::zeros(), &fol);
    inp.master_age = 11;
    assert_eq!(
        r.hitl.tick(&mut s, &inp).flags.fault,
        Some(HitlFault::MasterStale)
    );

    // Recovery: good readings give nominal output again.
    let out = r.hitl.tick(&mut s, &input(r.q0[0], Vector3::zeros(), &fol));
    assert!(out.flags.is_nominal(), "{:?}", out.flags);

    // A jump of the master (here 0.3 rad on the base joint in one tick).
    let jumped = r.q0[0] + v3(0.3, 0.0, 0.0);
    let out = r.hitl.tick(&mut s, &input(jumped, Vector3::zeros(), &fol));
    assert_eq!(out.flags.fault, Some(HitlFault::MasterJump));
    safe(&out);
    // The next tick re-syncs the reference to the new hand position.
    let out = r.hitl.tick(&mut s, &input(jumped, Vector3::zeros(), &fol));
    assert!(out.flags.fault.is_none());
    assert!((out.reference - out.positions[0]).norm() < T::of_f64(0.01));
}

for_both_floats!(faults);

/// Frozen readings: identical joints while the rates say the master moves
/// are a fault from the 50th tick on.
fn frozen_master<T: Real>() {
    let r = rig::<T>();
    let fol = on_shape(&r);
    let mut s = r.hitl.new_state();
    let qd = v3::<T>(0.1, 0.0, 0.0);
    let mut first = None;
    for k in 0..60 {
        let out = r.hitl.tick(&mut s, &input(r.q0[0], qd, &fol));
        if out.flags.fault == Some(HitlFault::MasterFrozen) {
            first.get_or_insert(k);
            safe(&out);
        }
    }
    assert_eq!(first, Some(50));
}

for_both_floats!(frozen_master);

fn stale_followers_hold<T: Real>() {
    let r = rig::<T>();
    let mut s = r.hitl.new_state();
    // Followers displaced from the shape, so they would move.
    let q1 = r.q0[1] + v3(0.05, 0.02, 0.0);
    let fresh = [FollowerReading::fresh(q1), FollowerReading::fresh(r.q0[2])];
    let out = r
        .hitl
        .tick(&mut s, &input(r.q0[0], Vector3::zeros(), &fresh));
    assert!(out.follower_rates[1].norm() > T::zero());
    // Follower 1's data stops arriving (its age grows): it holds and is
    // flagged; follower 2 keeps working; no fault.
    let old = FollowerReading {
        age: 11,
        ..FollowerReading::fresh(q1)
    };
    let out = r
        .hitl
        .tick(&mut s, &input(r.q0[0], Vector3::zeros(), &[old, fresh[1]]));
    assert_eq!(out.flags.fault, None);
    assert_eq!(out.flags.stale, 0b010);
    assert_eq!(out.follower_rates[1], Vector3::zeros());
    assert!(out.follower_rates[2].norm() > T::zero());
    // A NaN reading is treated the same, with the last good position.
    let bad = FollowerReading::fresh(v3(f64::NAN, 0.0, 0.0));
    let out = r
        .hitl
        .tick(&mut s, &input(r.q0[0], Vector3::zeros(), &[bad, fresh[1]]));
    assert_eq!(out.flags.stale, 0b010);
    assert!((out.positions[1] - r.hitl.followers()[0].fk(&q1)).norm() < T::of_f64(1e-6));
    // With no good reading ever, there is nothing to stand in: a fault.
    let mut s = r.hitl.new_state();
    let out = r
        .hitl
        .tick(&mut s, &input(r.q0[0], Vector3::zeros(), &[bad, fresh[1]]));
    assert_eq!(out.flags.fault, Some(HitlFault::NoFollowerPosition(1)));
}

for_both_floats!(stale_followers_hold);

/// `max_age` is inclusive: a reading exactly `max_age` ticks old (10 by
/// default) is used, one tick older is stale, for the master (a fault) and
/// for a follower (held, flagged) alike.
fn age_limit_is_inclusive<T: Real>() {
    let r = rig::<T>();
    let max_age = r.hitl.params().max_age();
    let q1 = r.q0[1] + v3(0.05, 0.02, 0.0);
    let aged = |age: u32| {
        [
            FollowerReading {
                age,
                ..FollowerReading::fresh(q1)
            },
            FollowerReading::fresh(r.q0[2]),
        ]
    };
    for (age, stale) in [(max_age, false), (max_age + 1, true)] {
        // The master at the age limit, or one tick past it.
        let mut s = r.hitl.new_state();
        let followers = aged(0);
        let master = HitlInput {
            master_age: age,
            ..input(r.q0[0], Vector3::zeros(), &followers)
        };
        let out = r.hitl.tick(&mut s, &master);
        let want = stale.then_some(HitlFault::MasterStale);
        assert_eq!(out.flags.fault, want, "master age {age}");
        // Follower 1 at the limit, or past it: used, or held and flagged.
        let mut s = r.hitl.new_state();
        r.hitl
            .tick(&mut s, &input(r.q0[0], Vector3::zeros(), &aged(0)));
        let out = r
            .hitl
            .tick(&mut s, &input(r.q0[0], Vector3::zeros(), &aged(age)));
        assert_eq!(out.flags.fault, None, "follower age {age}");
        assert_eq!(out.flags.stale, if stale { 0b010 } else { 0 }, "age {age}");
        assert_eq!(
            out.follower_rates[1] == Vector3::zeros(),
            stale,
            "age {age}"
        );
    }
}

for_both_floats!(age_limit_is_inclusive);

/// The rig's state, of law (9) on three agents in 3D.
type State<T> = HitlState<T, ModifiedState<T, 3, 3, 3>, 3>;

/// 0.3 rad on follower 1's shoulder: about 0.1 m at the hand, far above
/// the 5 mm per tick allowed at 1 kHz.
fn far<T: Real>(r: &Rig<T>) -> Vector3<T> {
    r.q0[1] + v3(0.0, 0.3, 0.0)
}

/// Eight ticks at rest with a one-tick outlier of follower 1 at tick 4,
/// beside the same ticks without it: the outlier holds the follower for
/// two ticks and leaves the reference and the force exactly as without
/// it. Returns the state of the run with the outlier.
fn outlier_run<T: Real>(r: &Rig<T>) -> State<T> {
    let (mut clean, mut glitchy) = (r.hitl.new_state(), r.hitl.new_state());
    let still = Vector3::zeros();
    let good = on_shape(r);
    let outlier = [FollowerReading::fresh(far(r)), good[1]];
    for k in 0..8 {
        let a = r.hitl.tick(&mut clean, &input(r.q0[0], still, &good));
        let g = r.hitl.tick(
            &mut glitchy,
            &input(r.q0[0], still, if k == 4 { &outlier } else { &good }),
        );
        let (want_jumped, want_stale) = if k == 4 || k == 5 {
            (0b010, 0b010)
        } else {
            (0, 0)
        };
        assert_eq!(
            (g.flags.jumped, g.flags.stale),
            (want_jumped, want_stale),
            "tick {k}"
        );
        assert_eq!(g.flags.fault, None, "tick {k}");
        assert_eq!(g.reference, a.reference, "tick {k}");
        assert_eq!(g.force, a.force, "tick {k}");
        assert_eq!(g.positions, a.positions, "tick {k}");
        if want_stale != 0 {
            assert_eq!(g.follower_rates[1], Vector3::zeros(), "tick {k}");
        }
    }
    glitchy
}

/// A follower reading whose end-effector jumps is not used: a one-tick
/// outlier holds the follower for two ticks and leaves the reference and
/// the force exactly as without it.
fn follower_outlier_holds<T: Real>() {
    outlier_run(&rig::<T>());
}

for_both_floats!(follower_outlier_holds);

/// After an outlier: a lasting step is taken on the next tick, a small step
/// is used at once, non-finite measured rates are replaced and flagged, and
/// a fault does not switch the followers' check off.
fn follower_jumps_hold<T: Real>() {
    let r = rig::<T>();
    let mut glitchy = outlier_run(&r);
    let still = Vector3::zeros();
    let good = on_shape(&r);
    let far = far(&r);
    // A lasting step: refused once, then used.
    let moved = [FollowerReading::fresh(far), good[1]];
    let out = r.hitl.tick(&mut glitchy, &input(r.q0[0], still, &moved));
    assert_eq!((out.flags.jumped, out.flags.stale), (0b010, 0b010));
    let out = r.hitl.tick(&mut glitchy, &input(r.q0[0], still, &moved));
    assert_eq!((out.flags.jumped, out.flags.stale), (0, 0));
    // (`fk` and `fk_jacobian` round differently in the last bit.)
    let fk = r.hitl.followers()[0].fk(&far);
    assert!((out.positions[1] - fk).norm() < T::of_f64(1e-6), "{fk:?}");
    // A step within the bound is used at once.
    let near = far + v3(0.0, 1e-3, 0.0);
    let out = r.hitl.tick(
        &mut glitchy,
        &input(r.q0[0], still, &[FollowerReading::fresh(near), good[1]]),
    );
    assert_eq!((out.flags.jumped, out.flags.stale), (0, 0));
    // Non-finite measured rates: the reading is used, the rates replaced.
    let nan_rates = FollowerReading {
        qd: Some(v3(0.0, f64::NAN, 0.0)),
        ..FollowerReading::fresh(near)
    };
    let out = r
        .hitl
        .tick(&mut glitchy, &input(r.q0[0], still, &[nan_rates, good[1]]));
    assert_eq!(out.flags.rates_replaced, 0b010);
    assert_eq!((out.flags.stale, out.flags.jumped), (0, 0));
    // A fault (here a stale master) does not switch the followers' check
    // off: agent 2's outlier on the re-sync tick is refused (bit 2).
    let readings = [FollowerReading::fresh(near), good[1]];
    let stale_master = HitlInput {
        master_age: 11,
        ..input(r.q0[0], still, &readings)
    };
    let out = r.hitl.tick(&mut glitchy, &stale_master);
    assert_eq!(out.flags.fault, Some(HitlFault::MasterStale));
    let outlier2 = [
        FollowerReading::fresh(near),
        FollowerReading::fresh(r.q0[2] + v3(0.0, 0.3, 0.0)),
    ];
    let out = r.hitl.tick(&mut glitchy, &input(r.q0[0], still, &outlier2));
    assert_eq!(out.flags.fault, None);
    assert_eq!((out.flags.jumped, out.flags.stale), (0b100, 0b100));
    assert_eq!(out.follower_rates[2], Vector3::zeros());
}

for_both_floats!(follower_jumps_hold);

/// Replaced rates and a refused jump are not a nominal tick.
#[test]
fn replaced_rates_and_jumps_are_not_nominal() {
    for flags in [
        HitlFlags {
            rates_replaced: 0b010,
            ..HitlFlags::default()
        },
        HitlFlags {
            jumped: 0b100,
            ..HitlFlags::default()
        },
    ] {
        assert!(!flags.is_nominal(), "{flags:?}");
    }
}

/// The rig's law, master, followers, impedance and parameters.
type Parts<T> = (Law<T>, Arm3<T>, [Arm3<T>; 2], Impedance<T>, HitlParams<T>);

/// The rig's parts in `f64`, to build variants of its loop.
fn parts() -> Parts<f64> {
    let r = rig::<f64>();
    let fol = r.hitl.followers();
    (
        r.hitl.law().clone(),
        *r.hitl.master(),
        [fol[0], fol[1]],
        *r.hitl.impedance(),
        *r.hitl.params(),
    )
}

/// The builder checks the follower count and that the law has one leader.
#[test]
fn construction_checks_followers_and_leaders() {
    let (law, master, fol, imp, p) = parts();
    let fol: &[Arm3<f64>] = &fol;
    let build = |law, fol| Hitl::<f64, _, 3, 3>::builder(law, master, fol, imp).params(&p);
    assert_eq!(
        build(law.clone(), &fol[..1]).build().err(),
        Some(HitlError::FollowerCount {
            expected: 2,
            got: 1
        })
    );
    let no_leader = GradientLaw::uniform(law.formation().clone(), 1.0).unwrap();
    assert_eq!(
        Hitl::<f64, _, 3, 3>::builder(no_leader, master, fol, imp)
            .params(&p)
            .build()
            .err(),
        Some(HitlError::Leaders(0))
    );
    let two = GradientLaw::uniform(law.formation().clone(), 1.0)
        .unwrap()
        .with_leaders(&[0, 2])
        .unwrap();
    assert_eq!(
        Hitl::<f64, _, 3, 3>::builder(two, master, fol, imp)
            .params(&p)
            .build()
            .err(),
        Some(HitlError::Leaders(2))
    );
}

/// Each bad parameter is an error naming it, and the period must be the
/// impedance law's.
#[test]
fn construction_checks_parameters() {
    let (law, master, fol, imp, p) = parts();
    let fol: &[Arm3<f64>] = &fol;
    let build = |law, fol| Hitl::<f64, _, 3, 3>::builder(law, master, fol, imp).params(&p);
    type Builder<'a> = hitl_formation::hitl::HitlBuilder<'a, f64, Law<f64>, 3, 3>;
    type Set = fn(Builder<'_>) -> Builder<'_>;
    let cases: [(HitlError, Set); 10] = [
        (HitlError::NotPositive("period"), |b| b.period(0.0)),
        // Positive, but `1/T` overflows (found by the fuzzer): out of range.
        (HitlError::OutOfRange("period"), |b| b.period(1e-310)),
        (HitlError::OutOfRange("period"), |b| {
            b.period(f64::MIN_POSITIVE / 8.0)
        }),
        (HitlError::Negative("leak"), |b| b.leak(-1.0)),
        (HitlError::NonFinite("max_master_step"), |b| {
            b.max_master_step(f64::NAN)
        }),
        (HitlError::NotPositive("speed_limit"), |b| {
            b.speed_limit(0.0)
        }),
        (HitlError::NotPositive("max_follower_step"), |b| {
            b.max_follower_step(0.0)
        }),
        (HitlError::NotPositive("rate.sigma0"), |b| {
            b.rate(RateOptions {
                sigma0: -1.0,
                lambda_max: 1.0,
            })
        }),
        (HitlError::NonFinite("rate.lambda_max"), |b| {
            b.rate(RateOptions {
                sigma0: 0.02,
                lambda_max: f64::INFINITY,
            })
        }),
        (HitlError::OutOfRange("max_master_step"), |b| {
            b.max_master_step(1e200)
        }),
    ];
    for (want, set) in cases {
        assert_eq!(set(build(law.clone(), fol)).build().err(), Some(want));
    }
    assert_eq!(
        build(law.clone(), fol).period(2e-3).build().err(),
        Some(HitlError::PeriodMismatch("impedance"))
    );
}

/// The law's filter period must be the loop's; the messages say what to
/// do; a law of smaller capacity than the loop builds.
#[test]
fn construction_checks_the_law() {
    let (law, master, fol, imp, p) = parts();
    let fol: &[Arm3<f64>] = &fol;
    // The law's derivative filter at 10 ms in a 1 ms loop: its rates would
    // be ten times off. (At its own 10 ms the loop is unstable too; the
    // filter opts out so that the period check is the one exercised.)
    let slow_filter = ModifiedLaw::uniform(
        law.formation().clone(),
        200.0,
        60.0,
        RateSource::Filtered(
            DifferenceFilter::try_new(1e-2, 50.0)
                .unwrap()
                .allow_unstable(),
        ),
    )
    .unwrap()
    .with_leaders(&[0])
    .unwrap();
    assert_eq!(
        Hitl::<f64, _, 3, 3>::builder(slow_filter, master, fol, imp)
            .params(&p)
            .build()
            .err(),
        Some(HitlError::PeriodMismatch("law"))
    );
    // The messages say what to do.
    assert!(
        HitlError::Leaders(0)
            .to_string()
            .contains("with_leaders(&[0])")
    );
    assert!(HitlError::PeriodMismatch("law").to_string().contains("law"));
    // Capacity smaller than the formation.
    let small = GradientLaw::uniform(
        Formation::from_distances(Graph::<3, 3>::triangle().unwrap(), &[1.0; 3]).unwrap(),
        1.0,
    )
    .unwrap()
    .with_leaders(&[0])
    .unwrap();
    assert!(
        Hitl::<f64, _, 3, 3>::builder(small, master, fol, imp)
            .params(&p)
            .build()
            .is_ok()
    );
}

/// Every output of a tick is finite; a fault gives the safe output.
fn finite_or_safe<T: Real>(out: &hitl_formation::hitl::HitlOutput<T, 3, 3>) {
    let fin = |v: &Vector3<T>| v.iter().all(|x| x.finite());
    assert!(out.follower_rates.iter().all(fin), "{out:?}");
    assert!(out.positions.iter().all(fin), "{out:?}");
    assert!(out.task_velocities.iter().all(fin), "{out:?}");
    assert!(
        fin(&out.torque) && fin(&out.force) && fin(&out.reference),
        "{out:?}"
    );
    assert!(out.distance_errors.iter().all(|d| d.finite()), "{out:?}");
    assert!(out.potential.finite(), "{out:?}");
    if out.flags.fault.is_some() {
        // The documented safe output: everything but the reference zero.
        let zero = |v: &Vector3<T>| *v == Vector3::zeros();
        assert!(zero(&out.torque) && zero(&out.force), "{out:?}");
        assert!(out.follower_rates.iter().all(zero), "{out:?}");
        assert!(out.task_velocities.iter().all(zero), "{out:?}");
        assert!(out.positions.iter().all(zero), "{out:?}");
        assert!(
            out.distance_errors.iter().all(|d| *d == T::zero()),
            "{out:?}"
        );
        assert_eq!(out.potential, T::zero());
    }
}

/// The rig's law, followers, impedance and parameters with another master.
fn with_master<T: Real>(r: &Rig<T>, master: Arm3<T>) -> Hitl<T, Law<T>, 3, 3> {
    let h = &r.hitl;
    Hitl::builder(h.law().clone(), master, h.followers(), *h.impedance())
        .params(h.params())
        .build()
        .unwrap()
}

/// Fuzz regression (`fuzz/src/hitl.rs`): a master far from the followers
/// (10¹⁰ m in `f32`, 10⁷⁸ m in `f64`) keeps the law's output finite but
/// puts the potential `V ~ length⁴` beyond the type's range; it saturates
/// at the type's largest value instead of coming out `+∞`.
fn far_formation_potential_saturates<T: Real>() {
    let r = rig::<T>();
    let far = if is_f32::<T>() { 1e10 } else { 1e78 };
    let hitl = with_master(&r, rig_elbow::<T>(v3(far, 0.0, 0.0), f64::INFINITY));
    let mut s = hitl.new_state();
    let fol = on_shape(&r);
    let out = hitl.tick(&mut s, &input(r.q0[0], Vector3::zeros(), &fol));
    assert_eq!(out.flags.fault, None, "{:?}", out.flags);
    finite_or_safe(&out);
    assert_eq!(Some(out.potential), T::max_value());
    // The followers are commanded at their rate limits (2 rad/s).
    for a in 1..3 {
        let m = out.follower_rates[a].amax();
        assert!(m <= T::of_f64(2.0) && m > T::one(), "{m}");
    }
}

for_both_floats!(far_formation_potential_saturates);

/// Fuzz regression (`fuzz/src/hitl.rs`): a finite reference rate whose
/// Euler step `x_m + ẋ_m T` overflows (here a huge leak and a long period)
/// is a `Kinematics` fault with the safe output, the reference keeps its
/// last finite value, and the next tick re-syncs; before the fix the tick
/// returned `reference = ±∞` without a fault.
fn reference_overflow_faults<T: Real>() {
    let f = T::of_f64;
    let r = rig::<T>();
    let period = f(1e3);
    let law = GradientLaw::uniform(r.hitl.law().formation().clone(), f(200.0))
        .unwrap()
        .with_leaders(&[0])
        .unwrap();
    let imp = Impedance::builder(period, f(1e-3))
        .stiffness_diagonal(Vector3::repeat(f(300.0)))
        .damping_diagonal(Vector3::repeat(f(3.0)))
        .force_limit(f(10.0))
        .build()
        .unwrap();
    // A 1000 s tick is far beyond the stable period of (6); the test is
    // about overflow, so the loop opts out of the stability check.
    let hitl = Hitl::<T, _, 3, 3>::builder(law, *r.hitl.master(), r.hitl.followers(), imp)
        .period(period)
        .leak(f(if is_f32::<T>() { 1e36 } else { 1e306 }))
        .allow_unstable()
        .build()
        .unwrap();
    let mut s = hitl.new_state();
    let fol = on_shape(&r);
    // Tick 1: the hand reports a rate, so x_m runs ahead by ẋ_h T.
    let out = hitl.tick(&mut s, &input(r.q0[0], v3(0.1, 0.0, 0.0), &fol));
    assert_eq!(out.flags.fault, None, "{:?}", out.flags);
    finite_or_safe(&out);
    let x_m = out.reference;
    assert!((x_m - out.positions[0]).norm() > f(1.0));
    // Tick 2: −k_c e T overflows; follower 2's reading is stale.
    let mut late = fol;
    late[1].age = 1000;
    let out = hitl.tick(&mut s, &input(r.q0[0], Vector3::zeros(), &late));
    assert_eq!(out.flags.fault, Some(HitlFault::ReferenceOverflow));
    // The fault and the readings' flags, no output flag: the force limit
    // was active in this tick's impedance stage (a metre of error at
    // 300 N/m against 10 N), but a faulted tick renders no force.
    let want = HitlFlags {
        fault: Some(HitlFault::ReferenceOverflow),
        stale: 0b100,
        ..HitlFlags::default()
    };
    assert_eq!(out.flags, want);
    finite_or_safe(&out);
    assert_eq!(out.reference, x_m);
    assert_eq!(s.reference(), x_m);
    // Tick 3: re-synced to the hand.
    let out = hitl.tick(&mut s, &input(r.q0[0], Vector3::zeros(), &fol));
    assert_eq!(out.flags.fault, None, "{:?}", out.flags);
    finite_or_safe(&out);
    assert!((out.reference - out.positions[0]).norm() < f(1e-3));
}

for_both_floats!(reference_overflow_faults);

/// Infinite master readings and the largest age: the documented fault,
/// never a non-finite output. (Ages are `u32`: zero is fresh, negative ones
/// cannot be expressed.)
fn extreme_master_readings<T: Real>() {
    let r = rig::<T>();
    let inf = f64::INFINITY;
    let fol = on_shape(&r);
    let mut s = r.hitl.new_state();
    for (q, qd) in [
        (v3(inf, 0.0, 0.0), Vector3::zeros()),
        (r.q0[0], v3(0.0, -inf, 0.0)),
    ] {
        let out = r.hitl.tick(&mut s, &input(q, qd, &fol));
        assert_eq!(out.flags.fault, Some(HitlFault::NonFiniteMaster));
        finite_or_safe(&out);
    }
    let mut inp = input(r.q0[0], Vector3::zeros(), &fol);
    inp.master_age = u32::MAX;
    let out = r.hitl.tick(&mut s, &inp);
    assert_eq!(out.flags.fault, Some(HitlFault::MasterStale));
    finite_or_safe(&out);
}

for_both_floats!(extreme_master_readings);

/// Infinite follower readings and the largest age hold the follower;
/// non-finite measured rates fall back to the last command.
fn extreme_follower_readings<T: Real>() {
    let r = rig::<T>();
    let inf = f64::INFINITY;
    // Followers displaced, so a working one moves.
    let q1 = r.q0[1] + v3(0.05, 0.02, 0.0);
    let mut s = r.hitl.new_state();
    let good = [FollowerReading::fresh(q1), FollowerReading::fresh(r.q0[2])];
    let out = r
        .hitl
        .tick(&mut s, &input(r.q0[0], Vector3::zeros(), &good));
    assert!(out.follower_rates[1].norm() > T::zero());
    let held = [
        FollowerReading::fresh(v3(-inf, 0.0, 0.0)),
        FollowerReading {
            age: u32::MAX,
            ..FollowerReading::fresh(r.q0[2])
        },
    ];
    let out = r
        .hitl
        .tick(&mut s, &input(r.q0[0], Vector3::zeros(), &held));
    assert_eq!(out.flags.fault, None);
    assert_eq!(out.flags.stale, 0b110);
    assert!(out.follower_rates.iter().all(|q| *q == Vector3::zeros()));
    finite_or_safe(&out);
    // A good position with non-finite measured rates: not stale, the
    // velocity estimate falls back to the last command.
    let nan_rate = [
        FollowerReading {
            qd: Some(v3(f64::NAN, inf, 0.0)),
            ..FollowerReading::fresh(q1)
        },
        FollowerReading::fresh(r.q0[2]),
    ];
    let out = r
        .hitl
        .tick(&mut s, &input(r.q0[0], Vector3::zeros(), &nan_rate));
    assert_eq!(out.flags.fault, None);
    assert_eq!(out.flags.stale, 0);
    finite_or_safe(&out);
}

for_both_floats!(extreme_follower_readings);

/// Subnormal joint values are ordinary small numbers.
fn subnormal_joints<T: Real>() {
    let r = rig::<T>();
    let fol = on_shape(&r);
    let tiny = T::MIN_POSITIVE * T::EPSILON;
    let mut s = r.hitl.new_state();
    let out = r.hitl.tick(
        &mut s,
        &input(Vector3::repeat(tiny), Vector3::repeat(tiny), &fol),
    );
    assert_eq!(out.flags.fault, None, "{:?}", out.flags);
    finite_or_safe(&out);
}

for_both_floats!(subnormal_joints);

/// Huge but finite revolute joints give finite positions (a finite output,
/// or a jump of the hand); angles and rates near the type's maximum
/// overflow: a `Kinematics` or `Law` fault, never a non-finite output.
fn huge_revolute_joints<T: Real>() {
    let f = T::of_f64;
    let r = rig::<T>();
    let huge = T::max_value().unwrap() * f(0.8);
    let fol = on_shape(&r);
    // Revolute master, huge angles (1e30 rad): finite positions, and from
    // a fresh state no jump is possible.
    let big = Vector3::repeat(f(1e30));
    let mut s = r.hitl.new_state();
    let out = r.hitl.tick(&mut s, &input(big, Vector3::zeros(), &fol));
    assert_eq!(out.flags.fault, None, "{:?}", out.flags);
    finite_or_safe(&out);
    // …after a good tick, the same reading is a jump or a finite output.
    let mut s = r.hitl.new_state();
    r.hitl.tick(&mut s, &input(r.q0[0], Vector3::zeros(), &fol));
    let out = r.hitl.tick(&mut s, &input(big, Vector3::zeros(), &fol));
    assert!(matches!(
        out.flags.fault,
        None | Some(HitlFault::MasterJump)
    ));
    finite_or_safe(&out);
    // Angles near the maximum: the elbow's q2 + q3 overflows, FK is NaN.
    let mut s = r.hitl.new_state();
    let out = r.hitl.tick(
        &mut s,
        &input(Vector3::repeat(huge), Vector3::zeros(), &fol),
    );
    assert_eq!(out.flags.fault, Some(HitlFault::Kinematics));
    finite_or_safe(&out);
    // Huge rates: the hand's velocity J q̇ overflows (a `Kinematics`
    // fault), or is finite and the law's output overflows (a `Law` fault),
    // or everything stays finite.
    let mut s = r.hitl.new_state();
    for qd in [Vector3::repeat(huge), v3(1.0, -1.0, 1.0) * huge] {
        let out = r.hitl.tick(&mut s, &input(r.q0[0], qd, &fol));
        assert!(
            matches!(
                out.flags.fault,
                None | Some(HitlFault::Kinematics | HitlFault::Law(_))
            ),
            "{:?}",
            out.flags
        );
        finite_or_safe(&out);
    }
}

for_both_floats!(huge_revolute_joints);

/// Prismatic joints near the type's maximum overflow forward kinematics,
/// of the master or of a follower: a `Kinematics` fault.
fn huge_prismatic_joints<T: Real>() {
    let f = T::of_f64;
    let r = rig::<T>();
    let huge = T::max_value().unwrap() * f(0.8);
    let fol = on_shape(&r);
    // Prismatic (Cartesian) master on a base turned 45° about z: x = R q
    // overflows for q near the maximum.
    let turned = Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), f(core::f64::consts::FRAC_PI_4)),
    );
    let gantry = Arm3::try_new(
        Kinematics::Cartesian(CartesianDims {
            offset: Vector3::zeros(),
        }),
        turned,
        JointLimits::unbounded(),
    )
    .unwrap();
    let hitl = with_master(&r, gantry);
    let mut s = hitl.new_state();
    let out = hitl.tick(
        &mut s,
        &input(Vector3::repeat(huge), Vector3::zeros(), &fol),
    );
    assert_eq!(out.flags.fault, Some(HitlFault::Kinematics));
    finite_or_safe(&out);
    // The same overflow in a follower's forward kinematics.
    let followers = [gantry, r.hitl.followers()[1]];
    let h = &r.hitl;
    let hitl =
        Hitl::<T, _, 3, 3>::builder(h.law().clone(), *h.master(), &followers, *h.impedance())
            .params(h.params())
            .build()
            .unwrap();
    let mut s = hitl.new_state();
    let bad = [FollowerReading::fresh(Vector3::repeat(huge)), fol[1]];
    let out = hitl.tick(&mut s, &input(r.q0[0], Vector3::zeros(), &bad));
    assert_eq!(out.flags.fault, Some(HitlFault::Kinematics));
    finite_or_safe(&out);
}

for_both_floats!(huge_prismatic_joints);

/// Singular inputs: a follower at its elbow singularity (stretched arm)
/// gets damped, rate-limited joint rates; `freeze_ticks = 0` disables the
/// freeze check.
fn singular_and_zero<T: Real>() {
    let r = rig::<T>();
    let mut s = r.hitl.new_state();
    let stretched = v3::<T>(0.0, 0.3, 0.0);
    let fol = [
        FollowerReading::fresh(stretched),
        FollowerReading::fresh(r.q0[2]),
    ];
    let out = r.hitl.tick(&mut s, &input(r.q0[0], Vector3::zeros(), &fol));
    assert_eq!(out.flags.fault, None, "{:?}", out.flags);
    assert_eq!(out.flags.damped & 0b010, 0b010, "{:?}", out.flags);
    assert!(out.follower_rates[1].amax() <= T::of_f64(2.0));
    finite_or_safe(&out);

    let h = &r.hitl;
    let hitl =
        Hitl::<T, _, 3, 3>::builder(h.law().clone(), *h.master(), h.followers(), *h.impedance())
            .params(h.params())
            .freeze_ticks(0)
            .build()
            .unwrap();
    let mut s = hitl.new_state();
    let fol = on_shape(&r);
    for _ in 0..100 {
        let out = hitl.tick(&mut s, &input(r.q0[0], v3(0.1, 0.0, 0.0), &fol));
        assert_eq!(out.flags.fault, None, "{:?}", out.flags);
    }
}

for_both_floats!(singular_and_zero);

// --------------------------------------------------------- paper's claims

fn run(law: LawKind, feedback: bool) -> Summary<f64> {
    let s = PaperScenario::<f64>::paper(law, feedback);
    s.run(|_| {}).unwrap()
}

/// At the documented gains, law (9) lowers the followers' error over the
/// first 5 s against law (6) (Figs. 5–10), and haptic feedback lowers it
/// further (Fig. 11): peak and RMS, by translation and with the
/// best-fitting rotation, and the distance errors. The comparison at fair
/// gains is `sim/tests/claims.rs`.
#[test]
fn paper_claims_hold_in_the_documented_scenario() {
    let l6 = run(LawKind::Gradient, false);
    let l9 = run(LawKind::Modified, false);
    let hitl = run(LawKind::Modified, true);
    for s in [&l6, &l9, &hitl] {
        assert_eq!(s.faults, 0);
    }
    let rot = |s: &Summary<f64>| {
        s.error_rotated[0]
            .first
            .rms()
            .max(s.error_rotated[1].first.rms())
    };
    let dist = |s: &Summary<f64>| s.distance.first.peak();
    assert!(l9.first_rms() < l6.first_rms());
    assert!(l9.first_peak() < l6.first_peak());
    assert!(hitl.first_rms() < l9.first_rms());
    assert!(hitl.first_peak() < l9.first_peak());
    assert!(rot(&l9) < rot(&l6) && rot(&hitl) < rot(&l9));
    assert!(dist(&l9) < dist(&l6) && dist(&hitl) < dist(&l9));
    // The motion constraints are active in this scenario.
    assert!(l6.rate_limited_ticks > 0);
    // Feedback is felt: a force of newtons, within the limit.
    assert!(hitl.force.first.peak() > 0.5 && hitl.force.first.peak() <= 10.0 + 1e-9);
}

/// With the leader at rest after moving, the haptic force decays to about
/// zero and the formation converges.
#[test]
fn force_decays_and_formation_converges_at_rest() {
    let mut s = PaperScenario::<f64>::paper(LawKind::Modified, true);
    s.rest_after = Some(6.0);
    s.duration = 30.0;
    s.first_end = 25.0;
    let mut last_dist = [f64::NAN; 3];
    let sum = s
        .run(|x| {
            last_dist = x.distance_errors;
        })
        .unwrap();
    assert_eq!(sum.faults, 0);
    assert!(sum.final_force < 0.05, "final force {} N", sum.final_force);
    for d in last_dist {
        assert!(d.abs() < 5e-4, "distance error {d} m");
    }
    // The last 5 s: small and steady.
    assert!(sum.distance.later.peak() < 2e-3);
    assert!(sum.force.later.peak() < 0.5);
}

/// A 60 s run stays bounded.
#[test]
fn long_run_stays_bounded() {
    let mut s = PaperScenario::<f64>::paper(LawKind::Modified, true);
    s.duration = 60.0;
    s.first_end = 10.0;
    let sum = s.run(|_| {}).unwrap();
    eprintln!(
        "60 s: later peak {:.4} m (rotated {:.4} / {:.4}), distance {:.4} m, offset {:.4} m",
        sum.later_peak(),
        sum.error_rotated[0].later.peak(),
        sum.error_rotated[1].later.peak(),
        sum.distance.later.peak(),
        sum.peak_reference_offset
    );
    assert_eq!(sum.faults, 0);
    // The translation-only error includes the formation's free rotation
    // about the leader, which a distance-based law does not control; the
    // rotation-fitted error and the distance errors measure the shape
    // itself. Each bound is about 20-30 % above what the run measures
    // (later peak 0.211 m, rotated 0.021 / 0.027 m, distance 0.019 m,
    // offset 0.019 m), so a loop that slowly drifts or grows fails it.
    assert!(sum.later_peak().is_finite() && sum.later_peak() < 0.25);
    for r in &sum.error_rotated {
        assert!(r.later.peak() < 0.035);
    }
    assert!(sum.distance.later.peak() < 0.025);
    assert!(sum.peak_reference_offset < 0.025);
}

/// `tick_into` is `tick` writing in place: the same outputs and states tick
/// after tick, whatever `out` held before (here: a faulted output).
#[test]
fn tick_into_matches_tick() {
    let r = rig::<f64>();
    let (mut s1, mut s2) = (r.hitl.new_state(), r.hitl.new_state());
    let mut q_f = [r.q0[1], r.q0[2] + v3(0.05, -0.04, 0.03)];
    let bad = [FollowerReading::fresh(q_f[0])];
    let mut out = r.hitl.tick(
        &mut r.hitl.new_state(),
        &input(r.q0[0], Vector3::zeros(), &bad),
    );
    assert!(out.flags.fault.is_some());
    for k in 0..50 {
        let t = f64::from(k) * 1e-3;
        let qd = v3(0.3, -0.2, 0.1);
        let q_m = r.q0[0] + qd * t;
        let fol = [
            FollowerReading::fresh(q_f[0]),
            FollowerReading::fresh(q_f[1]),
        ];
        let want = r.hitl.tick(&mut s1, &input(q_m, qd, &fol));
        r.hitl.tick_into(&mut s2, &input(q_m, qd, &fol), &mut out);
        assert_eq!(out, want, "tick {k}");
        assert_eq!(s1.reference(), s2.reference());
        for (q, qd) in q_f.iter_mut().zip(&want.follower_rates[1..]) {
            *q += qd * 1e-3;
        }
    }
}

/// A formation of more than 64 agents (the width of the flag masks) is
/// refused at construction.
#[test]
fn too_many_agents() {
    let r = rig::<f64>();
    let graph = Graph::<65, 127>::triangulated_strip(65).unwrap();
    let shape = Formation::from_distances(graph, &[0.2; 127]).unwrap();
    let law = GradientLaw::uniform(shape, 1.0)
        .unwrap()
        .with_leaders(&[0])
        .unwrap();
    let followers = vec![r.hitl.followers()[0]; 64];
    assert_eq!(
        Hitl::<f64, _, 65, 127>::builder(law, *r.hitl.master(), &followers, *r.hitl.impedance())
            .params(r.hitl.params())
            .build()
            .err(),
        Some(HitlError::TooManyAgents {
            agents: 65,
            capacity: 64
        })
    );
}

/// `tick_into` overwrites every field of a dirty output buffer: over a run
/// with a moving master, a stale follower and faults (a NaN master, then a
/// jump), the result equals `tick`'s by value from the same state, whatever
/// the buffer held before.
fn tick_into_overwrites_everything<T: Real>() {
    let r = rig::<T>();
    let f = T::of_f64;
    let mut a = r.hitl.new_state();
    let mut b = r.hitl.new_state();
    let mut out = r
        .hitl
        .tick(&mut b.clone(), &input(r.q0[0], Vector3::zeros(), &[]));
    for k in 0..40u32 {
        // Garbage in every field before each call.
        out.follower_rates = [Vector3::repeat(f(7.0)); 3];
        out.positions = [Vector3::repeat(f(-3.0)); 3];
        out.task_velocities = [Vector3::repeat(f(5.0)); 3];
        out.torque = Vector3::repeat(f(9.0));
        out.force = Vector3::repeat(f(9.0));
        out.reference = Vector3::repeat(f(2.0));
        out.distance_errors = [f(4.0); 3];
        out.potential = f(8.0);
        out.flags.stale = u64::MAX;
        out.flags.jumped = u64::MAX;
        out.flags.rates_replaced = u64::MAX;
        out.flags.speed_limited = u64::MAX;
        out.flags.rate_limited = u64::MAX;
        out.flags.damped = u64::MAX;
        out.flags.collapsed_edges = 99;
        out.flags.impedance.force_saturated = true;
        out.flags.impedance.rate_limited = true;
        let t = f(f64::from(k) * 1e-3);
        let mut q_m = r.q0[0] + Vector3::new(t * f(0.3), t * f(-0.2), t * f(0.1));
        if k == 20 {
            q_m.y = f(f64::NAN);
        }
        if k == 30 {
            q_m.x += f(1.0);
        }
        let qd = Vector3::new(f(0.3), f(-0.2), f(0.1));
        let mut fol = on_shape(&r);
        if k % 7 == 3 {
            fol[1].age = 1000;
        }
        let inp = input(q_m, qd, &fol);
        let want = r.hitl.tick(&mut a, &inp);
        r.hitl.tick_into(&mut b, &inp, &mut out);
        assert_eq!(out, want, "tick {k}");
        // The run does reach the faults and the stale follower.
        assert_eq!(want.flags.fault.is_some(), k == 20 || k == 30, "tick {k}");
        // A fault at the master: the fault alone (no reading was looked
        // at, no output flag).
        if want.flags.fault.is_some() {
            let only = HitlFlags {
                fault: want.flags.fault,
                ..HitlFlags::default()
            };
            assert_eq!(want.flags, only, "tick {k}");
        }
        if k % 7 == 3 && k != 20 && k != 30 {
            assert_eq!(want.flags.stale, 0b100, "tick {k}");
        }
    }
}
for_both_floats!(tick_into_overwrites_everything);
