//! Arm kinematics (`src/arm/`): FK, Jacobian and FK+J for every preset and
//! the general DH product, `f32` and `f64`; and the same FK+J through the
//! `k` crate, so the ratio is measured in one run.
//!
//! ```text
//! cargo bench --bench arm -- --warm-up-time 1 --measurement-time 2
//! ```
//!
//! Each iteration evaluates the next of [`common::POOL`] seeded joint
//! vectors (revolute joints over a full turn), so branchy trigonometry is
//! not timed on one lucky input.

use hitl_workloads::seeded as common;

use core::hint::black_box;

use common::{POOL, arms, elbow, joint_pool};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use hitl_formation::{Real, arm::Arm3};
// The elbow arm as a `k` chain, the one `cargo xtask count-peers` counts.
use hitl_peers::{k, k_elbow as kchain};
use nalgebra::Vector3;

/// Times `f` over the joint pool, one vector per iteration.
fn over_pool<T: Copy, R>(
    b: &mut criterion::Bencher<'_>,
    pool: &[Vector3<T>],
    mut f: impl FnMut(&Vector3<T>) -> R,
) {
    let mut i = 0;
    b.iter(|| {
        let q = black_box(&pool[i % POOL]);
        i += 1;
        f(q)
    });
}

fn kinematics<T: Real>(c: &mut Criterion, ty: &str) {
    let arms = arms::<T>();
    for (what, call) in [("fk", 0usize), ("jacobian", 1), ("fk_jacobian", 2)] {
        let mut g = c.benchmark_group(format!("arm/{what}/{ty}"));
        for (seed, (name, arm)) in arms.iter().enumerate() {
            let pool = joint_pool(arm, 0xA5 + seed as u64);
            g.bench_function(*name, |b| match call {
                0 => over_pool(b, &pool, |q| arm.fk(q)),
                1 => over_pool(b, &pool, |q| arm.jacobian(q)),
                _ => over_pool(b, &pool, |q| arm.fk_jacobian(q)),
            });
        }
        g.finish();
    }
}

fn arm_f64(c: &mut Criterion) {
    kinematics::<f64>(c, "f64");
}

fn arm_f32(c: &mut Criterion) {
    kinematics::<f32>(c, "f32");
}

/// Ours and `k` agree on the same joint vectors (position and positional
/// Jacobian, world frame). Panics, so the bench refuses to compare unequal
/// computations.
fn check_against_k<T: Real + k::nalgebra::RealField + k::SubsetOf<f64>>(tol: f64) {
    let ours = elbow::<T>();
    let theirs = kchain::elbow::<T>(T::of_f64);
    for q in joint_pool(&ours, 7) {
        let (p, j) = ours.fk_jacobian(&q);
        let (kp, kj) = theirs.fk_jacobian(&[q.x, q.y, q.z]);
        for r in 0..3 {
            let dp = (p[r].as_f64() - kp[r].as_f64()).abs();
            assert!(
                dp <= tol,
                "k position differs at q = {q:?}: {p:?} vs {kp:?}"
            );
            for c in 0..3 {
                let dj = (j[(r, c)].as_f64() - kj[r][c].as_f64()).abs();
                assert!(dj <= tol, "k Jacobian differs at q = {q:?}: {j} vs {kj:?}");
            }
        }
    }
}

fn versus_k<T: Real + k::nalgebra::RealField + k::SubsetOf<f64>>(
    c: &mut Criterion,
    ty: &str,
    tol: f64,
) {
    check_against_k::<T>(tol);
    let ours: Arm3<T> = elbow();
    let dh = ours.as_dh();
    let theirs = kchain::elbow::<T>(T::of_f64);
    let pool = joint_pool(&ours, 0xE1B0);
    let arrays: Vec<[T; 3]> = pool.iter().map(|q| [q.x, q.y, q.z]).collect();
    let mut g = c.benchmark_group(format!("arm/fk_jacobian_vs_k/{ty}"));
    g.bench_function(BenchmarkId::new("ours", "elbow"), |b| {
        over_pool(b, &pool, |q| ours.fk_jacobian(q))
    });
    g.bench_function(BenchmarkId::new("ours", "dh"), |b| {
        over_pool(b, &pool, |q| dh.fk_jacobian(q))
    });
    g.bench_function(BenchmarkId::new("k", "elbow"), |b| {
        let mut i = 0;
        b.iter(|| {
            let q = black_box(&arrays[i % POOL]);
            i += 1;
            theirs.fk_jacobian(q)
        })
    });
    g.finish();
}

fn arm_vs_k(c: &mut Criterion) {
    versus_k::<f64>(c, "f64", 1e-12);
    versus_k::<f32>(c, "f32", 1e-5);
}

criterion_group!(benches, arm_f64, arm_f32, arm_vs_k);
criterion_main!(benches);
