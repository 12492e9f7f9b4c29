//! The paper's experiment (§IV, Figs. 5–11): a human leads two follower arms
//! in a triangle through a passive master arm, in three runs — law (6)
//! without feedback, law (9) without feedback, law (9) with haptic feedback.
//!
//! ```text
//! cargo run --release --example paper_figures [-- [--config FILE] [OUT_DIR]]
//! ```
//!
//! `--config FILE` runs the scenario of a TOML or JSON file instead;
//! `examples/configs/paper.toml` is the paper's, and prints the same tables.
//!
//! Writes PNG figures in the manner of Figs. 5–11 to `target/figures/` (or
//! `OUT_DIR`) and prints two Markdown tables: the followers' errors over
//! the first 5 s and the rest of the run and the force, then the whole-run
//! and periodic steady-state errors, how much of the run was rate-limited,
//! the hand's deviation from its intended path and the leader's speed. The scenario is `PaperScenario::paper`; its docs list every
//! parameter.

#[path = "common/config.rs"]
mod config;
#[path = "common/plot.rs"]
mod plot;

use core::error::Error;
use std::path::PathBuf;

use hitl_sim::{LawKind, PaperScenario, Sample, Summary};
use plotters::prelude::{BLUE, GREEN, RED};

struct Trace {
    t: Vec<f64>,
    desired: [Vec<[f64; 3]>; 2],
    actual: [Vec<[f64; 3]>; 2],
    error: [Vec<[f64; 3]>; 2],
    distance: [Vec<f64>; 3],
    force: Vec<f64>,
}

fn arr(v: &nalgebra::Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn run(
    base: &PaperScenario<f64>,
    law: LawKind,
    feedback: bool,
) -> Result<(Summary<f64>, Trace), Box<dyn Error>> {
    let scenario = PaperScenario {
        law,
        feedback,
        ..*base
    };
    let mut tr = Trace {
        t: Vec::new(),
        desired: [Vec::new(), Vec::new()],
        actual: [Vec::new(), Vec::new()],
        error: [Vec::new(), Vec::new()],
        distance: [Vec::new(), Vec::new(), Vec::new()],
        force: Vec::new(),
    };
    let mut k = 0u64;
    let summary = scenario.run(|s: &Sample<f64>| {
        // Keep every 10th tick (100 Hz) for the figures.
        if k.is_multiple_of(10) {
            tr.t.push(s.t);
            for i in 0..2 {
                tr.desired[i].push(arr(&s.desired[i]));
                tr.actual[i].push(arr(&s.followers[i]));
                tr.error[i].push(arr(&s.error[i]));
            }
            for e in 0..3 {
                tr.distance[e].push(s.distance_errors[e] * 1e3);
            }
            tr.force.push(s.force.norm());
        }
        k += 1;
    })?;
    Ok((summary, tr))
}

/// A row of the first table: the errors over the first 5 s and the rest
/// of the run, the peak distance error and the force.
fn print_row(title: &str, s: &Summary<f64>) {
    let [a, b, c, d, e, f, g, h] = s.paper_row();
    println!("| {title} | {a:.2} | {b:.2} | {c:.2} | {d:.2} | {e:.2} | {f:.2} | {g:.3} | {h:.3} |");
}

/// The second table: whole-run and periodic errors, the formation's
/// distance errors relative to its edges, the rate-limited ticks, and what
/// the run asked of the hand.
fn print_whole_run(summaries: &[(&str, Summary<f64>)]) {
    println!();
    println!(
        "| run | whole-run RMS (mm) | periodic RMS (mm) | shape whole-run RMS (mm) | peak distance error / edge (%) | rate-limited ticks (%) | hand deviation RMS / peak (mm) | leader speed / intended |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let lengths = [0.156, 0.156, 0.24];
    for (title, s) in summaries {
        println!(
            "| {title} | {:.2} | {:.2} | {:.2} | {:.1} | {:.1} | {:.2} / {:.2} | {:.3} |",
            s.worst(|w| w.whole.rms()) * 1e3,
            s.worst(|w| w.periodic.rms()) * 1e3,
            s.worst_rotated(|w| w.whole.rms()) * 1e3,
            s.peak_relative_distance_error(&lengths) * 100.0,
            s.rate_limited_fraction() * 100.0,
            s.hand_deviation.whole.rms() * 1e3,
            s.hand_deviation.whole.peak() * 1e3,
            s.leader_speed_ratio(),
        );
    }
}

fn main() -> Result<(), Box<dyn Error>> {
    let (base, args) = config::from_args();
    let out: PathBuf = args
        .get(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("target/figures"));
    std::fs::create_dir_all(&out)?;
    plot::init_font()?;

    let runs = [
        ("law (6), no feedback", "law6", LawKind::Gradient, false),
        ("law (9), no feedback", "law9", LawKind::Modified, false),
        (
            "law (9) + haptic feedback",
            "law9_hitl",
            LawKind::Modified,
            true,
        ),
    ];
    println!(
        "| run | 0–5 s RMS (mm) | 0–5 s peak (mm) | 5–20 s RMS (mm) | 5–20 s peak (mm) | shape 0–5 s RMS (mm) | peak distance error (mm) | force RMS (N) | force peak (N) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut summaries = Vec::new();
    for (title, stem, law, feedback) in runs {
        let (s, tr) = run(&base, law, feedback)?;
        print_row(title, &s);
        summaries.push((title, s));
        for i in 0..2 {
            plot::tracking_figure(
                &out.join(format!("{stem}_follower{}.png", i + 1)),
                &format!(
                    "Follower {}: desired (red) and actual (blue), {title}",
                    i + 1
                ),
                &tr.t,
                &tr.desired[i],
                &tr.actual[i],
            )?;
        }
        plot::error_figure(
            &out.join(format!("{stem}_error.png")),
            &format!("Position error of the followers, {title}"),
            &tr.t,
            &[
                ("follower 1", &tr.error[0][..]),
                ("follower 2", &tr.error[1][..]),
            ],
        )?;
        plot::series_figure(
            &out.join(format!("{stem}_distance.png")),
            &format!("Distance errors |z_k| − d_k, {title}"),
            "error [mm]",
            &tr.t,
            &[
                ("edge 0–1", &tr.distance[0][..], RED),
                ("edge 0–2", &tr.distance[1][..], BLUE),
                ("edge 1–2", &tr.distance[2][..], GREEN),
            ],
        )?;
        if feedback {
            plot::series_figure(
                &out.join(format!("{stem}_force.png")),
                &format!("Haptic force felt |F|, {title}"),
                "|F| [N]",
                &tr.t,
                &[("|F|", &tr.force[..], RED)],
            )?;
        }
    }
    print_whole_run(&summaries);
    println!("figures written to {}", out.display());
    Ok(())
}
