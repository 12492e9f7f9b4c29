//! Criterion bench of the full HITL tick: the paper's loop (master + two
//! follower elbow arms, law (9) with a filtered `ė` on 3 edges, impedance
//! (13) and `JᵀF`, two resolved-rate solves), `f32` and `f64`.
//!
//! The loop, its primed state and the tick's inputs are the firmware's
//! (the `hitl-workloads` crate), so this times the same
//! tick that `cargo xtask count-m4` counts on the Cortex-M4 and
//! `cargo xtask count-host` counts on the host. Every iteration starts from
//! the same primed state (restored outside the timed call), so every
//! iteration runs the same tick.
//!
//! `cargo bench --bench hitl -- --warm-up-time 1 --measurement-time 2`

use core::hint::black_box;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use hitl_formation::Real;

use hitl_workloads as workloads;

fn tick<T: Real>(c: &mut Criterion, ty: &str) {
    let b = workloads::setup::<T>().expect("the firmware's loop builds and primes");
    let mut out = workloads::tick(&b, &mut b.state.clone());
    let mut g = c.benchmark_group(format!("hitl/{ty}"));
    // `Hitl::tick_into`: the output written in place, as firmware runs it.
    g.bench_function("tick_into", |bch| {
        bch.iter_batched_ref(
            || b.state.clone(),
            |st| workloads::tick_into(black_box(&b), st, black_box(&mut out)),
            BatchSize::SmallInput,
        )
    });
    // `Hitl::tick`: the output returned by value.
    g.bench_function("tick", |bch| {
        bch.iter_batched_ref(
            || b.state.clone(),
            |st| black_box(workloads::tick(black_box(&b), st)),
            BatchSize::SmallInput,
        )
    });
    g.finish();
}

fn benches(c: &mut Criterion) {
    tick::<f64>(c, "f64");
    tick::<f32>(c, "f32");
}

criterion_group!(hitl, benches);
criterion_main!(hitl);
