//! Criterion benchmark of random mesostructures (`rbsm_geometry::aggregates`): take and place of
//! Fuller-graded aggregates, d = 2–8 mm, 35 % of a square, gap and cover 0.2 mm. The square's
//! side is chosen for about 10^3 and 10^4 aggregates (180 and 560 mm; the counts are printed).

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use rbsm_geometry::Domain;
use rbsm_geometry::aggregates::{MesostructureParams, place_aggregates};

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("place-aggregates");
    g.sample_size(10);
    for side in [180.0, 560.0] {
        let d = Domain::try_rectangle(0.0, 0.0, side, side).expect("valid square");
        let p = MesostructureParams::new(2.0, 8.0, 0.35, 1);
        let n = place_aggregates(&d, &p).expect("placed").len();
        eprintln!("side {side} mm: {n} aggregates");
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| place_aggregates(black_box(&d), &p).expect("placed"))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
