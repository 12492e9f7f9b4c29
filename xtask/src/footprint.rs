//! The firmware image's footprint: flash and RAM by section, code by crate
//! and by workload, the library's share, and the control path's closure.

use std::collections::{BTreeSet, HashMap};
use std::path::Path;

use crate::elf::{self, Sections, Symbol, is_builtin, is_code};
use crate::util::Result;

/// Prints flash and static RAM.
pub fn print_sections(s: &Sections) {
    println!(
        "flash: .vector_table {} + .text {} + .rodata {} = {} bytes",
        s.vector_table,
        s.text,
        s.rodata,
        s.flash()
    );
    println!(
        "static RAM: .data {} + .bss {} = {} bytes",
        s.data,
        s.bss,
        s.ram()
    );
}

/// Sums sizes by key, largest first (ties by key).
fn ranked(sizes: HashMap<String, u64>) -> Vec<(String, u64)> {
    let mut v: Vec<(String, u64)> = sizes.into_iter().collect();
    v.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
    v
}

/// Code bytes by crate (the first path segment of the demangled name).
pub fn by_crate(syms: &[Symbol]) -> Vec<(String, u64)> {
    let mut size: HashMap<String, u64> = HashMap::new();
    for s in syms.iter().filter(|s| is_code(s)) {
        let name = s.name.trim_start_matches('<');
        let krate = match name.split_once("::") {
            Some((k, _)) => k.to_string(),
            None => "(unmangled: cortex-m-rt, compiler-builtins, markers)".to_string(),
        };
        *size.entry(krate).or_default() += u64::from(s.size);
    }
    ranked(size)
}

/// The library crates and their dependencies, by crate name.
const LIBRARY: [&str; 6] = [
    "hitl_formation",
    "nalgebra",
    "heapless",
    "libm",
    "simba",
    "num_traits",
];
const BUILTINS: &str = "compiler-builtins (mem*, soft-float helpers)";

/// Code and read-only data by origin: the library (by crate, and what LTO
/// inlined into the workloads), compiler-builtins, and the harness.
pub fn library_share(syms: &[Symbol]) -> Vec<(String, u64)> {
    let mut size: HashMap<String, u64> = HashMap::new();
    for s in syms
        .iter()
        .filter(|s| matches!(s.kind, 't' | 'T' | 'w' | 'W' | 'r' | 'R'))
    {
        let bare = s.name.trim_start_matches(['<', '&', ' ', '\t']);
        let krate = bare.split("::").next().unwrap_or("");
        let krate = krate.split(' ').next().unwrap_or("");
        let key = if LIBRARY.contains(&krate) {
            format!("library ({krate})")
        } else if is_workload(&s.name) {
            "library (inlined into workloads::)".to_string()
        } else if krate == "compiler_builtins" || is_builtin(&s.name) {
            BUILTINS.to_string()
        } else {
            "harness (rt, semihosting, main.rs checks)".to_string()
        };
        *size.entry(key).or_default() += u64::from(s.size);
    }
    ranked(size)
}

/// A function of the shared workloads (thin wrappers into which LTO inlines
/// library code), wherever the workloads live.
fn is_workload(name: &str) -> bool {
    name.starts_with("hitl_firmware::workloads::") || name.starts_with("hitl_workloads::")
}

/// Prints [`by_crate`], the workload functions and [`library_share`] of the
/// demangled symbols.
pub fn print_by_symbol(syms: &[Symbol]) {
    println!("workload functions (flash, bytes):");
    let mut w: Vec<&Symbol> = syms
        .iter()
        .filter(|s| s.name.contains("workloads::"))
        .collect();
    w.sort_by_key(|s| s.size);
    for s in w {
        println!("  {:6}  {}", s.size, s.name);
    }
    println!("code by crate (symbol sizes; LTO inlines library code into its callers, so");
    println!("  the workloads include the library code inlined into them):");
    for (k, n) in by_crate(syms) {
        println!("  {n:6}  {k}");
    }
}

/// Prints the library's share and returns the library's bytes.
pub fn print_library_share(syms: &[Symbol]) -> u64 {
    let share = library_share(syms);
    for (k, n) in &share {
        println!("  {n:6}  {k}");
    }
    let lib: u64 = share
        .iter()
        .filter(|(k, _)| k.starts_with("library"))
        .map(|p| p.1)
        .sum();
    let builtins = share.iter().find(|(k, _)| k == BUILTINS).map_or(0, |p| p.1);
    println!(
        "library code in the image: {lib} bytes ({:.1} KiB; + compiler-builtins {builtins})",
        lib as f64 / 1024.0
    );
    lib
}

