//! The performance budgets: the one place that says what CI accepts.
//!
//! | figure | measured by | limit |
//! |---|---|---|
//! | Cortex-M4 tick (`Hitl::tick_into`, f32), instructions net of the harness | `count-m4`, region `tick` | ≤ 2,600 |
//! | tick stack high-water mark, bytes | `count-m4`, stack painting | ≤ 2,048 (2 KiB) |
//! | control path + construction (f32-only image), bytes | `count-m4`, call-graph closure | ≤ 36,864 (36 KiB) |
//! | host elbow FK+J, f64, instructions per call (harness included) | `count-host`, `fkj/elbow/f64` | 208 + 10 % |
//! | host law (6), 3D, f64, 10,000 agents, instructions per edge | `count-host`, `law6/3d/10000/f64` | 48.05 + 10 % |
//!
//! The host baselines are the counts when the budgets were set; the gate
//! allows 10 % above them (a count below the baseline passes: the gates catch
//! regressions). Change a budget here, and say why in the commit.

/// One gated figure.
#[derive(Clone, Copy, Debug)]
pub struct Budget {
    /// What the figure is, as printed in a failure.
    pub figure: &'static str,
    /// Its unit, as printed.
    pub unit: &'static str,
    /// The largest value that passes.
    pub limit: f64,
}

/// Allowed growth of a host count over its baseline.
const HOST_SLACK: f64 = 0.10;

/// Cortex-M4 tick, instructions net of the harness.
pub const M4_TICK: Budget = Budget {
    figure: "Cortex-M4 tick (Hitl::tick_into, f32)",
    unit: "instructions",
    limit: 2600.0,
};

/// Tick stack high-water mark.
pub const M4_STACK: Budget = Budget {
    figure: "Cortex-M4 tick stack high-water mark",
    unit: "bytes",
    limit: 2048.0,
};

/// Control path plus construction, f32-only image.
pub const M4_CONTROL_PATH: Budget = Budget {
    figure: "Cortex-M4 control path + construction",
    unit: "bytes",
    limit: 36.0 * 1024.0,
};

/// Host elbow FK+J baseline (f64, per call, harness included).
pub const HOST_FKJ_BASELINE: f64 = 208.0;
/// Host law (6) baseline (3D, f64, 10,000 agents, per edge).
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
        },
    ),
    (
        "law6/3d/10000/f64",
        true,
        Budget {
            figure: "host law (6) (3D, f64, 10,000 agents, per edge)",
            unit: "instructions",
            limit: HOST_LAW6_BASELINE * (1.0 + HOST_SLACK),
        },
    ),
];

impl Budget {
    /// `Ok` with a line for the log when `value` is within the limit, else
    /// the failure message naming the figure, its value and its limit.
    pub fn check(&self, value: f64) -> Result<String, String> {
        let line = format!(
            "{}: {} {} (limit {})",
            self.figure,
            fmt_value(value),
            self.unit,
            fmt_value(self.limit)
        );
        if value <= self.limit {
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
        assert!(e.contains("construction: 40,000 bytes (limit 36,864)"));
        assert!(!e.contains("tick (Hitl"));
    }
}
