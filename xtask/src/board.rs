//! The real-time example for a real board (`boards/stm32f4-rtic/`, RTIC 2
//! on an STM32F411): its own workspace, so the HAL, RTIC and defmt never
//! enter the library's build. CI lints and builds it for the Cortex-M4F
//! target; it runs on the board only (its README shows how to flash it).

use std::process::Command;

use crate::firmware::TARGET;
use crate::util::{self, Result, step};

/// The example's folder, from the repository's root.
pub const DIR: &str = "boards/stm32f4-rtic";

/// fmt and clippy of the example, then its release build.
pub fn run() -> Result {
    util::need_rustup_target(TARGET)?;
    step(&format!(
        "board example ({DIR}): fmt, clippy, release build for {TARGET}"
    ));
    crate::lint(DIR, &[&["--release"]])?;
    util::run(
        Command::new("cargo")
            .current_dir(util::root().join(DIR))
            .args(["build", "--release"]),
    )?;
    println!("board example: builds");
    Ok(())
}