/// The functions of an image and the direct calls and branches between
/// them, from its disassembly.
pub struct CallGraph {
    /// Start address -> (size, demangled name), the largest symbol at each
    /// address.
    funcs: HashMap<u32, (u32, String)>,
    starts: Vec<u32>,
    calls: HashMap<u32, BTreeSet<u32>>,
    /// Register-indirect calls (`blx rN`) per function: they would hide
    /// callees from the closure.
    indirect: HashMap<u32, u32>,
    /// Branches to an address no sized symbol holds: unmeasured code.
    stray: HashMap<u32, u32>,
}

/// One decoded instruction line of `objdump -d`: address, mnemonic, operands.
fn insn(line: &str) -> Option<(u32, &str, &str)> {
    let t = line.trim_start();
    let colon = t.find(':')?;
    let addr = &t[..colon];
    if addr.is_empty() || !addr.bytes().all(|b| b.is_ascii_hexdigit()) {
        return None;
    }
    let rest = t[colon + 1..].trim_start();
    let end = rest.find(char::is_whitespace).unwrap_or(rest.len());
    if end == 0 {
        return None;
    }
    let op = &rest[..end];
    Some((
        u32::from_str_radix(addr, 16).ok()?,
        op,
        rest[end..].trim_start(),
    ))
}

/// A direct branch or call mnemonic (`b`, `bl`, `blx`, `b.w`, `bne.n`, ...).
fn is_branch(op: &str) -> bool {
    let base = op
        .strip_suffix(".w")
        .or_else(|| op.strip_suffix(".n"))
        .unwrap_or(op);
    match op {
        "bl" | "blx" | "b" | "b.w" | "b.n" => return true,
        _ => {}
    }
    let b = base.as_bytes();
    b.len() == 3 && b[0] == b'b' && b[1].is_ascii_lowercase() && b[2].is_ascii_lowercase()
}

/// The target of `8172 <name+0x12>`.
fn branch_target(args: &str) -> Option<u32> {
    let end = args.find(char::is_whitespace)?;
    if !args[end..].trim_start().starts_with('<') {
        return None;
    }
    u32::from_str_radix(&args[..end], 16).ok()
}

/// `blx rN`'s operand.
fn is_register(args: &str) -> bool {
    let Some(d) = args.strip_prefix('r') else {
        return false;
    };
    let n = d.bytes().take_while(u8::is_ascii_digit).count();
    n > 0 && !d[n..].starts_with(|c: char| c.is_alphanumeric() || c == '_')
}

impl CallGraph {
    /// Functions are the sized code symbols, keyed by address. An
    /// instruction belongs to the function whose `[address, address + size)`
    /// holds it, and a branch goes to the function whose range holds its
    /// target: objdump's own labels are not trusted, because it also decodes
    /// alignment padding and data between functions and names what it finds
    /// there after the preceding symbol. Bytes outside every sized symbol are
    /// never scanned. `raw` and `shown` are the same `nm` table, mangled
    /// (unique) and demangled (for the report).
    pub fn new(raw: &[Symbol], shown: &[Symbol], disassembly: &str) -> Result<Self> {
        let raw: Vec<&Symbol> = raw.iter().filter(|s| is_code(s)).collect();
        let shown: Vec<&Symbol> = shown.iter().filter(|s| is_code(s)).collect();
        let same = raw.len() == shown.len()
            && raw
                .iter()
                .zip(&shown)
                .all(|(a, b)| (a.addr, a.size) == (b.addr, b.size));
        if !same {
            return Err("nm and nm -C list different symbols".into());
        }
        let mut funcs: HashMap<u32, (u32, String)> = HashMap::new();
        for (r, s) in raw.iter().zip(&shown) {
            if r.size > 0 && funcs.get(&r.addr).is_none_or(|f| r.size > f.0) {
                funcs.insert(r.addr, (r.size, s.name.clone()));
            }
        }
        let mut starts: Vec<u32> = funcs.keys().copied().collect();
        starts.sort_unstable();
        let mut g = CallGraph {
            funcs,
            starts,
            calls: HashMap::new(),
            indirect: HashMap::new(),
            stray: HashMap::new(),
        };
        g.scan(disassembly);
        Ok(g)
    }

    fn owner(&self, addr: u32) -> Option<u32> {
        let i = self.starts.partition_point(|&s| s <= addr).checked_sub(1)?;
        let s = self.starts[i];
        (addr < s + self.funcs[&s].0).then_some(s)
    }

    fn scan(&mut self, disassembly: &str) {
        for line in disassembly.lines() {
            let Some((addr, op, args)) = insn(line) else {
                continue;
            };
            let Some(cur) = self.owner(addr) else {
                continue;
            };
            if op == "blx" && is_register(args) {
                *self.indirect.entry(cur).or_default() += 1;
                continue;
            }
            if !is_branch(op) {
                continue;
            }
            let Some(t) = branch_target(args) else {
                continue;
            };
            match self.owner(t) {
                None => *self.stray.entry(cur).or_default() += 1,
                Some(callee) if callee != cur => {
                    self.calls.entry(cur).or_default().insert(callee);
                }
                Some(_) => {}
            }
        }
    }

