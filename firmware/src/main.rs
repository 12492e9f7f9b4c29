//! Cortex-M4F firmware image for QEMU `mps2-an386`.
//!
//! Runs each measured workload (see [`workloads`]) between a pair of marker
//! functions, checks every result against an `f64` reference computed on the
//! target (a wrong result fails the run), measures the stack high-water mark
//! of one tick by stack painting, prints `key=value` lines through
//! semihosting and exits with success or failure.
//!
//! Adding a workload to the instruction count: one `region!` line in
//! [`run`]. `scripts/count-m4.sh` finds every `mark_<name>_begin` /
//! `mark_<name>_end` pair in the ELF by itself.
//!
//! Output goes through a tiny formatter of our own rather than `core::fmt`,
//! whose precompiled code keeps panic paths that would break the
//! `panic-never` link check.

#![no_std]
#![no_main]

mod out;
mod stack;
#[allow(dead_code)]
mod workloads;

use core::hint::black_box;
use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m_rt::entry;
use cortex_m_semihosting::debug;
use hitl_formation::Real;

#[cfg(feature = "panic-never")]
use panic_never as _;
#[cfg(not(feature = "panic-never"))]
use panic_semihosting as _;

/// Written by the marker functions, so that no two have the same body (which
/// would let LLVM merge them into one address).
static MARK: AtomicU32 = AtomicU32::new(0);

/// Runs `$body` once between `mark_<name>_begin()` and `mark_<name>_end()`,
/// two `#[inline(never)]`, unmangled, otherwise empty functions whose
/// addresses `scripts/count-m4.sh` reads from the ELF. `$id` must be unique.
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
    // the last region run is `tick`, whose end marker stores 2·4 + 1.
    let last = MARK.load(Ordering::Relaxed);
    out::num("last_mark=", last);
    ok &= last == 9;
    out::line("result=", if ok { "PASS" } else { "FAIL" });
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    #[allow(clippy::empty_loop)]
    loop {}
}

/// Runs every workload once per input; `false` when a result is wrong.
fn run() -> bool {
    let mut ok = true;

    // Harness cost: the same black_box traffic as one sin_cos call, no work.
    for &a in workloads::ANGLES.iter() {
        let x = a as f32;
        let r = region!(empty, 1, black_box((black_box(x), x)));
        ok &= r.0 == x;
    }

    // One f32 sin_cos_fast per region, over all the test angles.
    for &a in workloads::ANGLES.iter() {
        let x = a as f32;
        let (s, c) = region!(sin_cos_fast, 2, black_box(black_box(x).sin_cos_fast()));
        ok &= close(s, libm::sin(a), 1e-6) && close(c, libm::cos(a), 1e-6);
    }

    // libm's sincosf, for comparison (its reduction computes in f64).
    for &a in workloads::ANGLES.iter() {
        let x = a as f32;
        let (s, c) = region!(libm_sincosf, 3, black_box(libm::sincosf(black_box(x))));
        ok &= close(s, libm::sin(a), 1e-6) && close(c, libm::cos(a), 1e-6);
    }

    // The (stand-in) HITL tick, with its stack high-water mark.
    let input = workloads::tick_input::<f32>();
    let top = stack::paint();
    let got = region!(tick, 4, black_box(workloads::tick(black_box(&input))));
    let used = stack::used(top);
    out::num("stack_tick_bytes=", used);
    out::num("stack_paint_window_bytes=", stack::WINDOW);
    ok &= used < stack::WINDOW;

    let want = workloads::tick(&workloads::tick_input::<f64>());
    let err = workloads::tick_max_diff(&got, &want);
    out::num("tick_max_err_1e9=", (err * 1e9) as u32);
    ok &= err <= 1e-5;

    #[cfg(feature = "deliberate-panic")]
    {
        // A runtime index: a bounds-check panic path the link check must see.
        let i = black_box(7usize);
        ok &= got.p[i % 4].x.finite();
    }

    ok
}

/// `|a − b| ≤ tol`, false for NaN.
fn close(a: f32, b: f64, tol: f64) -> bool {
    let d = f64::from(a) - b;
    -tol <= d && d <= tol
}
