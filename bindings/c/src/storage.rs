//! Handles in caller storage, and the checks on every pointer the C side
//! hands in: the only `unsafe` of the crate besides the panic handler.
//!
//! The size and alignment constants are literals (cbindgen writes them into
//! the header as they are), one set per target family, and the compile-time
//! checks below hold them to `size_of`/`align_of`: a change of a handle's
//! layout fails the build here until the constants are updated, and a
//! target outside these families fails it at once.

use core::ffi::{CStr, c_void};
use core::mem::{align_of, size_of};

use crate::status::{Failure, hitl_status::*};

/// Bytes of a `hitl_loop_f32`.
#[cfg(target_pointer_width = "64")]
pub const HITL_LOOP_F32_SIZE: usize = 5224;
/// Bytes of a `hitl_loop_f64`.
#[cfg(target_pointer_width = "64")]
pub const HITL_LOOP_F64_SIZE: usize = 9392;
/// Bytes of a `hitl_arm_f32`.
#[cfg(target_pointer_width = "64")]
pub const HITL_ARM_F32_SIZE: usize = 192;
/// Bytes of a `hitl_arm_f64`.
#[cfg(target_pointer_width = "64")]
pub const HITL_ARM_F64_SIZE: usize = 384;
/// Bytes of a `hitl_law_f32`.
#[cfg(target_pointer_width = "64")]
pub const HITL_LAW_F32_SIZE: usize = 1920;
/// Bytes of a `hitl_law_f64`.
#[cfg(target_pointer_width = "64")]
pub const HITL_LAW_F64_SIZE: usize = 2984;
/// Alignment of a `hitl_loop_f32` (bytes).
#[cfg(target_pointer_width = "64")]
pub const HITL_LOOP_F32_ALIGN: usize = 8;
/// Alignment of a `hitl_loop_f64` (bytes).
#[cfg(target_pointer_width = "64")]
pub const HITL_LOOP_F64_ALIGN: usize = 8;
/// Alignment of a `hitl_arm_f32` (bytes).
#[cfg(target_pointer_width = "64")]
pub const HITL_ARM_F32_ALIGN: usize = 4;
/// Alignment of a `hitl_arm_f64` (bytes).
#[cfg(target_pointer_width = "64")]
pub const HITL_ARM_F64_ALIGN: usize = 8;
/// Alignment of a `hitl_law_f32` (bytes).
#[cfg(target_pointer_width = "64")]
pub const HITL_LAW_F32_ALIGN: usize = 8;
/// Alignment of a `hitl_law_f64` (bytes).
#[cfg(target_pointer_width = "64")]
pub const HITL_LAW_F64_ALIGN: usize = 8;
/// Bytes of a `hitl_loop_f32`.
#[cfg(target_pointer_width = "32")]
pub const HITL_LOOP_F32_SIZE: usize = 4760;
/// Bytes of a `hitl_loop_f64`.
#[cfg(target_pointer_width = "32")]
pub const HITL_LOOP_F64_SIZE: usize = 8976;
/// Bytes of a `hitl_arm_f32`.
#[cfg(target_pointer_width = "32")]
pub const HITL_ARM_F32_SIZE: usize = 192;
/// Bytes of a `hitl_arm_f64`.
#[cfg(target_pointer_width = "32")]
pub const HITL_ARM_F64_SIZE: usize = 384;
/// Bytes of a `hitl_law_f32`.
#[cfg(target_pointer_width = "32")]
pub const HITL_LAW_F32_SIZE: usize = 1496;
/// Bytes of a `hitl_law_f64`.
#[cfg(target_pointer_width = "32")]
pub const HITL_LAW_F64_SIZE: usize = 2608;
/// Alignment of a `hitl_loop_f32` (bytes).
#[cfg(target_pointer_width = "32")]
pub const HITL_LOOP_F32_ALIGN: usize = 8;
/// Alignment of a `hitl_loop_f64` (bytes).
#[cfg(target_pointer_width = "32")]
pub const HITL_LOOP_F64_ALIGN: usize = 8;
/// Alignment of a `hitl_arm_f32` (bytes).
#[cfg(target_pointer_width = "32")]
pub const HITL_ARM_F32_ALIGN: usize = 4;
/// Alignment of a `hitl_arm_f64` (bytes).
#[cfg(target_pointer_width = "32")]
pub const HITL_ARM_F64_ALIGN: usize = 8;
/// Alignment of a `hitl_law_f32` (bytes).
#[cfg(target_pointer_width = "32")]
pub const HITL_LAW_F32_ALIGN: usize = 4;
/// Alignment of a `hitl_law_f64` (bytes).
#[cfg(target_pointer_width = "32")]
pub const HITL_LAW_F64_ALIGN: usize = 8;

/// A handle type placed in caller storage: its exported size and alignment.
pub(crate) trait Handle: Sized {
    const SIZE: usize;
    const ALIGN: usize;
}

/// Declares the exported layout of a handle and checks it at compile time.
/// Handles own nothing (numbers, and `heapless` vectors of numbers held
/// inline), so C may drop one by forgetting it; `needs_drop` is true only
/// because `heapless::Vec` has a `Drop` that drops its elements.
macro_rules! handle_layout {
    ($($ty:ty => $size:ident, $align:ident;)*) => {$(
        impl Handle for $ty {
            const SIZE: usize = $size;
            const ALIGN: usize = $align;
        }
        const _: () = assert!(size_of::<$ty>() == $size, stringify!($size));
        const _: () = assert!(align_of::<$ty>() == $align, stringify!($align));
    )*};
}

