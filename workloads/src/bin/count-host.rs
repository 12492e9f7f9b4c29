//! Host instruction counting harness for `cargo xtask count-host`.
//!
//! Runs one named workload many times, each call inside the
//! `#[inline(never)]` function [`measure`], so that `valgrind
//! --tool=callgrind --toggle-collect='count_host::measure*'` counts exactly
//! the workload's calls (set-up, input generation and process start-up are
//! not counted).
//!
//! ```text
//! count-host --list              the workload names
//! count-host WORKLOAD [ITERS]    runs it; prints "WORKLOAD ITERS UNITS UNIT"
//! ```
//!
//! Each workload reports how many `UNITS` of work one call does (1 call, or
//! the edge count for the formation laws), so the xtask can print
//! instructions per call and per unit. The inputs are this crate's: the
//! seeded inputs of the benches ([`hitl_workloads::seeded`]) and the
//! firmware's measured loop ([`hitl_workloads::measured`]), so the host and
//! the Cortex-M4 count the same code on the same data. To add a workload,
//! add one line to [`WORKLOADS`].

use core::hint::black_box;
use std::process::ExitCode;

use hitl_formation::formation::{FormationLaw, LawInput, RateSource};
use hitl_formation::{Real, impedance::ImpedanceState};
use hitl_workloads::seeded::{
    FKJ_SEED, FormationCase, POOL, arms, elbow, filtered, impedance, impedance_inputs, joint_pool,
    t,
};
use hitl_workloads::{ANGLES, Bench};
use nalgebra::{Matrix3, Vector3};

/// The counted region: `iters` calls of `f`, each result passed through
/// `black_box` (the caller "uses" it). Never inlined, so callgrind can
/// toggle collection on entry and exit.
#[inline(never)]
fn measure<R>(iters: usize, mut f: impl FnMut(usize) -> R) {
    for i in 0..iters {
        black_box(f(black_box(i)));
    }
}

/// What a workload did: calls made and units of work per call.
struct Ran {
    iters: usize,
    units: usize,
    unit: &'static str,
}

impl Ran {
    fn calls(iters: usize) -> Self {
        Self {
            iters,
            units: 1,
            unit: "call",
        }
    }
}

/// Harness overhead: the loop, one joint-vector load and a `black_box` of
/// an FK+J-sized result (`(Vector3, Matrix3)`), no kinematics.
fn harness(iters: usize) -> Ran {
    let pool = joint_pool(&elbow::<f64>(), 1);
    measure(iters, |i| {
        let q = pool[i % POOL];
        (q, Matrix3::from_diagonal(&q))
    });
    Ran::calls(iters)
}

/// One sine-cosine pair per call, over the firmware's test angles.
fn sin_cos<T: Real>(iters: usize) -> Ran {
    let angles = ANGLES.map(t::<T>);
    measure(iters, |i| {
        hitl_formation::math::sin_cos(angles[i % angles.len()])
    });
    Ran::calls(iters)
}

/// `Arm3::fk_jacobian` of preset `which` (index into `seeded::arms`).
fn fk_jacobian<T: Real>(which: usize, iters: usize) -> Ran {
    let (_, arm) = arms::<T>()[which];
    let pool: Vec<Vector3<T>> = joint_pool(&arm, FKJ_SEED + which as u64);
    measure(iters, |i| arm.fk_jacobian(&pool[i % POOL]));
    Ran::calls(iters)
}

/// Law (6) or (9) on the tetrahedral strip (3D) or triangulated strip (2D)
/// of `N` agents (`E = 3N`).
fn law<T: Real, const D: usize, const N: usize, const E: usize>(kind: &str, iters: usize) -> Ran {
    let case = FormationCase::<T, D, N, E>::new(N, 0xF0 + N as u64);
    let mut u = case.output();
    match kind {
        "gradient" => {
            let law = case.gradient();
            measure(iters, |i| {
                law.compute(&mut (), LawInput::positions(&case.x[i & 1]), &mut u)
                    .is_ok()
            });
        }
        _ => {
            let rate = if kind == "filtered" {
                filtered::<T>()
            } else {
                RateSource::Measured
            };
            let law = case.modified(rate);
            let mut state = case.state();
            measure(iters, |i| {
                let input = LawInput::with_velocities(&case.x[i & 1], &case.v);
                law.compute(&mut state, input, &mut u).is_ok()
            });
        }
    }
    Ran {
        iters,
        units: case.edges(),
        unit: "edge",
    }
}

