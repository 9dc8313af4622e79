//! The grid sampler of random sequential addition against plain RSA, over 20 seeds on one domain
//! (a 40 mm square with a central hole of radius 6 mm, s = 1 mm, d_min = 0.8 s: about 1500
//! nuclei per pattern): the same number of nuclei, the minimum distance respected, the
//! nearest-neighbour distance distributions indistinguishable (two-sample Kolmogorov–Smirnov,
//! p > 0.01) and the radial distribution functions equal within 0.05 in every bin of width 0.2 s
//! from d_min to 3 s (two sets of 20 other seeds of one sampler differed by 0.013 to 0.028). The seeds are fixed, so the outcome is too; a sampler that is not uniform
//! over the uncovered region (say one that drew cells of different sizes with equal
//! probability) shifts the nearest-neighbour distribution by far more.

mod common;
use common::{l_shape, plate_with_holes};
use rbsm_geometry::{
    Domain, Hole, Nuclei, NucleiParams, Outline, Point2, Sampler, generate_nuclei_with,
};

const S: f64 = 1.0;
const SIDE: f64 = 40.0;
const R_HOLE: f64 = 6.0;
const SEEDS: u64 = 20;

fn domain() -> Domain {
    Domain::try_new(
        Outline::Rectangle {
            min: Point2::new(0.0, 0.0),
            max: Point2::new(SIDE, SIDE),
        },
        vec![Hole::Circle {
            centre: Point2::new(0.5 * SIDE, 0.5 * SIDE),
            radius: R_HOLE,
        }],
    )
    .unwrap()
}

/// (all nuclei, whether each is interior) of one pattern.
fn pattern(sampler: Sampler, seed: u64) -> (Vec<Point2>, Vec<bool>) {
    let n = generate_nuclei_with(&domain(), &NucleiParams::new(S, seed), sampler).unwrap();
    let interior = n.tags.iter().map(Vec::is_empty).collect();
    (n.points, interior)
}

/// Distance from a point to the nearest boundary of the domain (square sides and hole).
fn boundary_distance(p: Point2) -> f64 {
    let c = Point2::new(0.5 * SIDE, 0.5 * SIDE);
    [p.x, p.y, SIDE - p.x, SIDE - p.y, (p - c).norm() - R_HOLE]
        .into_iter()
        .fold(f64::INFINITY, f64::min)
}

struct Stats {
    counts: Vec<usize>,
    min_distance: f64,
    nn: Vec<f64>,
    /// Pair counts per RDF bin, and the number of centres they were counted around.
    rdf_pairs: Vec<f64>,
    rdf_centres: f64,
    density: f64,
    /// Interior nuclei farther than R_MAX from the boundary: how many lie within d_min of a
    /// line x or y = k TILE (the edges of the tiles of `Sampler::Tiled`), and how many not;
    /// the sums of the nearest-neighbour distances of each group.
    band: (f64, f64),
    off_band: (f64, f64),
}

/// The side of the tiles of `Sampler::Tiled`: 16 d_min, from the domain's lower-left corner.
const TILE: f64 = 16.0 * 0.8 * S;

/// Whether `p` lies within d_min of a tile edge inside the domain.
fn near_tile_edge(p: Point2) -> bool {
    let d = |x: f64| {
        let r = x.rem_euclid(TILE);
        r.min(TILE - r)
    };
    d(p.x).min(d(p.y)) < 0.8 * S
}

const R_MAX: f64 = 3.0 * S;
const DR: f64 = 0.2 * S;

fn stats(sampler: Sampler, first_seed: u64) -> Stats {
    let d_min = 0.8 * S;
    let bins = ((R_MAX - d_min) / DR).round() as usize;
    let mut st = Stats {
        counts: Vec::new(),
        min_distance: f64::INFINITY,
        nn: Vec::new(),
        rdf_pairs: vec![0.0; bins],
        rdf_centres: 0.0,
        density: 0.0,
        band: (0.0, 0.0),
        off_band: (0.0, 0.0),
    };
    let area = SIDE * SIDE - std::f64::consts::PI * R_HOLE * R_HOLE;
    for seed in first_seed..first_seed + SEEDS {
        let (p, interior) = pattern(sampler, seed);
        st.counts.push(p.len());
        st.density += p.len() as f64 / area / SEEDS as f64;
        for i in 0..p.len() {
            let mut nearest = f64::INFINITY;
            for j in 0..p.len() {
                if i == j {
                    continue;
                }
                let r = (p[i] - p[j]).norm();
                nearest = nearest.min(r);
                if interior[i] && boundary_distance(p[i]) > R_MAX && r >= d_min && r < R_MAX {
                    let b = (((r - d_min) / DR) as usize).min(bins - 1);
                    st.rdf_pairs[b] += 1.0;
                }
            }
            st.min_distance = st.min_distance.min(nearest);
            if interior[i] {
                st.nn.push(nearest);
            }
            if interior[i] && boundary_distance(p[i]) > R_MAX {
                st.rdf_centres += 1.0;
                let group = if near_tile_edge(p[i]) {
                    &mut st.band
                } else {
                    &mut st.off_band
                };
                group.0 += 1.0;
                group.1 += nearest;
            }
        }
    }
    st.nn.sort_by(f64::total_cmp);
    st
}

