//! The measured workloads, shared by the firmware image (`firmware/src/main.rs`,
//! counted under QEMU by `scripts/count-m4.sh`) and the host counter
//! (`examples/count_host.rs`, counted under callgrind by
//! `scripts/count-host.sh`), so both measure the same code on the same data.
//!
//! Only `core`, `nalgebra` and `hitl_formation` may be used here.
//!
//! **[`tick`] is a stand-in** for the HITL tick (master + 2 followers), which
//! does not exist yet: it has the tick's shape — trigonometry of 9 joint
//! angles, three 3×3 kinematic Jacobians, `Jᵀ F` for three arms — built from
//! what the library has today. When the real tick lands, replace the body of
//! [`tick`] (and [`TickInput`]/[`TickOutput`]) with a call to it.

use hitl_formation::Real;
use nalgebra::{Matrix3, Vector3};

/// Joint angles (rad) used by the per-call trig workloads: a spread over the
/// joint range `[-4π, 4π]`, all four quadrants.
pub const ANGLES: [f64; 16] = [
    0.0, 0.3, -0.7, 1.2, -1.9, 2.6, -3.1, 3.9, -4.4, 5.3, -6.0, 7.1, -8.2, 9.4, -10.8, 12.2,
];

/// Inputs of the stand-in tick: three 3-joint arms (master, two followers).
#[derive(Clone, Copy, Debug)]
pub struct TickInput<T> {
    /// Joint angles `q[arm][joint]` (rad).
    pub q: [[T; 3]; 3],
    /// Cartesian force on each end effector (N).
    pub f: [Vector3<T>; 3],
    /// Link lengths `a2`, `a3` of the anthropomorphic arm (m).
    pub links: [T; 2],
}

/// Outputs of the stand-in tick.
#[derive(Clone, Copy, Debug)]
pub struct TickOutput<T> {
    /// End-effector positions (m).
    pub p: [Vector3<T>; 3],
    /// Joint torques `τ = Jᵀ F` (N·m).
    pub tau: [Vector3<T>; 3],
}

/// Realistic tick data: joint angles in a working pose, forces of a few N.
pub fn tick_input<T: Real>() -> TickInput<T> {
    let c = T::of_f64;
    TickInput {
        q: [
            [c(0.35), c(0.80), c(-1.20)],
            [c(-0.52), c(0.65), c(-0.95)],
            [c(1.10), c(1.05), c(-1.60)],
        ],
        f: [
            Vector3::new(c(1.5), c(-0.4), c(2.0)),
            Vector3::new(c(-0.8), c(0.9), c(-1.1)),
            Vector3::new(c(0.2), c(1.7), c(0.6)),
        ],
        links: [c(0.30), c(0.25)],
    }
}

/// STAND-IN for the HITL tick: for each of the 3 arms, `sin_cos_fast` of its
/// 3 joint angles, the position and the 3×3 Jacobian of an anthropomorphic
/// arm (base yaw, shoulder and elbow pitch), and `τ = Jᵀ F`.
#[inline(never)]
pub fn tick<T: Real>(inp: &TickInput<T>) -> TickOutput<T> {
    let [a2, a3] = inp.links;
    let mut out = TickOutput {
        p: [Vector3::zeros(); 3],
        tau: [Vector3::zeros(); 3],
    };
    for ((q, f), (p, tau)) in inp
        .q
        .iter()
        .zip(inp.f.iter())
        .zip(out.p.iter_mut().zip(out.tau.iter_mut()))
    {
        let (s1, c1) = q[0].sin_cos_fast();
        let (s2, c2) = q[1].sin_cos_fast();
        let (s3, c3) = q[2].sin_cos_fast();
        let s23 = s2 * c3 + c2 * s3;
        let c23 = c2 * c3 - s2 * s3;
        let r = a2 * c2 + a3 * c23; // horizontal reach
        let h = a2 * s2 + a3 * s23; // height
        *p = Vector3::new(c1 * r, s1 * r, h);
        #[rustfmt::skip]
        let j = Matrix3::new(
            -s1 * r, -c1 * h, -c1 * a3 * s23,
             c1 * r, -s1 * h, -s1 * a3 * s23,
             T::zero(),     r,       a3 * c23,
        );
        *tau = j.tr_mul(f);
    }
    out
}

/// Largest absolute difference between two tick outputs, in `f64`.
pub fn tick_max_diff<A: Real, B: Real>(a: &TickOutput<A>, b: &TickOutput<B>) -> f64 {
    let mut worst = 0.0f64;
    for (va, vb) in
        a.p.iter()
            .chain(a.tau.iter())
            .zip(b.p.iter().chain(b.tau.iter()))
    {
        for (x, y) in va.iter().zip(vb.iter()) {
            let d = x.as_f64() - y.as_f64();
            let d = if d < 0.0 { -d } else { d };
            // NaN compares false: make it the worst.
            worst = if d <= worst {
                worst
            } else if d > worst {
                d
            } else {
                f64::INFINITY
            };
        }
    }
    worst
}
