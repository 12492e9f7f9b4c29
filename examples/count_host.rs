//! Host-side instruction counting harness for `scripts/count-host.sh`.
//!
//! `cargo run --release --example count_host -- N [NAME...]` runs each named
//! workload (all with no NAME; `list` prints the names) `N` times, each call
//! inside its own `#[inline(never)]` function `region_<name>`. The script
//! runs it under `valgrind --tool=callgrind --toggle-collect=...region_<name>`
//! (so only that function and what it calls is counted) and divides by `N`.
//!
//! The workloads are the firmware's (the `hitl-workloads` crate), so the
//! host and the Cortex-M4 measure the same code on the same data.
//!
//! Adding a workload: one `region_<name>` function below (inputs prepared
//! once in [`Data`], outside the counted region) and one line in `REGIONS`.
//! Nothing changes in the script.

use core::hint::black_box;

use hitl_workloads as workloads;

use hitl_formation::Real;
use workloads::{ANGLES, Bench, LawState, LoopState, TickOutput, setup};

/// Inputs, built once before any region runs, and the scratch copies of the
/// mutable states that [`Data::reset`] restores before every call (outside
/// the counted regions), so every call runs the same tick.
struct Data {
    b32: Bench<f32>,
    b64: Bench<f64>,
    st32: LoopState<f32>,
    st64: LoopState<f64>,
    law64: LawState<f64>,
    imp64: hitl_formation::ImpedanceState<f64>,
    out32: TickOutput<f32>,
    out64: TickOutput<f64>,
}

impl Data {
    fn reset(&mut self) {
        self.st32.clone_from(&self.b32.state);
        self.st64.clone_from(&self.b64.state);
        self.law64.clone_from(&self.b64.law_state);
        self.imp64 = self.b64.imp_state;
    }
}

/// Every measured region: name (as printed) and the function holding it.
/// `i` varies the input from call to call.
type Region = fn(&mut Data, usize);
const REGIONS: &[(&str, Region)] = &[
    ("empty", region_empty),
    ("sin_cos_fast_f32", region_sin_cos_fast_f32),
    ("libm_sincosf", region_libm_sincosf),
    ("sin_cos_fast_f64", region_sin_cos_fast_f64),
    ("fk_j_elbow_f64", region_fk_j_elbow_f64),
    ("fk_j_elbow_f32", region_fk_j_elbow_f32),
    ("fk_j_arm_f64", region_fk_j_arm_f64),
    ("law_inputs_f64", region_law_inputs_f64),
    ("impedance_step_f64", region_impedance_step_f64),
    ("resolved_rate_f64", region_resolved_rate_f64),
    ("tick_f32", region_tick_f32),
    ("tick_f64", region_tick_f64),
];

/// Harness cost alone: the same black_box traffic as one trig call.
#[inline(never)]
fn region_empty(_d: &mut Data, i: usize) {
    let x = ANGLES[i % ANGLES.len()] as f32;
    black_box((black_box(x), x));
}

#[inline(never)]
fn region_sin_cos_fast_f32(_d: &mut Data, i: usize) {
    let x = ANGLES[i % ANGLES.len()] as f32;
    black_box(black_box(x).sin_cos_fast());
}

#[inline(never)]
fn region_libm_sincosf(_d: &mut Data, i: usize) {
    let x = ANGLES[i % ANGLES.len()] as f32;
    black_box(libm::sincosf(black_box(x)));
}

#[inline(never)]
fn region_sin_cos_fast_f64(_d: &mut Data, i: usize) {
    let x = ANGLES[i % ANGLES.len()];
    black_box(black_box(x).sin_cos_fast());
}

#[inline(never)]
fn region_fk_j_elbow_f64(d: &mut Data, _i: usize) {
    black_box(workloads::fk_jacobian_elbow(black_box(&d.b64)));
}

#[inline(never)]
fn region_fk_j_elbow_f32(d: &mut Data, _i: usize) {
    black_box(workloads::fk_jacobian_elbow(black_box(&d.b32)));
}

#[inline(never)]
fn region_fk_j_arm_f64(d: &mut Data, _i: usize) {
    black_box(workloads::fk_jacobian_arm(black_box(&d.b64)));
}

#[inline(never)]
fn region_law_inputs_f64(d: &mut Data, _i: usize) {
    black_box(workloads::law_inputs(
        black_box(&d.b64),
        black_box(&mut d.law64),
    ));
}

#[inline(never)]
fn region_impedance_step_f64(d: &mut Data, _i: usize) {
    black_box(workloads::impedance_step(
        black_box(&d.b64),
        black_box(&mut d.imp64),
    ));
}

#[inline(never)]
fn region_resolved_rate_f64(d: &mut Data, _i: usize) {
    black_box(workloads::resolved_rate(black_box(&d.b64)));
}

/// `Hitl::tick_into`, as on the Cortex-M4.
#[inline(never)]
fn region_tick_f32(d: &mut Data, _i: usize) {
    workloads::tick_into(
        black_box(&d.b32),
        black_box(&mut d.st32),
        black_box(&mut d.out32),
    );
}

#[inline(never)]
fn region_tick_f64(d: &mut Data, _i: usize) {
    workloads::tick_into(
        black_box(&d.b64),
        black_box(&mut d.st64),
        black_box(&mut d.out64),
    );
}

fn main() {
    let mut args = std::env::args().skip(1);
    let first = args.next().unwrap_or_else(|| "1000".into());
    if first == "list" {
        for &(name, _) in REGIONS {
            std::println!("{name}");
        }
        return;
    }
    let n: usize = first.parse().expect("usage: count_host N [NAME...] | list");
    let names: Vec<String> = args.collect();
    let b32 = setup::<f32>().expect("f32 set-up");
    let b64 = setup::<f64>().expect("f64 set-up");
    // Results checked once, outside the counted regions.
    let out32 = workloads::tick(&b32, &mut b32.state.clone());
    let out64 = workloads::tick(&b64, &mut b64.state.clone());
    assert!(workloads::tick_is_live(&out32), "f32 tick is not live");
    let err = workloads::tick_max_diff(&out32, &out64);
    assert!(err <= 1e-3, "tick f32 vs f64: {err:e}");
    let mut d = Data {
        st32: b32.state.clone(),
        st64: b64.state.clone(),
        law64: b64.law_state.clone(),
        imp64: b64.imp_state,
        out32,
        out64,
        b32,
        b64,
    };
    for &(name, f) in REGIONS {
        if names.is_empty() || names.iter().any(|m| m == name) {
            for i in 0..n {
                d.reset();
                f(&mut d, i);
            }
        }
    }
}
