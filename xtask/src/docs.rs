//! The generated tables of `docs/performance.md`: each sits between a
//! `<!-- xtask:NAME:begin -->` and a `<!-- xtask:NAME:end -->` line, and
//! `--write-docs` replaces what is between them.

use std::fs;

use crate::budget::{self, Bound, Budget};
use crate::firmware::{LevelFootprint, M4Counts};
use crate::host::Count;
use crate::util::{self, Result, ctx, thousands};

/// Replaces the text between the markers of `name` with `body`.
pub fn splice(doc: &str, name: &str, body: &str) -> Result<String> {
    let begin = format!("<!-- xtask:{name}:begin -->");
    let end = format!("<!-- xtask:{name}:end -->");
    let b = doc
        .find(&begin)
        .ok_or_else(|| format!("docs: no `{begin}` marker"))?;
    let after = b + begin.len();
    let e = doc[after..]
        .find(&end)
        .map(|i| after + i)
        .ok_or_else(|| format!("docs: no `{end}` marker after `{begin}`"))?;
    let body = body.trim_end_matches('\n');
    Ok(format!("{}\n{body}\n{}", &doc[..after], &doc[e..]))
}

/// The generated sections of `docs/performance.md`, named after the
/// command that writes each (`--write-docs`).
pub const M4: &str = "count-m4";
/// See [`M4`].
pub const HOST: &str = "count-host";
/// See [`M4`].
pub const PEERS: &str = "count-peers";
/// See [`M4`] (`cargo xtask footprint --write-docs`).
pub const FOOTPRINT: &str = "footprint";

/// Rewrites the section `name` of `docs/performance.md`.
pub fn write(name: &str, body: &str) -> Result {
    let path = util::root().join("docs").join("performance.md");
    let doc = ctx(fs::read_to_string(&path), "docs/performance.md")?;
    let new = splice(&doc, name, body)?;
    ctx(fs::write(&path, new), "docs/performance.md")?;
    println!("docs/performance.md: section {name} rewritten");
    Ok(())
}

fn limit(b: &Budget) -> String {
    let side = match b.bound {
        Bound::AtMost => "≤",
        Bound::AtLeast => "≥",
    };
    if b.limit.fract() == 0.0 {
        format!("{side} {}", thousands(b.limit as u64))
    } else {
        format!("{side} {:.2}", b.limit)
    }
}

/// The Cortex-M4 tables.
pub fn m4_tables(c: &M4Counts) -> String {
    let mut s = String::from(
        "| region | runs | instructions (mean) | net of `empty` |\n|---|---|---|---|\n",
    );
    for r in &c.regions {
        s.push_str(&format!(
            "| `{}` | {} | {:.1} | {:.1} |\n",
            r.name, r.runs, r.mean, r.net
        ));
    }
    let tick = c
        .regions
        .iter()
        .find(|r| r.name == "tick")
        .map_or(f64::NAN, |r| r.net);
    let kib = |n: u64| format!("{} B ({:.1} KiB)", thousands(n), n as f64 / 1024.0);
    s.push_str("\n| figure | value | budget |\n|---|---|---|\n");
    let rows = [
        (
            "whole HITL tick (`Hitl::tick_into`), instructions net",
            format!("{tick:.0}"),
            limit(&budget::M4_TICK),
        ),
        (
            "tick stack high-water mark (stack painting)",
            format!("{} B", c.stack),
            limit(&budget::M4_STACK) + " B",
        ),
        (
            "control path (reachable from the f32 tick)",
            kib(c.control.tick),
            limit(&budget::M4_CONTROL_PATH) + " B",
        ),
        (
            "construction (reachable from `build`, not the tick)",
            kib(c.control.construction),
            limit(&budget::M4_CONSTRUCTION) + " B",
        ),
        (
            "control path + construction",
            kib(c.control.total()),
            String::new(),
        ),
        (
            "compiler-builtins reachable from either",
            format!("{} B", thousands(c.control.builtins)),
            String::new(),
        ),
        (
            "library code in the f32-only image, by symbol",
            kib(c.library),
            String::new(),
        ),
        (
            "flash of the f32-only image",
            kib(c.f32_only_flash),
            String::new(),
        ),
        (
            "C ABI `f32` staticlib (`bindings/c`), linked from `hitl_loop_tick_f32` alone",
            kib(c.c_abi.tick),
            String::new(),
        ),
        (
            "C ABI `f32` staticlib, linked from `hitl_loop_init_f32` and the tick",
            kib(c.c_abi.init_and_tick),
            String::new(),
        ),
        (
            "flash / static RAM of the measurement image",
            format!("{} B / {} B", thousands(c.flash), thousands(c.ram)),
            String::new(),
        ),
    ];
    for (what, v, b) in rows {
        s.push_str(&format!("| {what} | {v} | {b} |\n"));
    }
    s.push_str(&format!("\nMeasured with {}.\n", c.tools));
    s
}

