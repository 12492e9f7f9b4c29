//! The exported functions. Each is a thin `_f32`/`_f64` pair over one
//! generic body: cbindgen reads the pairs, and the bodies check every
//! pointer and length before any use.
//!
//! **Contract of every pointer argument:** null, or aligned and valid for
//! what the function reads or writes there, not written by anything else
//! during the call; storage passed to an init is not in use by anything
//! else while the handle lives there. Null pointers (except where a
//! parameter says it may be null), misaligned pointers, short storage and
//! out-of-range counts are refused with a status; nothing else is assumed.

use core::ffi::{c_char, c_void};

use hitl_formation::Real;

use crate::arm::hitl_arm;
use crate::law::hitl_law;
use crate::run::hitl_loop;
use crate::run::{hitl_input, hitl_output};
use crate::status::{Failure, hitl_error_detail, hitl_status};
use crate::storage::{Handle, get, get_mut, place, slice, slice_mut};
use crate::{hitl_arm_config, hitl_config, hitl_formation_config, hitl_law_config};

/// The status of `r`, with its detail written to `detail` when that is not
/// null (and aligned).
///
/// # Safety
/// `detail` as in the module's contract.
unsafe fn finish(r: Result<(), Failure>, detail: *mut hitl_error_detail) -> hitl_status {
    let status = r.err().map_or(hitl_status::HITL_OK, |f| f.status);
    // SAFETY: the module's contract for `detail`.
    if let Ok(d) = unsafe { get_mut(detail, c"detail") } {
        *d = r
            .err()
            .unwrap_or(Failure::bare(hitl_status::HITL_OK))
            .detail();
    }
    status
}

/// Builds a handle with `make` into `storage` and stores its address in
/// `out`.
///
/// # Safety
/// The module's contract.
unsafe fn init<H: Handle>(
    storage: *mut c_void,
    len: usize,
    out: *mut *mut H,
    detail: *mut hitl_error_detail,
    make: impl FnOnce() -> Result<H, Failure>,
) -> hitl_status {
    let r = (|| -> Result<(), Failure> {
        // SAFETY: the module's contract for `out` and `storage`.
        let out = unsafe { get_mut(out, c"out") }?;
        // SAFETY: as above.
        let handle = unsafe { place(storage, len, make) }?;
        *out = handle;
        Ok(())
    })();
    // SAFETY: the module's contract for `detail`.
    unsafe { finish(r, detail) }
}

/// # Safety
/// The module's contract.
unsafe fn loop_init<T: Real>(
    storage: *mut c_void,
    len: usize,
    cfg: *const hitl_config<T>,
    out: *mut *mut hitl_loop<T>,
    detail: *mut hitl_error_detail,
) -> hitl_status
where
    hitl_loop<T>: Handle,
{
    // SAFETY: the module's contract for `cfg`.
    let cfg = unsafe { get(cfg, c"cfg") };
    // SAFETY: the module's contract.
    unsafe { init(storage, len, out, detail, || hitl_loop::new(cfg?)) }
}

/// # Safety
/// The module's contract.
unsafe fn loop_tick<T: Real>(
    lp: *mut hitl_loop<T>,
    input: *const hitl_input<T>,
    output: *mut hitl_output<T>,
) -> hitl_status {
    let r = (|| -> Result<(), Failure> {
        // SAFETY: the module's contract for the three pointers.
        let (lp, input, output) = unsafe {
            (
                get_mut(lp, c"loop")?,
                get(input, c"input")?,
                get_mut(output, c"output")?,
            )
        };
        lp.tick(input, output)
    })();
    r.err().map_or(hitl_status::HITL_OK, |f| f.status)
}

/// # Safety
/// The module's contract.
unsafe fn loop_reset<T: Real>(lp: *mut hitl_loop<T>) -> hitl_status {
    // SAFETY: the module's contract for `lp`.
    match unsafe { get_mut(lp, c"loop") } {
        Ok(lp) => {
            lp.reset();
            hitl_status::HITL_OK
        }
        Err(f) => f.status,
    }
}

/// # Safety
/// The module's contract.
unsafe fn arm_init<T: Real>(
    storage: *mut c_void,
    len: usize,
    cfg: *const hitl_arm_config<T>,
    out: *mut *mut hitl_arm<T>,
    detail: *mut hitl_error_detail,
) -> hitl_status
where
    hitl_arm<T>: Handle,
{
    // SAFETY: the module's contract for `cfg`.
    let cfg = unsafe { get(cfg, c"cfg") };
    // SAFETY: the module's contract.
    unsafe { init(storage, len, out, detail, || hitl_arm::new(cfg?)) }
}

