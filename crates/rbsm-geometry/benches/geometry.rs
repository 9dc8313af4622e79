//! Criterion benchmarks of the geometry phases `nuclei` and `tessellate` on a square of side
//! √N mm with s = 1 mm (N cells), G-B nuclei, d_min = 0.8 s.
//!
//! Sizes 10^3 and 10^4 always; 10^5 and 10^6 only with `RBSM_BENCH_LARGE=1`, so that
//! `cargo test --benches` stays quick.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use rbsm_geometry::{Domain, NucleiParams, Tessellation, generate_nuclei};

fn sizes() -> Vec<usize> {
    let mut v = vec![1_000, 10_000];
    if std::env::var("RBSM_BENCH_LARGE").is_ok_and(|v| v == "1") {
        v.extend([100_000, 1_000_000]);
    }
    v
}

fn square(n: usize) -> Domain {
    let side = (n as f64).sqrt();
    Domain::try_rectangle(-side / 2.0, -side / 2.0, side / 2.0, side / 2.0).expect("valid square")
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("nuclei");
    g.sample_size(10);
    for n in sizes() {
        let d = square(n);
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| generate_nuclei(black_box(&d), &NucleiParams::new(1.0, 1)).expect("nuclei"))
        });
    }
    g.finish();
    let mut g = c.benchmark_group("tessellate");
    g.sample_size(10);
    for n in sizes() {
        let d = square(n);
        let nuclei = generate_nuclei(&d, &NucleiParams::new(1.0, 1)).expect("nuclei");
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                Tessellation::try_from_nuclei(black_box(&d), &nuclei.points, &nuclei.tags)
                    .expect("tessellation")
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