/// g(r) per bin.
fn rdf(st: &Stats) -> Vec<f64> {
    let d_min = 0.8 * S;
    st.rdf_pairs
        .iter()
        .enumerate()
        .map(|(b, &pairs)| {
            let (r0, r1) = (d_min + b as f64 * DR, d_min + (b + 1) as f64 * DR);
            let shell = std::f64::consts::PI * (r1 * r1 - r0 * r0);
            pairs / (st.rdf_centres * st.density * shell)
        })
        .collect()
}

/// Two-sample Kolmogorov–Smirnov statistic of sorted samples, and its asymptotic p-value
/// (Stephens' correction; Numerical Recipes' `probks`).
fn ks(a: &[f64], b: &[f64]) -> (f64, f64) {
    let (mut i, mut j, mut d) = (0usize, 0usize, 0.0f64);
    while i < a.len() && j < b.len() {
        let x = a[i].min(b[j]);
        while i < a.len() && a[i] <= x {
            i += 1;
        }
        while j < b.len() && b[j] <= x {
            j += 1;
        }
        d = d.max((i as f64 / a.len() as f64 - j as f64 / b.len() as f64).abs());
    }
    let (n, m) = (a.len() as f64, b.len() as f64);
    let en = (n * m / (n + m)).sqrt();
    let lambda = (en + 0.12 + 0.11 / en) * d;
    let mut p = 0.0;
    let mut sign = 1.0;
    for k in 1..=100 {
        let k = k as f64;
        p += sign * 2.0 * (-2.0 * k * k * lambda * lambda).exp();
        sign = -sign;
    }
    (d, p.clamp(0.0, 1.0))
}

#[test]
fn grid_sampler_gives_the_point_process_of_plain_rsa() {
    let grid = stats(Sampler::Grid, 1);
    let plain = stats(Sampler::Plain, 1);
    // N: the same stopping rule.
    assert_eq!(grid.counts, plain.counts);
    // The minimum distance (boundary nuclei included).
    let d_min = 0.8 * S;
    assert!(grid.min_distance >= d_min, "grid: {}", grid.min_distance);
    assert!(plain.min_distance >= d_min, "plain: {}", plain.min_distance);
    // Nearest-neighbour distances.
    let (d, p) = ks(&grid.nn, &plain.nn);
    assert!(
        p > 0.01,
        "nearest-neighbour distances differ: KS D = {d:.4}, p = {p:.4} ({} and {} distances)",
        grid.nn.len(),
        plain.nn.len()
    );
    // Radial distribution function.
    let (g1, g2) = (rdf(&grid), rdf(&plain));
    let worst = g1
        .iter()
        .zip(&g2)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f64, f64::max);
    assert!(
        worst <= 0.05,
        "radial distribution functions differ by {worst:.4}: grid {g1:.3?}, plain {g2:.3?}"
    );
    eprintln!(
        "N = {:?}; KS D = {d:.4}, p = {p:.3}; largest RDF difference {worst:.4}",
        grid.counts.first()
    );
}

#[test]
fn grid_sampler_is_deterministic_and_differs_from_plain_point_by_point() {
    let a = pattern(Sampler::Grid, 7);
    let b = pattern(Sampler::Grid, 7);
    assert_eq!(a, b);
    let c = pattern(Sampler::Plain, 7);
    assert_eq!(a.0.len(), c.0.len());
    assert_ne!(a.0, c.0);
}

/// Plain RSA's statistics of seeds 1..=20, computed once for the tests that compare with them.
fn plain_stats() -> &'static Stats {
    static PLAIN: std::sync::OnceLock<Stats> = std::sync::OnceLock::new();
    PLAIN.get_or_init(|| stats(Sampler::Plain, 1))
}

