//! Host instruction counts (x86-64, release) under valgrind's callgrind:
//! repeatable, unlike wall-clock time on a shared machine.
//!
//! The harness (`workloads/src/bin/count-host.rs`) runs one named workload
//! many times inside an `#[inline(never)]` function `count_host::measure`;
//! callgrind runs with `--toggle-collect=count_host::measure*`, so it counts
//! only the calls inside it (not set-up, input generation or process
//! start-up). The harness prints `NAME ITERS UNITS UNIT`; a workload's count
//! per call is the collected total over `ITERS`, and per unit (edge, for
//! the formation laws) over `ITERS * UNITS`.

use std::ffi::OsString;
use std::fs;
use std::path::Path;
use std::process::{Command, Stdio};

use crate::budget::{self, Budget};
use crate::util::{self, Result, TempFile, ctx, step};

/// One workload's count.
#[derive(Clone, Debug, PartialEq)]
pub struct Count {
    pub name: String,
    pub iters: u64,
    pub total: u64,
    pub units: u64,
    pub unit: String,
}

impl Count {
    pub fn per_call(&self) -> f64 {
        self.total as f64 / self.iters as f64
    }
    pub fn per_unit(&self) -> f64 {
        self.per_call() / self.units as f64
    }
}

/// Options of `count-host`.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// Workloads to count: names or globs with `*` (all when empty).
    pub patterns: Vec<String>,
    /// Calls per workload, instead of each workload's default.
    pub iters: Option<u64>,
    /// Also print callgrind_annotate's profile of each workload.
    pub annotate: bool,
}

/// `*` matches any run of characters; everything else itself.
pub fn glob(pattern: &str, name: &str) -> bool {
    let mut parts = pattern.split('*');
    let first = parts.next().unwrap_or("");
    let Some(mut rest) = name.strip_prefix(first) else {
        return false;
    };
    let parts: Vec<&str> = parts.collect();
    let Some((last, middle)) = parts.split_last() else {
        return rest.is_empty();
    };
    for p in middle {
        match rest.find(p) {
            Some(i) => rest = &rest[i + p.len()..],
            None => return false,
        }
    }
    rest.len() >= last.len() && rest.ends_with(last)
}

/// Parses the harness's `NAME ITERS UNITS UNIT` line.
pub fn parse_ran(line: &str) -> Option<(u64, u64, String)> {
    let mut f = line.split_whitespace().skip(1);
    let iters = f.next()?.parse().ok()?;
    let units = f.next()?.parse().ok()?;
    Some((iters, units, f.next()?.to_string()))
}

/// The `totals:` (or `summary:`) line of a callgrind output file.
pub fn parse_totals(text: &str) -> Option<u64> {
    text.lines()
        .find_map(|l| {
            l.strip_prefix("totals:")
                .or_else(|| l.strip_prefix("summary:"))
        })
        .and_then(|v| v.split_whitespace().next()?.parse().ok())
}

/// A counting harness: the command that runs one workload (the program and
/// any arguments before `WORKLOAD [ITERS]`), and the function whose calls
/// callgrind counts (`--toggle-collect`).
pub struct Harness {
    pub command: Vec<OsString>,
    pub toggle: &'static str,
}

impl Harness {
    /// `count-host`'s harness.
    fn host(bin: &Path) -> Self {
        Self {
            command: vec![bin.into()],
            toggle: "count_host::measure*",
        }
    }
}

/// Counts workload `name` of harness `h` under callgrind.
pub fn count_one(h: &Harness, name: &str, o: &Options) -> Result<Count> {
    let out = TempFile::new(&format!("cg-{}", name.replace('/', "_")));
    let mut c = Command::new("valgrind");
    c.arg("--tool=callgrind")
        .arg(format!("--callgrind-out-file={}", out.0.display()))
        .arg(format!("--toggle-collect={}", h.toggle))
        .args(&h.command)
        .arg(name);
    if let Some(n) = o.iters {
        c.arg(n.to_string());
    }
    let run = ctx(c.stdin(Stdio::null()).output(), "valgrind")?;
    if !run.status.success() {
        eprintln!("{}", String::from_utf8_lossy(&run.stderr));
        return Err(format!("{name}: the harness failed ({})", run.status));
    }
    let stdout = String::from_utf8_lossy(&run.stdout);
    let (iters, units, unit) = stdout
        .lines()
        .find_map(parse_ran)
        .ok_or_else(|| format!("{name}: no `NAME ITERS UNITS UNIT` line"))?;
    let cg = ctx(fs::read_to_string(&out.0), "callgrind output")?;
    let total = parse_totals(&cg).ok_or_else(|| format!("{name}: no totals"))?;
    if total == 0 || iters == 0 || units == 0 {
        return Err(format!("{name}: zero count"));
    }
    if o.annotate {
        let mut a = Command::new("callgrind_annotate");
        a.arg("--auto=no").arg(&out.0);
        let text = util::output(&mut a)?;
        text.lines()
            .skip_while(|l| !l.contains("file:function"))
            .take(25)
            .for_each(|l| println!("    {l}"));
    }
    let name = name.to_string();
    Ok(Count {
        name,
        iters,
        total,
        units,
        unit,
    })
}

