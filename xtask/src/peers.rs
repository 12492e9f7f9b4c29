//! The elbow FK+J of peer libraries, counted like ours (`host.rs`): the
//! `k` crate (`peers/src/bin/count-peers.rs`) and Pinocchio
//! (`peers/pinocchio/fkj.cpp`, built here with g++ against Pinocchio's
//! PyPI package). Both harnesses first check that the peer reproduces our
//! position and Jacobian on every joint vector of the pool (within 1e-12),
//! then run it inside a function `count_peers::measure`, which callgrind
//! toggles on. The gates compare each peer's count per call with ours
//! (`fkj/elbow/f64` of `count-host`): same arm, same joint vectors, same
//! harness loop on both sides.

use std::env;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Instant, SystemTime};

use crate::budget::{self, Budget};
use crate::host::{self, Count, Harness};
use crate::util::{self, Result, ctx, step};

/// Pinocchio's PyPI distribution and the Eigen headers it is built
/// against, pinned so that every machine counts the same code.
pub const PINOCCHIO: &str = "pin==4.1.0";
const EIGEN: &str = "cmeel-eigen==3.4.1";

/// The function both peer harnesses count inside.
const TOGGLE: &str = "count_peers::measure*";

/// The preprocessor definitions Pinocchio's CMake package gives its users:
/// Boost.MPL lists long enough for Pinocchio's joint variant, and the
/// declarations of the instantiations compiled into `libpinocchio_default`
/// (so the algorithms run as Pinocchio's own release build compiled them).
const DEFINES: [&str; 5] = [
    "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
    "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
    "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
    "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
    "-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION",
];

/// Cargo's target directory, where the peers' installs and builds live.
fn target_dir() -> PathBuf {
    env::var_os("CARGO_TARGET_DIR").map_or_else(|| util::root().join("target"), PathBuf::from)
}

fn modified(p: &Path) -> Option<SystemTime> {
    fs::metadata(p).and_then(|m| m.modified()).ok()
}

/// Installs Pinocchio and Eigen from PyPI into `dir` (with pip's
/// `--target`, outside any Python environment) unless `dir` holds this
/// very install; returns its `cmeel.prefix`.
fn install_pinocchio(dir: &Path) -> Result<PathBuf> {
    let stamp = dir.join("xtask-installed");
    let spec = format!("{PINOCCHIO} {EIGEN}\n");
    let prefix = dir.join("cmeel.prefix");
    if fs::read_to_string(&stamp).is_ok_and(|s| s == spec) {
        return Ok(prefix);
    }
    step(&format!(
        "install {PINOCCHIO} and {EIGEN} from PyPI (pip --target)"
    ));
    if dir.exists() {
        ctx(fs::remove_dir_all(dir), &dir.display().to_string())?;
    }
    let mut pip = Command::new("pip3");
    pip.args([
        "install",
        "--quiet",
        "--disable-pip-version-check",
        "--target",
    ]);
    util::run(pip.arg(dir).args([PINOCCHIO, EIGEN]))?;
    ctx(fs::write(&stamp, spec), "install stamp")?;
    Ok(prefix)
}

/// Builds the Pinocchio harness into `out` unless it is newer than its
/// source and the install.
fn build_pinocchio(prefix: &Path, out: &Path) -> Result<()> {
    let src = util::root().join("peers").join("pinocchio").join("fkj.cpp");
    let stamp = prefix.parent().map(|d| d.join("xtask-installed"));
    let fresh = modified(out).is_some_and(|built| {
        [Some(src.clone()), stamp]
            .iter()
            .flatten()
            .all(|p| modified(p).is_some_and(|m| m <= built))
    });
    if fresh {
        return Ok(());
    }
    step("build peers/pinocchio/fkj.cpp (g++ -O3, baseline x86-64 as the Rust side)");
    let lib = prefix.join("lib");
    let mut gxx = Command::new("g++");
    gxx.args(["-std=c++17", "-O3", "-DNDEBUG"]).args(DEFINES);
    gxx.arg(format!("-I{}", prefix.join("include").display()))
        .arg(format!("-I{}", prefix.join("include/eigen3").display()))
        .arg(&src)
        .arg("-o")
        .arg(out)
        .arg(format!("-L{}", lib.display()))
        .arg(format!("-Wl,-rpath,{}", lib.display()))
        .arg("-lpinocchio_default");
    util::run(&mut gxx)
}

