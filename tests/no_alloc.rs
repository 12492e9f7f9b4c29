//! Allocation-freedom of the control path, proved on the host with a
//! counting global allocator (`stats_alloc`, no user `unsafe`).
//!
//! Everything is built first (construction may allocate nothing either,
//! but it is not the control path); then every control-path call runs many
//! times, in `f32` and `f64`, on good and bad inputs (NaN, stale readings,
//! overflow), inside one counting [`Region`]: it must see zero allocations,
//! deallocations and reallocations. This file is its own test binary
//! without the libtest harness (`harness = false`): a plain `main` on one
//! thread, so nothing else allocates while the region counts.
//!
//! **Adding a control-path call** (e.g. the HITL tick of `src/hitl`):
//! build its configuration and state in [`Fixture::new`] and add one line
//! to the `tick_*` function of its layer (called by [`tick`]).

mod common;

use common::{elbow_dims, rig_arms, rig_law, t};
use core::hint::black_box;
use std::alloc::System;

use hitl_formation::arm::{
    CartesianDims, CylindricalDims, DhChain, DhConvention, DhJoint, DlsOptions, GravityModel,
    LinkMass, RateOptions, ScaraDims, SphericalDims,
};
use hitl_formation::formation::{
    AgentController, AgentState, DifferenceFilter, ExactSolver, FormationLaw, GradientLaw,
    LawInput, ModifiedLaw, ModifiedState, NeighbourReading, RateSource, StepBound, VelocityLimit,
};
use hitl_formation::impedance::{Impedance, ImpedanceState};
use hitl_formation::{
    Real, arm::Arm3, arm::JointLimits, arm::Kinematics, formation::Formation, graph::Graph,
    hitl::FollowerReading, hitl::Hitl, hitl::HitlFault, hitl::HitlInput, hitl::HitlOutput,
    hitl::HitlState,
};
use nalgebra::{Isometry3, Vector2, Vector3};
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

const N: usize = 6;
const E: usize = 12;
/// Agents of the test formations.
const AGENTS: usize = 5;

/// Everything the control path needs, built before counting.
struct Fixture<T: Real> {
    // Formation laws (2D strip of 5 agents; agent 0 leads in the leader law).
    gradient: GradientLaw<T, N, E>,
    measured: ModifiedLaw<T, N, E>,
    filtered: ModifiedLaw<T, N, E>,
    exact: ModifiedLaw<T, N, E>,
    exact_led: ModifiedLaw<T, N, E>,
    st_measured: ModifiedState<T, 2, N, E>,
    st_filtered: ModifiedState<T, 2, N, E>,
    st_exact: ModifiedState<T, 2, N, E>,
    st_exact_led: ModifiedState<T, 2, N, E>,
    limit: VelocityLimit<T>,
    agent_p: AgentController<T, 4>,
    agent_f: AgentController<T, 4>,
    agent_m: AgentController<T, 4>,
    st_agent: AgentState<T, 4>,
    x: [Vector2<T>; AGENTS],
    v: [Vector2<T>; AGENTS],
    u: [Vector2<T>; AGENTS],
    ws: [T; AGENTS],
    // Arms: the five presets and a general DH chain.
    arms: [Arm3<T>; 6],
    gravity: GravityModel<T>,
    // Impedance law with every limit.
    imp: Impedance<T>,
    st_imp: ImpedanceState<T>,
    // HITL tick (src/hitl): master + 2 elbow followers in 3D, law (9)
    // with the difference filter, gravity compensation, a speed limit.
    hitl: Hitl<T, ModifiedLaw<T, 3, 3>, 3, 3>,
    hitl_state: HitlState<T, ModifiedState<T, 3, 3, 3>, 3>,
    /// Joint positions on the shape: master, follower 1, follower 2.
    hitl_q0: [Vector3<T>; 3],
    /// Ticks by outcome, see [`HITL_OUTCOMES`].
    hitl_seen: [usize; 8],
}

/// The outcomes of the HITL tick that [`tick`] must reach.
const HITL_OUTCOMES: [&str; 8] = [
    "nominal or limited",
    "follower holding",
    "NonFiniteMaster",
    "MasterStale",
    "MasterJump",
    "MasterFrozen",
    "FollowerCount",
    "NoFollowerPosition",
];

