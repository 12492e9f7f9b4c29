//! Instruction counts of the firmware's measured regions, from QEMU's
//! execution log.
//!
//! QEMU translates one guest instruction per block and logs every block it
//! executes (`-d exec,nochain`), so the log has one line per executed
//! instruction with its PC. A region `r` is what runs between the return of
//! `mark_r_begin` and the entry of `mark_r_end` (addresses from `nm`); the
//! region `empty` holds the harness alone (call, `black_box` traffic), and a
//! region's net count subtracts the mean of `empty`.

use std::collections::{BTreeMap, HashMap};
use std::io::BufRead;

use crate::elf::{Symbol, is_code};

/// The marker functions of every region that has both.
#[derive(Debug, Default)]
pub struct Markers {
    /// Region names, sorted.
    pub names: Vec<String>,
    /// Address range `[lo, hi)` of each region's begin marker, by index.
    begin: Vec<(u32, u32)>,
    /// Entry address of each region's end marker, by index.
    end: Vec<u32>,
}

impl Markers {
    /// Finds every `mark_<name>_begin` / `mark_<name>_end` pair.
    pub fn from_symbols(syms: &[Symbol]) -> Self {
        let mut begin = BTreeMap::new();
        let mut end = BTreeMap::new();
        for s in syms {
            let Some(rest) = s.name.strip_prefix("mark_") else {
                continue;
            };
            if let Some(n) = rest.strip_suffix("_begin") {
                begin.insert(n.to_string(), (s.addr, s.addr + s.size));
            } else if let Some(n) = rest.strip_suffix("_end") {
                end.insert(n.to_string(), s.addr);
            }
        }
        let mut m = Markers::default();
        for (name, range) in begin {
            if let Some(&e) = end.get(&name) {
                m.names.push(name);
                m.begin.push(range);
                m.end.push(e);
            }
        }
        m
    }
}

/// The PC of a QEMU `-d exec` line: `Trace 0: 0x... [00000000/000004a8/...]`.
pub fn log_pc(line: &str) -> Option<u32> {
    let open = line.find('[')?;
    let rest = &line[open + 1..];
    let slash = rest.find('/')?;
    if slash == 0 || !rest[..slash].bytes().all(|b| b.is_ascii_hexdigit()) {
        return None;
    }
    let rest = &rest[slash + 1..];
    let slash = rest.find('/')?;
    u32::from_str_radix(&rest[..slash], 16).ok()
}

/// Where the walk through the log is.
#[derive(Clone, Copy)]
enum State {
    Outside,
    InBegin(usize),
    Counting(usize, u64),
}

/// The instruction count of every run of every region, by region index.
pub fn count_runs(markers: &Markers, pcs: impl Iterator<Item = u32>) -> Vec<Vec<u64>> {
    let mut in_begin: HashMap<u32, usize> = HashMap::new();
    for (i, &(lo, hi)) in markers.begin.iter().enumerate() {
        for pc in (lo..hi).step_by(2) {
            in_begin.insert(pc, i);
        }
    }
    let end_entry: HashMap<u32, usize> = markers
        .end
        .iter()
        .enumerate()
        .map(|(i, &a)| (a, i))
        .collect();
    let mut runs = vec![Vec::new(); markers.names.len()];
    let mut state = State::Outside;
    for pc in pcs {
        state = match state {
            State::Counting(cur, n) if end_entry.get(&pc) == Some(&cur) => {
                runs[cur].push(n);
                State::Outside
            }
            State::Counting(cur, n) => State::Counting(cur, n + 1),
            State::InBegin(cur) if in_begin.get(&pc) != Some(&cur) => State::Counting(cur, 1),
            s => s,
        };
        if let (State::Outside, Some(&r)) = (state, in_begin.get(&pc)) {
            state = State::InBegin(r);
        }
    }
    runs
}

/// The PCs of a QEMU log, streamed.
pub fn log_pcs(reader: impl BufRead) -> impl Iterator<Item = u32> {
    reader
        .lines()
        .map_while(|l| l.ok())
        .filter_map(|l| log_pc(&l))
}

/// One region's statistics.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    pub name: String,
    pub runs: usize,
    pub min: u64,
    pub max: u64,
    pub mean: f64,
    /// Mean less the mean of `empty` (`empty` itself: its mean).
    pub net: f64,
}

/// The statistics of every region; fails when a region never ran.
pub fn summarize(markers: &Markers, runs: &[Vec<u64>]) -> Result<Vec<Region>, String> {
    if markers.names.is_empty() {
        return Err("no mark_*_begin/mark_*_end pairs in the ELF".into());
    }
    let mean = |r: &[u64]| r.iter().sum::<u64>() as f64 / r.len() as f64;
    let base = markers
        .names
        .iter()
        .position(|n| n == "empty")
        .filter(|&i| !runs[i].is_empty())
        .map_or(0.0, |i| mean(&runs[i]));
    let never: Vec<&str> = (0..markers.names.len())
        .filter(|&i| runs[i].is_empty())
        .map(|i| markers.names[i].as_str())
        .collect();
    if !never.is_empty() {
        return Err(format!("regions that never ran: {}", never.join(" ")));
    }
    Ok(markers
        .names
        .iter()
        .zip(runs)
        .map(|(name, r)| {
            let m = mean(r);
            Region {
                name: name.clone(),
                runs: r.len(),
                min: *r.iter().min().unwrap_or(&0),
                max: *r.iter().max().unwrap_or(&0),
                mean: m,
                net: if name == "empty" { m } else { m - base },
            }
        })
        .collect())
}

