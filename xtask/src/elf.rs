//! The firmware ELF through GNU binutils for ARM: symbols (`nm -S`), section
//! sizes (`size -A`) and the disassembly (`objdump -d`).

use std::path::Path;
use std::process::Command;

use crate::util::{Result, output};

/// One sized symbol: start address (Thumb bit cleared), size, `nm` type
/// letter and name.
#[derive(Clone, Debug, PartialEq)]
pub struct Symbol {
    pub addr: u32,
    pub size: u32,
    pub kind: char,
    pub name: String,
}

#[cfg(test)]
impl Symbol {
    /// A code symbol (`T`) for the tests' synthetic images.
    pub fn text(addr: u32, size: u32, name: &str) -> Self {
        Symbol {
            addr,
            size,
            kind: 'T',
            name: name.into(),
        }
    }
}

/// Splits off the first whitespace-separated field.
fn field(s: &str) -> Option<(&str, &str)> {
    let s = s.trim_start();
    if s.is_empty() {
        return None;
    }
    let end = s.find(char::is_whitespace).unwrap_or(s.len());
    Some((&s[..end], &s[end..]))
}

/// Parses `nm -S` output: the lines with an address, a size, a type and a
/// name (the name may hold spaces when demangled). Lines without a size
/// are skipped.
pub fn parse_nm(text: &str) -> Vec<Symbol> {
    text.lines()
        .filter_map(|line| {
            let (a, rest) = field(line)?;
            let (z, rest) = field(rest)?;
            let (k, rest) = field(rest)?;
            let name = rest.trim();
            if name.is_empty() || k.len() != 1 {
                return None;
            }
            Some(Symbol {
                addr: u32::from_str_radix(a, 16).ok()? & !1,
                size: u32::from_str_radix(z, 16).ok()?,
                kind: k.chars().next()?,
                name: name.to_string(),
            })
        })
        .collect()
}

/// Code symbols (`t`, `T`, `w`, `W`).
pub fn is_code(s: &Symbol) -> bool {
    matches!(s.kind, 't' | 'T' | 'w' | 'W')
}

/// `arm-none-eabi-nm -S [extra...] elf`, parsed.
pub fn nm(elf: &Path, extra: &[&str]) -> Result<Vec<Symbol>> {
    let mut cmd = Command::new("arm-none-eabi-nm");
    cmd.arg("-S").args(extra).arg(elf);
    Ok(parse_nm(&output(&mut cmd)?))
}

/// Flash and static RAM by section, from `size -A`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sections {
    pub vector_table: u64,
    pub text: u64,
    pub rodata: u64,
    pub data: u64,
    pub bss: u64,
}

impl Sections {
    pub fn flash(&self) -> u64 {
        self.vector_table + self.text + self.rodata
    }
    pub fn ram(&self) -> u64 {
        self.data + self.bss
    }
}

/// Parses `size -A`.
pub fn parse_size(text: &str) -> Sections {
    let mut s = Sections::default();
    for line in text.lines() {
        let mut f = line.split_whitespace();
        let (Some(name), Some(n)) = (f.next(), f.next()) else {
            continue;
        };
        let Ok(n) = n.parse::<u64>() else { continue };
        match name {
            ".vector_table" => s.vector_table = n,
            ".text" => s.text = n,
            ".rodata" => s.rodata = n,
            ".data" => s.data = n,
            ".bss" => s.bss = n,
            _ => {}
        }
    }
    s
}

/// `arm-none-eabi-size -A elf`, parsed.
pub fn sections(elf: &Path) -> Result<Sections> {
    let mut cmd = Command::new("arm-none-eabi-size");
    cmd.arg("-A").arg(elf);
    Ok(parse_size(&output(&mut cmd)?))
}

/// `arm-none-eabi-objdump -d --no-show-raw-insn elf`.
pub fn disassembly(elf: &Path) -> Result<String> {
    let mut cmd = Command::new("arm-none-eabi-objdump");
    cmd.args(["-d", "--no-show-raw-insn"]).arg(elf);
    output(&mut cmd)
}

/// The compiler-builtins helpers: `mem*` and the soft-float and AEABI
/// runtime functions.
pub fn is_builtin(name: &str) -> bool {
    name.starts_with("compiler_builtins")
        || name.starts_with("__aeabi")
        || (name.starts_with("__") && (name[2..].contains("sf") || name[2..].contains("df")))
        || ["memcpy", "memset", "memmove", "memcmp"]
            .iter()
            .any(|m| name.starts_with(m))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nm_lines_with_sizes_and_spaced_names() {
        let text = "\
00000401 00000002 T mark_tick_begin
20000000 B __sbss
0000a1c4 0000012c t <hitl_formation::hitl::Hitl<f32, 3> as core::fmt::Debug>::fmt
";
        let s = parse_nm(text);
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].addr, 0x400);
        assert_eq!(s[0].size, 2);
        assert_eq!(
            s[1].name,
            "<hitl_formation::hitl::Hitl<f32, 3> as core::fmt::Debug>::fmt"
        );
        assert!(is_code(&s[1]));
    }

    #[test]
    fn size_sections() {
        let text = "\
hitl-firmware  :
section               size        addr
.vector_table         1024           0
.text                30000        1024
.rodata               2000       31024
.data                    8   536870912
.bss                    40   536870920
.debug_info         100000           0
Total               133072
";
        let s = parse_size(text);
        assert_eq!(s.flash(), 33024);
        assert_eq!(s.ram(), 48);
    }

    #[test]
    fn builtins() {
        assert!(is_builtin("__aeabi_memcpy4"));
        assert!(is_builtin("__adddf3"));
        assert!(is_builtin("memset"));
        assert!(is_builtin("compiler_builtins::mem::memcpy"));
        assert!(!is_builtin("__cpsid"));
        assert!(!is_builtin("hitl_formation::arm::Arm3::fk"));
    }
}
