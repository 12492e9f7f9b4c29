//! The Cortex-M4F image (`firmware/`): build, run under QEMU (`mps2-an386`,
//! pass/fail by semihosting), the panic-never link check, and the
//! instruction counts with their gates.

use std::env;
use std::fs;
use std::io::BufReader;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use crate::budget::{self, Budget};
use crate::cabi;
use crate::elf;
use crate::footprint;
use crate::m4count::{self, Markers, Region};
use crate::util::{self, Result, TempFile, ctx, step};

pub const TARGET: &str = "thumbv7em-none-eabihf";

/// Options shared by the firmware subcommands.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// `opt-level` of the release profile, when not the image's own (3).
    pub opt: Option<String>,
}

/// Installs QEMU, the ARM binutils and the rustup target when missing.
pub fn ensure_tools() -> Result {
    util::need_debian(&[
        ("qemu-system-arm", "qemu-system-arm"),
        ("arm-none-eabi-nm", "binutils-arm-none-eabi"),
    ])?;
    util::need_rustup_target(TARGET)
}

fn dir() -> PathBuf {
    util::root().join("firmware")
}

fn cargo(args: &[&str]) -> Command {
    let mut c = Command::new("cargo");
    c.current_dir(dir()).args(args);
    c
}

/// Release build of the image with `features`; returns the ELF's path.
pub fn build(o: &Options, features: &[&str]) -> Result<PathBuf> {
    let mut c = cargo(&["build", "--release", "--quiet"]);
    c.arg("--message-format=json-render-diagnostics");
    if !features.is_empty() {
        c.arg("--features").arg(features.join(","));
    }
    if let Some(opt) = &o.opt {
        c.env("CARGO_PROFILE_RELEASE_OPT_LEVEL", opt);
    }
    let out = util::output(&mut c)?;
    util::executable_from_json(&out).ok_or_else(|| "firmware build: no executable reported".into())
}

/// How long a run may take (`QEMU_TIMEOUT`, seconds; default 60).
fn timeout() -> Duration {
    let s = env::var("QEMU_TIMEOUT").ok().and_then(|s| s.parse().ok());
    Duration::from_secs(s.unwrap_or(60))
}

/// Runs `elf` under QEMU with `extra` arguments; the firmware's stdout
/// (semihosting) goes to `stdout`. Fails on a failed or timed-out run.
fn run_qemu(elf: &Path, extra: &[&str], stdout: &Path) -> Result {
    let mut c = Command::new("qemu-system-arm");
    c.args(["-machine", "mps2-an386", "-cpu", "cortex-m4", "-nographic"]);
    c.args(["-monitor", "none", "-serial", "none"]);
    c.args(["-semihosting-config", "enable=on,target=native"]);
    c.args(extra).arg("-kernel").arg(elf);
    let t = timeout();
    match util::run_with_timeout(&mut c, stdout, t)? {
        None => Err(format!("firmware: TIMEOUT after {}s", t.as_secs())),
        Some(s) if s.success() => Ok(()),
        Some(s) => Err(format!("firmware: FAIL ({s})")),
    }
}

fn print_file(path: &Path) -> Result<String> {
    let text = ctx(fs::read_to_string(path), "firmware output")?;
    print!("{text}");
    Ok(text)
}

/// Builds, prints the footprint, runs under QEMU: pass or fail.
pub fn run(o: &Options) -> Result {
    step(&format!("firmware: build (opt-level {})", opt_shown(o)));
    let elf = build(o, &[])?;
    print_footprint(&elf)?;
    step("firmware: run under qemu-system-arm -machine mps2-an386");
    let out = TempFile::new("fw-out");
    let r = run_qemu(&elf, &[], &out.0);
    print_file(&out.0)?;
    r?;
    println!("firmware: PASS");
    Ok(())
}

fn opt_shown(o: &Options) -> &str {
    o.opt.as_deref().unwrap_or("3")
}

/// The release opt-levels at which the image has no reachable panic path;
/// `cargo xtask ci` checks each ([`panic_never_levels`]).
pub const PANIC_FREE_OPT_LEVELS: [&str; 3] = ["2", "3", "s"];

/// [`panic_never`] at `o`'s opt-level, or at every level of
/// [`PANIC_FREE_OPT_LEVELS`] when `o` names none; leaves the ordinary image
/// of `o` built, for a run or count that follows.
pub fn panic_never_levels(o: &Options) -> Result {
    let levels: Vec<Option<String>> = match &o.opt {
        Some(opt) => vec![Some(opt.clone())],
        None => PANIC_FREE_OPT_LEVELS
            .iter()
            .map(|l| Some(l.to_string()))
            .collect(),
    };
    for opt in levels {
        panic_never(&Options { opt })?;
    }
    build(o, &[]).map(|_| ())
}

