//! The decentralised run (per-robot controllers, relative measurements in
//! each robot's own frame) against the centralised HITL loop.

use hitl_sim::{DecentralizedScenario, LawKind, PaperScenario};

fn scenario(delay_ticks: usize, dropout: f64) -> DecentralizedScenario<f64> {
    let mut base = PaperScenario::<f64>::paper(LawKind::Modified, false);
    base.duration = 8.0;
    base.first_end = 4.0;
    DecentralizedScenario {
        base,
        delay_ticks,
        dropout,
        max_age: 0.05,
    }
}

#[test]
fn equals_centralised_without_delay_or_dropouts() {
    let s = scenario(0, 0.0).run().unwrap();
    assert_eq!(s.dropped, 0);
    assert!(
        s.max_divergence < 1e-9,
        "diverged by {} m",
        s.max_divergence
    );
    let (c, d) = (
        s.central_distance.first.peak(),
        s.decentral_distance.first.peak(),
    );
    assert!((c - d).abs() < 1e-9);
}

#[test]
fn keeps_the_formation_with_delay_and_dropouts() {
    let clean = scenario(0, 0.0).run().unwrap();
    let s = scenario(20, 0.3).run().unwrap();
    assert!(s.dropped > 0);
    let pk = |w: &hitl_sim::WindowedStats<f64>| w.first.peak().max(w.later.peak());
    // Degraded, but held: 20 ms of delay and 30 % loss cost the distance
    // errors about 12 % (30.5 mm against 27.2 mm); the bound allows 25 %.
    let (c, d) = (pk(&clean.central_distance), pk(&s.decentral_distance));
    assert!(d.is_finite() && d > c && d < 1.25 * c, "{d} vs {c}");
}

#[test]
fn stale_readings_are_dropped() {
    // A delay beyond max_age (60 ms > 50 ms): every reading is stale and
    // dropped, 2 per follower per tick, so the followers never move and the
    // formation breaks as the leader moves away.
    let s = scenario(60, 0.0).run().unwrap();
    let ticks = (8.0f64 / 1e-3).round() as u64 + 1;
    assert_eq!(s.dropped, 4 * ticks);
    assert!(s.decentral_distance.later.peak() > 0.05);
}
