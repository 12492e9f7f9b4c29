//! Running commands and installing what is missing.

use std::env;
use std::fmt::Display;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::thread;
use std::time::{Duration, Instant};

/// Every failure is a message for the user; `main` prints it and exits 1.
pub type Result<T = ()> = std::result::Result<T, String>;

/// Turns any error into the message type, with some context.
pub fn ctx<T, E: Display>(r: std::result::Result<T, E>, what: &str) -> Result<T> {
    r.map_err(|e| format!("{what}: {e}"))
}

/// The repository's root (the parent of `xtask/`).
pub fn root() -> PathBuf {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    here.parent().unwrap_or(here).to_path_buf()
}

/// Prints a step header, as the old scripts did.
pub fn step(what: &str) {
    println!("==> {what}");
}

/// Shows a command the way a user would type it.
fn shown(cmd: &Command) -> String {
    let mut s = cmd.get_program().to_string_lossy().into_owned();
    for a in cmd.get_args() {
        s.push(' ');
        s.push_str(&a.to_string_lossy());
    }
    s
}

/// Runs `cmd` with inherited output; fails unless it exits 0.
pub fn run(cmd: &mut Command) -> Result {
    let status = ctx(cmd.status(), &shown(cmd))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("`{}` failed ({status})", shown(cmd)))
    }
}

/// Runs `cmd` and returns its stdout; fails unless it exits 0 (its stderr
/// is passed through).
pub fn output(cmd: &mut Command) -> Result<String> {
    let out = ctx(cmd.stderr(Stdio::inherit()).output(), &shown(cmd))?;
    if !out.status.success() {
        return Err(format!("`{}` failed ({})", shown(cmd), out.status));
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Runs `cmd` with stdin closed and stdout into `stdout_file`, killing it
/// after `timeout`. `None` on timeout.
pub fn run_with_timeout(
    cmd: &mut Command,
    stdout_file: &Path,
    timeout: Duration,
) -> Result<Option<ExitStatus>> {
    let file = ctx(
        fs::File::create(stdout_file),
        &stdout_file.display().to_string(),
    )?;
    let mut child = ctx(cmd.stdin(Stdio::null()).stdout(file).spawn(), &shown(cmd))?;
    let start = Instant::now();
    loop {
        if let Some(status) = ctx(child.try_wait(), "wait")? {
            return Ok(Some(status));
        }
        if start.elapsed() >= timeout {
            // Already gone is fine: the deadline decides.
            let _ = child.kill();
            let _ = child.wait();
            return Ok(None);
        }
        thread::sleep(Duration::from_millis(50));
    }
}

/// Whether `name` is an executable on `PATH`.
pub fn have(name: &str) -> bool {
    let Some(path) = env::var_os("PATH") else {
        return false;
    };
    env::split_paths(&path).any(|d| d.join(name).is_file())
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false)
}

/// Installs from Debian (apt-get) the package of each `(command, package)`
/// whose command is missing.
pub fn need_debian(pairs: &[(&str, &str)]) -> Result {
    let missing: Vec<&str> = pairs
        .iter()
        .filter(|(cmd, _)| !have(cmd))
        .map(|&(_, pkg)| pkg)
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    eprintln!("installing from Debian: {}", missing.join(" "));
    let apt = |args: &[&str]| {
        let mut c = if is_root() {
            Command::new("apt-get")
        } else {
            let mut c = Command::new("sudo");
            c.arg("apt-get");
            c
        };
        // Another apt-get (a colleague's, or the system's own updates) may
        // hold dpkg's lock: wait for it rather than fail.
        c.args(["-o", "DPkg::Lock::Timeout=600"]);
        c.args(args).env("DEBIAN_FRONTEND", "noninteractive");
        c
    };
    run(&mut apt(&["update", "-qq"]))?;
    let mut install = apt(&["install", "-y", "-qq", "--no-install-recommends"]);
    run(install.args(&missing).stdout(Stdio::null()))
}

/// Adds a rustup target unless it is installed.
pub fn need_rustup_target(target: &str) -> Result {
    let installed = output(Command::new("rustup").args(["target", "list", "--installed"]))?;
    if installed.lines().any(|l| l.trim() == target) {
        return Ok(());
    }
    run(Command::new("rustup").args(["target", "add", target]))
}

/// `cargo install --locked <krate>` unless `cargo <sub> --version` works.
pub fn need_cargo_tool(sub: &str, krate: &str) -> Result {
    let ok = Command::new("cargo")
        .args([sub, "--version"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if ok {
        return Ok(());
    }
    eprintln!("installing {krate}");
    run(Command::new("cargo").args(["install", krate, "--locked"]))
}

/// The path of the executable a `cargo build --message-format=json` built,
/// from its `compiler-artifact` messages (the last one with an
/// executable). Reading it from cargo, rather than guessing the target
/// directory, keeps `CARGO_TARGET_DIR` and profiles working.
pub fn executable_from_json(stdout: &str) -> Option<PathBuf> {
    const KEY: &str = "\"executable\":\"";
    stdout
        .lines()
        .filter(|l| l.contains("\"reason\":\"compiler-artifact\""))
        .filter_map(|l| {
            let start = l.find(KEY)? + KEY.len();
            let len = l[start..].find('"')?;
            Some(PathBuf::from(l[start..start + len].replace("\\\\", "\\")))
        })
        .next_back()
}

/// Builds binary `bin` of workspace package `package` (release) and
/// returns the executable's path.
pub fn release_bin(package: &str, bin: &str) -> Result<PathBuf> {
    let mut c = Command::new("cargo");
    c.current_dir(root());
    c.args([
        "build",
        "--release",
        "--quiet",
        "--package",
        package,
        "--bin",
        bin,
    ]);
    let out = output(c.arg("--message-format=json-render-diagnostics"))?;
    executable_from_json(&out).ok_or_else(|| format!("{bin}: no executable reported"))
}

/// `rustc 1.95.0 (...)`, for the record of what measured; `rustc ?` when
/// it cannot be run.
pub fn rustc_version() -> String {
    Command::new("rustc")
        .arg("--version")
        .output()
        .ok()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "rustc ?".into())
}

/// A temporary file path unique to this process, removed on drop.
pub struct TempFile(pub PathBuf);

impl TempFile {
    pub fn new(tag: &str) -> Self {
        let dir = env::var_os("TMPDIR").map_or_else(env::temp_dir, PathBuf::from);
        Self(dir.join(format!("xtask-{tag}-{}", std::process::id())))
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = fs::remove_file(&self.0);
    }
}

/// `1234567` as `1,234,567`.
pub fn thousands(n: u64) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn executable_is_the_last_artifact_with_one() {
        let json = concat!(
            "{\"reason\":\"compiler-artifact\",\"executable\":null}\n",
            "{\"reason\":\"compiler-artifact\",\"executable\":\"/t/a/hitl-firmware\",\"fresh\":true}\n",
            "{\"reason\":\"build-finished\",\"success\":true}\n",
        );
        assert_eq!(
            executable_from_json(json),
            Some(PathBuf::from("/t/a/hitl-firmware"))
        );
        assert_eq!(
            executable_from_json("{\"reason\":\"build-finished\"}"),
            None
        );
    }

    #[test]
    fn thousands_groups_by_three() {
        assert_eq!(thousands(0), "0");
        assert_eq!(thousands(999), "999");
        assert_eq!(thousands(2600), "2,600");
        assert_eq!(thousands(1_234_567), "1,234,567");
    }
}