/// # Safety
/// The module's contract; `q` and `p` hold 3 values, `j` 9.
unsafe fn arm_fk_jacobian<T: Real>(
    arm: *const hitl_arm<T>,
    q: *const T,
    p: *mut T,
    j: *mut T,
) -> hitl_status {
    let r = (|| -> Result<(), Failure> {
        // SAFETY: the module's contract for the four pointers.
        let (arm, q, p, j) = unsafe {
            (
                get(arm, c"arm")?,
                get(q.cast::<[T; 3]>(), c"q")?,
                get_mut(p.cast::<[T; 3]>(), c"p")?,
                get_mut(j.cast::<[T; 9]>(), c"j")?,
            )
        };
        arm.fk_jacobian(q, p, j);
        Ok(())
    })();
    r.err().map_or(hitl_status::HITL_OK, |f| f.status)
}

/// # Safety
/// The module's contract.
unsafe fn law_init<T: Real>(
    storage: *mut c_void,
    len: usize,
    formation: *const hitl_formation_config<T>,
    law: *const hitl_law_config<T>,
    out: *mut *mut hitl_law<T>,
    detail: *mut hitl_error_detail,
) -> hitl_status
where
    hitl_law<T>: Handle,
{
    // SAFETY: the module's contract for `formation` and `law`.
    let (formation, law) = unsafe { (get(formation, c"formation"), get(law, c"law")) };
    // SAFETY: the module's contract.
    unsafe {
        init(storage, len, out, detail, || {
            hitl_law::new(formation?, law?)
        })
    }
}

/// # Safety
/// The module's contract; `positions`, `velocities` (may be null) and `u`
/// hold `3 n` values.
unsafe fn law_compute<T: Real>(
    law: *mut hitl_law<T>,
    positions: *const T,
    velocities: *const T,
    n: usize,
    u: *mut T,
    detail: *mut hitl_error_detail,
) -> hitl_status {
    let r = (|| -> Result<(), Failure> {
        let len = n
            .checked_mul(3)
            .ok_or(Failure::new(hitl_status::HITL_ERR_LENGTH, c"n"))?;
        // SAFETY: the module's contract for the pointers, `3 n` values each.
        let (law, x, u) = unsafe {
            (
                get_mut(law, c"law")?,
                slice(positions, len, c"positions")?,
                slice_mut(u, len, c"u")?,
            )
        };
        let v = if velocities.is_null() {
            None
        } else {
            // SAFETY: as above.
            Some(unsafe { slice(velocities, len, c"velocities") }?)
        };
        law.compute(x, v, u)
    })();
    // SAFETY: the module's contract for `detail`.
    unsafe { finish(r, detail) }
}

/// # Safety
/// The module's contract.
unsafe fn law_reset<T: Real>(law: *mut hitl_law<T>) -> hitl_status {
    // SAFETY: the module's contract for `law`.
    match unsafe { get_mut(law, c"law") } {
        Ok(law) => {
            law.reset();
            hitl_status::HITL_OK
        }
        Err(f) => f.status,
    }
}

/// A static, NUL-terminated message for a `hitl_status` value (any value:
/// an unknown one has its own message). Never null.
#[unsafe(no_mangle)]
pub extern "C" fn hitl_error_message(status: u32) -> *const c_char {
    match hitl_status::from_code(status) {
        Some(s) => s.message().as_ptr(),
        None => c"unknown status".as_ptr(),
    }
}

/// A static, NUL-terminated message for a `HITL_FAULT_*` value (any value).
/// Never null.
#[unsafe(no_mangle)]
pub extern "C" fn hitl_fault_message(fault: u32) -> *const c_char {
    crate::run::fault_message(fault).as_ptr()
}

/// Validates `cfg` and writes its HITL loop into `storage` (`len` bytes, at
/// least `HITL_LOOP_F64_SIZE`, aligned to `HITL_LOOP_F64_ALIGN`); on
/// `HITL_OK`, `*out` is the loop (at `storage`). `detail` may be null;
/// otherwise it says what was refused. The loop owns nothing: there is no
/// drop, and the storage may be re-initialised or reused at any time.
///
/// # Safety
/// The pointer contract (the crate docs, and the top of the header).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hitl_loop_init_f64(
    storage: *mut c_void,
    len: usize,
    cfg: *const hitl_config<f64>,
    out: *mut *mut hitl_loop<f64>,
    detail: *mut hitl_error_detail,
) -> hitl_status {
    // SAFETY: this function's contract is the body's.
    unsafe { loop_init(storage, len, cfg, out, detail) }
}

