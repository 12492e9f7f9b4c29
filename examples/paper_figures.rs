//! The paper's experiment (§IV, Figs. 5–11): a human leads two follower arms
//! in a triangle through a passive master arm, in three runs — law (6)
//! without feedback, law (9) without feedback, law (9) with haptic feedback.
//!
//! ```text
//! cargo run --release --example paper_figures [-- OUT_DIR]
//! ```
//!
//! Writes PNG figures in the manner of Figs. 5–11 to `target/figures/` (or
//! `OUT_DIR`) and prints a table of transient and steady errors in mm and the
//! force felt. The scenario is `PaperScenario::paper`; its docs list every
//! parameter.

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

fn run(law: LawKind, feedback: bool) -> Result<(Summary<f64>, Trace), Box<dyn Error>> {
    let scenario = PaperScenario::<f64>::paper(law, feedback);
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

fn main() -> Result<(), Box<dyn Error>> {
    let out: PathBuf = std::env::args()
        .nth(1)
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
        "{:<28} {:>10} {:>10} {:>10} {:>10} {:>11} {:>10} {:>9} {:>9}",
        "run",
        "trans RMS",
        "trans peak",
        "steady RMS",
        "steady pk",
        "rot. trans",
        "dist peak",
        "F RMS",
        "F peak"
    );
    println!(
        "{:<28} {:>10} {:>10} {:>10} {:>10} {:>11} {:>10} {:>9} {:>9}",
        "", "[mm]", "[mm]", "[mm]", "[mm]", "RMS [mm]", "[mm]", "[N]", "[N]"
    );
    for (title, stem, law, feedback) in runs {
        let (s, tr) = run(law, feedback)?;
        let rot = s.error_rotated[0]
            .transient
            .rms()
            .max(s.error_rotated[1].transient.rms());
        let dist_peak = s.distance.transient.peak().max(s.distance.steady.peak());
        println!(
            "{:<28} {:>10.2} {:>10.2} {:>10.2} {:>10.2} {:>11.2} {:>10.2} {:>9.3} {:>9.3}",
            title,
            s.transient_rms() * 1e3,
            s.transient_peak() * 1e3,
            s.steady_rms() * 1e3,
            s.steady_peak() * 1e3,
            rot * 1e3,
            dist_peak * 1e3,
            s.force.transient.rms().max(s.force.steady.rms()),
            s.force.transient.peak().max(s.force.steady.peak()),
        );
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
    println!("figures written to {}", out.display());
    Ok(())
}
