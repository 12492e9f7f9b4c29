//! The project's tooling: `cargo xtask <command>`.
//!
//! ```text
//! cargo xtask ci [--fuzz-seconds N]     firmware checks, panic-never, the count gates, downstream, board, fuzz smoke
//! cargo xtask firmware [run|panic-never|all] [--opt LEVEL]
//! cargo xtask count-m4 [--opt LEVEL] [--profile REGION] [--list] [--no-gate] [--write-docs]
//! cargo xtask count-host [PATTERN...] [--iters N] [--annotate] [--no-gate] [--write-docs]
//! cargo xtask count-peers [--no-gate] [--write-docs]
//! cargo xtask footprint [--opt LEVEL] [--list] [--write-docs]
//! cargo xtask fuzz [SECONDS] [TARGET...] [--sanitizer NAME]
//! cargo xtask downstream
//! cargo xtask board
//! ```
//!
//! Each command installs what it needs when it is missing (QEMU and the ARM
//! binutils from Debian, valgrind, g++, the rustup target, cargo-fuzz,
//! Pinocchio from PyPI into the target directory). The
//! budgets the gates enforce are in `budget.rs`.

mod board;
mod budget;
mod cabi;
mod docs;
mod downstream;
mod elf;
mod firmware;
mod footprint;
mod fuzz;
mod host;
mod m4count;
mod peers;
mod util;

use std::process::{Command, ExitCode};

use util::{Result, step};

const USAGE: &str = "\
usage: cargo xtask <command> [options]

commands:
  ci [--fuzz-seconds N]
      firmware fmt/clippy, firmware run under QEMU, panic-never link check
      (opt-levels 2, 3, s), count-m4, count-host and count-peers with their
      gates, downstream, the board example's build, fuzz fmt and smoke
      (20 s each)
  firmware [run|panic-never|all] [--opt LEVEL]
      build the Cortex-M4F image and run it under QEMU (pass/fail), and/or
      link it with panic-never (must link) and with a deliberate panic (must
      not), at LEVEL or, without --opt, at each of opt-levels 2, 3 and s
  count-m4 [--opt LEVEL] [--profile REGION] [--list] [--no-gate] [--write-docs]
      instructions per firmware region under QEMU, stack high-water mark,
      footprint and control path, the C ABI's f32 staticlib (bindings/c)
      built and sized; gates: tick, stack, control path, construction
  count-host [PATTERN...] [--iters N] [--annotate] [--no-gate] [--write-docs]
      instructions per call and per unit of host workloads under callgrind
      (PATTERN: name or glob with *); gates: elbow FK+J, law (6) per edge
  count-peers [--no-gate] [--write-docs]
      the elbow FK+J of k and of Pinocchio (installed from PyPI) under
      callgrind, each checked against ours first; gates: their counts over
      ours at least the floors
  footprint [--opt LEVEL] [--list] [--write-docs]
      flash, RAM, code by crate and by workload, library share, control path,
      the C ABI's f32 staticlib linked from its tick and init; --write-docs:
      control path, construction and tick count at opt-levels 3, s and z
      into docs/performance.md
  fuzz [SECONDS] [TARGET...] [--sanitizer NAME]
      each cargo-fuzz target for SECONDS (default 300); fails on a crash
  downstream
      a user's crates written from the docs (downstream/): the no_std one
      built for the host and thumbv7em-none-eabihf (opt-levels 3 and s),
      the host one run
  board
      the real-time example (boards/stm32f4-rtic, RTIC 2 on an STM32F411):
      fmt, clippy, release build for thumbv7em-none-eabihf
";

/// The command line, split into flags (with their values) and positionals.
struct Args {
    positional: Vec<String>,
    flags: Vec<(String, Option<String>)>,
}

/// Flags that take a value.
const VALUED: [&str; 5] = [
    "--opt",
    "--profile",
    "--iters",
    "--fuzz-seconds",
    "--sanitizer",
];

impl Args {
    fn parse(args: impl Iterator<Item = String>, allowed: &[&str]) -> Result<Self> {
        let mut a = Args {
            positional: Vec::new(),
            flags: Vec::new(),
        };
        let mut it = args.peekable();
        while let Some(s) = it.next() {
            if !s.starts_with("--") {
                a.positional.push(s);
                continue;
            }
            let (name, inline) = match s.split_once('=') {
                Some((n, v)) => (n.to_string(), Some(v.to_string())),
                None => (s, None),
            };
            if !allowed.contains(&name.as_str()) {
                return Err(format!("unknown option {name}\n\n{USAGE}"));
            }
            let value = if VALUED.contains(&name.as_str()) {
                let v = inline.or_else(|| it.next());
                Some(v.ok_or_else(|| format!("{name} needs a value"))?)
            } else {
                None
            };
            a.flags.push((name, value));
        }
        Ok(a)
    }

    fn has(&self, flag: &str) -> bool {
        self.flags.iter().any(|f| f.0 == flag)
    }

    fn value(&self, flag: &str) -> Option<&str> {
        self.flags.iter().rev().find(|f| f.0 == flag)?.1.as_deref()
    }