    /// Every function reachable from `root`, itself included.
    fn closure(&self, root: u32) -> BTreeSet<u32> {
        let mut seen = BTreeSet::new();
        let mut todo = vec![root];
        while let Some(f) = todo.pop() {
            if seen.insert(f) {
                todo.extend(self.calls.get(&f).into_iter().flatten());
            }
        }
        seen
    }

    /// The one function whose demangled name ends with `suffix` and that
    /// belongs to the workloads.
    fn root(&self, suffix: &str) -> Result<u32> {
        let found: Vec<u32> = self
            .funcs
            .iter()
            .filter(|(_, (_, n))| n.contains("workloads") && n.ends_with(suffix))
            .map(|(&a, _)| a)
            .collect();
        match found[..] {
            [a] => Ok(a),
            [] => Err(format!(
                "control path: root symbol `…{suffix}` not in the image"
            )),
            _ => Err(format!("control path: several symbols `…{suffix}`")),
        }
    }
}

/// The control path's closure, construction's, and their sizes.
#[derive(Debug)]
pub struct ControlPath {
    /// Code bytes reachable from the f32 tick (builtins aside).
    pub tick: u64,
    /// Code bytes reachable from construction, not from the tick.
    pub construction: u64,
    /// compiler-builtins reachable from either.
    pub builtins: u64,
    /// (size, name) of the tick's closure and of construction's, largest first.
    pub tick_list: Vec<(u32, String)>,
    pub construction_list: Vec<(u32, String)>,
}

impl ControlPath {
    pub fn total(&self) -> u64 {
        self.tick + self.construction
    }
}

/// Code bytes of the image reachable (by direct calls and branches, through
/// every callee) from the f32 tick and from the workloads' `build`, which
/// constructs the loop as a firmware would at start-up: the footprint of the
/// control path and of construction, whatever LTO chose to inline where.
/// Fails when a root is missing, or when reached code calls through a
/// register or branches outside every sized symbol: either would hide code
/// from the count.
pub fn control_path(g: &CallGraph) -> Result<ControlPath> {
    let tick = g.closure(g.root("::tick_into::<f32>")?);
    let build = g.closure(g.root("::build::<f32>")?);
    let builtin = |f: &u32| is_builtin(&g.funcs[f].1);
    let size = |f: &u32| u64::from(g.funcs[f].0);
    let reached: BTreeSet<u32> = tick.union(&build).copied().collect();
    let names = |m: &HashMap<u32, u32>| -> Vec<String> {
        let mut v: Vec<String> = reached
            .iter()
            .filter(|f| m.contains_key(f))
            .map(|f| g.funcs[f].1.clone())
            .collect();
        v.sort();
        v
    };
    let hidden = names(&g.indirect);
    if !hidden.is_empty() {
        return Err(format!(
            "control path: register-indirect calls in reached code: {}",
            hidden.join(", ")
        ));
    }
    let lost = names(&g.stray);
    if !lost.is_empty() {
        return Err(format!(
            "control path: branches out of every sized symbol in reached code: {}",
            lost.join(", ")
        ));
    }
    let only_build: BTreeSet<u32> = build.difference(&tick).copied().collect();
    let list = |s: &BTreeSet<u32>| {
        let mut v: Vec<(u32, String)> = s.iter().map(|f| g.funcs[f].clone()).collect();
        v.sort_by(|a, b| b.0.cmp(&a.0).then_with(|| a.1.cmp(&b.1)));
        v
    };
    Ok(ControlPath {
        tick: tick.iter().filter(|f| !builtin(f)).map(size).sum(),
        construction: only_build.iter().filter(|f| !builtin(f)).map(size).sum(),
        builtins: reached.iter().filter(|f| builtin(f)).map(size).sum(),
        tick_list: list(&tick),
        construction_list: list(&only_build),
    })
}

