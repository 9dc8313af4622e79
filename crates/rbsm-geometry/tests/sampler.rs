//! The grid sampler of random sequential addition against plain RSA, over 20 seeds on one domain
//! (a 40 mm square with a central hole of radius 6 mm, s = 1 mm, d_min = 0.8 s: about 1500
//! nuclei per pattern): the same number of nuclei, the minimum distance respected, the
//! nearest-neighbour distance distributions indistinguishable (two-sample Kolmogorov–Smirnov,
//! p > 0.01) and the radial distribution functions equal within 0.05 in every bin of width 0.2 s
//! from d_min to 3 s (two sets of 20 other seeds of one sampler differed by 0.013 to 0.028). The seeds are fixed, so the outcome is too; a sampler that is not uniform
//! over the uncovered region (say one that drew cells of different sizes with equal
//! probability) shifts the nearest-neighbour distribution by far more.

use rbsm_geometry::{Domain, Hole, NucleiParams, Outline, Point2, Sampler, generate_nuclei_with};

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
