//! The paper's claims, measured fairly (`docs/design.md#the-fair-comparison`).
//!
//! At each point of a sweep (the documented scenario `PaperScenario::paper`,
//! then one parameter moved: the leader's amplitude and frequency, the
//! followers' joint-rate limit, and a slow leader, where the formation is
//! held), each law runs at its best gains from a grid, under the same
//! constraint: the stability margin `1 − ρ` of the linearised sampled loop
//! at least that of the paper's law (9) gains, and the same rate limits.
//! The score is the followers' whole-run RMS shape error (the shape placed
//! at the leader with the best-fitting rotation). Law (9) at its tuned gains
//! then runs again with haptic feedback. Every row shows the hand's
//! deviation from its intended path and the leader's speed beside the
//! follower errors.
//!
//! ```text
//! cargo run --release --example paper_sweep
//! ```
//!
//! Prints Markdown tables (the README's results section is this output).

use hitl_sim::{LawKind, Summary, Tuned, fair_sweep};

fn row(name: &str, run: &str, t: &Tuned<f64>, s: &Summary<f64>) {
    let c = &t.scenario.config;
    let lengths = [0.156, 0.156, 0.24];
    let mm = 1e3;
    println!(
        "| {name} | {run} | {:.0} / {:.0} | {:.2} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.0} | {:.2} / {:.1} | {:.3} |",
        c.delta,
        c.eta,
        t.margin * mm,
        s.worst(|w| w.whole.rms()) * mm,
        s.worst(|w| w.first.rms()) * mm,
        s.worst(|w| w.periodic.rms()) * mm,
        s.worst_rotated(|w| w.whole.rms()) * mm,
        s.peak_relative_distance_error(&lengths) * 100.0,
        s.rate_limited_fraction() * 100.0,
        s.hand_deviation.whole.rms() * mm,
        s.hand_deviation.whole.peak() * mm,
        s.leader_speed_ratio(),
    );
}

fn main() -> Result<(), Box<dyn core::error::Error>> {
    println!(
        "| point | run | δ / η | margin (1e-3) | whole RMS (mm) | 0–5 s RMS (mm) | periodic RMS (mm) | shape RMS (mm) | peak dist. err. / edge (%) | rate-limited ticks (%) | hand dev. RMS / peak (mm) | leader speed |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (name, p) in fair_sweep::<f64>() {
        let tuned = |law| {
            let mut sc = p;
            sc.law = law;
            sc.tune_fairly()
        };
        let t6 = tuned(LawKind::Gradient)?;
        let t9 = tuned(LawKind::Modified)?;
        let mut felt = t9;
        felt.scenario.feedback = true;
        row(name, "(6)", &t6, &t6.scenario.run(|_| {})?);
        row(name, "(9)", &t9, &t9.scenario.run(|_| {})?);
        row(name, "(9) + feedback", &felt, &felt.scenario.run(|_| {})?);
    }
    Ok(())
}
