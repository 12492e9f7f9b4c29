//! Cortex-M4F firmware image for QEMU `mps2-an386`.
//!
//! Runs each measured workload (see [`workloads`]) between a pair of marker
//! functions, checks every result against an `f64` reference computed on the
//! target (a wrong result fails the run), measures the stack high-water mark
//! of one tick by stack painting, prints `key=value` lines through
//! semihosting and exits with success or failure.
//!
//! Adding a workload to the instruction count: one `region!` line in
//! [`run`]. `cargo xtask count-m4` finds every `mark_<name>_begin` /
//! `mark_<name>_end` pair in the ELF by itself.
//!
//! Output goes through a tiny formatter of our own rather than `core::fmt`,
//! whose precompiled code keeps panic paths that would break the
//! `panic-never` link check.

#![no_std]
#![no_main]

mod out;
mod stack;

use hitl_workloads as workloads;

use core::hint::black_box;
use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m_rt::entry;
use cortex_m_semihosting::debug;
use hitl_formation::Real;
use hitl_formation::math::{sin_cos, sqrt};

#[cfg(feature = "panic-never")]
use panic_never as _;
#[cfg(not(feature = "panic-never"))]
use panic_semihosting as _;

/// Written by the marker functions, so that no two have the same body (which
/// would let LLVM merge them into one address).
static MARK: AtomicU32 = AtomicU32::new(0);

/// Runs `$body` once between `mark_<name>_begin()` and `mark_<name>_end()`,
/// two `#[inline(never)]`, unmangled, otherwise empty functions whose
/// addresses `cargo xtask count-m4` reads from the ELF. `$id` must be unique.
macro_rules! region {
    ($name:ident, $id:expr, $body:expr) => {{
        paste_markers!($name, $id);
        begin();
        let r = $body;
        end();
        r
    }};
}

/// Defines the two marker functions of a region (inside the block of the
/// `region!` that uses them).
macro_rules! paste_markers {
    ($name:ident, $id:expr) => {
        #[unsafe(export_name = concat!("mark_", stringify!($name), "_begin"))]
        #[inline(never)]
        extern "C" fn begin() {
            MARK.store(2 * $id, Ordering::Relaxed);
        }
        #[unsafe(export_name = concat!("mark_", stringify!($name), "_end"))]
        #[inline(never)]
        extern "C" fn end() {
            MARK.store(2 * $id + 1, Ordering::Relaxed);
        }
    };
}

#[entry]
fn main() -> ! {
    let mut ok = run();
    // Reading MARK keeps the markers' stores (and so their distinct bodies):
    // the last region run is `tick`, whose end marker stores 2·LAST_ID + 1.
    let last = MARK.load(Ordering::Relaxed);
    out::num("last_mark=", last);
    ok &= last == 2 * LAST_ID + 1;
    out::line("result=", if ok { "PASS" } else { "FAIL" });
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    #[allow(clippy::empty_loop)]
    loop {}
}

/// The id of the last region run (`tick`).
const LAST_ID: u32 = 9;