/// Links with `panic-never` (must link: no reachable panic path), then with
/// a deliberate panic (must fail to link: the check is not blind), at `o`'s
/// opt-level.
pub fn panic_never(o: &Options) -> Result {
    let level = opt_shown(o);
    step(&format!(
        "panic-never (opt-level {level}): the image must link with no panic path"
    ));
    build(o, &["panic-never"]).map_err(|e| {
        format!(
            "panic-never: FAIL at opt-level {level}: the firmware has a reachable panic path ({e})"
        )
    })?;
    println!("panic-never: links at opt-level {level} (no reachable panic)");
    step(&format!(
        "panic-never (opt-level {level}): a deliberate panic path must fail the link"
    ));
    let mut c = cargo(&[
        "build",
        "--release",
        "--features",
        "panic-never,deliberate-panic",
    ]);
    if let Some(opt) = &o.opt {
        c.env("CARGO_PROFILE_RELEASE_OPT_LEVEL", opt);
    }
    let out = ctx(c.stdout(Stdio::null()).output(), "cargo build")?;
    let log = String::from_utf8_lossy(&out.stderr);
    if out.status.success() {
        return Err(format!(
            "panic-never: FAIL at opt-level {level}: the deliberate panic path linked; the check is blind"
        ));
    }
    let Some(line) = log.lines().find(|l| l.contains("panicking branch")) else {
        eprintln!("{log}");
        return Err(format!(
            "panic-never: FAIL at opt-level {level}: the build failed for another reason"
        ));
    };
    println!(
        "panic-never: deliberate panic rejected at link time (opt-level {level}), as it must be:"
    );
    println!("  {}", line.trim());
    Ok(())
}

/// Flash, RAM, workloads, code by crate.
pub fn print_footprint(elf: &Path) -> Result {
    footprint::print_sections(&elf::sections(elf)?);
    footprint::print_by_symbol(&elf::nm(elf, &["-C"])?);
    Ok(())
}

/// What `count-m4` measured.
pub struct M4Counts {
    /// The tools that measured: QEMU and rustc versions.
    pub tools: String,
    pub regions: Vec<Region>,
    pub stack: u64,
    pub flash: u64,
    pub ram: u64,
    pub f32_only_flash: u64,
    pub library: u64,
    pub control: footprint::ControlPath,
    pub c_abi: cabi::Footprint,
}

/// The QEMU flag for one instruction per translated block.
fn one_insn_per_block() -> Result<(Vec<&'static str>, String)> {
    let v = util::output(Command::new("qemu-system-arm").arg("--version"))?;
    let (major, minor) = qemu_version(&v).ok_or("qemu-system-arm: unknown version")?;
    let flags = if (major, minor) >= (8, 1) {
        vec!["-accel", "tcg,one-insn-per-tb=on"]
    } else {
        vec!["-singlestep"]
    };
    Ok((flags, format!("QEMU {major}.{minor}")))
}

/// `(major, minor)` from `QEMU emulator version 7.2.22 (...)`.
pub fn qemu_version(text: &str) -> Option<(u32, u32)> {
    let v = text.split("version ").nth(1)?;
    let mut it = v.split(|c: char| !c.is_ascii_digit());
    Some((it.next()?.parse().ok()?, it.next()?.parse().ok()?))
}

/// The value of a `key=value` line of the firmware's output.
pub fn firmware_value(output: &str, key: &str) -> Option<u64> {
    output
        .lines()
        .find_map(|l| l.strip_prefix(key)?.strip_prefix('=')?.trim().parse().ok())
}

/// What one counted run of the measurement image gives.
struct M4Run {
    tools: String,
    regions: Vec<Region>,
    stack: u64,
    sections: elf::Sections,
}

/// Builds the measurement image, runs it under QEMU with one instruction
/// per block, counts every region and reads the stack; `profile` adds one
/// region's instructions by function.
fn run_counted(o: &Options, profile: Option<&str>) -> Result<M4Run> {
    step(&format!("build (opt-level {})", opt_shown(o)));
    let elf = build(o, &[])?;
    let (flags, qemu) = one_insn_per_block()?;
    let log = TempFile::new("m4-log");
    let out = TempFile::new("m4-out");
    step(&format!(
        "run under QEMU ({} -d exec,nochain)",
        flags.join(" ")
    ));
    let log_path = log.0.to_string_lossy().into_owned();
    let mut extra = flags.clone();
    extra.extend(["-d", "exec,nochain", "-D", &log_path]);
    let r = run_qemu(&elf, &extra, &out.0);
    let text = print_file(&out.0)?;
    r.map_err(|e| format!("count-m4: firmware run failed: {e}"))?;

    step("instructions per region (Cortex-M4F, f32)");
    let markers = Markers::from_symbols(&elf::nm(&elf, &[])?);
    let runs = m4count::count_runs(&markers, pcs(&log.0)?);
    let regions = m4count::summarize(&markers, &runs).map_err(|e| format!("count-m4: {e}"))?;
    m4count::print_regions(&regions);
    if let Some(p) = profile {
        print_profile(&elf, p, &log.0)?;
    }
    drop(log);

    step("footprint");
    let sections = elf::sections(&elf)?;
    print_footprint(&elf)?;
    let stack = firmware_value(&text, "stack_tick_bytes").ok_or("count-m4: no stack_tick_bytes")?;
    println!("stack high-water (painting): {stack} bytes");
    Ok(M4Run {
        tools: format!("{qemu}, {}", util::rustc_version()),
        regions,
        stack,
        sections,
    })
}

