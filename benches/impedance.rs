//! Impedance law (`src/impedance/`): `update` (force, law (13)) and `step`
//! (force, `τ = Jᵀ F`, torque and torque-rate limits), `f32` and `f64`.
//!
//! ```text
//! cargo bench --bench impedance -- --warm-up-time 1 --measurement-time 2
//! ```
//!
//! Inputs cycle through [`common::POOL`] seeded samples: a slowly varying
//! position error of a few cm and master Jacobians of the elbow arm.

use hitl_workloads::seeded as common;

use core::hint::black_box;

use common::{POOL, impedance, impedance_inputs};
use criterion::{Criterion, criterion_group, criterion_main};
use hitl_formation::{Real, impedance::ImpedanceState};

fn laws<T: Real>(c: &mut Criterion, ty: &str) {
    let imp = impedance::<T>();
    let (errors, jacobians) = impedance_inputs::<T>(0x1A);
    let mut g = c.benchmark_group(format!("impedance/{ty}"));
    g.bench_function("update", |b| {
        let mut state = ImpedanceState::new();
        let mut i = 0;
        b.iter(|| {
            let e = black_box(&errors[i % POOL]);
            i += 1;
            imp.update(&mut state, e)
        })
    });
    g.bench_function("step", |b| {
        let mut state = ImpedanceState::new();
        let mut i = 0;
        b.iter(|| {
            let k = i % POOL;
            i += 1;
            imp.step(
                &mut state,
                black_box(&errors[k]),
                black_box(&jacobians[k]),
                None,
            )
        })
    });
    g.finish();
}

fn impedance_f64(c: &mut Criterion) {
    laws::<f64>(c, "f64");
}

fn impedance_f32(c: &mut Criterion) {
    laws::<f32>(c, "f32");
}

criterion_group!(benches, impedance_f64, impedance_f32);
criterion_main!(benches);