fn impedance_update<T: Real>(iters: usize) -> Ran {
    let imp = impedance::<T>();
    let (errors, _) = impedance_inputs::<T>(0x1A);
    let mut state = ImpedanceState::new();
    measure(iters, |i| imp.update(&mut state, &errors[i % POOL]));
    Ran::calls(iters)
}

fn impedance_step<T: Real>(iters: usize) -> Ran {
    let imp = impedance::<T>();
    let (errors, jacobians) = impedance_inputs::<T>(0x1A);
    let mut state = ImpedanceState::new();
    measure(iters, |i| {
        let k = i % POOL;
        imp.step(&mut state, &errors[k], &jacobians[k], None)
    });
    Ran::calls(iters)
}

/// The firmware's loop, built and primed, with its results checked once
/// (outside the counted calls): live, and `f32` within 1e-3 of `f64`.
fn bench<T: Real>() -> Bench<T> {
    let b = hitl_workloads::setup::<T>().expect("set-up of the measured loop");
    let out = hitl_workloads::tick(&b, &mut b.state.clone());
    assert!(hitl_workloads::tick_is_live(&out), "the tick is not live");
    let r = hitl_workloads::setup::<f64>().expect("f64 set-up");
    let want = hitl_workloads::tick(&r, &mut r.state.clone());
    let err = hitl_workloads::tick_max_diff(&out, &want);
    assert!(err <= 1e-3, "tick vs f64: {err:e}");
    b
}

/// `Hitl::tick_into`, as on the Cortex-M4: every call from the same primed
/// state, restored outside the counted call.
fn tick<T: Real>(iters: usize) -> Ran {
    let b = bench::<T>();
    let mut state = b.state.clone();
    let mut out = hitl_workloads::tick(&b, &mut b.state.clone());
    for _ in 0..iters {
        state.clone_from(&b.state);
        measure(1, |_| hitl_workloads::tick_into(&b, &mut state, &mut out));
    }
    Ran::calls(iters)
}

/// The firmware's pieces of the tick, on the measured tick's data.
fn piece<T: Real>(which: &str, iters: usize) -> Ran {
    let b = bench::<T>();
    match which {
        "fk_j_elbow" => measure(iters, |_| hitl_workloads::fk_jacobian_elbow(black_box(&b))),
        "fk_j_arm" => measure(iters, |_| hitl_workloads::fk_jacobian_arm(black_box(&b))),
        "resolved_rate" => measure(iters, |_| hitl_workloads::resolved_rate(black_box(&b))),
        "law_inputs" => {
            let mut st = b.law_state.clone();
            for _ in 0..iters {
                st.clone_from(&b.law_state);
                measure(1, |_| hitl_workloads::law_inputs(&b, &mut st));
            }
        }
        _ => {
            for _ in 0..iters {
                let mut st = b.imp_state;
                measure(1, |_| hitl_workloads::impedance_step(&b, &mut st));
            }
        }
    }
    Ran::calls(iters)
}

