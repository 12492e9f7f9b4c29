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

/// The elbow arm as a `k` chain: joint 1 about `z0` at the base, joint 2
/// about `z1` after `Tz(d1) Rx(π/2)`, joint 3 about `z2` after `Tx(a2)`, and
/// a fixed tool frame at `Tx(a3)` — the standard DH table of
/// `ElbowDims::dh`, with the same base pose as ours.
mod kchain {
    use k::nalgebra as kna;

    /// A serial chain and its tool node (whose world transform `k`
    /// caches while computing the Jacobian).
    pub struct Elbow<T: kna::RealField> {
        pub chain: k::SerialChain<T>,
        pub tool: k::Node<T>,
    }

    pub fn elbow<T: kna::RealField + Copy + k::SubsetOf<f64>>(conv: impl Fn(f64) -> T) -> Elbow<T> {
        let (d1, a2, a3) = super::common::ELBOW;
        let z = kna::Vector3::z_axis();
        let rot = |axis: kna::Unit<kna::Vector3<T>>| k::JointType::Rotational { axis };
        let base = kna::Isometry3::new(
            kna::Vector3::new(conv(1.0), conv(0.5), conv(0.0)),
            kna::Vector3::new(conv(0.0), conv(0.0), conv(0.3)),
        );
        let j1 = k::NodeBuilder::new()
            .name("q1")
            .joint_type(rot(z))
            .origin(base)
            .into_node();
        let j2 = k::NodeBuilder::new()
            .name("q2")
            .joint_type(rot(z))
            .origin(kna::Isometry3::new(
                kna::Vector3::new(conv(0.0), conv(0.0), conv(d1)),
                kna::Vector3::new(conv(core::f64::consts::FRAC_PI_2), conv(0.0), conv(0.0)),
            ))
            .into_node();
        let j3 = k::NodeBuilder::new()
            .name("q3")
            .joint_type(rot(z))
            .translation(kna::Translation3::new(conv(a2), conv(0.0), conv(0.0)))
            .into_node();
        let tool = k::NodeBuilder::new()
            .name("tool")
            .joint_type(k::JointType::Fixed)
            .translation(kna::Translation3::new(conv(a3), conv(0.0), conv(0.0)))
            .into_node();
        k::connect![j1 => j2 => j3 => tool];
        Elbow {
            chain: k::SerialChain::from_end(&tool),
            tool,
        }
    }

    impl<T: kna::RealField + Copy + k::SubsetOf<f64>> Elbow<T> {
        /// Tool position and the 3×3 positional block of `k`'s 6×3
        /// geometric Jacobian, row-major, for joint vector `q`.
        #[inline]
        pub fn fk_jacobian(&self, q: &[T; 3]) -> ([T; 3], [[T; 3]; 3]) {
            self.chain.set_joint_positions_unchecked(q);
            let j = k::jacobian(&self.chain);
            let p = self
                .tool
                .world_transform()
                .expect("cached by jacobian")
                .translation
                .vector;
            (
                [p.x, p.y, p.z],
                core::array::from_fn(|r| core::array::from_fn(|c| j[(r, c)])),
            )
        }
    }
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