    fn number(&self, flag: &str) -> Result<Option<u64>> {
        self.value(flag)
            .map(|v| {
                v.parse::<u64>()
                    .ok()
                    .filter(|&n| n > 0)
                    .ok_or_else(|| format!("{flag}: a positive integer, not {v:?}"))
            })
            .transpose()
    }

    fn firmware(&self) -> firmware::Options {
        firmware::Options {
            opt: self.value("--opt").map(str::to_string),
        }
    }
}

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let Some(cmd) = args.next() else {
        eprint!("{USAGE}");
        return ExitCode::FAILURE;
    };
    match dispatch(&cmd, args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask {cmd}: {e}");
            ExitCode::FAILURE
        }
    }
}

fn dispatch(cmd: &str, args: impl Iterator<Item = String>) -> Result {
    match cmd {
        "ci" => ci(&Args::parse(args, &["--fuzz-seconds"])?),
        "firmware" => firmware_cmd(&Args::parse(args, &["--opt"])?),
        "count-m4" => count_m4(&Args::parse(
            args,
            &["--opt", "--profile", "--list", "--no-gate", "--write-docs"],
        )?),
        "count-host" => count_host(&Args::parse(
            args,
            &["--iters", "--annotate", "--no-gate", "--write-docs"],
        )?),
        "count-peers" => count_peers(&Args::parse(args, &["--no-gate", "--write-docs"])?),
        "footprint" => footprint_cmd(&Args::parse(args, &["--opt", "--list", "--write-docs"])?),
        "fuzz" => fuzz_cmd(&Args::parse(args, &["--sanitizer"])?),
        "downstream" => Args::parse(args, &[]).and_then(|_| downstream::run()),
        "board" => Args::parse(args, &[]).and_then(|_| board::run()),
        "help" | "-h" | "--help" => {
            print!("{USAGE}");
            Ok(())
        }
        _ => Err(format!("unknown command\n\n{USAGE}")),
    }
}

fn firmware_cmd(a: &Args) -> Result {
    let o = a.firmware();
    firmware::ensure_tools()?;
    match a.positional.first().map_or("run", String::as_str) {
        "run" => firmware::run(&o),
        "panic-never" => firmware::panic_never_levels(&o),
        "all" => firmware::run(&o).and_then(|()| firmware::panic_never_levels(&o)),
        other => Err(format!(
            "firmware: unknown mode {other:?} (run | panic-never | all)"
        )),
    }
}

/// Gates apply to the image CI builds: not to another opt-level, nor when
/// asked not to.
fn gated(a: &Args) -> bool {
    if a.has("--opt") && !a.has("--no-gate") {
        println!("(gates not applied: the budgets are for the default opt-level)");
    }
    !a.has("--no-gate") && !a.has("--opt")
}

fn count_m4(a: &Args) -> Result {
    firmware::ensure_tools()?;
    let c = firmware::count_m4(&a.firmware(), a.value("--profile"), a.has("--list"))?;
    if a.has("--write-docs") {
        docs::write(docs::M4, &docs::m4_tables(&c))?;
    }
    if gated(a) {
        step("gates (Cortex-M4)");
        budget::gate(&firmware::gates(&c))?;
    }
    Ok(())
}

fn count_host(a: &Args) -> Result {
    let o = host::Options {
        patterns: a.positional.clone(),
        iters: a.number("--iters")?,
        annotate: a.has("--annotate"),
    };
    // Gates need the default call counts (per-call figures shift with the
    // loop's share otherwise).
    let gate = !a.has("--no-gate") && o.iters.is_none();
    let counts = host::count(&o, gate)?;
    if a.has("--write-docs") {
        docs::write(docs::HOST, &docs::host_table(&counts, &host::tools()))?;
    }
    if gate {
        step("gates (host)");
        budget::gate(&host::gates(&counts))?;
    }
    Ok(())
}

fn count_peers(a: &Args) -> Result {
    let ours = host::count(&fkj_only(), false)?;
    let p = peers::count()?;
    let gates = peers::ratios(&ours, &p);
    if a.has("--write-docs") {
        let ours = peers::ours(&ours).ok_or("count-peers: our FK+J was not counted")?;
        let tools = format!("{}, {}", host::tools(), peers::tools());
        docs::write(docs::PEERS, &docs::peers_table(ours, &p, &tools))?;
    }
    if !a.has("--no-gate") {
        step("gates (peers)");
        budget::gate(&gates)?;
    }
    Ok(())
}

/// Our elbow FK+J alone, the count the peer ratios divide by.
fn fkj_only() -> host::Options {
    host::Options {
        patterns: vec![budget::HOST[0].0.to_string()],
        ..host::Options::default()
    }
}

fn footprint_cmd(a: &Args) -> Result {
    firmware::ensure_tools()?;
    if a.has("--write-docs") {
        return footprint_by_level(a);
    }
    let o = a.firmware();
    step("footprint of the measurement image");
    let elf = firmware::build(&o, &[])?;
    firmware::print_footprint(&elf)?;
    step("footprint of the f32 control path alone (features f32-only)");
    let small = firmware::build(&o, &["f32-only"])?;
    footprint::print_sections(&elf::sections(&small)?);
    footprint::print_library_share(&elf::nm(&small, &["-C"])?);
    footprint::print_control_path(&small, a.has("--list"))?;
    cabi::footprint()?;
    Ok(())
}

