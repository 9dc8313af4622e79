//! Graded nuclei: random sequential addition with a variable minimum distance
//! $d_{\min}(\mathbf x) = \rho\,h(\mathbf x)$ ($\rho = d_{\min}/s$, 0.8 by default) over a
//! [`SizeField`].
//!
//! * **Boundary.** Each edge and circle gets $\mathrm{round}(\int dl/h)$ nuclei at equal steps of
//!   $\int dl/h$ (so their spacing follows $h$), then encroached subsegments are split as on a
//!   uniform mesh.
//! * **Interior.** A candidate $\mathbf c$ is accepted if, for every nucleus $\mathbf p$,
//!   $|\mathbf c - \mathbf p| \ge \rho \min(h(\mathbf c), h(\mathbf p))$, and it lies outside
//!   every boundary edge's diametral disc (and the optional margin). So any two nuclei
//!   $\mathbf p, \mathbf q$ are at least $\rho\min(h(\mathbf p), h(\mathbf q))$ apart. RSA stops
//!   when the total reaches $N = \mathrm{round}(\int_{\Omega_h} h^{-2}\,dA)$ (mean cell area
//!   $h^2$ locally), or when no valid point is left.
//! * **Candidates** come from a quadtree of background cells (roots of side $\rho s/2$), each of
//!   side at most $0.7\rho\,h_{\rm lo}$ ($h_{\rm lo}$ the Lipschitz lower bound of $h$ over the
//!   cell), so a nucleus covers its own cell. A cell is drawn uniformly and kept with
//!   probability $\min(1, (a/(\rho h/2))^2)$ ($a$ its side before any split, $h$ at its
//!   centre), then a point is
//!   drawn uniformly in it: candidates come with a density proportional to $1/h^2$, the density
//!   of nuclei wanted, so every part of the domain fills at the same pace. A cell is dropped
//!   only when it provably holds no valid point (outside $\Omega_h$; or its four corners in one
//!   exclusion disc of radius $\rho\min(h(\mathbf p), h_{\rm lo})$, or in one diametral disc).
//!   When the rejections since the last split reach the number of active cells, every active
//!   cell is split into four (5 times at most). Sequential, hence deterministic per seed.
//!
//! Where the field is uniform the uniform sampler of [`crate::generate_nuclei`] runs instead,
//! bit for bit.

use rand_core::SeedableRng;

use crate::domain::Domain;
use crate::nuclei::{
    GRID_LEVELS, Grid, Nuclei, NucleiParams, NucleiRng, boundary_edges, boundary_nuclei,
    checked_params, hilbert_order, midpoint, segment_distance_squared, uniform01,
};
use crate::size::{LIPSCHITZ, SizeField};
use crate::{GeometryError, Point2};

/// Levels below the root cells the initial quadtree may reach (cells down to
/// $2^{-12}$ of the root's side).
const MAX_DEPTH: u32 = 12;