/// Runs every workload once per input; `false` when a result is wrong.
fn run() -> bool {
    let mut ok = true;

    // Harness cost: the same black_box traffic as one sin_cos call, no work.
    for &a in workloads::ANGLES.iter() {
        let x = a as f32;
        let r = region!(empty, 1, black_box((black_box(x), x)));
        ok &= r.0 == x;
    }

    // One f32 `math::sin_cos` per region, over all the test angles.
    for &a in workloads::ANGLES.iter() {
        let x = a as f32;
        let (s, c) = region!(sin_cos, 2, black_box(sin_cos(black_box(x))));
        ok &= trig_ok(s, c, a);
    }

    // libm's sincosf, for comparison (its reduction computes in f64).
    #[cfg(not(feature = "f32-only"))]
    for &a in workloads::ANGLES.iter() {
        let x = a as f32;
        let (s, c) = region!(libm_sincosf, 3, black_box(libm::sincosf(black_box(x))));
        ok &= trig_ok(s, c, a);
    }

    // One f32 square root per region: the library's `math::sqrt`, then
    // libm's `sqrtf` (what nalgebra's `sqrt`/`norm` call without std).
    for &a in workloads::ANGLES.iter() {
        let x = (a * a + 0.01) as f32;
        let s = region!(sqrt, 11, black_box(sqrt(black_box(x))));
        ok &= sqrt_ok(s, x);
    }
    #[cfg(not(feature = "f32-only"))]
    for &a in workloads::ANGLES.iter() {
        let x = (a * a + 0.01) as f32;
        let s = region!(libm_sqrtf, 12, black_box(libm::sqrtf(black_box(x))));
        ok &= sqrt_ok(s, x);
    }

    // The paper's loop, built and primed once (not measured).
    let Some(b) = workloads::setup::<f32>() else {
        out::line("setup=", "FAIL");
        return false;
    };
    #[cfg(not(feature = "f32-only"))]
    let Some(r) = workloads::setup::<f64>() else {
        out::line("setup_f64=", "FAIL");
        return false;
    };

    // The pieces of the tick, each on the measured tick's data.
    let (p, j) = region!(
        fk_j_elbow,
        4,
        black_box(workloads::fk_jacobian_elbow(black_box(&b)))
    );
    ok &= finite(p.iter().chain(j.iter()));
    #[cfg(not(feature = "f32-only"))]
    {
        let (pr, jr) = workloads::fk_jacobian_elbow(&r);
        ok &= check(
            "fk_j_elbow",
            p.iter().chain(j.iter()),
            pr.iter().chain(jr.iter()),
            1e-6,
        );
    }

    let (p, j) = region!(
        fk_j_arm,
        5,
        black_box(workloads::fk_jacobian_arm(black_box(&b)))
    );
    ok &= finite(p.iter().chain(j.iter()));
    #[cfg(not(feature = "f32-only"))]
    {
        let (pr, jr) = workloads::fk_jacobian_arm(&r);
        ok &= check(
            "fk_j_arm",
            p.iter().chain(j.iter()),
            pr.iter().chain(jr.iter()),
            1e-6,
        );
    }

    let mut st = b.law_state.clone();
    let u = region!(
        law_inputs,
        6,
        black_box(workloads::law_inputs(black_box(&b), black_box(&mut st)))
    );
    ok &= finite(u.iter().flat_map(|v| v.iter()));
    #[cfg(not(feature = "f32-only"))]
    {
        let ur = workloads::law_inputs(&r, &mut r.law_state.clone());
        ok &= check(
            "law_inputs",
            u.iter().flat_map(|v| v.iter()),
            ur.iter().flat_map(|v| v.iter()),
            1e-4,
        );
    }

    let mut st = b.imp_state;
    let imp = region!(
        impedance_step,
        7,
        black_box(workloads::impedance_step(black_box(&b), black_box(&mut st)))
    );
    ok &= imp.status.fault.is_none() && finite(imp.force.iter().chain(imp.torque.iter()));
    #[cfg(not(feature = "f32-only"))]
    {
        let ir = workloads::impedance_step(&r, &mut r.imp_state.clone());
        ok &= check(
            "impedance_step",
            imp.force.iter().chain(imp.torque.iter()),
            ir.force.iter().chain(ir.torque.iter()),
            1e-3,
        );
    }

    let qd = region!(
        resolved_rate,
        8,
        black_box(workloads::resolved_rate(black_box(&b)))
    );
    ok &= finite(qd.iter());
    #[cfg(not(feature = "f32-only"))]
    {
        let qr = workloads::resolved_rate(&r);
        ok &= check("resolved_rate", qd.iter(), qr.iter(), 1e-4);
    }

    // The whole HITL tick, with its stack high-water mark.
    // `Hitl::tick`, the output returned by value (and so copied).
    let mut st = b.state.clone();
    let by_value = region!(
        tick_by_value,
        10,
        black_box(workloads::tick(black_box(&b), black_box(&mut st)))
    );

    // `Hitl::tick_into`, the output written in place: the tick firmware
    // runs. (`got` starts as a copy of the by-value output.)
    let mut got = by_value;
    let mut st = b.state.clone();
    let top = stack::paint();
    region!(
        tick,
        LAST_ID,
        workloads::tick_into(black_box(&b), black_box(&mut st), black_box(&mut got))
    );
    let used = stack::used(top);
    out::num("stack_tick_bytes=", used);
    out::num("stack_paint_window_bytes=", stack::WINDOW);
    ok &= used < stack::WINDOW;
    // Magnitudes of the measured tick's outputs (to show they are not trivial).
    out::num(
        "tick_force_uN=",
        (sqrt(got.force.norm_squared()) * 1e6) as u32,
    );
    out::num(
        "tick_rate1_urad_s=",
        (sqrt(got.follower_rates[1].norm_squared()) * 1e6) as u32,
    );
    out::num(
        "tick_rate2_urad_s=",
        (sqrt(got.follower_rates[2].norm_squared()) * 1e6) as u32,
    );
    out::num(
        "tick_ref_offset_um=",
        (sqrt((got.reference - got.positions[0]).norm_squared()) * 1e6) as u32,
    );
    let live = workloads::tick_is_live(&got);
    out::line("tick_live=", if live { "yes" } else { "NO" });
    ok &= live;
    #[cfg(not(feature = "f32-only"))]
    {
        let want = workloads::tick(&r, &mut r.state.clone());
        let err = workloads::tick_max_diff(&got, &want);
        ok &= workloads::tick_max_diff(&by_value, &want) <= 1e-3;
        out::num("tick_max_err_1e9=", to_u32(err * 1e9));
        ok &= err <= 1e-3;
    }

    #[cfg(feature = "deliberate-panic")]
    {
        // A runtime index: a bounds-check panic path the link check must see.
        let i = black_box(7usize);
        ok &= got.positions[i % 4].x.finite();
    }

    ok
}

