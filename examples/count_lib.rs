//! Host instruction counting: runs one named workload many times inside a
//! `#[inline(never)]` marker function, so `valgrind --tool=callgrind
//! --toggle-collect='count_lib::measure*'` counts exactly the workload
//! calls (setup, input generation and process start-up are not counted).
//!
//! ```text
//! cargo run --release --example count_lib -- --list
//! cargo run --release --example count_lib -- WORKLOAD   # prints "WORKLOAD ITERS UNITS UNIT"
//! scripts/count-lib.sh                                   # all workloads under callgrind
//! ```
//!
//! Inputs are the benches' seeded inputs (`benches/common/mod.rs`). Each
//! workload reports how many `UNITS` of work one call does (1 call, or the
//! edge count for formation laws), so the script can print instructions per
//! call and per unit. To add a workload, add one line to [`WORKLOADS`].

#[path = "../benches/common/mod.rs"]
#[allow(unreachable_pub)]
mod common;

use core::hint::black_box;
use std::process::ExitCode;

use common::{FormationCase, POOL, arms, filtered, impedance, impedance_inputs, joint_pool};
use hitl_formation::formation::{FormationLaw, LawInput, RateSource};
use hitl_formation::{ImpedanceState, Real};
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
    let pool = joint_pool(&common::elbow::<f64>(), 1);
    measure(iters, |i| {
        let q = pool[i % POOL];
        (q, Matrix3::from_diagonal(&q))
    });
    Ran::calls(iters)
}

/// `Arm3::fk_jacobian` of preset `which` (index into `common::arms`).
fn fk_jacobian<T: Real>(which: usize, iters: usize) -> Ran {
    let (_, arm) = arms::<T>()[which];
    let pool: Vec<Vector3<T>> = joint_pool(&arm, 0xA5 + which as u64);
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

/// A named workload and its default iteration count.
type Workload = (&'static str, usize, fn(usize) -> Ran);

/// A formation-law workload: `law!(name, iters, T, D, n, kind)` with
/// capacities `N = n`, `E = 3n`.
macro_rules! law {
    ($name:literal, $iters:expr, $t:ty, $d:literal, $n:literal, $kind:literal) => {
        ($name, $iters, |k| law::<$t, $d, $n, { 3 * $n }>($kind, k))
    };
}

/// Every workload, in the order the script prints them. Preset indices
/// follow `common::arms`: elbow, scara, spherical, cylindrical, cartesian,
/// dh (the elbow by the general DH product). Law kinds: `law6` gradient,
/// `law9f` modified with filtered rates, `law9m` with measured velocities.
#[rustfmt::skip]
const WORKLOADS: &[Workload] = &[
    ("harness", 10_000, harness),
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
];

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        None | Some("--help" | "-h") => {
            eprintln!("usage: count_lib --list | count_lib WORKLOAD [ITERS]");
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
                eprintln!("count_lib: unknown workload {name:?} (see --list)");
                return ExitCode::FAILURE;
            };
            let iters = match args.get(1).map(|s| s.parse::<usize>()) {
                None => default,
                Some(Ok(n)) if n > 0 => n,
                Some(_) => {
                    eprintln!("count_lib: ITERS must be a positive integer");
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
