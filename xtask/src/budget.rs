//! The performance budgets: the one place that says what CI accepts.
//!
//! | figure | measured by | limit |
//! |---|---|---|
//! | Cortex-M4 tick (`Hitl::tick_into`, f32), instructions net of the harness | `count-m4`, region `tick` | ≤ 2,600 |
//! | tick stack high-water mark, bytes | `count-m4`, stack painting | ≤ 2,048 (2 KiB) |
//! | control path (f32-only image), bytes | `count-m4`, call-graph closure of the tick | ≤ 36,864 (36 KiB) |
//! | construction (f32-only image), bytes | `count-m4`, call-graph closure of `build`, not the tick | ≤ 23,552 (23 KiB) |
//! | host elbow FK+J, f64, instructions per call (harness included) | `count-host`, `fkj/elbow/f64` | 208 + 10 % |
//! | host law (6), 3D, f64, 10,000 agents, instructions per edge | `count-host`, `law6/3d/10000/f64` | 48.05 + 10 % |
//! | elbow FK+J, `k`'s count over ours (f64, per call) | `count-peers`, `fkj/elbow/f64/k` | ≥ 24 |
//! | elbow FK+J, Pinocchio's count over ours (f64, per call) | `count-peers`, `fkj/elbow/f64/pinocchio` | ≥ 8 |
//!
//! The host baselines are the counts when the budgets were set; the gate
//! allows 10 % above them (a count below the baseline passes: the gates catch
//! regressions). The peer floors are the ratios when they were set, rounded
//! down to a whole number (`k` 24.9, Pinocchio 8.36): a peer's count on the
//! same arm and joint vectors over ours, so our FK+J getting slower (or a
//! peer getting faster) fails them. Change a budget here, and say why in the
//! commit.
//!
//! The flash budget was set as one figure, control path plus construction
//! ≤ 36 KiB, when construction was about 6.8 KB. Construction now also
//! certifies the sampled law (9) (the certificate refuses a loop unstable
//! at its own period) and checks the shape (realisability, the pebble
//! game), set-up code that the tick never runs, so the two are gated apart:
//! the control path keeps the 36 KiB, and construction has a ceiling just
//! above what it measures, to catch regressions: 22 KiB when the certificate
//! came down to 22,216 B, then 23 KiB for the pebble game's and the
//! realisability checks' adjacency (22,822 B), which builds a 10,000-agent
//! formation in milliseconds instead of minutes. One combined
//! 36 KiB gate would leave construction about 4.5 KB beside today's control
//! path (32,370 B), less than the validating constructors of the arms, the
//! impedance law and the formation take without any certificate (see
//! `docs/performance.md#flash-what-construction-is-made-of`).

/// One gated figure.
#[derive(Clone, Copy, Debug)]
pub struct Budget {
    /// What the figure is, as printed in a failure.
    pub figure: &'static str,
    /// Its unit, as printed.
    pub unit: &'static str,
    /// The bound that passes: the largest value, or the smallest.
    pub limit: f64,
    /// Which side of `limit` passes.
    pub bound: Bound,
}

/// Which side of its limit a figure must stay.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bound {
    /// At most the limit (counts, bytes).
    AtMost,
    /// At least the limit (ratios to peers).
    AtLeast,
}

/// Allowed growth of a host count over its baseline.
const HOST_SLACK: f64 = 0.10;

/// Cortex-M4 tick, instructions net of the harness.
pub const M4_TICK: Budget = Budget {
    figure: "Cortex-M4 tick (Hitl::tick_into, f32)",
    unit: "instructions",
    limit: 2600.0,
    bound: Bound::AtMost,
};

/// Tick stack high-water mark.
pub const M4_STACK: Budget = Budget {
    figure: "Cortex-M4 tick stack high-water mark",
    unit: "bytes",
    limit: 2048.0,
    bound: Bound::AtMost,
};

/// Control path (reachable from the tick), f32-only image.
pub const M4_CONTROL_PATH: Budget = Budget {
    figure: "Cortex-M4 control path",
    unit: "bytes",
    limit: 36.0 * 1024.0,
    bound: Bound::AtMost,
};

/// Construction (reachable from `build`, not from the tick), f32-only
/// image (see the module docs).
pub const M4_CONSTRUCTION: Budget = Budget {
    figure: "Cortex-M4 construction",
    unit: "bytes",
    limit: 23.0 * 1024.0,
    bound: Bound::AtMost,
};

/// Host elbow FK+J baseline (f64, per call, harness included).
pub const HOST_FKJ_BASELINE: f64 = 208.0;
/// Host law (6) baseline (3D, f64, 10,000 agents, per edge), gated at the
/// size it was set at. (It was gated on 1,000 agents while the set-up
/// checks every formation passes at construction scanned the edge list and
/// took minutes at 10,000; they now read an adjacency, and the whole count
/// takes seconds under callgrind.)
pub const HOST_LAW6_BASELINE: f64 = 48.05;

