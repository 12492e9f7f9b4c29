//! The generated tables of `docs/performance.md`: each sits between a
//! `<!-- xtask:NAME:begin -->` and a `<!-- xtask:NAME:end -->` line, and
//! `--write-docs` replaces what is between them.

use std::fs;

use crate::budget::{self, Bound, Budget};
use crate::firmware::M4Counts;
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
        for name in [M4, HOST, PEERS] {
            let body = format!("generated {name}");
            let new = splice(&doc, name, &body).unwrap();
            assert!(new.contains(&body), "{name}");
        }
    }

    #[test]
    fn host_table_marks_the_gated_rows() {
        let c = Count {
            name: "law6/3d/1000/f64".into(),
            iters: 10,
            total: 1_441_500,
            units: 3_000,
            unit: "edge".into(),
        };
        let t = host_table(&[c], "valgrind-3.19.0, rustc 1.95.0");
        assert!(t.contains("| `law6/3d/1000/f64` | 10 | 144150.0 | 48.05 / edge | ≤ 52.86 |"));
    }
}