/// As `hitl_loop_init_f64`, in `float` (`HITL_LOOP_F32_SIZE`, `_ALIGN`).
///
/// # Safety
/// The pointer contract (the crate docs, and the top of the header).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hitl_loop_init_f32(
    storage: *mut c_void,
    len: usize,
    cfg: *const hitl_config<f32>,
    out: *mut *mut hitl_loop<f32>,
    detail: *mut hitl_error_detail,
) -> hitl_status {
    // SAFETY: this function's contract is the body's.
    unsafe { loop_init(storage, len, cfg, out, detail) }
}

/// One tick: the readings `input` in, the commands and diagnostics into
/// `output` (every field written). Bad readings do not fail the call: they
/// are in `output->flags`, with the safe output on a fault. Fails only on a
/// null or misaligned pointer or `input->follower_count > HITL_MAX_FOLLOWERS`
/// (`output` then untouched). Allocates nothing, cannot panic.
///
/// # Safety
/// The pointer contract (the crate docs, and the top of the header).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hitl_loop_tick_f64(
    lp: *mut hitl_loop<f64>,
    input: *const hitl_input<f64>,
    output: *mut hitl_output<f64>,
) -> hitl_status {
    // SAFETY: this function's contract is the body's.
    unsafe { loop_tick(lp, input, output) }
}

/// As `hitl_loop_tick_f64`, in `float`.
///
/// # Safety
/// The pointer contract (the crate docs, and the top of the header).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hitl_loop_tick_f32(
    lp: *mut hitl_loop<f32>,
    input: *const hitl_input<f32>,
    output: *mut hitl_output<f32>,
) -> hitl_status {
    // SAFETY: this function's contract is the body's.
    unsafe { loop_tick(lp, input, output) }
}

/// Restarts the loop's state (filters, reference, reading memory) as after
/// init; the next tick syncs the reference to the hand.
///
/// # Safety
/// The pointer contract (the crate docs, and the top of the header).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hitl_loop_reset_f64(lp: *mut hitl_loop<f64>) -> hitl_status {
    // SAFETY: this function's contract is the body's.
    unsafe { loop_reset(lp) }
}

/// As `hitl_loop_reset_f64`, in `float`.
///
/// # Safety
/// The pointer contract (the crate docs, and the top of the header).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hitl_loop_reset_f32(lp: *mut hitl_loop<f32>) -> hitl_status {
    // SAFETY: this function's contract is the body's.
    unsafe { loop_reset(lp) }
}

/// Validates `cfg` and writes its arm into `storage` (`len` bytes, at least
/// `HITL_ARM_F64_SIZE`, aligned to `HITL_ARM_F64_ALIGN`); on `HITL_OK`,
/// `*out` is the arm. `detail` may be null.
///
/// # Safety
/// The pointer contract (the crate docs, and the top of the header).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hitl_arm_init_f64(
    storage: *mut c_void,
    len: usize,
    cfg: *const hitl_arm_config<f64>,
    out: *mut *mut hitl_arm<f64>,
    detail: *mut hitl_error_detail,
) -> hitl_status {
    // SAFETY: this function's contract is the body's.
    unsafe { arm_init(storage, len, cfg, out, detail) }
}

/// As `hitl_arm_init_f64`, in `float` (`HITL_ARM_F32_SIZE`, `_ALIGN`).
///
/// # Safety
/// The pointer contract (the crate docs, and the top of the header).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hitl_arm_init_f32(
    storage: *mut c_void,
    len: usize,
    cfg: *const hitl_arm_config<f32>,
    out: *mut *mut hitl_arm<f32>,
    detail: *mut hitl_error_detail,
) -> hitl_status {
    // SAFETY: this function's contract is the body's.
    unsafe { arm_init(storage, len, cfg, out, detail) }
}

/// Forward kinematics and Jacobian at the joint positions `q` (3 values, rad
/// or m): the tool position `p` (3 values, m, world frame) and `J = ∂p/∂q`
/// into `j` (9 values, row-major: `J[r][c]` at `j[3 r + c]`). Allocates
/// nothing, cannot panic.
///
/// # Safety
/// The pointer contract (the crate docs, and the top of the header).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hitl_arm_fk_jacobian_f64(
    arm: *const hitl_arm<f64>,
    q: *const f64,
    p: *mut f64,
    j: *mut f64,
) -> hitl_status {
    // SAFETY: this function's contract is the body's.
    unsafe { arm_fk_jacobian(arm, q, p, j) }
}

