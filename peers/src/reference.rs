//! This crate's FK+J on the host workload's joint pool: what every peer
//! must reproduce before it is counted.

use core::fmt::Write;

use hitl_workloads::seeded::{ELBOW, FKJ_SEED, base, elbow, joint_pool};

/// Largest difference allowed between a peer's position (m) or Jacobian
/// entry (m/rad) and ours: rounding of a few products of unit-sized
/// factors, far below any modelling difference (a wrong sign, axis or
/// offset moves an entry by the order of a link length, 0.1 m).
pub const TOL: f64 = 1e-12;

/// One joint vector and our FK+J of it, world frame.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    /// Joint angles, rad.
    pub q: [f64; 3],
    /// Tool position, m.
    pub p: [f64; 3],
    /// Positional Jacobian `∂p/∂q`, m/rad, row-major.
    pub j: [[f64; 3]; 3],
}

impl Sample {
    /// The largest absolute difference between a peer's `(p, J)` and ours.
    pub fn max_diff(&self, p: &[f64; 3], j: &[[f64; 3]; 3]) -> f64 {
        let dp = (0..3).map(|r| (p[r] - self.p[r]).abs());
        let dj = (0..9).map(|k| (j[k / 3][k % 3] - self.j[k / 3][k % 3]).abs());
        // NaN compares false in `max`: a non-finite entry must fail.
        dp.chain(dj).fold(
            0.0,
            |m, d| if d.is_nan() { f64::INFINITY } else { m.max(d) },
        )
    }
}

/// The joint pool of the host workload `fkj/elbow/f64` (seed
/// [`FKJ_SEED`]) with our FK+J of each joint vector.
pub fn samples() -> Vec<Sample> {
    let arm = elbow::<f64>();
    joint_pool(&arm, FKJ_SEED)
        .iter()
        .map(|q| {
            let (p, j) = arm.fk_jacobian(q);
            Sample {
                q: [q.x, q.y, q.z],
                p: [p.x, p.y, p.z],
                j: core::array::from_fn(|r| core::array::from_fn(|c| j[(r, c)])),
            }
        })
        .collect()
}

/// The arm and [`samples`] as text, for a peer outside Rust: a line
/// `elbow d1 a2 a3` (m), a line `base tx ty tz r00 r01 … r22` (the base
/// pose's translation, m, and rotation matrix, row-major), then a line
/// `sample q1 q2 q3 px py pz j00 j01 … j22` per joint vector. Every number
/// is printed in the shortest form that reads back to the same `f64`.
pub fn text() -> String {
    let (d1, a2, a3) = ELBOW;
    let b = base::<f64>();
    let (t, r) = (b.translation.vector, b.rotation.to_rotation_matrix());
    let mut s = format!(
        "elbow {d1:e} {a2:e} {a3:e}\nbase {:e} {:e} {:e}",
        t.x, t.y, t.z
    );
    for k in 0..9 {
        let _ = write!(s, " {:e}", r[(k / 3, k % 3)]);
    }
    for x in samples() {
        s.push_str("\nsample");
        let flat = x.q.iter().chain(&x.p).chain(x.j.iter().flatten());
        for v in flat {
            let _ = write!(s, " {v:e}");
        }
    }
    s.push('\n');
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_text_reads_back_to_the_same_numbers() {
        let t = text();
        let mut lines = t.lines();
        assert_eq!(lines.next(), Some("elbow 3e-1 4e-1 3.5e-1"));
        assert!(
            lines
                .next()
                .is_some_and(|l| l.starts_with("base 1e0 5e-1 0e0 "))
        );
        let first = samples()[0];
        let got: Vec<f64> = lines
            .next()
            .unwrap()
            .split_whitespace()
            .skip(1)
            .map(|v| v.parse().unwrap())
            .collect();
        let want: Vec<f64> = first
            .q
            .iter()
            .chain(&first.p)
            .chain(first.j.iter().flatten())
            .copied()
            .collect();
        assert_eq!(got, want);
        assert_eq!(t.lines().count(), 2 + samples().len());
    }

    #[test]
    fn a_difference_or_a_nan_is_caught() {
        let s = samples()[3];
        assert_eq!(s.max_diff(&s.p, &s.j), 0.0);
        let mut j = s.j;
        j[2][1] += 1e-9;
        assert!(s.max_diff(&s.p, &j) > TOL);
        let mut p = s.p;
        p[0] = f64::NAN;
        assert_eq!(s.max_diff(&p, &s.j), f64::INFINITY);
    }
}
