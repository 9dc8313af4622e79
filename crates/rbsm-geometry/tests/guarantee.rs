//! The meshing guarantee (see the crate docs): every valid domain tessellates, with every
//! boundary edge a Delaunay edge, no negative boundary half-facet, every Voronoi vertex in the
//! domain and the cells summing to the domain's area.
//!
//! The named cases are the refusals issue 40 reported; the random ones draw simple polygons with
//! holes of every hard kind: corners down to 5°, re-entrant corners, holes 0.05 s from the
//! boundary and from each other, slits 0.2 s wide, holes of radius 0.1 s, ellipses of aspect 20.
//! `cargo test` runs [`CASES`] of them; `RBSM_GUARANTEE_CASES=N` runs N.

use rand_core::{Rng, SeedableRng};
use rbsm_geometry::*;

/// Random domains in `cargo test`.
const CASES: usize = 300;

fn p(x: f64, y: f64) -> Point2 {
    Point2::new(x, y)
}

/// Every property of the guarantee, `Err` naming the first one broken.
fn check(t: &Tessellation) -> Result<(), String> {
    let s = t.mean_cell_size();
    let total: f64 = t.cell_areas().iter().sum();
    if (total - t.area()).abs() > 1e-12 * t.area() {
        return Err(format!("cells {total} vs domain {}", t.area()));
    }
    if let Some(c) = t.cell_areas().iter().position(|&a| a <= 0.0) {
        return Err(format!("cell {c} has area {}", t.cell_areas()[c]));
    }
    for (k, x) in t.nuclei().iter().enumerate() {
        let d = t.signed_distance(*x);
        if d < -1e-9 * s || (!t.is_boundary_cell(CellId(k as u32)) && d <= 0.0) {
            return Err(format!("nucleus {k} at {x:?} outside by {d}"));
        }
    }
    for (hf, h) in t.half_facets().iter().enumerate() {
        if t.neighbours()[hf / 3][hf % 3].is_none() && h.h < -1e-9 * s {
            return Err(format!("boundary half-facet {hf} has h = {}", h.h));
        }
    }
    for (k, tri) in t.triangles().iter().enumerate() {
        if t.signed_distance(tri.circumcentre) < -1e-9 * s {
            return Err(format!("circumcentre of triangle {k} outside"));
        }
    }
    Ok(())
}

fn tessellate(d: &Domain, s: f64, seed: u64) -> Result<Tessellation, String> {
    let t = Tessellation::try_random(d, &NucleiParams::new(s, seed)).map_err(|e| e.to_string())?;
    check(&t)?;
    Ok(t)
}

fn plate(holes: Vec<Hole>) -> Domain {
    Domain::try_new(
        Outline::Rectangle {
            min: p(0.0, 0.0),
            max: p(100.0, 100.0),
        },
        holes,
    )
    .unwrap()
}

#[test]
fn a_hole_1_mm_from_the_plate_edge_meshes() {
    // Issue 40: 100 mm plate, s = 3 mm, a hole of radius 4 mm whose edge is 1 mm from the
    // plate's edge ("try a smaller s, or a wider gap").
    let d = plate(vec![Hole::Circle {
        centre: p(5.0, 50.0),
        radius: 4.0,
    }]);
    for seed in 0..5 {
        tessellate(&d, 3.0, seed).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
    }
}

