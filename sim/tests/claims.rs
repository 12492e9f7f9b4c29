//! The README's claims about the paper's experiment, each asserted with a
//! margin (`docs/design.md#the-fair-comparison`): a claim that held only
//! by a hair would not be made. The points and gains are those of
//! `cargo run --release --example paper_sweep`.

use hitl_sim::{LawKind, PaperScenario, Summary, fair_sweep};

/// The sweep point named `name`.
fn point(name: &str) -> PaperScenario<f64> {
    fair_sweep::<f64>()
        .into_iter()
        .find(|(n, _)| *n == name)
        .map(|(_, p)| p)
        .unwrap_or_else(|| panic!("no sweep point {name}"))
}

/// The followers' whole-run RMS shape error (m), the score of the search.
fn shape(s: &Summary<f64>) -> f64 {
    s.worst_rotated(|w| w.whole.rms())
}

/// `p` with law `law` at gains `δ`, `η`, feedback on or off.
fn at(
    p: &PaperScenario<f64>,
    law: LawKind,
    delta: f64,
    eta: f64,
    feedback: bool,
) -> PaperScenario<f64> {
    let mut sc = *p;
    sc.law = law;
    sc.config.delta = delta;
    sc.config.eta = eta;
    sc.feedback = feedback;
    sc
}

/// Where the followers saturate hardest (a faster leader, slower joints),
/// law (9) at the gains the sweep found for it gives at least 15% less
/// shape error than law (6) at its best gain of the grid, both under the
/// same margin of the sampled loop.
#[test]
fn law9_beats_the_best_tuned_law6_where_the_followers_saturate() {
    for (name, delta, eta) in [
        ("frequency x1.5", 400.0, 120.0),
        ("frequency x2", 200.0, 60.0),
        ("rate limit 0.25 rad/s", 400.0, 120.0),
    ] {
        let p = point(name);
        let l9 = at(&p, LawKind::Modified, delta, eta, false);
        assert!(l9.loop_margin().unwrap() >= p.fair_margin().unwrap());
        let mut l6 = p;
        l6.law = LawKind::Gradient;
        let best6 = l6.tune_fairly().unwrap();
        let s9 = l9.run(|_| {}).unwrap();
        assert_eq!(s9.faults, 0);
        let (e6, e9) = (best6.score, shape(&s9));
        assert!(
            e9 < 0.85 * e6,
            "{name}: law (9) {e9} m against law (6) {e6} m"
        );
    }
}

/// At the nominal point the advantage is not real: law (6) at its best
/// gain of the grid comes within 5% of law (9) at the gains the sweep found
/// for it.
#[test]
fn law9_has_no_real_advantage_at_the_nominal_point() {
    let p = point("nominal");
    let mut l6 = p;
    l6.law = LawKind::Gradient;
    let best6 = l6.tune_fairly().unwrap();
    let s9 = at(&p, LawKind::Modified, 3200.0, 60.0, false)
        .run(|_| {})
        .unwrap();
    assert!(best6.score < 1.05 * shape(&s9));
}

/// Haptic feedback lowers the shape error by at least 25%, and costs the
/// human: the hand strays at least three times as far from its intended
/// path and the leader slows: by at least 1% at the nominal point, by at
/// least 8% where the followers saturate hardest.
#[test]
fn feedback_holds_the_shape_and_costs_the_hand() {
    for (name, delta, eta, slower) in [
        ("nominal", 3200.0, 60.0, 0.99),
        ("frequency x1.5", 400.0, 120.0, 0.92),
        ("rate limit 0.25 rad/s", 400.0, 120.0, 0.92),
    ] {
        let p = point(name);
        let open = at(&p, LawKind::Modified, delta, eta, false)
            .run(|_| {})
            .unwrap();
        let felt = at(&p, LawKind::Modified, delta, eta, true)
            .run(|_| {})
            .unwrap();
        assert!(shape(&felt) < 0.75 * shape(&open), "{name}");
        let dev = |s: &Summary<f64>| s.hand_deviation.whole.rms();
        assert!(dev(&felt) > 3.0 * dev(&open), "{name}");
        assert!(
            felt.leader_speed_ratio() < slower * open.leader_speed_ratio(),
            "{name}"
        );
    }
}

/// At the documented gains every run of the nominal point breaks the
/// formation: a distance error above 8% of its edge, and the followers
/// rate-limited on more than 10% of the ticks.
#[test]
fn the_nominal_point_breaks_the_formation() {
    let lengths = [0.156, 0.156, 0.24];
    for (law, feedback) in [
        (LawKind::Gradient, false),
        (LawKind::Modified, false),
        (LawKind::Modified, true),
    ] {
        let s = PaperScenario::<f64>::paper(law, feedback)
            .run(|_| {})
            .unwrap();
        assert!(
            s.peak_relative_distance_error(&lengths) > 0.08,
            "{law:?} {feedback}"
        );
        assert!(s.rate_limited_fraction() > 0.10, "{law:?} {feedback}");
    }
}

/// A slow leader (a quarter of the frequencies): the formation is held,
/// every distance within 1% of its edge, no tick rate-limited.
#[test]
fn a_slow_leader_keeps_the_formation() {
    let lengths = [0.156, 0.156, 0.24];
    let p = point("frequency x0.25");
    for law in [LawKind::Gradient, LawKind::Modified] {
        let s = at(&p, law, 3200.0, 60.0, false).run(|_| {}).unwrap();
        assert!(s.peak_relative_distance_error(&lengths) < 0.01, "{law:?}");
        assert_eq!(s.rate_limited_ticks, 0, "{law:?}");
    }
}

/// The README's first table (the paper's, at the documented gains) is what
/// the scenario computes: every figure within 2 % of a fresh run. A change
/// that moves the table fails here until the README is updated.
#[test]
fn the_readme_table_is_what_the_scenario_gives() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md"))
        .expect("README.md");
    let row = |title: &str| -> Vec<f64> {
        let table = readme
            .split("| run | 0–5 s RMS (mm)")
            .nth(1)
            .expect("README has the paper table");
        let line = table
            .lines()
            .find(|l| l.starts_with(&format!("| {title} |")))
            .unwrap_or_else(|| panic!("README has no row {title:?}"));
        line.split('|')
            .skip(2)
            .filter(|c| !c.trim().is_empty())
            .map(|c| c.trim().parse().expect("a number"))
            .collect()
    };
    for (title, law, feedback) in [
        ("law (6), no feedback", LawKind::Gradient, false),
        ("law (9), no feedback", LawKind::Modified, false),
        ("law (9) + haptic feedback", LawKind::Modified, true),
    ] {
        let want = row(title);
        let got = PaperScenario::<f64>::paper(law, feedback)
            .run(|_| {})
            .unwrap()
            .paper_row();
        assert_eq!(want.len(), got.len(), "{title}");
        for (col, (w, g)) in want.iter().zip(&got).enumerate() {
            assert!(
                (g / w - 1.0).abs() <= 0.02,
                "{title}, column {col}: README {w}, run {g}"
            );
        }
    }
}