/// Prints the regions as the old script did.
pub fn print_regions(regions: &[Region]) {
    println!(
        "{:<16} {:>5} {:>8} {:>8} {:>10} {:>10}",
        "region", "runs", "min", "max", "mean", "net mean"
    );
    for r in regions {
        println!(
            "{:<16} {:>5} {:>8} {:>8} {:>10.1} {:>10.1}",
            r.name, r.runs, r.min, r.max, r.mean, r.net
        );
    }
    println!("(net = mean - mean of `empty`, the harness cost of one region)");
}

/// Instructions by function of the first run of `region` (harness
/// included), most first. `syms` are demangled.
pub fn profile(
    syms: &[Symbol],
    region: &str,
    pcs: impl Iterator<Item = u32>,
) -> Result<Vec<(String, u64)>, String> {
    let mut code: Vec<&Symbol> = syms.iter().filter(|s| is_code(s)).collect();
    code.sort_by(|a, b| (a.addr, a.size, &a.name).cmp(&(b.addr, b.size, &b.name)));
    let find = |n: String| {
        code.iter()
            .find(|s| s.name == n)
            .copied()
            .ok_or_else(|| format!("no region {region}"))
    };
    let b = find(format!("mark_{region}_begin"))?;
    let e = find(format!("mark_{region}_end"))?.addr;
    let (blo, bhi) = (b.addr, b.addr + b.size);
    let owner = |pc: u32| {
        let i = code.partition_point(|s| s.addr <= pc);
        match i.checked_sub(1).map(|i| code[i]) {
            Some(s) if pc < s.addr + s.size => s.name.as_str(),
            _ => "?",
        }
    };
    let mut by: HashMap<&str, u64> = HashMap::new();
    let mut state = 0; // 0 before, 1 in the begin marker, 2 counting
    for pc in pcs {
        match state {
            2 if pc == e => break,
            2 => *by.entry(owner(pc)).or_default() += 1,
            1 if !(blo..bhi).contains(&pc) => {
                state = 2;
                *by.entry(owner(pc)).or_default() += 1;
            }
            0 if (blo..bhi).contains(&pc) => state = 1,
            _ => {}
        }
    }
    let mut v: Vec<(String, u64)> = by.into_iter().map(|(n, k)| (n.to_string(), k)).collect();
    v.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn markers() -> (Vec<Symbol>, Markers) {
        let syms = vec![
            Symbol::text(0x100, 4, "mark_empty_begin"),
            Symbol::text(0x104, 4, "mark_empty_end"),
            Symbol::text(0x110, 4, "mark_tick_begin"),
            Symbol::text(0x114, 4, "mark_tick_end"),
            Symbol::text(0x120, 4, "mark_lonely_begin"),
            Symbol::text(0x200, 0x40, "work"),
        ];
        let m = Markers::from_symbols(&syms);
        (syms, m)
    }

    #[test]
    fn qemu_log_lines() {
        assert_eq!(
            log_pc("Trace 0: 0x7f1c4000 [00000000/000004a8/0x00000000/0x00000000] main"),
            Some(0x4a8)
        );
        assert_eq!(log_pc("Trace 0: 0x7f [0/00000100/0x40]"), Some(0x100));
        assert_eq!(log_pc("IN: main"), None);
        assert_eq!(log_pc("[x/12/]"), None);
    }

    #[test]
    fn regions_count_between_the_markers_minus_the_harness() {
        let (_, m) = markers();
        assert_eq!(m.names, ["empty", "tick"]);
        // The synthetic trace: `empty` is its begin marker's two PCs, three
        // harness PCs and its end marker; `tick` runs twice, with 10 and 12
        // PCs between its markers.
        let mut pcs = vec![0x50, 0x100, 0x102, 0x60, 0x62, 0x64, 0x104, 0x106];
        for n in [10, 12] {
            pcs.extend([0x110, 0x112]);
            pcs.extend((0..n).map(|k| 0x200 + 2 * k));
            pcs.push(0x114);
        }
        let runs = count_runs(&m, pcs.into_iter());
        assert_eq!(runs, vec![vec![3], vec![10, 12]]);
        let r = summarize(&m, &runs).unwrap();
        assert_eq!(r[0].net, 3.0);
        assert_eq!((r[1].runs, r[1].min, r[1].max), (2, 10, 12));
        assert_eq!(r[1].mean, 11.0);
        assert_eq!(r[1].net, 8.0);
    }

    #[test]
    fn a_region_that_never_ran_fails() {
        let (_, m) = markers();
        let runs = count_runs(&m, [0x100u32, 0x60, 0x104].into_iter());
        let e = summarize(&m, &runs).unwrap_err();
        assert_eq!(e, "regions that never ran: tick");
        assert!(summarize(&Markers::default(), &[]).is_err());
    }

    #[test]
    fn profile_by_function() {
        let (syms, _) = markers();
        let pcs = [0x110u32, 0x112, 0x200, 0x202, 0x300, 0x114, 0x200];
        let p = profile(&syms, "tick", pcs.into_iter()).unwrap();
        assert_eq!(p, vec![("work".to_string(), 2), ("?".to_string(), 1)]);
        assert!(profile(&syms, "nope", [].into_iter()).is_err());
    }
}