/// Measures and prints the control path of `elf`; `list` adds the closures
/// by function.
pub fn print_control_path(elf: &Path, list: bool) -> Result<ControlPath> {
    let raw = elf::nm(elf, &[])?;
    let shown = elf::nm(elf, &["-C"])?;
    let g = CallGraph::new(&raw, &shown, &elf::disassembly(elf)?)?;
    let c = control_path(&g)?;
    let kib = |n: u64| n as f64 / 1024.0;
    println!(
        "control path (reachable from Hitl::tick_into, f32): {} bytes ({:.1} KiB)",
        c.tick,
        kib(c.tick)
    );
    println!(
        "construction (reachable from workloads::build, not the tick): {} bytes ({:.1} KiB)",
        c.construction,
        kib(c.construction)
    );
    println!(
        "control path + construction: {} bytes ({:.1} KiB)",
        c.total(),
        kib(c.total())
    );
    println!(
        "compiler-builtins reachable from either: {} bytes",
        c.builtins
    );
    if list {
        println!("tick closure by function:");
        for (n, name) in &c.tick_list {
            println!("  {n:6}  {}", truncate(name, 110));
        }
        println!("construction (build, not the tick) by function:");
        for (n, name) in &c.construction_list {
            println!("  {n:6}  {}", truncate(name, 110));
        }
    }
    Ok(c)
}

fn truncate(s: &str, n: usize) -> &str {
    s.char_indices().nth(n).map_or(s, |(i, _)| &s[..i])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn objdump_lines() {
        assert_eq!(
            insn("    800a:\tbl\t8172 <foo+0x12>"),
            Some((0x800a, "bl", "8172 <foo+0x12>"))
        );
        assert_eq!(insn("00008000 <foo>:"), None);
        assert_eq!(insn("\t..."), None);
        assert!(is_branch("bne.n") && is_branch("b.w") && is_branch("blx") && is_branch("bge"));
        assert!(!is_branch("cbz") && !is_branch("ldr"));
        assert_eq!(branch_target("8172 <foo+0x12>"), Some(0x8172));
        assert_eq!(branch_target("r0, r1, #3"), None);
        assert!(is_register("r3") && is_register("r12 ; x") && !is_register("lr"));
    }

    fn graph() -> (Vec<Symbol>, String) {
        let syms = vec![
            Symbol::text(0x100, 0x10, "hitl_workloads::tick_into::<f32>"),
            Symbol::text(0x110, 0x10, "hitl_workloads::build::<f32>"),
            Symbol::text(0x120, 0x20, "hitl_formation::law"),
            Symbol::text(0x140, 0x08, "memcpy"),
            Symbol::text(0x150, 0x40, "unreached"),
        ];
        let dis = "\
00000100 <hitl_workloads::tick_into::<f32>>:
     100:\tbl\t120 <hitl_formation::law>
     104:\tbne.n\t108 <hitl_workloads::tick_into::<f32>+0x8>
00000110 <hitl_workloads::build::<f32>>:
     110:\tbl\t140 <memcpy>
     114:\tb.w\t120 <hitl_formation::law>
00000150 <unreached>:
     150:\tblx\tr3
";
        (syms, dis.to_string())
    }

    #[test]
    fn closure_sizes_by_root() {
        let (syms, dis) = graph();
        let g = CallGraph::new(&syms, &syms, &dis).unwrap();
        let c = control_path(&g).unwrap();
        assert_eq!(c.tick, 0x10 + 0x20);
        assert_eq!(c.construction, 0x10);
        assert_eq!(c.builtins, 0x08);
        assert_eq!(c.total(), 0x40);
    }

    #[test]
    fn hidden_code_in_reached_functions_fails() {
        let (syms, dis) = graph();
        let dis = dis.replace("b.w\t120", "blx\tr2\n     118:\tb.w\t120");
        let g = CallGraph::new(&syms, &syms, &dis).unwrap();
        assert!(control_path(&g).unwrap_err().contains("register-indirect"));
        let (syms, dis) = graph();
        let dis = dis.replace("bl\t120", "bl\t900");
        let g = CallGraph::new(&syms, &syms, &dis).unwrap();
        assert!(
            control_path(&g)
                .unwrap_err()
                .contains("out of every sized symbol")
        );
    }

    #[test]
    fn crates_and_shares() {
        let syms = vec![
            Symbol::text(0, 10, "hitl_formation::a"),
            Symbol::text(10, 5, "<nalgebra::b as c>::d"),
            Symbol::text(20, 7, "hitl_firmware::workloads::tick_into::<f32>"),
            Symbol::text(30, 3, "__aeabi_memcpy"),
            Symbol::text(40, 2, "main"),
        ];
        let share = library_share(&syms);
        let get = |k: &str| share.iter().find(|p| p.0 == k).map(|p| p.1);
        assert_eq!(get("library (hitl_formation)"), Some(10));
        assert_eq!(get("library (nalgebra)"), Some(5));
        assert_eq!(get("library (inlined into workloads::)"), Some(7));
        assert_eq!(get(BUILTINS), Some(3));
        assert_eq!(get("harness (rt, semihosting, main.rs checks)"), Some(2));
        let c = by_crate(&syms);
        assert_eq!(c[0], ("hitl_formation".to_string(), 10));
    }
}
