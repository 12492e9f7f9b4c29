//! The paper's claims, measured fairly (`docs/design.md#the-fair-comparison`).
//!
//! At each point of a sweep (the documented scenario `PaperScenario::paper`,
//! then one parameter moved: the leader's amplitude and frequency, the
//! followers' joint-rate limit, and two points where the formation is
//! held), each law runs at its best gains from a grid, under the same
//! constraint: the stability margin `1 − ρ` of the linearised sampled loop
//! at least that of the paper's law (9) gains, and the same rate limits.
//! The score is the followers' whole-run RMS error (the shape placed at the
//! leader by translation, the paper's measure). Law (9) at its tuned gains
//! then runs again with haptic feedback. Every row shows the hand's
//! deviation from its intended path and the leader's speed beside the
//! follower errors.
//!
//! ```text
//! cargo run --release --example paper_sweep
//! ```
//!
//! Prints Markdown tables (the README's results section is this output).

use hitl_sim::{LawKind, PaperScenario, SimError, Summary, Tuned};

/// The gain grids: `δ` (1/(m²·s)) for both laws, `η` (1/m²) for law (9).
const DELTAS: [f64; 6] = [100.0, 200.0, 400.0, 800.0, 1600.0, 3200.0];
const ETAS: [f64; 4] = [15.0, 30.0, 60.0, 120.0];

/// The sweep's points: a name and the scenario.
fn points() -> Vec<(String, PaperScenario<f64>)> {
    let base = PaperScenario::<f64>::paper(LawKind::Modified, false);
    let mut v = vec![("nominal".to_string(), base)];
    for k in [1.5, 2.0] {
        let mut p = base;
        p.amplitude *= k;
        v.push((format!("amplitude x{k}"), p));
    }
    for k in [1.5, 2.0] {
        let mut p = base;
        p.omega *= k;
        v.push((format!("frequency x{k}"), p));
    }
    let mut p = base;
    p.config.joint_rate_limit = 0.25;
    v.push(("rate limit 0.25 rad/s".into(), p));
    let mut p = base;
    p.omega *= 0.25;
    // One period of the slowest motion, 4 × (2π/1.5) s.
    p.periodic_window *= 2.0;
    p.duration = 40.0;
    v.push(("frequency x0.25, 40 s".into(), p));
    p.config.joint_rate_limit = 4.0;
    p.actuator_lag = 0.02;
    v.push(("frequency x0.25, 40 s, rate limit 4 rad/s, lag 20 ms".into(), p));
    v
}

/// The best gains of `law` at point `p` under the common margin.
fn tuned(p: &PaperScenario<f64>, law: LawKind, min_margin: f64) -> Result<Tuned<f64>, SimError> {
    let mut sc = *p;
    sc.law = law;
    sc.tune(&DELTAS, &ETAS, min_margin, |s| s.worst(|w| w.whole.rms()))?
        .ok_or(SimError::NonFinite("no gain on the grid qualifies"))
}

fn row(name: &str, run: &str, t: &Tuned<f64>, s: &Summary<f64>) {
    let c = &t.scenario.config;
    let lengths = [0.156, 0.156, 0.24];
    let mm = 1e3;
    println!(
        "| {name} | {run} | {:.0} / {:.0} | {:.2} | {:.1} | {:.1} | {:.1} | {:.1} | {:.0} | {:.0} | {:.2} / {:.1} | {:.3} |",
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
    let min_margin = PaperScenario::<f64>::paper(LawKind::Modified, false).loop_margin()?;
    println!("common constraint: loop margin 1 − ρ ≥ {:.3e} per tick", min_margin);
    println!();
    println!(
        "| point | run | δ / η | margin (1e-3) | whole RMS (mm) | 0–5 s RMS (mm) | periodic RMS (mm) | shape RMS (mm) | peak dist. err. / edge (%) | rate-limited ticks (%) | hand dev. RMS / peak (mm) | leader speed |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (name, p) in points() {
        let t6 = tuned(&p, LawKind::Gradient, min_margin)?;
        let t9 = tuned(&p, LawKind::Modified, min_margin)?;
        let mut felt = t9;
        felt.scenario.feedback = true;
        let s6 = t6.scenario.run(|_| {})?;
        let s9 = t9.scenario.run(|_| {})?;
        let sf = felt.scenario.run(|_| {})?;
        row(&name, "(6)", &t6, &s6);
        row(&name, "(9)", &t9, &s9);
        row(&name, "(9) + feedback", &felt, &sf);
    }
    Ok(())
}