fn outcome<const N: usize, const E: usize, T: Real>(out: &HitlOutput<T, N, E>) -> usize {
    match out.flags.fault {
        None if out.flags.stale == 0 => 0,
        None => 1,
        Some(HitlFault::NonFiniteMaster) => 2,
        Some(HitlFault::MasterStale) => 3,
        Some(HitlFault::MasterJump) => 4,
        Some(HitlFault::MasterFrozen) => 5,
        Some(HitlFault::FollowerCount { .. }) => 6,
        Some(HitlFault::NoFollowerPosition(_)) => 7,
        Some(f) => panic!("unexpected HITL fault {f:?}"),
    }
}

impl<T: Real> Fixture<T> {
    fn new() -> Self {
        let g = Graph::<N, E>::triangulated_strip(AGENTS).unwrap();
        let xref: [Vector2<T>; AGENTS] = core::array::from_fn(|i| {
            Vector2::new(t(0.5 * i as f64), t(if i % 2 == 0 { 0.0 } else { 0.6 }))
        });
        let f = Formation::from_reference(g, &xref).unwrap();
        let filt = DifferenceFilter::try_new(t(1e-3), t(50.0)).unwrap();
        let modi = |r| ModifiedLaw::uniform(f.clone(), t(1.0), t(0.5), r).unwrap();
        let exact = RateSource::Exact(ExactSolver::default());
        let gradient = GradientLaw::uniform(f.clone(), t(1.0)).unwrap();
        let measured = modi(RateSource::Measured);
        let filtered = modi(RateSource::Filtered(filt));
        let agent_p = AgentController::from_gradient(&gradient, 2, t(0.05)).unwrap();
        let agent_f = AgentController::from_modified(&filtered, 2, t(0.05)).unwrap();
        let agent_m = AgentController::from_modified(&measured, 2, t(0.05)).unwrap();
        let arms = fixture_arms();
        let link = |m: f64| LinkMass {
            mass: t(m),
            com: Vector3::new(t(0.1), t(0.0), t(0.0)),
        };
        let imp = fixture_impedance();
        let (hitl, hitl_q0) = hitl_fixture(&imp, &link);
        Self {
            hitl_state: hitl.new_state(),
            hitl,
            hitl_q0,
            hitl_seen: [0; 8],
            exact: modi(exact),
            exact_led: modi(exact).with_leaders(&[0]).unwrap(),
            gradient,
            measured,
            filtered,
            st_measured: ModifiedState::new(),
            st_filtered: ModifiedState::new(),
            st_exact: ModifiedState::new(),
            st_exact_led: ModifiedState::new(),
            limit: VelocityLimit::try_new(t(0.3)).unwrap(),
            agent_p,
            agent_f,
            agent_m,
            st_agent: AgentState::new(),
            x: xref,
            v: [Vector2::zeros(); AGENTS],
            u: [Vector2::zeros(); AGENTS],
            ws: [T::zero(); AGENTS],
            arms,
            gravity: GravityModel::try_with_standard_gravity([link(2.0), link(1.5), link(0.5)])
                .unwrap(),
            imp,
            st_imp: ImpedanceState::new(),
        }
    }
}

/// The five presets and a general DH chain, on a shifted base; every other
/// arm with joint limits (±3 rad, 2 rad/s).
fn fixture_arms<T: Real>() -> [Arm3<T>; 6] {
    let unb = JointLimits::unbounded();
    let lim = JointLimits::try_new(
        Vector3::repeat(t(-3.0)),
        Vector3::repeat(t(3.0)),
        Vector3::repeat(t(2.0)),
    )
    .unwrap();
    let base = Isometry3::translation(t(0.2), t(-0.1), t(0.05));
    let kins = [
        Kinematics::Elbow(elbow_dims()),
        Kinematics::Scara(ScaraDims {
            d1: t(0.3),
            a1: t(0.4),
            a2: t(0.3),
        }),
        Kinematics::Spherical(SphericalDims {
            d1: t(0.4),
            d2: t(0.1),
        }),
        Kinematics::Cylindrical(CylindricalDims { d1: t(0.2) }),
        Kinematics::Cartesian(CartesianDims {
            offset: Vector3::repeat(t(0.1)),
        }),
        Kinematics::Dh(
            DhChain::try_new(
                DhConvention::Standard,
                [
                    DhJoint::Revolute {
                        a: t(0.0),
                        alpha: t(core::f64::consts::FRAC_PI_2),
                        d: t(0.3),
                        offset: t(0.0),
                    },
                    DhJoint::Revolute {
                        a: t(0.4),
                        alpha: t(0.0),
                        d: t(0.0),
                        offset: t(0.0),
                    },
                    DhJoint::Prismatic {
                        a: t(0.0),
                        alpha: t(0.0),
                        theta: t(0.0),
                        offset: t(0.1),
                    },
                ],
                Vector3::new(t(0.05), t(0.0), t(0.0)),
            )
            .unwrap(),
        ),
    ];
    core::array::from_fn(|i| {
        Arm3::try_new(kins[i], base, if i % 2 == 0 { unb } else { lim }).unwrap()
    })
}

