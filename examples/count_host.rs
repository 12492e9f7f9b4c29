//! Host-side instruction counting harness for `scripts/count-host.sh`.
//!
//! `cargo run --release --example count_host -- N [NAME...]` runs each named
//! workload (all with no NAME; `list` prints the names) `N` times, each call
//! inside its own `#[inline(never)]` function `region_<name>`. The script
//! runs it under `valgrind --tool=callgrind --toggle-collect=...region_<name>`
//! (so only that function and what it calls is counted) and divides by `N`.
//!
//! The workloads are the firmware's (`firmware/src/workloads.rs`), so the
//! host and the Cortex-M4 measure the same code on the same data.
//!
//! Adding a workload: one `region_<name>` function below (inputs prepared
//! once in [`Data`], outside the counted region) and one line in `REGIONS`.
//! Nothing changes in the script.

use core::hint::black_box;

#[path = "../firmware/src/workloads.rs"]
#[allow(dead_code)]
mod workloads;

use hitl_formation::Real;
use workloads::{ANGLES, TickInput, tick, tick_input};

/// Inputs, built once before any region runs.
struct Data {
    tick_f32: TickInput<f32>,
    tick_f64: TickInput<f64>,
}

/// Every measured region: name (as printed) and the function holding it.
/// `i` varies the input from call to call.
type Region = fn(&Data, usize);
const REGIONS: &[(&str, Region)] = &[
    ("empty", region_empty),
    ("sin_cos_fast_f32", region_sin_cos_fast_f32),
    ("libm_sincosf", region_libm_sincosf),
    ("sin_cos_fast_f64", region_sin_cos_fast_f64),
    ("tick_f32", region_tick_f32),
    ("tick_f64", region_tick_f64),
];

/// Harness cost alone: the same black_box traffic as one trig call.
#[inline(never)]
fn region_empty(_d: &Data, i: usize) {
    let x = ANGLES[i % ANGLES.len()] as f32;
    black_box((black_box(x), x));
}

#[inline(never)]
fn region_sin_cos_fast_f32(_d: &Data, i: usize) {
    let x = ANGLES[i % ANGLES.len()] as f32;
    black_box(black_box(x).sin_cos_fast());
}

#[inline(never)]
fn region_libm_sincosf(_d: &Data, i: usize) {
    let x = ANGLES[i % ANGLES.len()] as f32;
    black_box(libm::sincosf(black_box(x)));
}

#[inline(never)]
fn region_sin_cos_fast_f64(_d: &Data, i: usize) {
    let x = ANGLES[i % ANGLES.len()];
    black_box(black_box(x).sin_cos_fast());
}

#[inline(never)]
fn region_tick_f32(d: &Data, _i: usize) {
    black_box(tick(black_box(&d.tick_f32)));
}

#[inline(never)]
fn region_tick_f64(d: &Data, _i: usize) {
    black_box(tick(black_box(&d.tick_f64)));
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
    let d = Data {
        tick_f32: tick_input::<f32>(),
        tick_f64: tick_input::<f64>(),
    };
    // Results checked once, outside the counted regions.
    let err = workloads::tick_max_diff(&tick(&d.tick_f32), &tick(&d.tick_f64));
    assert!(err <= 1e-5, "tick f32 vs f64: {err:e}");
    for &(name, f) in REGIONS {
        if names.is_empty() || names.iter().any(|m| m == name) {
            for i in 0..n {
                f(&d, i);
            }
        }
    }
}
