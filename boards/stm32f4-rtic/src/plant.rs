//! What the board would read from its encoders and write to its drives,
//! simulated so that the example runs on a bare board: the hand moves the
//! master's joints (a joint-space sinusoid), and each follower's joints
//! integrate the rates last commanded to them. The typed samples and the
//! command are what real drivers (SPI encoders, a CAN bus) would pass.

use hitl_formation::math::sin_cos;
use hitl_formation::nalgebra::Vector3;

use crate::config::PERIOD;

/// One sample of the master's joint encoders and tachometers.
#[derive(Clone, Copy, Debug)]
pub struct MasterSample {
    /// Joint positions `q_m` (rad).
    pub q: Vector3<f32>,
    /// Joint rates `q̇_m` (rad/s).
    pub qd: Vector3<f32>,
}

/// One sample of the followers' joint encoders (rad), follower 1 first.
#[derive(Clone, Copy, Debug)]
pub struct FollowerSample {
    /// Joint positions of followers 1 and 2 (rad).
    pub q: [Vector3<f32>; 2],
}

/// What one tick commands: the followers' joint rates (rad/s) and the
/// master's joint torques (N·m).
#[derive(Clone, Copy, Debug)]
pub struct Command {
    /// Joint-rate commands of followers 1 and 2 (rad/s).
    pub follower_rates: [Vector3<f32>; 2],
    /// Master joint torques `τ` (N·m).
    pub torque: Vector3<f32>,
}

/// Elbow-up joint angles (rad) with the tips on the prescribed triangle:
/// master, follower 1, follower 2.
const Q_START: [[f32; 3]; 3] = [
    [0.0, 1.441_244, -1.955_193],
    [2.427_502, 1.448_326, -1.963_297],
    [-2.427_502, 1.448_326, -1.963_297],
];

/// The followers start a few centimetres off the shape (rad).
const Q_OFFSET: [[f32; 3]; 2] = [[0.08, -0.10, 0.12], [-0.06, 0.09, -0.10]];

/// The hand's motion in joint space, `q = q0 + A ∘ sin(φ)`, `φ̇ = ω`:
/// amplitudes (rad) and angular frequencies (rad/s).
const AMPLITUDE: [f32; 3] = [0.30, 0.20, 0.25];
const OMEGA: [f32; 3] = [0.6, 0.9, 0.75];

fn v3(a: [f32; 3]) -> Vector3<f32> {
    Vector3::new(a[0], a[1], a[2])
}

/// The simulated arms.
pub struct Plant {
    /// The hand's phase per master joint (rad), kept in `[−π, π)` so that
    /// `f32` keeps its resolution over hours.
    phase: [f32; 3],
    /// Follower joint positions (rad).
    followers: [Vector3<f32>; 2],
}

impl Plant {
    /// The paper's start: the master on the shape, the followers off it.
    pub fn new() -> Self {
        Self {
            phase: [0.0; 3],
            followers: [
                v3(Q_START[1]) + v3(Q_OFFSET[0]),
                v3(Q_START[2]) + v3(Q_OFFSET[1]),
            ],
        }
    }

    /// Reads the encoders, then lets the hand move on by one period.
    pub fn sample(&mut self) -> (MasterSample, FollowerSample) {
        let mut q = v3(Q_START[0]);
        let mut qd = Vector3::zeros();
        for (k, phase) in self.phase.iter_mut().enumerate() {
            let (s, c) = sin_cos(*phase);
            q[k] += AMPLITUDE[k] * s;
            qd[k] = AMPLITUDE[k] * OMEGA[k] * c;
            *phase += OMEGA[k] * PERIOD;
            if *phase >= core::f32::consts::PI {
                *phase -= core::f32::consts::TAU;
            }
        }
        let followers = FollowerSample { q: self.followers };
        (MasterSample { q, qd }, followers)
    }

    /// The drives: each follower moves at its commanded joint rates for one
    /// period (the master's torque goes to the hand, outside the model).
    pub fn apply(&mut self, c: &Command) {
        for (q, qd) in self.followers.iter_mut().zip(&c.follower_rates) {
            *q += qd * PERIOD;
        }
    }
}
