//! Runs each cargo-fuzz target for a while and reports executions and
//! crashes; fails on any crash.
//!
//! Corpora grow in `fuzz/corpus/<target>/`, crashing inputs land in
//! `fuzz/artifacts/<target>/` and logs in `fuzz/logs/`. The default
//! sanitizer, `none`, works on stable; another one needs nightly features,
//! so `RUSTC_BOOTSTRAP=1` is set for it. The library forbids unsafe code,
//! so the sanitizers add little beyond libFuzzer's coverage-guided search.

use std::fs;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

use crate::util::{self, Result, ctx, step};

/// Every fuzz target, in the order they run.
pub const TARGETS: [&str; 5] = ["graph_formation", "laws", "arm", "impedance", "hitl"];

/// Options of `fuzz`.
#[derive(Clone, Debug)]
pub struct Options {
    pub seconds: u64,
    /// Targets to run (all when empty).
    pub targets: Vec<String>,
    pub sanitizer: String,
}

fn files_in(dir: &Path) -> usize {
    fs::read_dir(dir).map_or(0, |d| {
        d.filter_map(|e| e.ok())
            .filter(|e| e.path().is_file())
            .count()
    })
}

/// The last `stat::number_of_executed_units:` of a libFuzzer log.
pub fn executions(log: &str) -> Option<u64> {
    log.lines()
        .filter_map(|l| l.strip_prefix("stat::number_of_executed_units:"))
        .filter_map(|v| v.trim().parse().ok())
        .next_back()
}

pub fn run(o: &Options) -> Result {
    util::need_cargo_tool("fuzz", "cargo-fuzz")?;
    let root = util::root();
    let fuzz = root.join("fuzz");
    ctx(fs::create_dir_all(fuzz.join("logs")), "fuzz/logs")?;
    let targets: Vec<&str> = if o.targets.is_empty() {
        TARGETS.to_vec()
    } else {
        o.targets.iter().map(String::as_str).collect()
    };
    step(&format!(
        "fuzz: {} for {} s each (sanitizer {})",
        targets.join(" "),
        o.seconds,
        o.sanitizer
    ));
    let mut failed = Vec::new();
    for t in targets {
        let artifacts = fuzz.join("artifacts").join(t);
        let before = files_in(&artifacts);
        let log_path = fuzz.join("logs").join(format!("{t}.log"));
        let log = ctx(fs::File::create(&log_path), "fuzz log")?;
        let start = Instant::now();
        let mut c = Command::new("cargo");
        c.current_dir(&root)
            .args(["fuzz", "run", "-s", &o.sanitizer, t, "--"])
            .arg(format!("-max_total_time={}", o.seconds))
            .arg("-print_final_stats=1")
            .stdout(ctx(log.try_clone(), "fuzz log")?)
            .stderr(log);
        if o.sanitizer != "none" {
            c.env("RUSTC_BOOTSTRAP", "1");
        }
        let ok = ctx(c.status(), "cargo fuzz")?.success();
        let took = start.elapsed().as_secs();
        let text = fs::read_to_string(&log_path).unwrap_or_default();
        let crashes = files_in(&artifacts).saturating_sub(before);
        let execs = executions(&text).map_or("?".to_string(), |n| n.to_string());
        println!(
            "{t}: {} s (run {took} s incl. build), {execs} executions, {crashes} crashes",
            o.seconds
        );
        if !ok || crashes > 0 {
            let keys = [
                "panicked at",
                "SUMMARY",
                "artifact_prefix",
                "Test unit written",
            ];
            text.lines()
                .filter(|l| keys.iter().any(|k| l.contains(k)))
                .take(5)
                .for_each(|l| println!("  {l}"));
            failed.push(t);
        }
    }
    if failed.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "fuzz: failed: {} (logs in fuzz/logs/)",
            failed.join(" ")
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn final_stats() {
        let log = "INFO: x\nstat::number_of_executed_units: 12\nstat::number_of_executed_units: 3303397\nstat::peak_rss_mb: 40\n";
        assert_eq!(executions(log), Some(3_303_397));
        assert_eq!(executions("nothing"), None);
    }
}
