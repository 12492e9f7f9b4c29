//! The downstream check (`downstream/`): a user's crates written from the
//! documentation only must keep building. `robot`, a firmware-like `no_std`
//! library, is built for the host and for the Cortex-M4F target; `desk`, a
//! host binary, runs the README's quickstart and drives `robot`'s loop, and
//! fails on a wrong result. Both again at opt-level `"s"`, which most
//! firmware ships: `robot` built for the target, `desk` run.

use std::process::Command;

use crate::firmware::TARGET;
use crate::util::{self, Result, step};

fn cargo(args: &[&str]) -> Command {
    let mut c = Command::new("cargo");
    c.current_dir(util::root().join("downstream")).args(args);
    c
}

/// `cmd` with the release profile at opt-level `"s"`.
fn size_first(cmd: &mut Command) -> &mut Command {
    cmd.env("CARGO_PROFILE_RELEASE_OPT_LEVEL", "s")
}

/// fmt and clippy of the downstream workspace, `robot` built for the host
/// and for [`TARGET`], `desk` built and run.
pub fn run() -> Result {
    util::need_rustup_target(TARGET)?;
    step("downstream: fmt, clippy (host and thumbv7em-none-eabihf)");
    crate::lint(
        "downstream",
        &[
            &["--workspace", "--all-targets"],
            &["-p", "downstream-robot", "--target", TARGET],
        ],
    )?;
    step("downstream: robot (no_std) for the host");
    util::run(&mut cargo(&["build", "-p", "downstream-robot"]))?;
    step(&format!("downstream: robot (no_std) for {TARGET}"));
    util::run(&mut cargo(&[
        "build",
        "-p",
        "downstream-robot",
        "--target",
        TARGET,
    ]))?;
    step("downstream: desk (host): the README's quickstart and the robot's loop");
    util::run(&mut cargo(&["run", "-p", "downstream-desk"]))?;
    step(&format!(
        "downstream at opt-level s: robot (release) for {TARGET}, desk (release) run"
    ));
    util::run(size_first(&mut cargo(&[
        "build",
        "--release",
        "-p",
        "downstream-robot",
        "--target",
        TARGET,
    ])))?;
    util::run(size_first(&mut cargo(&[
        "run",
        "--release",
        "-p",
        "downstream-desk",
    ])))?;
    println!("downstream: PASS");
    Ok(())
}
