//! Instruction count of the anthropomorphic (elbow) `Arm3::fk_jacobian`, per
//! call, under valgrind's callgrind.
//!
//! ```text
//! cargo build --release --example count_fkj
//! for f in fkj_f64 fkj_f32; do
//!   valgrind --tool=callgrind --callgrind-out-file=/tmp/cg.$f \
//!     --toggle-collect="*count_fkj*$f*" target/release/examples/count_fkj
//! done
//! ```
//!
//! Each marker function below is `#[inline(never)]` and makes exactly one
//! `fk_jacobian` call, so the "Collected" total over the `N` calls printed
//! by the program, divided by `N`, is the cost per call (call overhead and
//! result stores included). Joint values sweep `±3` rad, so the trigonometry
//! sees ordinary arguments, not one cached value.

use core::hint::black_box;

use hitl_formation::Real;
use hitl_formation::arm::{Arm3, ElbowDims, JointLimits, Kinematics};
use nalgebra::{Isometry3, Matrix3, Vector3};

/// Calls per scalar type.
const N: usize = 10_000;

#[inline(never)]
fn fkj_f64(arm: &Arm3<f64>, q: &Vector3<f64>) -> (Vector3<f64>, Matrix3<f64>) {
    arm.fk_jacobian(q)
}

#[inline(never)]
fn fkj_f32(arm: &Arm3<f32>, q: &Vector3<f32>) -> (Vector3<f32>, Matrix3<f32>) {
    arm.fk_jacobian(q)
}

fn arm<T: Real>() -> Arm3<T> {
    let r = T::of_f64;
    Arm3::try_new(
        Kinematics::Elbow(ElbowDims {
            d1: r(0.3),
            a2: r(0.4),
            a3: r(0.35),
        }),
        Isometry3::new(
            Vector3::new(r(0.5), r(-0.3), r(0.1)),
            Vector3::new(r(0.2), r(-0.4), r(0.7)),
        ),
        JointLimits::unbounded(),
    )
    .expect("valid arm")
}

/// Joint values of call `i`: three incommensurate sweeps over `±3` rad.
fn q<T: Real>(i: usize) -> Vector3<T> {
    let t = i as f64 / N as f64;
    let w = |k: f64| T::of_f64(3.0 * (2.0 * core::f64::consts::PI * k * t).sin());
    Vector3::new(w(1.0), w(2.618), w(4.236))
}

fn main() {
    let a64 = arm::<f64>();
    let a32 = arm::<f32>();
    let q64: Vec<Vector3<f64>> = (0..N).map(q).collect();
    let q32: Vec<Vector3<f32>> = (0..N).map(q).collect();
    let mut s64 = 0.0;
    for x in &q64 {
        let (p, j) = fkj_f64(black_box(&a64), black_box(x));
        s64 += p.x + j[(2, 2)];
    }
    let mut s32 = 0.0f32;
    for x in &q32 {
        let (p, j) = fkj_f32(black_box(&a32), black_box(x));
        s32 += p.x + j[(2, 2)];
    }
    println!("{N} calls per type (checksums {s64:.6} {s32:.4})");
}