/// The impedance law (13) with every limit: force, torque and torque rate.
fn fixture_impedance<T: Real>() -> Impedance<T> {
    Impedance::builder(t(1e-3), t(200.0))
        .stiffness_diagonal(Vector3::repeat(t(300.0)))
        .damping_diagonal(Vector3::repeat(t(2.0)))
        .mass_diagonal(Vector3::repeat(t(0.01)))
        .force_limit(t(5.0))
        .torque_limits(Vector3::repeat(t(2.0)))
        .torque_rate_limit(Vector3::repeat(t(500.0)))
        .build()
        .unwrap()
}

/// The HITL loop of the fixture and its arms' joint positions on the shape
/// (as `tests/hitl.rs`, with gravity compensation and a speed limit).
fn hitl_fixture<T: Real>(
    imp: &Impedance<T>,
    link: &dyn Fn(f64) -> LinkMass<T>,
) -> (Hitl<T, ModifiedLaw<T, 3, 3>, 3, 3>, [Vector3<T>; 3]) {
    let arms = rig_arms::<T>(4.0);
    let law = rig_law(&arms);
    let gravity =
        GravityModel::try_with_standard_gravity([link(0.3), link(0.2), link(0.1)]).unwrap();
    let hitl = Hitl::builder(law, arms.master, &arms.followers, *imp)
        .period(t(1e-3))
        .gravity(gravity)
        .leak(t(0.5))
        .speed_limit(t(0.05))
        .freeze_ticks(3)
        .build()
        .unwrap();
    (hitl, arms.q0)
}

/// One tick of every control-path call; `i` varies the inputs, and every
/// 7th tick feeds bad data (NaN, stale, overflow) to exercise error paths.
fn tick<T: Real>(fx: &mut Fixture<T>, i: usize) {
    let s: T = t((i as f64 * 0.37).sin());
    let bad = i % 7 == 3;
    let mut x = fx.x;
    for (k, p) in x.iter_mut().enumerate() {
        p.x += s * t(0.1 * k as f64);
        p.y -= s * t(0.05);
    }
    if bad {
        x[i % AGENTS].y = t(f64::NAN);
    }
    let v: [Vector2<T>; AGENTS] = core::array::from_fn(|k| fx.v[k] + Vector2::repeat(s * t(0.01)));

    tick_laws(fx, x, v);
    tick_agents(fx, x, v, bad);
    tick_arms(fx, s, bad);
    tick_impedance(fx, s, bad);
    tick_hitl(fx, s, i);
}

/// The formation laws (6) and (9) with every rate source, and saturation.
fn tick_laws<T: Real>(fx: &mut Fixture<T>, x: [Vector2<T>; AGENTS], v: [Vector2<T>; AGENTS]) {
    let u = &mut fx.u;
    let _ = black_box(
        fx.gradient
            .compute(&mut (), LawInput::positions(black_box(&x)), u),
    );
    let _ = black_box(fx.measured.compute(
        &mut fx.st_measured,
        LawInput::with_velocities(&x, &v),
        u,
    ));
    let _ = black_box(
        fx.filtered
            .compute(&mut fx.st_filtered, LawInput::positions(&x), u),
    );
    let _ = black_box(
        fx.exact
            .compute(&mut fx.st_exact, LawInput::positions(&x), u),
    );
    let _ = black_box(fx.exact_led.compute(
        &mut fx.st_exact_led,
        LawInput::with_velocities(&x, &v),
        u,
    ));
    // Missing velocities: an error, still no allocation.
    let _ = black_box(
        fx.measured
            .compute(&mut fx.st_measured, LawInput::positions(&x), u),
    );
    let mut flags = [false; AGENTS];
    let _ = black_box(fx.limit.apply(u, Some(&mut flags)));
    let _ = black_box(fx.limit.apply_where(u, None, |k| k != 0));
    let _ = black_box(StepBound::estimate(&fx.gradient, &fx.x, &mut fx.ws));
}

