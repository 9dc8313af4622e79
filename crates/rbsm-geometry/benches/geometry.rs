//! Criterion benchmarks of the geometry phases `nuclei` (the default grid sampler),
//! `nuclei_tiled` (`Sampler::Tiled`) and `tessellate` on a square of side √N mm with s = 1 mm
//! (N cells), G-B nuclei, d_min = 0.8 s.
//!
//! Sizes 10^3 and 10^4 always; 10^5 and 10^6 only with `RBSM_BENCH_LARGE=1`, so that
//! `cargo test --benches` stays quick.
//!
//! `graded`: a square with 10 holes of radius 0.3 s meshed with `Grading::Auto` (N cells), against
//! the uniform mesh of the same square with the same cell count (s chosen for it); 10^4 always,
//! 10^5 with `RBSM_BENCH_LARGE=1`.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use rbsm_geometry::{
    Domain, Grading, Hole, NucleiParams, Outline, Point2, Sampler, SizeField, Tessellation,
    generate_nuclei, generate_nuclei_sized, generate_nuclei_with,
};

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
    let mut g = c.benchmark_group("nuclei_tiled");
    g.sample_size(10);
    for n in sizes() {
        let d = square(n);
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                generate_nuclei_with(black_box(&d), &NucleiParams::new(1.0, 1), Sampler::Tiled)
                    .expect("nuclei")
            })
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

/// A square of side √n with 10 holes of radius 0.3 (s = 1) on a ring around its centre.
fn holed_square(n: usize) -> Domain {
    let side = (n as f64).sqrt();
    let holes = (0..10)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 10.0;
            Hole::Circle {
                centre: Point2::new(0.3 * side * a.cos(), 0.3 * side * a.sin()),
                radius: 0.3,
            }
        })
        .collect();
    Domain::try_new(
        Outline::Rectangle {
            min: Point2::new(-side / 2.0, -side / 2.0),
            max: Point2::new(side / 2.0, side / 2.0),
        },
        holes,
    )
    .expect("valid domain")
}

fn bench_graded(c: &mut Criterion) {
    let mut sizes = vec![10_000];
    if std::env::var("RBSM_BENCH_LARGE").is_ok_and(|v| v == "1") {
        sizes.push(100_000);
    }
    let mut g = c.benchmark_group("graded");
    g.sample_size(10);
    for n in sizes {
        let d = holed_square(n);
        let params = NucleiParams::new(1.0, 1);
        let field = SizeField::try_new(&d, 1.0, &[], Grading::Auto).expect("field");
        let cells = generate_nuclei_sized(&d, &params, &field)
            .expect("nuclei")
            .points
            .len();
        // The uniform mesh of the same cell count.
        let s_u = (d.area() / cells as f64).sqrt();
        let uniform = NucleiParams::new(s_u, 1);
        g.bench_with_input(BenchmarkId::new("auto", n), &n, |b, _| {
            b.iter(|| {
                let nuclei = generate_nuclei_sized(black_box(&d), &params, &field).expect("nuclei");
                Tessellation::try_from_nuclei(&d, &nuclei.points, &nuclei.tags).expect("tess")
            })
        });
        g.bench_with_input(BenchmarkId::new("uniform", n), &n, |b, _| {
            b.iter(|| {
                let nuclei = generate_nuclei(black_box(&d), &uniform).expect("nuclei");
                Tessellation::try_from_nuclei(&d, &nuclei.points, &nuclei.tags).expect("tess")
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench, bench_graded);
criterion_main!(benches);
