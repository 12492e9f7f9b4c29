//! A libFuzzer-free runner of the fuzz harnesses: replays the committed
//! inputs (`fuzz/corpus/<target>/`, `fuzz/regressions/<target>/`), then feeds
//! each harness seeded pseudo-random inputs for a fixed time. Deterministic
//! for a given seed and iteration count; no coverage guidance (that is what
//! `cargo fuzz run` adds).
//!
//! ```text
//! cargo run --release --no-default-features --bin smoke -- [SECONDS] [TARGET...]
//! ```
//!
//! Prints one line per target (`<target>: <n> executions, <c> crashes`)
//! and exits non-zero if any input panicked; crashing inputs are written to
//! `fuzz/artifacts/<target>/smoke-crash-<i>`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use hitl_formation_fuzz::TARGETS;

struct XorShift(u64);

impl XorShift {
    fn next(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }
}

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|rd| rd.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    v.retain(|p| p.is_file());
    v.sort();
    v
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let seconds: f64 = args.first().and_then(|s| s.parse().ok()).unwrap_or(20.0);
    let wanted: Vec<&str> = args.iter().skip(1).map(String::as_str).collect();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // Quiet panics: each one is counted and reported below.
    std::panic::set_hook(Box::new(|info| {
        eprintln!("panic: {info}");
    }));
    let mut failed = false;
    for (name, run) in TARGETS {
        if !wanted.is_empty() && !wanted.contains(&name) {
            continue;
        }
        let mut execs = 0u64;
        let mut crashes = 0u64;
        let on_input = |data: &[u8], execs: &mut u64, crashes: &mut u64| {
            *execs += 1;
            if std::panic::catch_unwind(|| run(data)).is_err() {
                let dir = root.join("artifacts").join(name);
                let _ = std::fs::create_dir_all(&dir);
                let path = dir.join(format!("smoke-crash-{}", *crashes));
                let _ = std::fs::write(&path, data);
                eprintln!("{name}: crash, input written to {}", path.display());
                *crashes += 1;
            }
        };
        let mut replayed = 0;
        for sub in ["corpus", "regressions"] {
            for f in files(&root.join(sub).join(name)) {
                if let Ok(data) = std::fs::read(&f) {
                    on_input(&data, &mut execs, &mut crashes);
                    replayed += 1;
                }
            }
        }
        let mut rng = XorShift(0x9E37_79B9_7F4A_7C15 ^ name.len() as u64);
        let deadline = Instant::now() + Duration::from_secs_f64(seconds);
        let mut buf = Vec::with_capacity(4096);
        while Instant::now() < deadline {
            for _ in 0..64 {
                let len = (rng.next() % 1024) as usize;
                buf.clear();
                while buf.len() < len {
                    buf.extend_from_slice(&rng.next().to_le_bytes());
                }
                buf.truncate(len);
                // Sprinkle special-value tags (0..=11) so NaN, infinities,
                // subnormals and huge values are common.
                for i in 0..len / 8 {
                    let at = (rng.next() as usize) % len.max(1);
                    if at < buf.len() {
                        buf[at] = (rng.next() % 12) as u8;
                    }
                    let _ = i;
                }
                on_input(&buf, &mut execs, &mut crashes);
            }
        }
        println!("{name}: {execs} executions ({replayed} replayed), {crashes} crashes");
        failed |= crashes > 0;
    }
    if failed {
        std::process::exit(1);
    }
}
