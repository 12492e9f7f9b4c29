//! Each follower runs its own per-robot controller from relative
//! measurements in its own frame, with measurement delay and dropouts, next
//! to the centralised HITL loop of the same scenario.
//!
//! ```text
//! cargo run --release --example decentralized [-- --config FILE]
//! ```
//!
//! `--config FILE` takes the base scenario from a TOML or JSON file
//! (`examples/configs/paper.toml` is the paper's).
//!
//! With no delay and no dropouts the two runs agree to rounding; with them
//! the formation still holds, and the table says by how much it degrades.

#[path = "common/config.rs"]
mod config;

use hitl_sim::{DecentralizedScenario, LawKind, PaperScenario};

fn main() -> Result<(), Box<dyn core::error::Error>> {
    let (file, _) = config::from_args();
    let base = PaperScenario {
        law: LawKind::Modified,
        feedback: false,
        ..file
    };
    println!(
        "{:>9} {:>8} {:>16} {:>18} {:>18} {:>9}",
        "delay", "dropout", "max |Δx| [m]", "central dist pk", "decentral dist pk", "dropped"
    );
    println!(
        "{:>9} {:>8} {:>16} {:>18} {:>18} {:>9}",
        "[ms]", "", "", "[mm]", "[mm]", "readings"
    );
    for (delay, dropout) in [(0, 0.0), (5, 0.0), (20, 0.0), (0, 0.1), (0, 0.3), (20, 0.3)] {
        let s = DecentralizedScenario {
            base,
            delay_ticks: delay,
            dropout,
            max_age: 0.05,
        }
        .run()?;
        let pk = |w: &hitl_sim::WindowedStats<f64>| w.first.peak().max(w.later.peak()) * 1e3;
        println!(
            "{:>9} {:>8.2} {:>16.3e} {:>18.2} {:>18.2} {:>9}",
            delay as f64 * base.config.period * 1e3,
            dropout,
            s.max_divergence,
            pk(&s.central_distance),
            pk(&s.decentral_distance),
            s.dropped
        );
    }
    Ok(())
}