/// Installs and builds what the peers need (printing how long the
/// Pinocchio install and build took), then counts each peer.
pub fn count() -> Result<Vec<Count>> {
    util::need_debian(&[
        ("valgrind", "valgrind"),
        ("g++", "g++"),
        ("pip3", "python3-pip"),
    ])?;
    let dir = target_dir().join("peers");
    ctx(fs::create_dir_all(&dir), &dir.display().to_string())?;
    step("build the k harness (release)");
    let k = util::release_bin("hitl-peers", "count-peers")?;
    let reference = dir.join("reference.txt");
    let text = util::output(Command::new(&k).arg("--reference"))?;
    ctx(fs::write(&reference, text), "reference.txt")?;
    let t = Instant::now();
    let prefix = install_pinocchio(&dir.join("pinocchio"))?;
    let pinocchio_install = t.elapsed();
    let fkj = dir.join("fkj-pinocchio");
    let t = Instant::now();
    build_pinocchio(&prefix, &fkj)?;
    let pinocchio_build = t.elapsed();
    println!(
        "pinocchio: install {:.0} s, build {:.0} s (0 when already done)",
        pinocchio_install.as_secs_f64(),
        pinocchio_build.as_secs_f64()
    );
    let harnesses = [
        ("fkj/elbow/f64/k", vec![k.into()]),
        (
            "fkj/elbow/f64/pinocchio",
            vec![fkj.into(), reference.into()],
        ),
    ];
    step("instructions per peer workload (callgrind)");
    host::print_header();
    let mut counts = Vec::new();
    for (name, command) in harnesses {
        let h = Harness {
            command,
            toggle: TOGGLE,
        };
        let c = host::count_one(&h, name, &host::Options::default())
            .map_err(|e| format!("count-peers: {e}"))?;
        host::print_count(&c);
        counts.push(c);
    }
    Ok(counts)
}

/// Our count the ratios divide by: `count-host`'s `fkj/elbow/f64`.
pub fn ours(host: &[Count]) -> Option<&Count> {
    let name = budget::HOST[0].0;
    host.iter().find(|c| c.name == name)
}

/// Each peer's count per call over ours; NaN (which fails its floor) when
/// either was not counted.
pub fn ratios(host: &[Count], peers: &[Count]) -> Vec<(Budget, f64)> {
    let ours = ours(host).map_or(f64::NAN, Count::per_call);
    budget::PEERS
        .iter()
        .map(|&(name, b)| {
            let theirs = peers
                .iter()
                .find(|c| c.name == name)
                .map_or(f64::NAN, Count::per_call);
            (b, theirs / ours)
        })
        .collect()
}

/// `g++ 12.2.0, pin==4.1.0, k 0.32.0`, for the record of what measured.
pub fn tools() -> String {
    let gxx = util::output(Command::new("g++").arg("-dumpfullversion"))
        .map_or_else(|_| "?".into(), |v| v.trim().to_string());
    let lock = fs::read_to_string(util::root().join("Cargo.lock")).unwrap_or_default();
    let k = lock_version(&lock, "k").unwrap_or("?");
    format!("g++ {gxx}, {PINOCCHIO} ({EIGEN}), k {k}")
}

/// The version of package `name` in a `Cargo.lock`.
fn lock_version<'a>(lock: &'a str, name: &str) -> Option<&'a str> {
    let key = format!("name = \"{name}\"");
    let mut lines = lock.lines();
    lines.find(|l| *l == key)?;
    lines
        .next()?
        .strip_prefix("version = \"")?
        .strip_suffix('"')
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count(name: &str, total: u64) -> Count {
        Count {
            name: name.into(),
            iters: 10_000,
            total,
            units: 1,
            unit: "call".into(),
        }
    }

    #[test]
    fn ratios_divide_the_peer_by_ours_and_fail_when_missing() {
        let host = [count("fkj/elbow/f64", 2_110_000)];
        let peers = [
            count("fkj/elbow/f64/k", 53_770_000),
            count("fkj/elbow/f64/pinocchio", 18_060_000),
        ];
        let r = ratios(&host, &peers);
        assert!((r[0].1 - 5377.0 / 211.0).abs() < 1e-12);
        assert!((r[1].1 - 1806.0 / 211.0).abs() < 1e-12);
        assert!(budget::gate(&r).is_ok());
        // Ours slower by a third: both ratios fall under their floors.
        let slow = [count("fkj/elbow/f64", 2_813_000)];
        assert!(budget::gate(&ratios(&slow, &peers)).is_err());
        assert!(ratios(&[], &peers).iter().all(|g| g.1.is_nan()));
        assert!(budget::gate(&ratios(&host, &peers[..1])).is_err());
    }

    #[test]
    fn versions_from_the_lock_file() {
        let lock = "[[package]]\nname = \"k\"\nversion = \"0.32.0\"\nsource = \"x\"\n";
        assert_eq!(lock_version(lock, "k"), Some("0.32.0"));
        assert_eq!(lock_version(lock, "kk"), None);
    }
}