/// Every value finite.
fn finite<'a>(v: impl IntoIterator<Item = &'a f32>) -> bool {
    v.into_iter().all(|x| x.finite())
}

/// Prints `<name>_max_err_1e9=` and compares with `tol`.
#[cfg(not(feature = "f32-only"))]
fn check<'a>(
    name: &str,
    got: impl IntoIterator<Item = &'a f32>,
    want: impl IntoIterator<Item = &'a f64>,
    tol: f64,
) -> bool {
    let err = workloads::max_diff(got, want);
    out::prefixed_num(name, "_max_err_1e9=", to_u32(err * 1e9));
    err <= tol
}

/// Saturating `f64 → u32` (NaN gives `u32::MAX`).
#[cfg(not(feature = "f32-only"))]
fn to_u32(x: f64) -> u32 {
    if (0.0..4e9).contains(&x) {
        x as u32
    } else {
        u32::MAX
    }
}

/// `sin_cos` result against `f64` (or, in the `f32-only` image, the
/// Pythagorean identity alone).
fn trig_ok(s: f32, c: f32, a: f64) -> bool {
    #[cfg(not(feature = "f32-only"))]
    {
        close(s, libm::sin(a), 1e-6) && close(c, libm::cos(a), 1e-6)
    }
    #[cfg(feature = "f32-only")]
    {
        let _ = a;
        (-1e-6..=1e-6).contains(&(s * s + c * c - 1.0))
    }
}

/// `s ≈ √x` to 1 part in 10⁶ (checked through `s² ≈ x` in `f32`).
fn sqrt_ok(s: f32, x: f32) -> bool {
    (-1e-6 * x..=1e-6 * x).contains(&(s * s - x))
}

/// `|a − b| ≤ tol`, false for NaN.
#[cfg(not(feature = "f32-only"))]
fn close(a: f32, b: f64, tol: f64) -> bool {
    let d = f64::from(a) - b;
    -tol <= d && d <= tol
}