handle_layout! {
    crate::hitl_loop<f32> => HITL_LOOP_F32_SIZE, HITL_LOOP_F32_ALIGN;
    crate::hitl_loop<f64> => HITL_LOOP_F64_SIZE, HITL_LOOP_F64_ALIGN;
    crate::hitl_arm<f32> => HITL_ARM_F32_SIZE, HITL_ARM_F32_ALIGN;
    crate::hitl_arm<f64> => HITL_ARM_F64_SIZE, HITL_ARM_F64_ALIGN;
    crate::hitl_law<f32> => HITL_LAW_F32_SIZE, HITL_LAW_F32_ALIGN;
    crate::hitl_law<f64> => HITL_LAW_F64_SIZE, HITL_LAW_F64_ALIGN;
}

/// Builds a handle with `make` and moves it into `storage` (`len` bytes),
/// after checking the storage, and returns it.
///
/// # Safety
/// `storage`, when not null, is valid for writes of `len` bytes and not
/// in use by anything else while the handle lives there.
pub(crate) unsafe fn place<'a, H: Handle>(
    storage: *mut c_void,
    len: usize,
    make: impl FnOnce() -> Result<H, Failure>,
) -> Result<&'a mut H, Failure> {
    if storage.is_null() {
        return Err(Failure::null(c"storage"));
    }
    if len < H::SIZE {
        return Err(Failure::new(HITL_ERR_STORAGE_SIZE, c"storage"));
    }
    let at = storage.cast::<H>();
    if at.addr() % H::ALIGN != 0 {
        return Err(Failure::new(HITL_ERR_ALIGN, c"storage"));
    }
    let value = guarded(make)?;
    // SAFETY: `at` is not null, aligned for `H` and, by the caller's
    // promise, valid for `len ≥ size_of::<H>()` bytes and unshared; `write`
    // does not read or drop what was there (handles own nothing).
    unsafe {
        at.write(value);
        Ok(&mut *at)
    }
}

/// `make()`, with a panic (a bug) caught as `HITL_ERR_PANIC` on std builds.
fn guarded<H>(make: impl FnOnce() -> Result<H, Failure>) -> Result<H, Failure> {
    #[cfg(feature = "std")]
    {
        // Construction only reads the config copied into `make`'s captures
        // and builds a fresh value: nothing half-changed is observable
        // after a caught panic.
        let caught = std::panic::catch_unwind(core::panic::AssertUnwindSafe(make));
        caught.unwrap_or(Err(Failure::bare(HITL_ERR_PANIC)))
    }
    #[cfg(not(feature = "std"))]
    make()
}

/// The object behind `p`, `field` naming it in the refusal: null and
/// misaligned pointers are refused.
///
/// # Safety
/// `p`, when not null and aligned, points to a valid `T` that nothing
/// writes for `'a`.
pub(crate) unsafe fn get<'a, T>(p: *const T, field: &'static CStr) -> Result<&'a T, Failure> {
    if !p.is_aligned() {
        return Err(Failure::new(HITL_ERR_ALIGN, field));
    }
    // SAFETY: aligned, and valid when not null by the caller's promise.
    unsafe { p.as_ref() }.ok_or(Failure::null(field))
}

/// [`get`] for a mutable object.
///
/// # Safety
/// `p`, when not null and aligned, points to a valid `T` that nothing else
/// reads or writes for `'a`.
pub(crate) unsafe fn get_mut<'a, T>(p: *mut T, field: &'static CStr) -> Result<&'a mut T, Failure> {
    if !p.is_aligned() {
        return Err(Failure::new(HITL_ERR_ALIGN, field));
    }
    // SAFETY: aligned, and valid and unshared when not null by the
    // caller's promise.
    unsafe { p.as_mut() }.ok_or(Failure::null(field))
}

/// The `len` values at `p`.
///
/// # Safety
/// `p`, when not null and aligned, points to `len` valid values that
/// nothing writes for `'a`.
pub(crate) unsafe fn slice<'a, T>(
    p: *const T,
    len: usize,
    field: &'static CStr,
) -> Result<&'a [T], Failure> {
    if p.is_null() {
        return Err(Failure::null(field));
    }
    if !p.is_aligned() {
        return Err(Failure::new(HITL_ERR_ALIGN, field));
    }
    // SAFETY: not null, aligned, and `len` valid values by the caller's
    // promise.
    Ok(unsafe { core::slice::from_raw_parts(p, len) })
}

/// [`slice`] for values to write.
///
/// # Safety
/// `p`, when not null and aligned, points to `len` values valid for writes
/// that nothing else reads or writes for `'a`.
pub(crate) unsafe fn slice_mut<'a, T>(
    p: *mut T,
    len: usize,
    field: &'static CStr,
) -> Result<&'a mut [T], Failure> {
    if p.is_null() {
        return Err(Failure::null(field));
    }
    if !p.is_aligned() {
        return Err(Failure::new(HITL_ERR_ALIGN, field));
    }
    // SAFETY: not null, aligned, and `len` unshared values by the caller's
    // promise.
    Ok(unsafe { core::slice::from_raw_parts_mut(p, len) })
}