/// The host gates: workload name in the counting harness, whether the
/// figure is per unit of work (per edge) rather than per call, and its
/// budget.
pub const HOST: [(&str, bool, Budget); 2] = [
    (
        "fkj/elbow/f64",
        false,
        Budget {
            figure: "host elbow FK+J (f64, per call)",
            unit: "instructions",
            limit: HOST_FKJ_BASELINE * (1.0 + HOST_SLACK),
            bound: Bound::AtMost,
        },
    ),
    (
        "law6/3d/10000/f64",
        true,
        Budget {
            figure: "host law (6) (3D, f64, 10,000 agents, per edge)",
            unit: "instructions",
            limit: HOST_LAW6_BASELINE * (1.0 + HOST_SLACK),
            bound: Bound::AtMost,
        },
    ),
];

/// The peer gates: the peer's workload in `count-peers`, and the floor of
/// its count over ours (`fkj/elbow/f64` of `count-host`, the first of
/// [`HOST`]), both per call on the same arm and joint vectors.
pub const PEERS: [(&str, Budget); 2] = [
    (
        "fkj/elbow/f64/k",
        Budget {
            figure: "elbow FK+J, k's instructions over ours (f64, per call)",
            unit: "×",
            limit: 24.0,
            bound: Bound::AtLeast,
        },
    ),
    (
        "fkj/elbow/f64/pinocchio",
        Budget {
            figure: "elbow FK+J, Pinocchio's instructions over ours (f64, per call)",
            unit: "×",
            limit: 8.0,
            bound: Bound::AtLeast,
        },
    ),
];

impl Budget {
    /// `Ok` with a line for the log when `value` is on the passing side of
    /// the limit, else the failure message naming the figure, its value and
    /// its limit. NaN fails either way.
    pub fn check(&self, value: f64) -> Result<String, String> {
        let (word, passes) = match self.bound {
            Bound::AtMost => ("limit", value <= self.limit),
            Bound::AtLeast => ("floor", value >= self.limit),
        };
        let line = format!(
            "{}: {} {} ({word} {})",
            self.figure,
            fmt_value(value),
            self.unit,
            fmt_value(self.limit)
        );
        if passes {
            Ok(format!("gate passed: {line}"))
        } else {
            Err(format!("gate FAILED: {line}"))
        }
    }
}

/// Integers without decimals, others with two.
fn fmt_value(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        crate::util::thousands(v as u64)
    } else {
        format!("{v:.2}")
    }
}

/// Checks every `(budget, value)`; prints the passes and returns all the
/// failures as one message.
pub fn gate(results: &[(Budget, f64)]) -> Result<(), String> {
    let mut failed = Vec::new();
    for (b, v) in results {
        match b.check(*v) {
            Ok(line) => println!("{line}"),
            Err(line) => {
                eprintln!("{line}");
                failed.push(line);
            }
        }
    }
    if failed.is_empty() {
        Ok(())
    } else {
        Err(failed.join("; "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failure_names_figure_value_and_limit() {
        let e = M4_TICK.check(2601.0).unwrap_err();
        assert_eq!(
            e,
            "gate FAILED: Cortex-M4 tick (Hitl::tick_into, f32): 2,601 instructions (limit 2,600)"
        );
        assert!(M4_TICK.check(2600.0).is_ok());
    }

    /// Every budget, at its limit and just past it on either side: the
    /// limit itself passes, one step beyond fails, one step inside passes.
    #[test]
    fn every_budget_passes_at_its_limit_and_fails_past_it() {
        let mut all = vec![M4_TICK, M4_STACK, M4_CONTROL_PATH, M4_CONSTRUCTION];
        all.extend(HOST.iter().map(|g| g.2));
        all.extend(PEERS.iter().map(|g| g.1));
        for b in all {
            let step = b.limit * 1e-6;
            let (inside, outside) = match b.bound {
                Bound::AtMost => (b.limit - step, b.limit + step),
                Bound::AtLeast => (b.limit + step, b.limit - step),
            };
            assert!(b.check(b.limit).is_ok(), "{}", b.figure);
            assert!(b.check(inside).is_ok(), "{}", b.figure);
            assert!(b.check(outside).is_err(), "{}", b.figure);
            assert!(b.check(f64::NAN).is_err(), "{}", b.figure);
        }
    }

    #[test]
    fn a_ratio_below_its_floor_fails_and_names_the_floor() {
        let k = PEERS[0].1;
        assert_eq!(
            k.check(23.9).unwrap_err(),
            "gate FAILED: elbow FK+J, k's instructions over ours (f64, per call): 23.90 × (floor 24)"
        );
        assert!(k.check(41.0).is_ok());
        assert!(PEERS[1].1.check(7.99).is_err());
        assert!(PEERS[1].1.check(8.56).is_ok());
    }

    #[test]
    fn host_limits_are_ten_percent_over_the_baselines() {
        assert!((HOST[0].2.limit - 228.8).abs() < 1e-9);
        assert!((HOST[1].2.limit - 52.855).abs() < 1e-9);
        assert!(HOST[1].2.check(52.86).is_err());
        assert!(HOST[1].2.check(48.05).is_ok());
    }

    #[test]
    fn gate_reports_every_failure() {
        let r = gate(&[
            (M4_STACK, 4096.0),
            (M4_CONTROL_PATH, 40000.0),
            (M4_TICK, 1.0),
        ]);
        let e = r.unwrap_err();
        assert!(e.contains("stack high-water mark: 4,096 bytes (limit 2,048)"));
        assert!(e.contains("control path: 40,000 bytes (limit 36,864)"));
        assert!(!e.contains("tick (Hitl"));
    }
}