/// The release opt-levels of the footprint table: the image's own (3)
/// first, then the two most firmware ships for flash.
const FOOTPRINT_LEVELS: [&str; 3] = ["3", "s", "z"];

/// Counts the image at each of [`FOOTPRINT_LEVELS`] and rewrites the
/// footprint table of `docs/performance.md`.
fn footprint_by_level(a: &Args) -> Result {
    if a.has("--opt") {
        return Err("footprint --write-docs measures every opt-level: drop --opt".into());
    }
    let mut rows = Vec::new();
    for level in FOOTPRINT_LEVELS {
        let o = firmware::Options {
            opt: Some(level.to_string()),
        };
        rows.push((level, firmware::footprint_at(&o, a.has("--list"))?));
    }
    // Leave the default image built, for a run or count that follows.
    firmware::build(&firmware::Options::default(), &[])?;
    docs::write(docs::FOOTPRINT, &docs::footprint_table(&rows))
}

fn fuzz_cmd(a: &Args) -> Result {
    let mut pos = a.positional.iter();
    let seconds = match pos.next() {
        None => 300,
        Some(s) => s
            .parse()
            .map_err(|_| format!("fuzz: SECONDS must be an integer, not {s:?}"))?,
    };
    let targets: Vec<String> = pos.cloned().collect();
    if let Some(t) = targets
        .iter()
        .find(|t| !fuzz::TARGETS.contains(&t.as_str()))
    {
        return Err(format!(
            "fuzz: unknown target {t:?} ({})",
            fuzz::TARGETS.join(" ")
        ));
    }
    fuzz::run(&fuzz::Options {
        seconds,
        targets,
        sanitizer: a.value("--sanitizer").unwrap_or("none").to_string(),
    })
}

/// `cargo fmt -- --check` and `cargo clippy` of a separate workspace.
fn lint(dir: &str, clippy: &[&[&str]]) -> Result {
    let root = util::root().join(dir);
    util::run(
        Command::new("cargo")
            .current_dir(&root)
            .args(["fmt", "--", "--check"]),
    )?;
    for extra in clippy {
        let mut c = Command::new("cargo");
        c.current_dir(&root).arg("clippy").args(*extra);
        util::run(c.args(["--", "-D", "warnings"]))?;
    }
    Ok(())
}

/// What CI runs after the workspace's fmt, clippy, tests, no_std build and
/// docs (`.ci/run`): every firmware and tooling check, and the gates.
fn ci(a: &Args) -> Result {
    let fuzz_seconds = a.number("--fuzz-seconds")?.unwrap_or(20);
    let o = firmware::Options::default();
    firmware::ensure_tools()?;
    step("firmware: fmt, clippy (thumbv7em-none-eabihf)");
    lint(
        "firmware",
        &[&["--release"], &["--release", "--features", "f32-only"]],
    )?;
    firmware::run(&o)?;
    firmware::panic_never_levels(&o)?;
    let m4 = firmware::count_m4(&o, None, false)?;
    // The gated workloads only: the full table is `count-host --write-docs`.
    let gated_only = host::Options {
        patterns: budget::HOST.iter().map(|g| g.0.to_string()).collect(),
        ..host::Options::default()
    };
    let counts = host::count(&gated_only, true)?;
    let p = peers::count()?;
    step("gates");
    let mut all = firmware::gates(&m4);
    all.extend(host::gates(&counts));
    all.extend(peers::ratios(&counts, &p));
    budget::gate(&all)?;
    downstream::run()?;
    board::run()?;
    step("fuzz crate: fmt");
    lint("fuzz", &[])?;
    fuzz::run(&fuzz::Options {
        seconds: fuzz_seconds,
        targets: Vec::new(),
        sanitizer: "none".into(),
    })?;
    step("xtask ci passed");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str, allowed: &[&str]) -> Result<Args> {
        Args::parse(s.split_whitespace().map(String::from), allowed)
    }

    #[test]
    fn flags_values_and_positionals() {
        let a = parse(
            "law6/* --iters 5 --annotate fkj/*",
            &["--iters", "--annotate"],
        )
        .unwrap();
        assert_eq!(a.positional, ["law6/*", "fkj/*"]);
        assert_eq!(a.number("--iters").unwrap(), Some(5));
        assert!(a.has("--annotate"));
        let a = parse("--opt=s", &["--opt"]).unwrap();
        assert_eq!(a.value("--opt"), Some("s"));
    }

    #[test]
    fn bad_command_lines_are_refused() {
        assert!(parse("--bogus", &["--opt"]).is_err());
        assert!(parse("--opt", &["--opt"]).is_err());
        let a = parse("--iters 0", &["--iters"]).unwrap();
        assert!(a.number("--iters").is_err());
        assert!(dispatch("nope", std::iter::empty()).is_err());
    }
}