/// Counts the selected workloads (every gated one too when `gated`).
pub fn count(o: &Options, gated: bool) -> Result<Vec<Count>> {
    util::need_debian(&[("valgrind", "valgrind")])?;
    step("build the counting harness (release)");
    let bin = util::release_bin("hitl-workloads", "count-host")?;
    let all = util::output(Command::new(&bin).arg("--list"))?;
    let harness = Harness::host(&bin);
    let names: Vec<&str> = all
        .lines()
        .map(str::trim)
        .filter(|n| !n.is_empty())
        .filter(|n| {
            o.patterns.is_empty()
                || o.patterns.iter().any(|p| glob(p, n))
                || (gated && budget::HOST.iter().any(|g| g.0 == *n))
        })
        .collect();
    if names.is_empty() {
        return Err("count-host: no workload matches".into());
    }
    step("instructions per workload (callgrind)");
    print_header();
    let mut counts = Vec::new();
    for n in names {
        let c = count_one(&harness, n, o).map_err(|e| format!("count-host: {e}"))?;
        print_count(&c);
        counts.push(c);
    }
    println!("(x86-64 host, release; the harness's own loop and black_box are included)");
    Ok(counts)
}

/// The header of [`print_count`]'s lines.
pub fn print_header() {
    println!(
        "{:<24} {:>8} {:>14} {:>12} {:>12}",
        "workload", "iters", "instructions", "per call", "per unit"
    );
}

/// One workload's line: calls, instructions, per call, per unit.
pub fn print_count(c: &Count) {
    let unit = if c.unit == "call" {
        "-".to_string()
    } else {
        format!("{:.2}/{}", c.per_unit(), c.unit)
    };
    println!(
        "{:<24} {:>8} {:>14} {:>12.1} {:>12}",
        c.name,
        c.iters,
        c.total,
        c.per_call(),
        unit
    );
}

/// `valgrind-3.19.0, rustc 1.95.0 (...)`, for the record of what measured.
pub fn tools() -> String {
    let valgrind = util::output(Command::new("valgrind").arg("--version"))
        .map_or_else(|_| "valgrind ?".into(), |v| v.trim().to_string());
    format!("{valgrind}, {}", util::rustc_version())
}

/// The host gates on the counts; a gated workload that was not counted
/// fails.
pub fn gates(counts: &[Count]) -> Vec<(Budget, f64)> {
    budget::HOST
        .iter()
        .map(|&(name, per_unit, b)| {
            let v = counts
                .iter()
                .find(|c| c.name == name)
                .map_or(f64::INFINITY, |c| {
                    if per_unit { c.per_unit() } else { c.per_call() }
                });
            (b, v)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn globs() {
        assert!(glob("*", "fkj/elbow/f64"));
        assert!(glob("law9f/*", "law9f/3d/3/f64"));
        assert!(!glob("law9f/*", "law6/3d/3/f64"));
        assert!(glob("fkj/*/f64", "fkj/scara/f64"));
        assert!(!glob("fkj/*/f64", "fkj/scara/f32"));
        assert!(glob("harness", "harness"));
        assert!(!glob("harness", "harness2"));
        assert!(glob("*3d*f32", "law6/3d/10000/f32"));
    }

    #[test]
    fn harness_lines_and_callgrind_totals() {
        assert_eq!(
            parse_ran("law6/3d/100/f64 1000 300 edge"),
            Some((1000, 300, "edge".into()))
        );
        assert_eq!(parse_ran("garbage"), None);
        let cg = "version: 1\ncreator: callgrind\nevents: Ir\nsummary: 2080000\ntotals: 2080000\n";
        assert_eq!(parse_totals(cg), Some(2_080_000));
    }

    #[test]
    fn gates_per_call_and_per_edge() {
        let c = |name: &str, total, iters, units| Count {
            name: name.into(),
            iters,
            total,
            units,
            unit: "edge".into(),
        };
        let counts = [
            c("fkj/elbow/f64", 2_080_000, 10_000, 1),
            c("law6/3d/10000/f64", 48_050 * 300, 10, 30_000),
        ];
        let g = gates(&counts);
        assert_eq!(g[0].1, 208.0);
        assert!((g[1].1 - 48.05).abs() < 1e-9);
        assert!(budget::gate(&g).is_ok());
        assert_eq!(gates(&counts[..1])[1].1, f64::INFINITY);
    }
}
