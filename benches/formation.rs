//! Formation laws (`src/formation/`): (6) and (9) with measured and
//! filtered edge rates over a size sweep of rigid formations, reported per
//! edge (`Throughput::Elements(|E|)`), `f32` and `f64`; the exact rate
//! source at small sizes.
//!
//! ```text
//! cargo bench --bench formation -- --warm-up-time 1 --measurement-time 2
//! ```
//!
//! Formations are tetrahedral strips in 3D (`3n − 6` edges, minimally
//! rigid) and triangulated strips in 2D (`2n − 3` edges), with capacities
//! `N = n`, `E = 3n` per size. The laws and states are boxed, and the whole
//! bench runs on a thread with a large stack: `Graph<10_000, 30_000>` alone
//! is ~480 KB and the constructors return by value.

use hitl_workloads::seeded as common;

use core::hint::black_box;

use common::{FormationCase, exact, filtered};
use criterion::{BenchmarkId, Criterion, Throughput};
use hitl_formation::Real;
use hitl_formation::formation::{FormationLaw, LawInput, RateSource};

/// Benches laws (6), (9)-measured and (9)-filtered at one size.
fn laws<T: Real, const D: usize, const N: usize, const E: usize>(c: &mut Criterion, ty: &str) {
    let case = FormationCase::<T, D, N, E>::new(N, 0xF0 + N as u64);
    let edges = case.edges();
    let tag = if D == 3 { "3d" } else { "2d" };
    let mut u = case.output();

    let gradient = case.gradient();
    let mut g = c.benchmark_group(format!("formation/gradient/{tag}/{ty}"));
    g.throughput(Throughput::Elements(edges as u64));
    g.bench_function(BenchmarkId::from_parameter(N), |b| {
        let mut i = 0;
        b.iter(|| {
            i ^= 1;
            gradient
                .compute(&mut (), LawInput::positions(black_box(&case.x[i])), &mut u)
                .expect("law (6)")
        })
    });
    g.finish();
    drop(gradient);

    for (name, rate) in [
        ("filtered", filtered::<T>()),
        ("measured", RateSource::Measured),
    ] {
        let law = case.modified(rate);
        let mut state = case.state();
        let mut g = c.benchmark_group(format!("formation/modified_{name}/{tag}/{ty}"));
        g.throughput(Throughput::Elements(edges as u64));
        g.bench_function(BenchmarkId::from_parameter(N), |b| {
            let mut i = 0;
            b.iter(|| {
                i ^= 1;
                let input = LawInput::with_velocities(black_box(&case.x[i]), &case.v);
                law.compute(&mut state, input, &mut u).expect("law (9)")
            })
        });
        g.finish();
    }
}

/// Law (9) with the exact closed loop (conjugate gradients) at one size.
fn exact_law<T: Real, const D: usize, const N: usize, const E: usize>(c: &mut Criterion, ty: &str) {
    let case = FormationCase::<T, D, N, E>::new(N, 0xE0 + N as u64);
    let law = case.modified(exact());
    let mut state = case.state();
    let mut u = case.output();
    let report = law
        .compute(&mut state, LawInput::positions(&case.x[0]), &mut u)
        .expect("law (9) exact");
    let solver = report.solver.expect("solver report");
    eprintln!(
        "formation/modified_exact/3d/{ty}/{N}: {} CG iterations, converged {}",
        solver.iterations, solver.converged
    );
    let mut g = c.benchmark_group(format!("formation/modified_exact/3d/{ty}"));
    g.throughput(Throughput::Elements(case.edges() as u64));
    g.bench_function(BenchmarkId::from_parameter(N), |b| {
        let mut i = 0;
        b.iter(|| {
            i ^= 1;
            let input = LawInput::positions(black_box(&case.x[i]));
            law.compute(&mut state, input, &mut u)
                .expect("law (9) exact")
        })
    });
    g.finish();
}

/// Instantiates `$f::<T, D, n, 3n>` for every size.
macro_rules! sweep {
    ($f:ident, $c:expr, $t:ty, $d:literal, $ty:literal, [$($n:literal),*]) => {
        $( $f::<$t, $d, $n, { 3 * $n }>($c, $ty); )*
    };
}

fn benches(c: &mut Criterion) {
    sweep!(laws, c, f64, 3, "f64", [3, 10, 100, 1000, 10000]);
    sweep!(laws, c, f32, 3, "f32", [3, 10, 100, 1000, 10000]);
    sweep!(laws, c, f64, 2, "f64", [3, 10, 100, 1000, 10000]);
    sweep!(exact_law, c, f64, 3, "f64", [4, 10, 100]);
}

fn main() {
    // Criterion runs benches on the calling thread; give it room for the
    // by-value constructors of the 10,000-agent formation.
    std::thread::Builder::new()
        .name("formation-bench".into())
        .stack_size(256 << 20)
        .spawn(|| {
            let mut c = Criterion::default().configure_from_args();
            benches(&mut c);
            c.final_summary();
        })
        .expect("spawn bench thread")
        .join()
        .expect("bench thread");
}
