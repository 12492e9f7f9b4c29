//! A host user of `hitl-formation`, written from its documentation only:
//! the README's quickstart (law (9) on a moving leader, `f64`), then the
//! firmware-like `downstream-robot` controller (`f32`) driven for 5 s with
//! the master's joints swaying and the followers' joints integrating their
//! commanded rates. Exits non-zero when a check fails.

use std::process::ExitCode;

use downstream_robot::{Controller, PERIOD};
use hitl_formation::Error;
use hitl_formation::formation::{DifferenceFilter, RateSource};
use hitl_formation::nalgebra::Vector3;
use hitl_formation::prelude::*;

/// The README's quickstart: a triangle under law (9), its leader swaying
/// 5 cm at 1.5 rad/s, the followers single integrators `ẋ_i = u_i`
/// (eq. 5) at 1 kHz. Returns the follower edge's length at the end (m).
fn quickstart() -> Result<f64, Error> {
    let x_ref = [
        Vector3::new(0.2, 0.0, 0.2),
        Vector3::new(0.3, -0.12, 0.2),
        Vector3::new(0.3, 0.12, 0.2),
    ];
    let shape = Formation::from_reference(Graph::<3, 3>::triangle()?, &x_ref)?; // m
    let period = 1e-3; // s
    let rate = RateSource::Filtered(DifferenceFilter::try_new(period, 50.0)?);
    let law = ModifiedLaw::uniform(shape, 200.0, 60.0, rate)?.with_leaders(&[0])?;
    let mut state = law.new_state();
    let (mut x, mut u) = (x_ref, [Vector3::zeros(); 3]);
    for n in 0..5_000 {
        let t = f64::from(n) * period;
        x[0] = x_ref[0] + Vector3::new(0.0, 0.05 * (1.5 * t).sin(), 0.0);
        law.compute(&mut state, LawInput::positions(&x), &mut u)?;
        x[1] += period * u[1];
        x[2] += period * u[2];
    }
    Ok((x[1] - x[2]).norm())
}

/// What the robot run measured.
struct RobotRun {
    /// Ticks that ended in the safe output.
    faults: usize,
    /// The largest `|F|` rendered on the hand (N).
    max_force: f32,
    /// The largest distance error `| |z_k| − d_k |` over the run (m).
    max_distance_error: f32,
}

/// 5 s of the robot's loop: the human sways the master's first two joints
/// by 0.1 rad at 1.5 rad/s; each follower's joints follow their commands
/// exactly (`q ← q + T q̇`).
fn robot() -> Result<RobotRun, Error> {
    let mut c = Controller::new()?;
    let (master, followers) = (*c.hitl().master(), c.hitl().followers());
    let q0 = downstream_robot::start_joints(&master, &[followers[0], followers[1]])?;
    let mut q = [q0[1], q0[2]];
    let mut run = RobotRun {
        faults: 0,
        max_force: 0.0,
        max_distance_error: 0.0,
    };
    for n in 0..5_000u16 {
        let t = f32::from(n) * PERIOD;
        let (s, co) = (1.5 * t).sin_cos();
        let sway = Vector3::new(0.1, 0.1, 0.0);
        let q_master = q0[0] + sway * s;
        let qd_master = sway * (1.5 * co);
        let out = c.tick(q_master, qd_master, q);
        run.faults += usize::from(out.flags.fault.is_some());
        run.max_force = run.max_force.max(out.force.norm());
        for e in out.distance_errors {
            run.max_distance_error = run.max_distance_error.max(e.abs());
        }
        q[0] += PERIOD * out.follower_rates[1];
        q[1] += PERIOD * out.follower_rates[2];
    }
    Ok(run)
}

fn main() -> ExitCode {
    let (edge, run) = match quickstart().and_then(|e| Ok((e, robot()?))) {
        Ok(v) => v,
        Err(e) => {
            eprintln!("downstream-desk: {e}");
            return ExitCode::FAILURE;
        }
    };
    println!("quickstart: follower edge {edge:.4} m (shape 0.24 m)");
    println!(
        "robot, 5 s at 1 kHz: {} faulted ticks, |F| <= {:.3} N, distance errors <= {:.2} mm",
        run.faults,
        run.max_force,
        run.max_distance_error * 1e3
    );
    // The README's assertion, and a loop that ran without a fault, within
    // its force limit (10 N) and kept the triangle within 5 cm.
    let ok = (edge - 0.24).abs() < 5e-3
        && run.faults == 0
        && run.max_force <= 10.0
        && run.max_distance_error < 0.05;
    if ok {
        ExitCode::SUCCESS
    } else {
        eprintln!("downstream-desk: a check failed");
        ExitCode::FAILURE
    }
}