/// As `hitl_arm_fk_jacobian_f64`, in `float`.
///
/// # Safety
/// The pointer contract (the crate docs, and the top of the header).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hitl_arm_fk_jacobian_f32(
    arm: *const hitl_arm<f32>,
    q: *const f32,
    p: *mut f32,
    j: *mut f32,
) -> hitl_status {
    // SAFETY: this function's contract is the body's.
    unsafe { arm_fk_jacobian(arm, q, p, j) }
}

/// Validates the formation and the law (6) or (9) on it and writes the law,
/// with its state, into `storage` (`len` bytes, at least `HITL_LAW_F64_SIZE`,
/// aligned to `HITL_LAW_F64_ALIGN`); on `HITL_OK`, `*out` is the law.
/// `detail` may be null.
///
/// # Safety
/// The pointer contract (the crate docs, and the top of the header).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hitl_law_init_f64(
    storage: *mut c_void,
    len: usize,
    formation: *const hitl_formation_config<f64>,
    law: *const hitl_law_config<f64>,
    out: *mut *mut hitl_law<f64>,
    detail: *mut hitl_error_detail,
) -> hitl_status {
    // SAFETY: this function's contract is the body's.
    unsafe { law_init(storage, len, formation, law, out, detail) }
}

/// As `hitl_law_init_f64`, in `float` (`HITL_LAW_F32_SIZE`, `_ALIGN`).
///
/// # Safety
/// The pointer contract (the crate docs, and the top of the header).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hitl_law_init_f32(
    storage: *mut c_void,
    len: usize,
    formation: *const hitl_formation_config<f32>,
    law: *const hitl_law_config<f32>,
    out: *mut *mut hitl_law<f32>,
    detail: *mut hitl_error_detail,
) -> hitl_status {
    // SAFETY: this function's contract is the body's.
    unsafe { law_init(storage, len, formation, law, out, detail) }
}

/// The law's inputs `u_i` (m/s) for the `n` agents at `positions` (m), agent
/// `i` at `3 i` of each array (`3 n` values): law (6) `u_i = −Σ_j δ_k e_k
/// z_ij`, law (9) `u_i = −Σ_j (δ_k e_k + η_k ė_k) z_ij` with `e_k = |z_k|² −
/// d_k²` and `z_ij = x_i − x_j`; leaders get 0. `velocities` (m/s) may be
/// null unless law (9) measures `ė` (`HITL_RATE_MEASURED`); a filtered `ė`
/// advances the law's filter once per call. Refusals of the input (a wrong
/// `n`, non-finite values) are `HITL_ERR_LAW`, with `detail` (may be null).
/// Allocates nothing, cannot panic.
///
/// # Safety
/// The pointer contract (the crate docs, and the top of the header).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hitl_law_compute_f64(
    law: *mut hitl_law<f64>,
    positions: *const f64,
    velocities: *const f64,
    n: usize,
    u: *mut f64,
    detail: *mut hitl_error_detail,
) -> hitl_status {
    // SAFETY: this function's contract is the body's.
    unsafe { law_compute(law, positions, velocities, n, u, detail) }
}

/// As `hitl_law_compute_f64`, in `float`.
///
/// # Safety
/// The pointer contract (the crate docs, and the top of the header).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hitl_law_compute_f32(
    law: *mut hitl_law<f32>,
    positions: *const f32,
    velocities: *const f32,
    n: usize,
    u: *mut f32,
    detail: *mut hitl_error_detail,
) -> hitl_status {
    // SAFETY: this function's contract is the body's.
    unsafe { law_compute(law, positions, velocities, n, u, detail) }
}

/// Restarts the law's state (law (9)'s filter memory).
///
/// # Safety
/// The pointer contract (the crate docs, and the top of the header).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hitl_law_reset_f64(law: *mut hitl_law<f64>) -> hitl_status {
    // SAFETY: this function's contract is the body's.
    unsafe { law_reset(law) }
}

/// As `hitl_law_reset_f64`, in `float`.
///
/// # Safety
/// The pointer contract (the crate docs, and the top of the header).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hitl_law_reset_f32(law: *mut hitl_law<f32>) -> hitl_status {
    // SAFETY: this function's contract is the body's.
    unsafe { law_reset(law) }
}