/// The per-robot controller on fresh, stale, missing and NaN readings.
fn tick_agents<T: Real>(
    fx: &mut Fixture<T>,
    x: [Vector2<T>; AGENTS],
    v: [Vector2<T>; AGENTS],
    bad: bool,
) {
    let reading = |k: usize, age: f64| {
        Some(NeighbourReading::<T, 2> {
            offset: x[k] - x[2],
            velocity: Some(v[k] - v[2]),
            age: t(age),
        })
    };
    let readings = [
        reading(0, 0.0),
        reading(1, if bad { 1.0 } else { 0.0 }),
        if bad { None } else { reading(3, 0.0) },
        reading(4, if bad { f64::NAN } else { 0.01 }),
    ];
    for ctl in [&fx.agent_p, &fx.agent_f, &fx.agent_m] {
        let _ = black_box(ctl.compute(&mut fx.st_agent, black_box(&readings)));
    }
    let _ = black_box(fx.agent_p.compute(&mut fx.st_agent, &readings[..2]));
}

/// The arms: FK/J, `J̇q̇`, IK (analytic and DLS), resolved rate,
/// singularity, gravity.
fn tick_arms<T: Real>(fx: &Fixture<T>, s: T, bad: bool) {
    let q = Vector3::new(
        s * t(0.8),
        t::<T>(0.4) + s * t(0.2),
        t::<T>(-0.7) + s * t(0.1),
    );
    let q = if bad {
        Vector3::new(q.x, t(f64::INFINITY), q.z)
    } else {
        q
    };
    let qd = Vector3::new(t(0.3), s, t(-0.2));
    let xd = Vector3::new(s * t(0.1), t(0.05), t(-0.02));
    let dls = DlsOptions::default();
    let rate = RateOptions::default();
    for arm in &fx.arms {
        let (p, j) = arm.fk_jacobian(black_box(&q));
        black_box((p, j));
        black_box(arm.fk(&q));
        black_box(arm.jacobian(&q));
        black_box(arm.jdot_qdot(&q, &qd));
        let _ = black_box(arm.try_fk_jacobian(&q));
        black_box(arm.singularity(&j));
        let target = arm.fk(&Vector3::new(t(0.2), t(0.3), t(-0.4)));
        let _ = black_box(arm.ik(black_box(&target)));
        let _ = black_box(arm.ik_nearest(&target, &Vector3::zeros()));
        let _ = black_box(arm.ik_dls(&target, &Vector3::repeat(t(0.1)), &dls));
        let _ = black_box(arm.resolved_rate(&q, &xd, &rate));
        let _ = black_box(arm.resolved_rate_with_jacobian(&j, &xd, &rate));
        let _ = black_box(fx.gravity.torques(arm, &q));
    }
}

/// The impedance law (13): update, step with gravity, faults, reset.
fn tick_impedance<T: Real>(fx: &mut Fixture<T>, s: T, bad: bool) {
    let e = Vector3::new(
        s * t(0.01),
        t::<T>(0.002),
        if bad { t(f64::NAN) } else { t(0.0) },
    );
    let (_, j) = fx.arms[0].fk_jacobian(&Vector3::new(t(0.1), t(0.5), t(-0.8)));
    let g = Vector3::new(t(0.0), s, t(0.1));
    black_box(fx.imp.update(&mut fx.st_imp, black_box(&e)));
    black_box(fx.imp.step(&mut fx.st_imp, &e, &j, Some(&g)));
    if fx.st_imp.fault().is_some() {
        fx.st_imp.reset();
    }
}