#[test]
fn holes_smaller_than_s_mesh() {
    // Issue 40: "would get 1 nuclei with s = 3 mm; at least 3 are needed"; thirty holes of
    // radius 1–3 mm at s = 3 mm.
    let mut d = NucleiRng::seed_from_u64(30);
    let mut u = || (d.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    let mut holes: Vec<(Point2, f64)> = Vec::new();
    while holes.len() < 30 {
        let (c, r) = (p(5.0 + 90.0 * u(), 5.0 + 90.0 * u()), 1.0 + 2.0 * u());
        if holes.iter().all(|&(q, rq)| (q - c).norm() > r + rq + 1.0) {
            holes.push((c, r));
        }
    }
    let d = plate(
        holes
            .iter()
            .map(|&(centre, radius)| Hole::Circle { centre, radius })
            .collect(),
    );
    let t = tessellate(&d, 3.0, 1).unwrap();
    for k in 0..30 {
        let part = t.part_id(&format!("hole{k}")).unwrap();
        assert!(t.cells_on_part(part).len() >= 3, "hole{k}");
    }
    let tiny = plate(vec![Hole::Circle {
        centre: p(50.0, 50.0),
        radius: 0.3,
    }]);
    tessellate(&tiny, 3.0, 2).unwrap();
}

#[test]
fn no_split_where_no_rule_binds() {
    // The paper's domains: every boundary nucleus at spacing s, as before the splitting.
    for (d, s, n) in [
        (
            Domain::try_rectangle(0.0, 0.0, 100.0, 100.0).unwrap(),
            5.0,
            80,
        ),
        (Domain::try_disc(p(0.0, 0.0), 75.0).unwrap(), 3.0, 158),
        (
            plate(vec![Hole::Circle {
                centre: p(50.0, 50.0),
                radius: 10.0,
            }]),
            3.0,
            4 * 33 + 21,
        ),
    ] {
        let nuclei = generate_nuclei(&d, &NucleiParams::new(s, 1)).unwrap();
        assert_eq!(nuclei.tags.iter().filter(|t| !t.is_empty()).count(), n);
    }
}

/// Uniform draws from a seeded generator.
struct Draw(NucleiRng);

impl Draw {
    fn u(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.u()
    }
    fn log(&mut self, a: f64, b: f64) -> f64 {
        (a.ln() + (b.ln() - a.ln()) * self.u()).exp()
    }
    fn int(&mut self, a: usize, b: usize) -> usize {
        a + (self.0.next_u64() % (b - a + 1) as u64) as usize
    }
}

fn polygon_distance(v: &[Point2], x: Point2) -> f64 {
    (0..v.len())
        .map(|k| {
            let (a, b) = (v[k], v[(k + 1) % v.len()]);
            let t = ((x - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
            (a + t * (b - a) - x).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

fn inside(v: &[Point2], x: Point2) -> bool {
    let mut inside = false;
    for k in 0..v.len() {
        let (a, b) = (v[k], v[(k + 1) % v.len()]);
        if (a.y > x.y) != (b.y > x.y) && a.x + (x.y - a.y) / (b.y - a.y) * (b.x - a.x) > x.x {
            inside = !inside;
        }
    }
    inside
}

/// A random domain of size about 100 and its `s`: a star-shaped outline (some corners as sharp
/// as 5°, re-entrant ones, a wedge or a slit cut in), holes of every kind at small gaps.
fn random_domain(d: &mut Draw) -> (Domain, f64, String) {
    let s = d.log(2.0, 12.0);
    let n = d.int(3, 24);
    let phase = d.range(0.0, std::f64::consts::TAU);
    let mut outline: Vec<Point2> = (0..n)
        .map(|k| {
            let a = phase + std::f64::consts::TAU * (k as f64 + d.range(-0.3, 0.3)) / n as f64;
            let r = 50.0 * d.range(0.4, 1.0);
            p(r * a.cos(), r * a.sin())
        })
        .collect();
    let mut what = format!("{n}-gon, s = {s:.2}");
    // A sharp spike (a corner of 5°–30°) or a slit 0.2 s wide cut into the outline.
    match d.int(0, 2) {
        0 => {
            let k = d.int(0, n - 1);
            let (a, b) = (outline[k], outline[(k + 1) % n]);
            let m = Point2::from((a.coords + b.coords) / 2.0);
            let len = 40.0;
            let angle = d.range(5.0, 30.0).to_radians();
            let half = len * (angle / 2.0).tan();
            let out = m.coords.normalize();
            let tang = (b - a).normalize() * half.min(0.45 * (b - a).norm());
            outline.splice(k + 1..k + 1, [m - tang, m + out * len, m + tang]);
            what += &format!(", spike {:.0}°", angle.to_degrees());
        }
        1 => {
            let k = d.int(0, n - 1);
            let (a, b) = (outline[k], outline[(k + 1) % n]);
            let m = Point2::from((a.coords + b.coords) / 2.0);
            let w = (0.1 * s).min(0.2 * (b - a).norm());
            let inward = -m.coords.normalize() * (0.5 * m.coords.norm());
            let tang = (b - a).normalize() * w;
            outline.splice(
                k + 1..k + 1,
                [m - tang, m - tang + inward, m + tang + inward, m + tang],
            );
            what += ", slit 0.2 s";
        }
        _ => {}
    }
    let mut holes = Vec::new();
    let mut placed: Vec<(Point2, f64)> = Vec::new();
    for _ in 0..d.int(0, 6) {
        let gap = s * d.log(0.05, 2.0);
        let r = match d.int(0, 3) {
            0 => 0.1 * s,
            _ => d.range(0.1 * s, 12.0),
        };
        for _ in 0..40 {
            let mut c = p(d.range(-50.0, 50.0), d.range(-50.0, 50.0));
            if d.u() < 0.4 {
                // Next to the previous hole.
                if let Some(&(q, rq)) = placed.last() {
                    let a = d.range(0.0, std::f64::consts::TAU);
                    c = q + (rq + r + gap) * Vector2::new(a.cos(), a.sin());
                }
            }
            if !inside(&outline, c) || polygon_distance(&outline, c) < r + gap {
                continue;
            }
            if placed.iter().any(|&(q, rq)| (q - c).norm() < rq + r + gap) {
                continue;
            }
            placed.push((c, r));
            let hole = match d.int(0, 3) {
                0 | 1 => Hole::Circle {
                    centre: c,
                    radius: r,
                },
                2 => {
                    // An ellipse of aspect up to 20 as a polygon inscribed in the circle.
                    let aspect = d.log(1.0, 20.0);
                    let (angle, m) = (d.range(0.0, 3.2), d.int(8, 40));
                    Hole::Polygon {
                        vertices: (0..m)
                            .map(|k| {
                                let t = std::f64::consts::TAU * k as f64 / m as f64;
                                let (x, y) = (r * t.cos(), r / aspect * t.sin());
                                c + Vector2::new(
                                    x * angle.cos() - y * angle.sin(),
                                    x * angle.sin() + y * angle.cos(),
                                )
                            })
                            .collect(),
                    }
                }
                _ => {
                    // A slit: a thin rectangle 0.2 s wide.
                    let angle = d.range(0.0, 3.2);
                    let (e, f) = (
                        Vector2::new(angle.cos(), angle.sin()) * r,
                        Vector2::new(-angle.sin(), angle.cos()) * (0.1 * s).min(r / 2.0),
                    );
                    Hole::Polygon {
                        vertices: vec![c - e - f, c + e - f, c + e + f, c - e + f],
                    }
                }
            };
            holes.push(hole);
            break;
        }
    }
    what += &format!(", {} holes", holes.len());
    let domain = Domain::try_new(
        Outline::Polygon {
            vertices: outline.clone(),
        },
        holes,
    );
    match domain {
        Ok(dm) => (dm, s, what),
        // A spike or slit that crossed the outline: draw again.
        Err(_) => random_domain(d),
    }
}

#[test]
fn random_domains_with_hard_features_all_tessellate() {
    let cases = std::env::var("RBSM_GUARANTEE_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(CASES);
    let mut failures = Vec::new();
    for k in 0..cases {
        let mut d = Draw(NucleiRng::seed_from_u64(0x40_0000 + k as u64));
        let (domain, s, what) = random_domain(&mut d);
        if domain.area() <= 4.0 * s * s {
            continue;
        }
        if let Err(e) = tessellate(&domain, s, k as u64) {
            failures.push(format!("case {k} ({what}): {e}"));
        }
    }
    eprintln!("{} of {cases} random domains refused", failures.len());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The guarantee on graded meshes: automatic grading to the local feature size, and a
/// refinement disc at a random point with a quarter of `s`.
#[test]
fn random_domains_graded_all_tessellate() {
    let cases = std::env::var("RBSM_GUARANTEE_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(CASES / 3);
    let mut failures = Vec::new();
    for k in 0..cases {
        let mut d = Draw(NucleiRng::seed_from_u64(0x41_0000 + k as u64));
        let (domain, s, what) = random_domain(&mut d);
        if domain.area() <= 4.0 * s * s {
            continue;
        }
        let refine = [Refinement {
            shape: RefineShape::Circle {
                centre: p(d.range(-30.0, 30.0), d.range(-30.0, 30.0)),
                radius: d.range(1.0, 10.0),
            },
            s: 0.25 * s,
        }];
        let field = SizeField::try_new(&domain, s, &refine, Grading::Auto).unwrap();
        let result = Tessellation::try_graded(&domain, &NucleiParams::new(s, k as u64), &field)
            .map_err(|e| e.to_string())
            .and_then(|t| check(&t));
        if let Err(e) = result {
            failures.push(format!("case {k} ({what}): {e}"));
        }
    }
    eprintln!(
        "{} of {cases} graded random domains refused",
        failures.len()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