/// Boundary nuclei along $h$ and interior nuclei by variable-radius random sequential addition
/// (see the module docs); exactly [`crate::generate_nuclei`] where `field` is uniform.
///
/// # Errors
/// Those of [`crate::generate_nuclei`]; [`GeometryError::SizeFieldMismatch`] if the field's
/// $s$ is not `params.s`.
pub fn generate_nuclei_sized(
    domain: &Domain,
    params: &NucleiParams,
    field: &SizeField,
) -> Result<Nuclei, GeometryError> {
    if field.s() != params.s {
        return Err(GeometryError::SizeFieldMismatch {
            field: field.s(),
            s: params.s,
        });
    }
    if field.is_uniform() {
        return crate::generate_nuclei(domain, params);
    }
    let (s, d_min, margin) = checked_params(domain, params)?;
    let rho = d_min / s;
    let (mut nuclei, region) = boundary_nuclei(domain, field)?;
    let (lo, hi) = region.bounding_box();
    let (w, hgt) = (hi.x - lo.x, hi.y - lo.y);
    let edges = boundary_edges(domain, &nuclei);
    let max_half = edges
        .iter()
        .map(|(a, b)| 0.5 * (b - a).norm())
        .fold(0.0, f64::max);
    let a_root = 0.5 * d_min;
    let mut edge_grid = Grid::new(lo, hi, (max_half + margin).max(d_min));
    for (a, b) in &edges {
        edge_grid.insert(midpoint(*a, *b));
    }
    // Segments near a root-sized cell: the block around it holds every one within its diagonal.
    let mut seg_grid = Grid::new(lo, hi, (max_half + a_root).max(d_min));
    for (a, b) in &edges {
        seg_grid.insert(midpoint(*a, *b));
    }
    // Buckets of side ρ s: a query of radius ρ h(c) ≤ ρ s spans at most 3 × 3 of them.
    let cell_size = rho * s;
    let mut grid = Grid::new(lo, hi, cell_size);
    let mut hv: Vec<f64> = Vec::with_capacity(nuclei.points.len());
    for p in &nuclei.points {
        grid.insert(*p);
        hv.push(field.h(*p));
    }
    let side = |level: u32| a_root / f64::from(1u32 << level);
    let corners = |i: u32, j: u32, size: f64| {
        let (x0, y0) = (lo.x + f64::from(i) * size, lo.y + f64::from(j) * size);
        [
            Point2::new(x0, y0),
            Point2::new(x0 + size, y0),
            Point2::new(x0, y0 + size),
            Point2::new(x0 + size, y0 + size),
        ]
    };
    let half_diagonal = |size: f64| std::f64::consts::FRAC_1_SQRT_2 * size;
    // A cell holds no valid point if one exclusion disc (radius ρ min(h(p), h_lo)) or one
    // diametral disc holds its four corners.
    let covered = |i: u32, j: u32, size: f64, points: &[Point2], hv: &[f64], grid: &Grid| {
        let c = corners(i, j, size);
        let centre = midpoint(c[0], c[3]);
        let hc = field.h(centre);
        let h_lo = hc - LIPSCHITZ * half_diagonal(size);
        if h_lo > 0.0 {
            let r = rho * hc + half_diagonal(size);
            if grid.any_within(centre, r, |k| {
                let rk = rho * hv[k].min(h_lo);
                c.iter().all(|q| (points[k] - q).norm_squared() < rk * rk)
            }) {
                return true;
            }
        }
        edge_grid.any_near(c[0], |k| {
            let (a, b) = edges[k];
            c.iter().all(|q| (a - q).dot(&(b - q)) < 0.0)
        })
    };
    // The quadtree: root cells of side ρ s/2, split while larger than 0.7 ρ h_lo (a nucleus
    // then covers its own cell: its diagonal is below ρ h_lo). Each active
    // cell: (i, j, level, h at its centre).
    let nx = ((w / a_root).ceil() as u32).max(1);
    let ny = ((hgt / a_root).ceil() as u32).max(1);
    let mut active: Vec<(u32, u32, u32, f64)> = Vec::new();
    let (mut inv_area, mut inside_area) = (0.0f64, 0.0f64);
    let mut stack: Vec<(u32, u32, u32)> = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            stack.push((i, j, 0));
            while let Some((i, j, level)) = stack.pop() {
                let size = side(level);
                let c = corners(i, j, size);
                let centre = midpoint(c[0], c[3]);
                let hc = field.h(centre);
                let h_lo = hc - LIPSCHITZ * half_diagonal(size);
                if level < MAX_DEPTH && size > 0.7 * rho * h_lo.max(0.0) {
                    for (di, dj) in [(1, 1), (0, 1), (1, 0), (0, 0)] {
                        stack.push((2 * i + di, 2 * j + dj, level + 1));
                    }
                    continue;
                }
                let inside = region.contains(centre);
                if inside {
                    inv_area += size * size / (hc * hc);
                    inside_area += size * size;
                }
                let hd2 = half_diagonal(size).powi(2);
                let crossed = seg_grid.any_near(centre, |k| {
                    let (a, b) = edges[k];
                    segment_distance_squared(centre, a, b) <= hd2
                });
                if (inside || crossed) && !covered(i, j, size, &nuclei.points, &hv, &grid) {
                    active.push((i, j, level, hc));
                }
            }
        }
    }
    // N = |Ω_h| · mean(1/h²) over the cells whose centre is inside.
    let target = if inside_area > 0.0 {
        (region.area() * inv_area / inside_area).round() as usize
    } else {
        0
    };
    if nuclei.points.len() >= target {
        return Ok(nuclei);
    }
    let in_diametral_disc = |c: Point2| {
        edge_grid.any_near(c, |k| {
            let (a, b) = edges[k];
            (a - c).dot(&(b - c)) < 0.0
        })
    };
    let near_line = |c: Point2| {
        margin > 0.0
            && edge_grid.any_near(c, |k| {
                let (a, b) = edges[k];
                segment_distance_squared(c, a, b) < margin * margin
            })
    };
    let mut rng = NucleiRng::seed_from_u64(params.seed);
    let max_rejections = 1_000_000usize.max(100 * target);
    let (mut rejections, mut since_split, mut splits) = (0usize, 0usize, 0u32);
    while nuclei.points.len() < target {
        if active.is_empty() {
            break;
        }
        if since_split >= active.len() && splits < GRID_LEVELS {
            // Split every active cell into four, keeping the children not covered.
            let mut next = Vec::with_capacity(2 * active.len());
            for &(i, j, level, hc) in &active {
                let half = side(level + 1);
                for (di, dj) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let (ci, cj) = (2 * i + di, 2 * j + dj);
                    if !covered(ci, cj, half, &nuclei.points, &hv, &grid) {
                        next.push((ci, cj, level + 1, hc));
                    }
                }
            }
            active = next;
            splits += 1;
            since_split = 0;
            continue;
        }
        // A cell uniformly, kept with probability (size / (ρ h / 2))² (capped at 1) at its size
        // before the splits: candidates then come with a
        // density proportional to 1/h², the density of nuclei wanted, so every part of the
        // domain fills at the same pace.
        let k = ((uniform01(&mut rng) * active.len() as f64) as usize).min(active.len() - 1);
        let (i, j, level, h_cell) = active[k];
        let size = side(level);
        let base = size * f64::from(1u32 << splits);
        let keep = (base / (0.5 * rho * h_cell)).powi(2);
        if uniform01(&mut rng) >= keep {
            continue;
        }
        let c = Point2::new(
            lo.x + (f64::from(i) + uniform01(&mut rng)) * size,
            lo.y + (f64::from(j) + uniform01(&mut rng)) * size,
        );
        let hc = field.h(c);
        let valid = region.contains(c)
            && !grid.any_within(c, rho * hc, |k| {
                let r = rho * hc.min(hv[k]);
                (nuclei.points[k] - c).norm_squared() < r * r
            })
            && !in_diametral_disc(c)
            && !near_line(c);
        if !valid {
            if covered(i, j, size, &nuclei.points, &hv, &grid) {
                active.swap_remove(k);
            }
            rejections += 1;
            since_split += 1;
            if rejections > max_rejections {
                return Err(GeometryError::RsaStalled {
                    placed: nuclei.points.len(),
                    target,
                    rejections,
                });
            }
            continue;
        }
        rejections = 0;
        grid.insert(c);
        hv.push(hc);
        nuclei.points.push(c);
        nuclei.tags.push(Vec::new());
    }
    hilbert_order(&mut nuclei, lo, w, hgt);
    Ok(nuclei)
}
