//! Where do the paper's claims hold? One parameter at a time is moved away
//! from the documented scenario (`PaperScenario::paper`): the leader's
//! amplitude and frequency, the followers' joint-rate limit (saturation)
//! and actuator lag. For each point the three runs are repeated and the
//! claims checked on the followers' transient error (RMS and peak, shape
//! placed at the leader by translation, as in the paper) and on the peak
//! distance error `|z_k| − d_k` (blind to the formation's free rotation):
//!
//! * A: law (9) gives less error than law (6);
//! * B: law (9) with haptic feedback gives less error than law (9) alone.
//!
//! ```text
//! cargo run --release --example paper_sweep
//! ```

use hitl_sim::{LawKind, PaperScenario, Summary};

fn runs(p: &PaperScenario<f64>) -> Result<[Summary<f64>; 3], hitl_sim::SimError> {
    let mut a = *p;
    a.law = LawKind::Gradient;
    a.feedback = false;
    let mut b = *p;
    b.law = LawKind::Modified;
    b.feedback = false;
    let mut c = *p;
    c.law = LawKind::Modified;
    c.feedback = true;
    Ok([a.run(|_| {})?, b.run(|_| {})?, c.run(|_| {})?])
}

fn yn(b: bool) -> &'static str {
    if b { "yes" } else { "NO" }
}

fn main() -> Result<(), Box<dyn core::error::Error>> {
    let base = PaperScenario::<f64>::paper(LawKind::Modified, true);
    let mut points: Vec<(String, PaperScenario<f64>)> = vec![("documented".into(), base)];
    for k in [0.5, 1.5, 2.0] {
        let mut p = base;
        p.amplitude *= k;
        points.push((format!("amplitude ×{k}"), p));
    }
    for k in [0.5, 1.5, 2.0] {
        let mut p = base;
        p.omega *= k;
        points.push((format!("frequency ×{k}"), p));
    }
    for r in [0.25, 1.0, 4.0] {
        let mut p = base;
        p.config.joint_rate_limit = r;
        points.push((format!("rate limit {r} rad/s"), p));
    }
    for lag in [0.0, 0.05, 0.2] {
        let mut p = base;
        p.actuator_lag = lag;
        points.push((format!("lag {} ms", lag * 1e3), p));
    }

    println!(
        "{:<22} | {:>26} | {:>26} | {:>20} | {:>5} {:>5}",
        "point",
        "transient RMS (6)/(9)/HITL",
        "transient peak (6)/(9)/HITL",
        "dist peak (6)/(9)/H",
        "A",
        "B"
    );
    println!(
        "{:<22} | {:>26} | {:>26} | {:>20} |",
        "", "[mm]", "[mm]", "[mm]"
    );
    let mut held = [0usize; 2];
    for (name, p) in &points {
        let [l6, l9, h] = runs(p)?;
        let rms = [l6.transient_rms(), l9.transient_rms(), h.transient_rms()].map(|v| v * 1e3);
        let pk = [l6.transient_peak(), l9.transient_peak(), h.transient_peak()].map(|v| v * 1e3);
        let dist = [&l6, &l9, &h].map(|s| s.distance.transient.peak() * 1e3);
        let a = rms[1] < rms[0] && pk[1] < pk[0] && dist[1] < dist[0];
        let b = rms[2] < rms[1] && pk[2] < pk[1] && dist[2] < dist[1];
        held[0] += usize::from(a);
        held[1] += usize::from(b);
        println!(
            "{:<22} | {:>8.1} {:>8.1} {:>8.1} | {:>8.1} {:>8.1} {:>8.1} | {:>6.1} {:>6.1} {:>6.1} | {:>5} {:>5}",
            name,
            rms[0],
            rms[1],
            rms[2],
            pk[0],
            pk[1],
            pk[2],
            dist[0],
            dist[1],
            dist[2],
            yn(a),
            yn(b)
        );
    }
    println!(
        "claim A held at {}/{} points, claim B at {}/{}",
        held[0],
        points.len(),
        held[1],
        points.len()
    );
    Ok(())
}