/// A named workload and its default call count.
type Workload = (&'static str, usize, fn(usize) -> Ran);

/// A formation-law workload: `law!(name, iters, T, D, n, kind)` with
/// capacities `N = n`, `E = 3n`.
macro_rules! law {
    ($name:literal, $iters:expr, $t:ty, $d:literal, $n:literal, $kind:literal) => {
        ($name, $iters, |k| law::<$t, $d, $n, { 3 * $n }>($kind, k))
    };
}

/// Every workload, in the order the xtask prints them. Preset indices
/// follow `seeded::arms`: elbow, scara, spherical, cylindrical, cartesian,
/// dh (the elbow by the general DH product). Law kinds: `law6` gradient,
/// `law9f` modified with filtered rates, `law9m` with measured velocities.
/// `tick/*` and `fw/*` are the firmware's regions on the host.
#[rustfmt::skip]
const WORKLOADS: &[Workload] = &[
    ("harness", 10_000, harness),
    ("sin_cos/f32", 10_000, sin_cos::<f32>),
    ("sin_cos/f64", 10_000, sin_cos::<f64>),
    ("fkj/elbow/f64", 10_000, |n| fk_jacobian::<f64>(0, n)),
    ("fkj/elbow/f32", 10_000, |n| fk_jacobian::<f32>(0, n)),
    ("fkj/scara/f64", 10_000, |n| fk_jacobian::<f64>(1, n)),
    ("fkj/spherical/f64", 10_000, |n| fk_jacobian::<f64>(2, n)),
    ("fkj/cylindrical/f64", 10_000, |n| fk_jacobian::<f64>(3, n)),
    ("fkj/cartesian/f64", 10_000, |n| fk_jacobian::<f64>(4, n)),
    ("fkj/dh/f64", 10_000, |n| fk_jacobian::<f64>(5, n)),
    law!("law6/3d/3/f64", 10_000, f64, 3, 3, "gradient"),
    law!("law6/3d/100/f64", 1_000, f64, 3, 100, "gradient"),
    law!("law6/3d/1000/f64", 100, f64, 3, 1000, "gradient"),
    law!("law6/3d/10000/f64", 10, f64, 3, 10000, "gradient"),
    law!("law9f/3d/3/f64", 10_000, f64, 3, 3, "filtered"),
    law!("law9f/3d/100/f64", 1_000, f64, 3, 100, "filtered"),
    law!("law9f/3d/1000/f64", 100, f64, 3, 1000, "filtered"),
    law!("law9f/3d/10000/f64", 10, f64, 3, 10000, "filtered"),
    law!("law9m/3d/10000/f64", 10, f64, 3, 10000, "measured"),
    law!("law6/3d/10000/f32", 10, f32, 3, 10000, "gradient"),
    law!("law9f/3d/10000/f32", 10, f32, 3, 10000, "filtered"),
    law!("law6/2d/10000/f64", 10, f64, 2, 10000, "gradient"),
    law!("law9f/2d/10000/f64", 10, f64, 2, 10000, "filtered"),
    ("impedance/update/f64", 10_000, impedance_update::<f64>),
    ("impedance/step/f64", 10_000, impedance_step::<f64>),
    ("impedance/update/f32", 10_000, impedance_update::<f32>),
    ("impedance/step/f32", 10_000, impedance_step::<f32>),
    ("fw/fk_j_elbow/f64", 1_000, |n| piece::<f64>("fk_j_elbow", n)),
    ("fw/fk_j_arm/f64", 1_000, |n| piece::<f64>("fk_j_arm", n)),
    ("fw/law_inputs/f64", 1_000, |n| piece::<f64>("law_inputs", n)),
    ("fw/impedance_step/f64", 1_000, |n| piece::<f64>("impedance_step", n)),
    ("fw/resolved_rate/f64", 1_000, |n| piece::<f64>("resolved_rate", n)),
    ("tick/f32", 1_000, tick::<f32>),
    ("tick/f64", 1_000, tick::<f64>),
];

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        None | Some("--help" | "-h") => {
            eprintln!("usage: count-host --list | count-host WORKLOAD [ITERS]");
            ExitCode::FAILURE
        }
        Some("--list") => {
            for (name, _, _) in WORKLOADS {
                println!("{name}");
            }
            ExitCode::SUCCESS
        }
        Some(name) => {
            let Some(&(name, default, run)) = WORKLOADS.iter().find(|w| w.0 == name) else {
                eprintln!("count-host: unknown workload {name:?} (see --list)");
                return ExitCode::FAILURE;
            };
            let iters = match args.get(1).map(|s| s.parse::<usize>()) {
                None => default,
                Some(Ok(n)) if n > 0 => n,
                Some(_) => {
                    eprintln!("count-host: ITERS must be a positive integer");
                    return ExitCode::FAILURE;
                }
            };
            // The 10,000-agent formation is built by value on the stack.
            let ran = std::thread::Builder::new()
                .stack_size(256 << 20)
                .spawn(move || run(iters))
                .expect("spawn")
                .join()
                .expect("workload thread");
            println!("{name} {} {} {}", ran.iters, ran.units, ran.unit);
            ExitCode::SUCCESS
        }
    }
}