#[test]
fn tiled_sampler_gives_the_point_process_of_plain_rsa() {
    let tiled = stats(Sampler::Tiled, 1);
    let plain = plain_stats();
    assert_eq!(tiled.counts, plain.counts);
    let d_min = 0.8 * S;
    assert!(tiled.min_distance >= d_min, "tiled: {}", tiled.min_distance);
    let (d, p) = ks(&tiled.nn, &plain.nn);
    let (g1, g2) = (rdf(&tiled), rdf(plain));
    let worst = g1
        .iter()
        .zip(&g2)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f64, f64::max);
    // Along the tile edges: the share of the nuclei there, and their mean nearest-neighbour
    // distance, against plain RSA's in the same band.
    let share = |st: &Stats| st.band.0 / (st.band.0 + st.off_band.0);
    let mean = |g: (f64, f64)| g.1 / g.0;
    let density_ratio = share(&tiled) / share(plain);
    let nn_ratio = mean(tiled.band) / mean(plain.band);
    eprintln!(
        "tiled: KS D = {d:.4}, p = {p:.3}; largest RDF difference {worst:.4}; \
         tile-edge band: {} nuclei, density ratio {density_ratio:.4}, mean NN {:.4} vs {:.4} \
         (ratio {nn_ratio:.4}); off the band: mean NN {:.4} vs {:.4}",
        tiled.band.0,
        mean(tiled.band),
        mean(plain.band),
        mean(tiled.off_band),
        mean(plain.off_band),
    );
    assert!(
        p > 0.01,
        "nearest-neighbour distances differ: KS D = {d:.4}, p = {p:.4}"
    );
    assert!(
        worst <= 0.05,
        "radial distribution functions differ by {worst:.4}: tiled {g1:.3?}, plain {g2:.3?}"
    );
    assert!(
        (density_ratio - 1.0).abs() <= 0.03,
        "density along the tile edges: {density_ratio:.4} of plain RSA's"
    );
    assert!(
        (nn_ratio - 1.0).abs() <= 0.01,
        "mean nearest-neighbour distance along the tile edges: {nn_ratio:.4} of plain RSA's"
    );
}

/// The nuclei of `Sampler::Tiled` under a rayon pool of `threads` threads.
fn tiled_with_threads(domain: &Domain, params: &NucleiParams, threads: usize) -> Nuclei {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| generate_nuclei_with(domain, params, Sampler::Tiled).unwrap())
}

/// The domains of `common`, an L-shaped polygon (50 mm legs, 25 mm wide) and a plate with a
/// circular and a triangular hole: at s = 0.5 mm both span many tiles, some wholly outside Ω_h
/// (the L's missing quadrant, 25 mm, holds whole tiles of 6.4 mm).
#[test]
fn tiled_sampler_is_the_same_for_any_thread_count_and_valid_on_every_domain() {
    let margin = 0.25;
    let cases = [
        (domain(), NucleiParams::new(S, 7)),
        (l_shape(), NucleiParams::new(0.5, 3)),
        (
            l_shape(),
            NucleiParams {
                boundary_margin: margin,
                ..NucleiParams::new(0.5, 4)
            },
        ),
        (plate_with_holes(), NucleiParams::new(0.5, 5)),
    ];
    for (k, (d, params)) in cases.iter().enumerate() {
        let one = tiled_with_threads(d, params, 1);
        let two = tiled_with_threads(d, params, 2);
        assert_eq!(one, two, "case {k}: 1 and 2 threads differ");
        let grid = generate_nuclei_with(d, params, Sampler::Grid).unwrap();
        assert_eq!(one.points.len(), grid.points.len(), "case {k}: N");
        assert_ne!(one.points, grid.points, "case {k}");
        // The boundary nuclei are those of every sampler, then the minimum distance holds,
        // and the tessellation accepts the nuclei (every boundary edge a Gabriel edge).
        let nb = one.tags.iter().filter(|t| !t.is_empty()).count();
        assert_eq!(one.points[..nb], grid.points[..nb], "case {k}");
        let d_min = params.d_min();
        let p = &one.points;
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                assert!(
                    (p[i] - p[j]).norm() >= d_min,
                    "case {k}: nuclei {i} and {j} closer than d_min"
                );
            }
        }
        rbsm_geometry::Tessellation::try_from_nuclei(d, &one.points, &one.tags)
            .unwrap_or_else(|e| panic!("case {k}: {e}"));
        if params.boundary_margin > 0.0 {
            let Outline::Polygon { vertices } = d.outer() else {
                unreachable!("the L-shape")
            };
            for q in &p[nb..] {
                let near = (0..vertices.len())
                    .map(|e| {
                        let (a, b) = (vertices[e], vertices[(e + 1) % vertices.len()]);
                        let t = ((q - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
                        (a + t * (b - a) - q).norm()
                    })
                    .fold(f64::INFINITY, f64::min);
                assert!(near >= margin, "case {k}: {q} within the margin");
            }
        }
    }
    // Deterministic per seed, and another seed gives other nuclei.
    let (d, params) = &cases[0];
    let again = generate_nuclei_with(d, params, Sampler::Tiled).unwrap();
    assert_eq!(again, tiled_with_threads(d, params, 2));
    let other = generate_nuclei_with(d, &NucleiParams::new(S, 8), Sampler::Tiled).unwrap();
    assert_ne!(other.points, again.points);
}