/// The footprint and tick count of the image at each opt-level measured,
/// `(level, row)` in order; the budgets apply to the first (the image's
/// own level).
pub fn footprint_table(rows: &[(&str, LevelFootprint)]) -> String {
    let mut s = String::from(
        "| opt-level | tick (`Hitl::tick_into`), instructions net | control path | construction | flash of the f32-only image |\n|---|---|---|---|---|\n",
    );
    let kib = |n: u64| format!("{} B ({:.1} KiB)", thousands(n), n as f64 / 1024.0);
    let mut unmeasured = Vec::new();
    for (level, r) in rows {
        let (control, construction) = match &r.control {
            Ok(c) => (kib(c.tick), kib(c.construction)),
            Err(e) => {
                // The reason, without the list of functions (`footprint
                // --opt LEVEL` prints it).
                let reason = e.split(" in reached code").next().unwrap_or(e);
                unmeasured.push(format!("`{level}` ({reason})"));
                ("not measured".into(), "not measured".into())
            }
        };
        s.push_str(&format!(
            "| `{level}` | {:.0} | {control} | {construction} | {} |\n",
            r.tick,
            kib(r.f32_only_flash)
        ));
    }
    for u in unmeasured {
        s.push_str(&format!(
            "\nNot measured at {u}: the closure would miss their callees; \
             `cargo xtask footprint --opt LEVEL` lists the functions.\n"
        ));
    }
    if let Some((_, r)) = rows.first() {
        s.push_str(&format!("\nMeasured with {}.\n", r.tools));
    }
    s
}

/// The host table.
pub fn host_table(counts: &[Count], tools: &str) -> String {
    let mut s = String::from(
        "| workload | calls | per call | per unit | budget |\n|---|---|---|---|---|\n",
    );
    for c in counts {
        let unit = if c.unit == "call" {
            String::new()
        } else {
            format!("{:.2} / {}", c.per_unit(), c.unit)
        };
        let gate = budget::HOST
            .iter()
            .find(|g| g.0 == c.name)
            .map_or(String::new(), |g| limit(&g.2));
        s.push_str(&format!(
            "| `{}` | {} | {:.1} | {} | {} |\n",
            c.name,
            thousands(c.iters),
            c.per_call(),
            unit,
            gate
        ));
    }
    s.push_str(&format!("\nMeasured with {tools}.\n"));
    s
}

