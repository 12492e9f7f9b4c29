//! Peer counting harness for `cargo xtask count-peers`: the `k` crate's
//! FK+J of the elbow arm, on the joint pool of the host workload
//! `fkj/elbow/f64`, each call inside the `#[inline(never)]` function
//! [`measure`] so that `valgrind --tool=callgrind
//! --toggle-collect='count_peers::measure*'` counts exactly those calls.
//!
//! ```text
//! count-peers --list              the workload names
//! count-peers --reference         the arm, the pool and our FK+J, as text
//! count-peers WORKLOAD [ITERS]    checks the peer against ours on the whole
//!                                 pool, then runs it; prints
//!                                 "WORKLOAD ITERS 1 call"
//! ```
//!
//! The Pinocchio harness (`peers/pinocchio/fkj.cpp`) reads `--reference`
//! and counts the same way, under the same toggle.

use core::hint::black_box;
use std::process::ExitCode;

use hitl_peers::k_elbow;
use hitl_peers::reference::{self, TOL};
use hitl_workloads::seeded::POOL;

/// The counted region, as in `count-host`: `iters` calls of `f`, each
/// result passed through `black_box`.
#[inline(never)]
fn measure<R>(iters: usize, mut f: impl FnMut(usize) -> R) {
    for i in 0..iters {
        black_box(f(black_box(i)));
    }
}

/// `k`'s FK+J, after checking it against ours on every joint vector.
fn k_fkj(iters: usize) -> Result<(), String> {
    let chain = k_elbow::elbow::<f64>(|x| x);
    let samples = reference::samples();
    for s in &samples {
        let (p, j) = chain.fk_jacobian(&s.q);
        let d = s.max_diff(&p, &j);
        if d > TOL {
            return Err(format!("k differs from ours by {d:e} at q = {:?}", s.q));
        }
    }
    let pool: Vec<[f64; 3]> = samples.iter().map(|s| s.q).collect();
    measure(iters, |i| chain.fk_jacobian(&pool[i % POOL]));
    Ok(())
}

/// A named workload, its default call count and its runner.
type Workload = (&'static str, usize, fn(usize) -> Result<(), String>);

const WORKLOADS: &[Workload] = &[("fkj/elbow/f64/k", 10_000, k_fkj)];

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let run = |name: &str, iters: Option<&String>| -> Result<(), String> {
        let &(name, default, f) = WORKLOADS
            .iter()
            .find(|w| w.0 == name)
            .ok_or_else(|| format!("unknown workload {name:?} (see --list)"))?;
        let iters = match iters.map(|s| s.parse::<usize>()) {
            None => default,
            Some(Ok(n)) if n > 0 => n,
            Some(_) => return Err("ITERS must be a positive integer".into()),
        };
        f(iters)?;
        println!("{name} {iters} 1 call");
        Ok(())
    };
    let r = match args.first().map(String::as_str) {
        None | Some("--help" | "-h") => {
            Err("usage: count-peers --list | --reference | WORKLOAD [ITERS]".into())
        }
        Some("--list") => {
            WORKLOADS.iter().for_each(|w| println!("{}", w.0));
            Ok(())
        }
        Some("--reference") => {
            print!("{}", reference::text());
            Ok(())
        }
        Some(name) => run(name, args.get(1)),
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("count-peers: {e}");
            ExitCode::FAILURE
        }
    }
}