/// The net instructions of the region `tick` (infinite when it is missing).
pub fn tick_net(regions: &[Region]) -> f64 {
    regions
        .iter()
        .find(|r| r.name == "tick")
        .map_or(f64::INFINITY, |r| r.net)
}

/// Counts every region under QEMU, the stack, the footprints; `profile`
/// adds one region's instructions by function.
pub fn count_m4(o: &Options, profile: Option<&str>, list: bool) -> Result<M4Counts> {
    let run = run_counted(o, profile)?;
    step("footprint of the f32 control path alone (features f32-only: no f64 reference checks)");
    let small = build(o, &["f32-only"])?;
    let small_sections = elf::sections(&small)?;
    footprint::print_sections(&small_sections);
    let library = footprint::print_library_share(&elf::nm(&small, &["-C"])?);
    let control = footprint::print_control_path(&small, list)?;
    build(o, &[])?;
    let c_abi = cabi::footprint()?;
    Ok(M4Counts {
        tools: run.tools,
        regions: run.regions,
        stack: run.stack,
        flash: run.sections.flash(),
        ram: run.sections.ram(),
        f32_only_flash: small_sections.flash(),
        library,
        control,
        c_abi,
    })
}

/// One row of the footprint table: the image at one opt-level.
pub struct LevelFootprint {
    /// The tools that measured: QEMU and rustc versions.
    pub tools: String,
    /// The tick's net instructions.
    pub tick: f64,
    /// Flash of the f32-only image.
    pub f32_only_flash: u64,
    /// The control path and construction, or why they could not be
    /// measured (at `"z"` reached code calls through registers).
    pub control: std::result::Result<footprint::ControlPath, String>,
}

/// The tick count, the f32-only flash and the control path of the image
/// at `o`'s opt-level; only the control path may fail to be measured.
pub fn footprint_at(o: &Options, list: bool) -> Result<LevelFootprint> {
    let run = run_counted(o, None)?;
    step("footprint of the f32 control path alone (features f32-only: no f64 reference checks)");
    let small = build(o, &["f32-only"])?;
    let small_sections = elf::sections(&small)?;
    footprint::print_sections(&small_sections);
    let control = footprint::print_control_path(&small, list);
    if let Err(e) = &control {
        println!("(not measured: {e})");
    }
    Ok(LevelFootprint {
        tools: run.tools,
        tick: tick_net(&run.regions),
        f32_only_flash: small_sections.flash(),
        control,
    })
}

fn pcs(log: &Path) -> Result<impl Iterator<Item = u32>> {
    let f = ctx(fs::File::open(log), "QEMU log")?;
    Ok(m4count::log_pcs(BufReader::with_capacity(1 << 20, f)))
}

fn print_profile(elf: &Path, region: &str, log: &Path) -> Result {
    step(&format!(
        "region {region}: instructions by function (first run)"
    ));
    let syms = elf::nm(elf, &["-C"])?;
    let p = m4count::profile(&syms, region, pcs(log)?).map_err(|e| format!("count-m4: {e}"))?;
    println!("{:7}  total", p.iter().map(|x| x.1).sum::<u64>());
    for (name, k) in p {
        println!("{k:7}  {name}");
    }
    Ok(())
}

/// The Cortex-M4 gates on what [`count_m4`] measured.
pub fn gates(c: &M4Counts) -> Vec<(Budget, f64)> {
    vec![
        (budget::M4_TICK, tick_net(&c.regions)),
        (budget::M4_STACK, c.stack as f64),
        (budget::M4_CONTROL_PATH, c.control.tick as f64),
        (budget::M4_CONSTRUCTION, c.control.construction as f64),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn versions_and_values() {
        let v = "QEMU emulator version 7.2.22 (Debian 1:7.2+dfsg-7)\nCopyright";
        assert_eq!(qemu_version(v), Some((7, 2)));
        assert_eq!(qemu_version("QEMU emulator version 10.0.2"), Some((10, 0)));
        let out = "last_mark=19\nstack_tick_bytes=844\nstack_paint_window_bytes=16384\n";
        assert_eq!(firmware_value(out, "stack_tick_bytes"), Some(844));
        assert_eq!(firmware_value(out, "stack_tick"), None);
    }
}
