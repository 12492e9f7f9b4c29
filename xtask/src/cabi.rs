//! The C ABI's firmware build (`bindings/c`, feature `firmware`): the
//! `f32` staticlib for Cortex-M4F, and its footprint as a C firmware would
//! link it, from its exported roots alone.

use std::path::PathBuf;
use std::process::Command;

use crate::elf;
use crate::firmware::TARGET;
use crate::util::{self, Result, TempFile, step};

/// Flash (`.text` + `.rodata`, bytes) of the staticlib linked from the
/// tick alone, and from init and tick.
#[derive(Clone, Copy, Debug)]
pub struct Footprint {
    pub tick: u64,
    pub init_and_tick: u64,
}

/// Builds the firmware staticlib with the firmware image's release profile
/// (fat LTO, one codegen unit, panics abort); returns the archive's path.
pub fn build() -> Result<PathBuf> {
    step("C ABI: firmware staticlib (bindings/c, f32, thumbv7em-none-eabihf)");
    let mut c = Command::new("cargo");
    c.current_dir(util::root())
        .args(["build", "--quiet", "--release", "-p", "hitl-formation-c"])
        .args([
            "--target",
            TARGET,
            "--no-default-features",
            "--features",
            "firmware",
        ])
        .env("CARGO_PROFILE_RELEASE_LTO", "fat")
        .env("CARGO_PROFILE_RELEASE_CODEGEN_UNITS", "1")
        .env("CARGO_PROFILE_RELEASE_PANIC", "abort");
    util::run(&mut c)?;
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map_or_else(|| util::root().join("target"), PathBuf::from);
    Ok(target
        .join(TARGET)
        .join("release")
        .join("libhitl_formation_c.a"))
}

/// Flash of `lib` linked with `--gc-sections` from `roots` (the first the
/// entry). `hitl_panic`, the integrator's, is an absolute symbol here: the
/// image is measured, never run.
fn linked_flash(lib: &std::path::Path, roots: &[&str]) -> Result<u64> {
    let out = TempFile::new(&format!("cabi-{}", roots.len()));
    let mut c = Command::new("arm-none-eabi-ld");
    c.args(["--gc-sections", "--defsym=hitl_panic=0", "-e", roots[0]]);
    for r in roots {
        c.args(["-u", r]);
    }
    c.arg("-o").arg(&out.0).arg(lib);
    util::run(&mut c)?;
    Ok(elf::sections(&out.0)?.flash())
}

/// Builds the staticlib and measures it.
pub fn footprint() -> Result<Footprint> {
    let lib = build()?;
    let tick = linked_flash(&lib, &["hitl_loop_tick_f32"])?;
    let init_and_tick = linked_flash(&lib, &["hitl_loop_tick_f32", "hitl_loop_init_f32"])?;
    println!("C ABI f32 staticlib, linked alone: tick {tick} B, init + tick {init_and_tick} B");
    Ok(Footprint {
        tick,
        init_and_tick,
    })
}