/// The HITL tick (`src/hitl`): good readings, then in turn a stale and a
/// NaN follower (hold), a NaN, a stale, a jumping and a frozen master and a
/// wrong follower count (faults, re-sync), and a follower with no position
/// yet on a fresh state.
fn tick_hitl<T: Real>(fx: &mut Fixture<T>, s: T, i: usize) {
    let q0 = fx.hitl_q0;
    let phase = i % 20;
    let wiggle_at = |k: usize| {
        let s: T = t((k as f64 * 0.37).sin());
        Vector3::new(s * t(0.02), s * t(0.01), t(0.0))
    };
    let wiggle = wiggle_at(i);
    let mut q_m = q0[0] + wiggle;
    let qd_m = Vector3::new(t(0.1), s, t(0.0));
    let mut master_age = 0;
    let mut fol = [
        FollowerReading::fresh(q0[1] + wiggle * t::<T>(0.5)),
        FollowerReading {
            qd: Some(Vector3::new(t(0.01), s * t(0.01), t(0.0))),
            ..FollowerReading::fresh(q0[2])
        },
    ];
    let mut count = 2;
    match phase {
        6 => fol[0].age = 11,
        7 => {
            fol[1].q.y = t(f64::NAN);
            fol[0].qd = Some(Vector3::repeat(t(f64::NAN)));
        }
        8 => q_m.x = t(f64::NAN),
        9 => master_age = 11,
        11 => q_m.x += t(0.5),
        // The joints of phase 12, repeated while the rates say it moves.
        13..=17 => q_m = q0[0] + wiggle_at(i - phase + 12),
        18 => count = 1,
        _ => {}
    }
    let inp = HitlInput {
        q_master: q_m,
        qd_master: qd_m,
        master_age,
        followers: &fol[..count],
    };
    let out = black_box(fx.hitl.tick(&mut fx.hitl_state, black_box(&inp)));
    fx.hitl_seen[outcome(&out)] += 1;
    let mut fresh = fx.hitl.new_state();
    let mut none_yet = fol;
    none_yet[0].q.x = t(f64::NAN);
    let inp = HitlInput {
        q_master: q0[0],
        qd_master: Vector3::zeros(),
        master_age: 0,
        followers: &none_yet,
    };
    let out = black_box(fx.hitl.tick(&mut fresh, &inp));
    fx.hitl_seen[outcome(&out)] += 1;
}

fn count<T: Real>(ticks: usize) -> stats_alloc::Stats {
    let mut fx = Fixture::<T>::new();
    // One warm-up tick outside the region: nothing lazy is expected, but a
    // first-use allocation inside std would not be the library's.
    tick(&mut fx, 0);
    let region = Region::new(GLOBAL);
    for i in 0..ticks {
        tick(&mut fx, i);
    }
    let stats = region.change();
    for (seen, what) in fx.hitl_seen.iter().zip(HITL_OUTCOMES) {
        assert!(*seen > 0, "HITL outcome {what} never reached");
    }
    println!(
        "no_alloc {}: HITL tick outcomes {:?}",
        core::any::type_name::<T>(),
        HITL_OUTCOMES.iter().zip(fx.hitl_seen).collect::<Vec<_>>()
    );
    stats
}

/// No libtest harness (`harness = false` in Cargo.toml): libtest's main
/// thread allocates while a test runs (it waits on a channel for results),
/// and a global counter sees every thread. Here the measuring thread is the
/// only one.
fn main() {
    let ticks = 2000;
    for (ty, stats) in [("f32", count::<f32>(ticks)), ("f64", count::<f64>(ticks))] {
        assert_eq!(
            (stats.allocations, stats.deallocations, stats.reallocations),
            (0, 0, 0),
            "{ty}: the control path allocated: {stats:?}"
        );
        println!("no_alloc {ty}: {ticks} ticks of every control-path call, 0 allocations");
    }
    // The counter works: a deliberate allocation is seen.
    let region = Region::new(GLOBAL);
    let v = black_box(vec![0u8; 64]);
    drop(v);
    let c = region.change();
    assert_eq!((c.allocations, c.deallocations), (1, 1));
    println!("test result: ok. 1 passed; 0 failed; 0 ignored; 0 measured; 0 filtered out");
}