/// The peer table: our elbow FK+J and each peer's, per call, and the
/// ratios with their floors.
pub fn peers_table(ours: &Count, peers: &[Count], tools: &str) -> String {
    let mut s = String::from(
        "| elbow FK+J, `f64` | workload | instructions per call | peer / ours | floor |\n|---|---|---|---|---|\n",
    );
    s.push_str(&format!(
        "| hitl-formation | `{}` | {:.1} | | |\n",
        ours.name,
        ours.per_call()
    ));
    let ratios = crate::peers::ratios(core::slice::from_ref(ours), peers);
    for (c, (b, r)) in peers.iter().zip(ratios) {
        let who = c.name.rsplit('/').next().unwrap_or(&c.name);
        s.push_str(&format!(
            "| {who} | `{}` | {:.1} | {r:.2}× | {}× |\n",
            c.name,
            c.per_call(),
            limit(&b)
        ));
    }
    s.push_str(&format!("\nMeasured with {tools}.\n"));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splice_replaces_between_markers_only() {
        let doc = "# t\n<!-- xtask:m4:begin -->\nold\nold\n<!-- xtask:m4:end -->\nrest\n";
        let new = splice(doc, "m4", "new\n").unwrap();
        assert_eq!(
            new,
            "# t\n<!-- xtask:m4:begin -->\nnew\n<!-- xtask:m4:end -->\nrest\n"
        );
        assert_eq!(splice(&new, "m4", "new").unwrap(), new);
        assert!(splice(doc, "host", "x").is_err());
        assert!(splice("<!-- xtask:m4:begin -->", "m4", "x").is_err());
    }

    #[test]
    fn peers_table_gives_each_ratio_and_its_floor() {
        let c = |name: &str, total| Count {
            name: name.into(),
            iters: 10_000,
            total,
            units: 1,
            unit: "call".into(),
        };
        let t = peers_table(
            &c("fkj/elbow/f64", 2_110_000),
            &[
                c("fkj/elbow/f64/k", 53_770_000),
                c("fkj/elbow/f64/pinocchio", 18_060_000),
            ],
            "g++ 12.2.0",
        );
        assert!(t.contains("| hitl-formation | `fkj/elbow/f64` | 211.0 | | |"));
        assert!(t.contains("| k | `fkj/elbow/f64/k` | 5377.0 | 25.48× | ≥ 24× |"));
        assert!(t.contains("| pinocchio | `fkj/elbow/f64/pinocchio` | 1806.0 | 8.56× | ≥ 8× |"));
    }

    /// Every section the xtask writes has its markers in the real file, in
    /// order, so `--write-docs` can rewrite it.
    #[test]
    fn performance_md_has_every_generated_section() {
        let path = util::root().join("docs").join("performance.md");
        let doc = fs::read_to_string(path).unwrap();
        for name in [M4, HOST, PEERS, FOOTPRINT] {
            let body = format!("generated {name}");
            let new = splice(&doc, name, &body).unwrap();
            assert!(new.contains(&body), "{name}");
        }
    }

    #[test]
    fn footprint_table_has_one_row_per_level_in_order() {
        let row = |tick: f64, control: u64| LevelFootprint {
            tools: "QEMU 7.2, rustc 1.95.0".into(),
            tick,
            f32_only_flash: 74_076,
            control: Ok(crate::footprint::ControlPath {
                tick: control,
                construction: 25_326,
                builtins: 0,
                tick_list: Vec::new(),
                construction_list: Vec::new(),
            }),
        };
        let z = LevelFootprint {
            control: Err("control path: register-indirect calls in reached code: f, g".into()),
            ..row(13352.0, 0)
        };
        let t = footprint_table(&[
            ("3", row(2571.0, 32_370)),
            ("s", row(3100.0, 20_480)),
            ("z", z),
        ]);
        let three = t.find(
            "| `3` | 2571 | 32,370 B (31.6 KiB) | 25,326 B (24.7 KiB) | 74,076 B (72.3 KiB) |",
        );
        let s = t.find("| `s` | 3100 | 20,480 B (20.0 KiB) |");
        let z = t.find("| `z` | 13352 | not measured | not measured | 74,076 B (72.3 KiB) |");
        assert!(three.is_some() && three < s && s < z, "{t}");
        assert!(t.contains("Not measured at `z` (control path: register-indirect calls): the"));
        assert!(!t.contains("f, g"));
        assert!(t.ends_with("Measured with QEMU 7.2, rustc 1.95.0.\n"));
    }

    #[test]
    fn host_table_marks_the_gated_rows() {
        let c = Count {
            name: "law6/3d/10000/f64".into(),
            iters: 10,
            total: 14_415_000,
            units: 30_000,
            unit: "edge".into(),
        };
        let t = host_table(&[c], "valgrind-3.19.0, rustc 1.95.0");
        assert!(t.contains("| `law6/3d/10000/f64` | 10 | 1441500.0 | 48.05 / edge | ≤ 52.86 |"));
    }
}
