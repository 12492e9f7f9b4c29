//! The C test program `tests/paper_loop.c`, compiled with the system's C
//! compiler (`cc`, or `$CC`) against the staticlib and run: the paper's loop
//! built and ticked through the C ABI, in `double` and `float`, must give
//! bit for bit (0 ULP) the outputs of the Rust loop built from
//! `hitl_workloads::PaperConfig` under the same drive (described in the C
//! file).

use std::path::{Path, PathBuf};
use std::process::Command;

use hitl_formation::Real;
use hitl_formation::hitl::{FollowerReading, HitlInput, HitlOutput};
use hitl_formation::nalgebra::Vector3;
use hitl_workloads::{PaperConfig, tick_is_live};

/// Ticks run, as `TICKS` in the C program.
const TICKS: usize = 200;
/// As in the C program (rad, rad/s).
const Q_START: [[f64; 3]; 3] = [
    [0.0, 1.441244, -1.955193],
    [2.427502, 1.448326, -1.963297],
    [-2.427502, 1.448326, -1.963297],
];
const Q_OFFSET: [[f64; 3]; 2] = [[0.08, -0.10, 0.12], [-0.06, 0.09, -0.10]];
const MASTER_RATE: [f64; 3] = [0.30, -0.20, 0.25];

/// A float printed as the C program prints it: its bits in hex.
trait Bits: Real {
    const NAME: &'static str;
    fn hex(self) -> String;
}

impl Bits for f64 {
    const NAME: &'static str = "f64";
    fn hex(self) -> String {
        format!("{:016x}", self.to_bits())
    }
}

impl Bits for f32 {
    const NAME: &'static str = "f32";
    fn hex(self) -> String {
        format!("{:08x}", self.to_bits())
    }
}

fn v3<T: Real>(a: [f64; 3]) -> Vector3<T> {
    Vector3::new(T::of_f64(a[0]), T::of_f64(a[1]), T::of_f64(a[2]))
}

/// The C program's line for tick `k`.
fn line<T: Bits>(k: usize, o: &HitlOutput<T, 3, 3>) -> String {
    let mut s = format!("{} {k}", T::NAME);
    let vectors = o
        .follower_rates
        .iter()
        .chain([&o.torque, &o.force])
        .chain(&o.positions)
        .chain([&o.reference])
        .chain(&o.task_velocities);
    for x in vectors.flat_map(|v| v.iter()) {
        s += &format!(" {}", x.hex());
    }
    for x in o.distance_errors.iter().chain([&o.potential]) {
        s += &format!(" {}", x.hex());
    }
    let f = &o.flags;
    s += &format!(
        " {} {:x} {:x} {:x} {:x} {}",
        u32::from(f.fault.is_some()),
        f.stale,
        f.rate_limited,
        f.damped,
        f.speed_limited,
        f.collapsed_edges
    );
    s
}

/// The Rust loop under the C program's drive: its lines, and whether its
/// last tick was live (no fault, followers commanded, a force felt).
fn rust_lines<T: Bits>() -> (Vec<String>, bool) {
    let paper = PaperConfig::<T>::paper();
    let law = paper.modified_law().expect("the paper's law");
    let hitl = paper.hitl(law).expect("the paper's loop");
    let mut state = hitl.new_state();
    let dt = T::of_f64(1e-3);
    let mut q_f = [
        v3::<T>(Q_START[1]) + v3(Q_OFFSET[0]),
        v3::<T>(Q_START[2]) + v3(Q_OFFSET[1]),
    ];
    let (mut lines, mut live) = (Vec::new(), false);
    for k in 0..TICKS {
        let t = T::of_f64(k as f64) * dt;
        let rate = v3::<T>(MASTER_RATE);
        let readings = q_f.map(FollowerReading::fresh);
        let input = HitlInput {
            q_master: v3::<T>(Q_START[0]) + rate * t,
            qd_master: rate,
            master_age: 0,
            followers: &readings,
        };
        let out = hitl.tick(&mut state, &input);
        lines.push(line(k, &out));
        for (q, qd) in q_f.iter_mut().zip(&out.follower_rates[1..]) {
            *q += qd * dt;
        }
        live = tick_is_live(&out);
    }
    (lines, live)
}

/// The staticlib cargo built beside this test's executable.
fn staticlib() -> PathBuf {
    let exe = std::env::current_exe().expect("the test's path");
    let deps = exe.parent().expect("the deps directory");
    let lib = deps.join("libhitl_formation_c.a");
    assert!(lib.exists(), "no staticlib at {}", lib.display());
    lib
}

/// Compiles and runs the C program; its standard output.
fn run_c_program() -> String {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let exe = Path::new(env!("CARGO_TARGET_TMPDIR")).join("paper_loop");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let status = Command::new(&cc)
        .args([
            "-std=c11",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-O2",
        ])
        .arg("-ffp-contract=off")
        .arg("-I")
        .arg(dir.join("include"))
        .arg(dir.join("tests").join("paper_loop.c"))
        .arg(staticlib())
        .args(["-lm", "-lpthread", "-ldl"])
        .arg("-o")
        .arg(&exe)
        .status()
        .unwrap_or_else(|e| panic!("cannot run the C compiler `{cc}`: {e}"));
    assert!(status.success(), "{cc} failed on tests/paper_loop.c");
    let out = Command::new(&exe).output().expect("run the C program");
    assert!(
        out.status.success(),
        "the C program failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("the C program prints ASCII")
}

/// The first line where `c` and `rust` differ, shown.
fn first_difference(c: &[&str], rust: &[String]) -> Option<String> {
    if c.len() != rust.len() {
        return Some(format!(
            "{} lines from C, {} from Rust",
            c.len(),
            rust.len()
        ));
    }
    let (a, b) = c.iter().zip(rust).find(|(a, b)| **a != b.as_str())?;
    Some(format!("C:    {a}\nRust: {b}"))
}

#[test]
fn the_c_program_ticks_the_paper_loop_bit_for_bit() {
    let c = run_c_program();
    let c: Vec<&str> = c.lines().collect();
    let (r64, live64) = rust_lines::<f64>();
    let (r32, live32) = rust_lines::<f32>();
    // The comparison means something only if the outputs do.
    assert!(live64 && live32, "the drive leaves the loop idle");
    let (c64, c32) = c.split_at(c.len().min(TICKS));
    if let Some(d) = first_difference(c64, &r64) {
        panic!("f64 loop: C and Rust differ:\n{d}");
    }
    if let Some(d) = first_difference(c32, &r32) {
        panic!("f32 loop: C and Rust differ:\n{d}");
    }
}
