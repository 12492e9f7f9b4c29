//! Stack high-water mark by painting: fill a window below the current stack
//! pointer with a pattern, run the code, then find the lowest word that
//! changed.
//!
//! Both loops are inline assembly, so neither uses the stack it measures.
//! This is the only `unsafe` in the firmware (the library forbids it).

use core::arch::asm;

/// Bytes painted below the stack pointer (the tick target is ≤ 2 KiB).
pub const WINDOW: u32 = 16 * 1024;
const PATTERN: u32 = 0xC0DE_5A5A;

/// Paints `[sp − WINDOW, sp)` and returns `sp`. Inlined, so `sp` is the
/// caller's stack pointer at the call that follows.
#[inline(always)]
pub fn paint() -> u32 {
    let sp: u32;
    // SAFETY: writes only below the stack pointer, memory no live frame
    // uses; 16 KiB fits in the 4 MiB of RAM above `.bss`. No interrupts are
    // enabled, so nothing else uses that memory meanwhile.
    unsafe {
        asm!(
            "mov {sp}, sp",
            "mov {p}, sp",
            "sub {bot}, {sp}, {win}",
            "2:",
            "str {pat}, [{p}, #-4]!",
            "cmp {p}, {bot}",
            "bhi 2b",
            sp = out(reg) sp,
            p = out(reg) _,
            bot = out(reg) _,
            win = in(reg) WINDOW,
            pat = in(reg) PATTERN,
            options(nostack),
        );
    }
    sp
}

/// Bytes of the painted window that were written since [`paint`] returned
/// `top`: the high-water mark of the code run in between.
#[inline(always)]
pub fn used(top: u32) -> u32 {
    let mut a = top - WINDOW;
    // SAFETY: reads the words of the window just painted, below `top`.
    unsafe {
        asm!(
            "2:",
            "ldr {v}, [{a}]",
            "cmp {v}, {pat}",
            "bne 3f",
            "adds {a}, #4",
            "cmp {a}, {top}",
            "blo 2b",
            "3:",
            a = inout(reg) a,
            v = out(reg) _,
            top = in(reg) top,
            pat = in(reg) PATTERN,
            options(nostack, readonly),
        );
    }
    top - a
}
