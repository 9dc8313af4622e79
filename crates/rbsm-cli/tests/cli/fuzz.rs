//! Fuzzing the case format and the geometry: random well-formed cases (domains convex and not,
//! up to 40 vertices, 0–4 holes of every kind, some nearly touching; s drawn from L/3 to L/400,
//! then raised to keep area / s² ≤ [`MAX_CELLS`], so that L/s stays below about 55; random
//! parts, conditions, materials and kinematics) and random malformed ones (a well-formed case
//! with one mutation: a dropped key, a value of another type, NaN, ±inf, huge and tiny numbers,
//! an unknown key).
//!
//! Invariants: no panic; a solved run has a relative residual below 1e-8 and no NaN or inf in any
//! output; an error is typed (a validation variant of `CliError`, never an I/O or output one)
//! and names its key or geometry; under an affine condition on the whole boundary, every CP
//! stress of the FE kinematics is exact to 1e-8.
//!
//! Of the well-formed cases at least [`MIN_SOLVED_SHARE`] must solve and the patch test must
//! check at least [`MIN_PATCH_SHARE`] of them (a typed error is a valid outcome of one case,
//! not of most).
//!
//! `cargo test` runs [`CASES`] cases (half well-formed, half malformed), from fixed seeds;
//! `RBSM_FUZZ_CASES=N` runs N, `RBSM_FUZZ_ONLY=K` only case K (as a failure report names it).
//! Every failure found became a named test in [`regressions`].

use std::collections::BTreeMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

use rand_core::{Rng, SeedableRng};
use rbsm_cli::{CliError, Options};
use rbsm_geometry::NucleiRng;
use toml::{Table, Value};

use crate::{Csv, Scratch};

/// The geometry's refusals that the meshing guarantee rules out for a valid domain (the
/// geometry crate's docs): each fails a well-formed case.
const GEOMETRY_REFUSALS: [&str; 8] = [
    "NegativeBoundaryHalfFacet",
    "TooFewBoundaryNuclei",
    "BoundaryEdgeNotDelaunay",
    "StrayBoundaryEdge",
    "CircumcentreOutside",
    "CircleTooFewNuclei",
    "NucleusNotTriangulated",
    "BoundaryRefinementStalled",
];
/// Cases in `cargo test` (half of them well-formed).
const CASES: usize = 500;
/// The largest number of cells a well-formed case asks for (area / s²) in `cargo test`; runs of
/// more cases (`RBSM_FUZZ_CASES`) allow [`MAX_CELLS_LONG`].
const MAX_CELLS: f64 = 150.0;
/// The cell cap of long fuzz runs.
const MAX_CELLS_LONG: f64 = 3000.0;
/// The share of well-formed cases that must solve (the rest are refused with typed errors: a
/// hole placed anywhere, a part that selects nothing, a domain too thin for its s). Measured
/// on the `cargo test` seeds: 98 of 250 (39 %; 97 refused by the tessellation, 18 by the
/// domain, 18 by a condition, 10 empty selections, 8 solves, 1 cannot crack); 33 % leaves
/// room for a few more refusals from a generator change, not for a regression that refuses
/// valid cases by the dozen.
const MIN_SOLVED_SHARE: f64 = 0.33;
/// The share of well-formed cases whose FE CP stresses the patch test must check. Measured:
/// 34 of 250 (81 drawn, 14 %); at least 10 %.
const MIN_PATCH_SHARE: f64 = 0.10;
/// The finest L / s the `cargo test` cases must reach under [`MAX_CELLS`] (measured 52.9, on
/// a slender domain; L/400 is never drawn at 150 cells).
const MIN_FINEST: f64 = 40.0;
/// The FE kinematics, exact under a uniform strain.
const FE: [&str; 3] = ["fe-rbsm", "fe-quad4", "fe-allman"];
/// Every registered kinematics.
const ALL: [&str; 5] = ["fe-rbsm", "fe-quad4", "fe-allman", "rbsm", "spring-network"];

fn cases() -> usize {
    std::env::var("RBSM_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(CASES)
}

fn only() -> Option<usize> {
    std::env::var("RBSM_FUZZ_ONLY")
        .ok()
        .and_then(|v| v.parse().ok())
}

/// Uniform draws from the workspace's seeded generator.
struct Draw(NucleiRng);

impl Draw {
    fn new(seed: u64) -> Self {
        Self(NucleiRng::seed_from_u64(seed))
    }
    /// Uniform in [0, 1).
    fn u(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.u()
    }
    /// Log-uniform in [a, b].
    fn log(&mut self, a: f64, b: f64) -> f64 {
        (a.ln() + (b.ln() - a.ln()) * self.u()).exp()
    }
    /// Uniform integer in [a, b].
    fn int(&mut self, a: usize, b: usize) -> usize {
        a + (self.0.next_u64() % (b - a + 1) as u64) as usize
    }
    fn chance(&mut self, p: f64) -> bool {
        self.u() < p
    }
    fn pick<T: Clone>(&mut self, items: &[T]) -> T {
        items[self.int(0, items.len() - 1)].clone()
    }
}

fn xy(x: f64, y: f64) -> Value {
    Value::Array(vec![Value::Float(x), Value::Float(y)])
}

fn table(entries: Vec<(&str, Value)>) -> Value {
    Value::Table(
        entries
            .into_iter()
            .map(|(k, v)| (k.to_owned(), v))
            .collect(),
    )
}

fn text(s: &str) -> Value {
    Value::String(s.to_owned())
}

/// [`text`], where a local `text` shadows it.
fn text_value(s: &str) -> Value {
    text(s)
}

/// A simple polygon around `c`: sorted angles, so it is star-shaped about `c`; all radii `r`
/// (convex) or between 0.35 r and r (in general not convex).
fn polygon(d: &mut Draw, c: [f64; 2], r: f64, n: usize, convex: bool) -> Vec<[f64; 2]> {
    let phase = d.range(0.0, std::f64::consts::TAU);
    let mut v: Vec<[f64; 2]> = (0..n)
        .map(|k| {
            let a = phase + std::f64::consts::TAU * (k as f64 + d.range(-0.4, 0.4)) / n as f64;
            let rk = if convex { r } else { r * d.range(0.35, 1.0) };
            [c[0] + rk * a.cos(), c[1] + rk * a.sin()]
        })
        .collect();
    if d.chance(0.5) {
        v.reverse();
    }
    v
}

fn vertices(v: &[[f64; 2]]) -> Value {
    Value::Array(v.iter().map(|p| xy(p[0], p[1])).collect())
}

/// Whether `p` lies inside the closed polygon `v` (even-odd rule).
fn inside(v: &[[f64; 2]], p: [f64; 2]) -> bool {
    let mut inside = false;
    for k in 0..v.len() {
        let (a, b) = (v[k], v[(k + 1) % v.len()]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if x > p[0] {
                inside = !inside;
            }
        }
    }
    inside
}

/// The distance from `p` to the polygon `v`'s edges.
fn distance_to_outline(v: &[[f64; 2]], p: [f64; 2]) -> f64 {
    (0..v.len())
        .map(|k| {
            let (a, b) = (v[k], v[(k + 1) % v.len()]);
            let (ab, ap) = ([b[0] - a[0], b[1] - a[1]], [p[0] - a[0], p[1] - a[1]]);
            let t =
                ((ab[0] * ap[0] + ab[1] * ap[1]) / (ab[0] * ab[0] + ab[1] * ab[1])).clamp(0.0, 1.0);
            ((ap[0] - t * ab[0]).powi(2) + (ap[1] - t * ab[1]).powi(2)).sqrt()
        })
        .fold(f64::INFINITY, f64::min)
}

/// What the checks need to know of a generated case.
#[derive(Debug, Clone, Default)]
struct Expect {
    /// The domain kind, its number of holes and L / s, for the verbose listing.
    shape: String,
    /// Under an affine condition on the whole boundary: B (row by row), E, ν, plane strain.
    affine: Option<([[f64; 2]; 2], f64, f64, bool)>,
    /// An incremental analysis whose reference load is 0: it must be refused.
    unloaded: bool,
    /// An opening control whose points are a million mm outside the body: it must be refused.
    far_opening: bool,
    /// L / s as drawn (before a cracking case coarsens s).
    l_over_s: f64,
}

/// A random well-formed case.
fn well_formed(d: &mut Draw, max_cells: f64) -> (Table, Expect) {
    let scale = d.log(0.1, 200.0);
    let c = [d.range(-2.0, 2.0) * scale, d.range(-2.0, 2.0) * scale];
    // The outer boundary, its bounding box, its area and its tags.
    let kind = d.pick(&["rectangle", "disc", "polygon", "polygon"]);
    let (mut domain, lo, hi, area, mut tags, disc): (
        Vec<(&str, Value)>,
        _,
        _,
        f64,
        Vec<String>,
        _,
    ) = match kind {
        "rectangle" => {
            let ratio = d.log(1.0, 20.0);
            let (w, h) = if d.chance(0.5) {
                (scale, scale / ratio)
            } else {
                (scale / ratio, scale)
            };
            let lo = [c[0] - w / 2.0, c[1] - h / 2.0];
            let hi = [c[0] + w / 2.0, c[1] + h / 2.0];
            (
                vec![("min", xy(lo[0], lo[1])), ("max", xy(hi[0], hi[1]))],
                lo,
                hi,
                w * h,
                ["bottom", "right", "top", "left"]
                    .map(String::from)
                    .to_vec(),
                None,
            )
        }
        "disc" => {
            let r = scale / 2.0;
            (
                vec![("centre", xy(c[0], c[1])), ("radius", Value::Float(r))],
                [c[0] - r, c[1] - r],
                [c[0] + r, c[1] + r],
                std::f64::consts::PI * r * r,
                vec!["rim".to_owned()],
                Some((c, r)),
            )
        }
        _ => {
            let n = d.int(3, 40);
            let convex = d.chance(0.4);
            let v = polygon(d, c, scale / 2.0, n, convex);
            let area = (0..n)
                .map(|k| {
                    let (a, b) = (v[k], v[(k + 1) % n]);
                    a[0] * b[1] - a[1] * b[0]
                })
                .sum::<f64>()
                .abs()
                / 2.0;
            let lo = [
                v.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min),
                v.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min),
            ];
            let hi = [
                v.iter().map(|p| p[0]).fold(f64::NEG_INFINITY, f64::max),
                v.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max),
            ];
            (
                vec![("vertices", vertices(&v))],
                lo,
                hi,
                area,
                (0..n).map(|k| format!("edge{k}")).collect(),
                None,
            )
        }
    };
    let outer_tags = tags.clone();
    let l = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    // s from L/3 to L/400, mostly coarse, then capped so that area / s² ≤ max_cells: with 150
    // cells L/s ≤ √(150 L²/area), about 12 on a square and 55 on the slenderest rectangle, so
    // the finest draws are capped (the fuzz run asserts the range it reached).
    let s = (l / d.log(3.0, 400.0)).max((area / max_cells).sqrt());

    // Holes: circles, polygons and ellipses inside the outer boundary and apart from each other,
    // some nearly touching one another or the outer boundary (a gap from s/1000 to 2 s); a few
    // placed anywhere (which the domain may refuse).
    let outline: Vec<[f64; 2]> = match (kind, &domain[..]) {
        ("rectangle", _) => vec![lo, [hi[0], lo[1]], hi, [lo[0], hi[1]]],
        ("disc", _) => {
            let (dc, dr) = disc.expect("a disc");
            (0..64)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / 64.0;
                    [dc[0] + dr * a.cos(), dc[1] + dr * a.sin()]
                })
                .collect()
        }
        (_, [(_, Value::Array(v))]) => v
            .iter()
            .map(|p| match p {
                Value::Array(xy) => [xy[0].as_float().unwrap(), xy[1].as_float().unwrap()],
                _ => unreachable!("vertices are pairs"),
            })
            .collect(),
        _ => unreachable!("a polygon has its vertices"),
    };
    let mut holes = Vec::new();
    let mut circles: Vec<([f64; 2], f64, String)> = Vec::new();
    let mut placed: Vec<([f64; 2], f64)> = Vec::new();
    let n_holes = if d.chance(0.4) { 0 } else { d.int(1, 4) };
    for _ in 0..n_holes {
        let gap = s * d.log(1e-3, 2.0);
        let hole_kind = d.pick(&["circle", "circle", "polygon", "ellipse"]);
        let anywhere = d.chance(0.05);
        let near = if anywhere { 0 } else { d.int(0, 4) };
        let mut spot = None;
        for _ in 0..30 {
            let mut hc = [d.range(lo[0], hi[0]), d.range(lo[1], hi[1])];
            let mut r = l * d.range(0.04, 0.2);
            if anywhere {
                spot = Some((hc, r));
                break;
            }
            if !inside(&outline, hc) {
                continue;
            }
            let wall = distance_to_outline(&outline, hc);
            match (near, placed.last()) {
                // Nearly touching the outer boundary.
                (0, _) => r = wall - gap,
                // Nearly touching the previous hole.
                (1, Some(&(pc, pr))) => {
                    let a = d.range(0.0, std::f64::consts::TAU);
                    let dist = pr + r + gap;
                    hc = [pc[0] + dist * a.cos(), pc[1] + dist * a.sin()];
                }
                _ => {}
            }
            let clear = inside(&outline, hc)
                && r > 0.01 * l
                && distance_to_outline(&outline, hc) >= r + 0.9 * gap.min(s)
                && placed.iter().all(|&(pc, pr)| {
                    ((pc[0] - hc[0]).powi(2) + (pc[1] - hc[1]).powi(2)).sqrt()
                        >= pr + r + 0.9 * gap.min(s)
                });
            if clear {
                spot = Some((hc, r));
                break;
            }
        }
        let Some((hc, r)) = spot else { continue };
        let k = holes.len();
        placed.push((hc, r));
        let hole = match hole_kind {
            "circle" => {
                circles.push((hc, r, format!("hole{k}")));
                table(vec![
                    ("kind", text("circle")),
                    ("centre", xy(hc[0], hc[1])),
                    ("radius", Value::Float(r)),
                ])
            }
            "polygon" => {
                let n = d.int(3, 12);
                let convex = d.chance(0.5);
                table(vec![
                    ("kind", text("polygon")),
                    ("vertices", vertices(&polygon(d, hc, r, n, convex))),
                ])
            }
            _ => {
                let mut e = vec![
                    ("kind", text("ellipse")),
                    ("centre", xy(hc[0], hc[1])),
                    ("semi_axes", xy(r, r * d.range(0.15, 1.0))),
                    ("angle_deg", Value::Float(d.range(0.0, 180.0))),
                ];
                if d.chance(0.3) {
                    e.push(("vertices", Value::Integer(d.int(3, 40) as i64)));
                }
                table(e)
            }
        };
        holes.push(hole);
        tags.push(format!("hole{k}"));
    }
    domain.insert(0, ("kind", text(kind)));
    let holes_count = holes.len();
    if !holes.is_empty() {
        domain.push(("holes", Value::Array(holes)));
    }

    let tessellation = if kind == "rectangle" && n_holes == 0 && d.chance(0.15) {
        table(vec![("kind", text("lattice")), ("s", Value::Float(s))])
    } else {
        let mut t = vec![
            ("kind", text("random")),
            ("s", Value::Float(s)),
            ("seed", Value::Integer(d.int(0, 1 << 30) as i64)),
        ];
        if d.chance(0.2) {
            t.push(("d_min", Value::Float(s * d.range(0.5, 0.83))));
        }
        table(t)
    };

    let e = d.log(1e-3, 1e6);
    let nu = d.range(-0.9, 0.49);
    let plane_strain = d.chance(0.4);
    let mut material = vec![
        ("E", Value::Float(e)),
        ("nu", Value::Float(nu)),
        (
            "hypothesis",
            text(if plane_strain {
                "plane-strain"
            } else {
                "plane-stress"
            }),
        ),
    ];
    if d.chance(0.3) {
        material.push(("thickness", Value::Float(d.log(0.1, 10.0))));
    }

    let mut case = Table::new();
    case.insert("material".into(), table(material));
    case.insert("domain".into(), table(domain));
    case.insert("tessellation".into(), tessellation);
    let mut parts = Table::new();
    let mut conditions = Vec::new();
    let mut expect = Expect {
        shape: format!("{kind}, {} holes, L/s = {:.0}", holes_count, l / s),
        l_over_s: l / s,
        ..Expect::default()
    };
    let point = |d: &mut Draw| xy(d.range(lo[0], hi[0]), d.range(lo[1], hi[1]));
    let small = |d: &mut Draw| d.range(-1.0, 1.0) * 1e-3;
    let ids: Vec<&str> = if d.chance(0.3) {
        // The FE patch test: the affine field on the whole boundary.
        let b = [[small(d), small(d)], [small(d), small(d)]];
        parts.insert(
            "boundary".into(),
            table(vec![
                ("kind", text("union")),
                ("of", Value::Array(tags.iter().map(|t| text(t)).collect())),
            ]),
        );
        conditions.push(table(vec![
            ("kind", text("affine")),
            ("on", text("boundary")),
            ("a", xy(small(d), small(d))),
            (
                "B",
                Value::Array(vec![xy(b[0][0], b[0][1]), xy(b[1][0], b[1][1])]),
            ),
        ]));
        expect.affine = Some((b, e, nu, plane_strain));
        FE.iter()
            .copied()
            .filter(|_| d.chance(0.5))
            .collect::<Vec<_>>()
    } else if d.chance(0.05) {
        // A few load steps of an incremental (cracking) analysis: one part held, another pulled;
        // at most 40 cells and 4 steps, so that it stays quick.
        let coarse = s.max((area / 40.0).sqrt());
        case.get_mut("tessellation")
            .and_then(Value::as_table_mut)
            .expect("the tessellation table")
            .insert("s".into(), Value::Float(coarse));
        let support = d.pick(&outer_tags);
        let pull = d.pick(&tags);
        let f_t = e * 1e-4 * d.range(0.5, 2.0);
        case.get_mut("material")
            .and_then(Value::as_table_mut)
            .expect("the material table")
            .insert(
                "damage".into(),
                table(vec![
                    ("law", text("lattice-damage")),
                    ("f_t", Value::Float(f_t)),
                    ("G_F", Value::Float(f_t * s * d.log(0.01, 1.0))),
                ]),
            );
        conditions.push(table(vec![
            ("kind", text("displacement")),
            ("on", text(&support)),
            ("u", Value::Float(0.0)),
            ("v", Value::Float(0.0)),
        ]));
        let component = d.pick(&["u", "v"]);
        // One in ten pulls by nothing: the analysis must be refused as unloaded.
        let pulled = if d.chance(0.1) {
            0.0
        } else {
            2.0 * f_t / e * l
        };
        conditions.push(table(vec![
            ("kind", text("displacement")),
            ("on", text(&pull)),
            (component, Value::Float(pulled)),
        ]));
        let (analysis, far) =
            incremental_analysis(d, &pull, component, f_t * s * s, pulled, lo, hi);
        case.insert("analysis".into(), analysis);
        expect.unloaded = pulled == 0.0;
        expect.far_opening = far;
        ["fe-rbsm", "rbsm", "spring-network"]
            .iter()
            .copied()
            .filter(|_| d.chance(0.5))
            .collect::<Vec<_>>()
    } else {
        let support = d.pick(&outer_tags);
        if d.chance(0.8) {
            conditions.push(table(vec![
                ("kind", text("displacement")),
                ("on", text(&support)),
                ("u", Value::Float(0.0)),
                ("v", Value::Float(0.0)),
            ]));
        } else {
            conditions.push(table(vec![
                ("kind", text("displacement")),
                ("on", text(&support)),
                ("u", Value::Float(0.0)),
            ]));
            conditions.push(table(vec![
                ("kind", text("displacement")),
                ("on", text(&support)),
                ("at", point(d)),
                ("v", Value::Float(0.0)),
            ]));
        }
        for _ in 0..d.int(1, 3) {
            let on = d.pick(&tags);
            let load = match d.int(0, 9) {
                0 | 1 => table(vec![
                    ("kind", text("traction")),
                    ("on", text(&on)),
                    ("t", xy(d.range(-1.0, 1.0), d.range(-1.0, 1.0))),
                ]),
                2 => table(vec![
                    ("kind", text("pressure")),
                    ("on", text(&on)),
                    ("p", Value::Float(d.range(-1.0, 1.0))),
                ]),
                3 => table(vec![
                    ("kind", text("force")),
                    ("at", point(d)),
                    ("f", xy(d.range(-1.0, 1.0) * s, d.range(-1.0, 1.0) * s)),
                ]),
                4 => {
                    let b = [[small(d), small(d)], [small(d), small(d)]];
                    table(vec![
                        ("kind", text("affine")),
                        ("on", text(&on)),
                        (
                            "B",
                            Value::Array(vec![xy(b[0][0], b[0][1]), xy(b[1][0], b[1][1])]),
                        ),
                        ("components", Value::Array(vec![text(d.pick(&["u", "v"]))])),
                    ])
                }
                5 => match circles.first() {
                    Some((cc, _, tag)) => table(vec![
                        ("kind", text("radial")),
                        ("on", text(tag)),
                        ("centre", xy(cc[0], cc[1])),
                        ("u_r", Value::Float(small(d) * l)),
                    ]),
                    None => table(vec![
                        ("kind", text("displacement")),
                        ("on", text(&on)),
                        ("theta", Value::Float(small(d))),
                    ]),
                },
                6 => {
                    // A line through the middle of the box: it may select no nucleus.
                    let a = d.range(0.0, std::f64::consts::PI);
                    parts.insert(
                        "line".into(),
                        table(vec![
                            ("kind", text("line")),
                            ("point", xy((lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0)),
                            ("direction", xy(a.cos(), a.sin())),
                            ("tol", Value::Float(s * d.range(0.1, 1.0))),
                        ]),
                    );
                    table(vec![
                        ("kind", text("displacement")),
                        ("on", text("line")),
                        ("v", Value::Float(small(d) * l)),
                    ])
                }
                7 => {
                    let of = match (disc, circles.first()) {
                        (Some(_), _) => "rim".to_owned(),
                        (None, Some((cc, r, tag))) => {
                            parts.insert(
                                "ring".into(),
                                table(vec![
                                    ("kind", text("circle")),
                                    ("centre", xy(cc[0], cc[1])),
                                    ("radius", Value::Float(*r)),
                                ]),
                            );
                            tag.clone()
                        }
                        (None, None) => on.clone(),
                    };
                    if of == on && disc.is_none() && circles.is_empty() {
                        table(vec![
                            ("kind", text("pressure")),
                            ("on", text(&on)),
                            ("p", Value::Float(d.range(-1.0, 1.0))),
                        ])
                    } else {
                        let from = d.range(-180.0, 180.0);
                        parts.insert(
                            "arc".into(),
                            table(vec![
                                ("kind", text("arc")),
                                ("of", text(&of)),
                                ("from_deg", Value::Float(from)),
                                ("to_deg", Value::Float(from + d.range(10.0, 350.0))),
                            ]),
                        );
                        table(vec![
                            ("kind", text("traction")),
                            ("on", text("arc")),
                            ("t", xy(d.range(-1.0, 1.0), d.range(-1.0, 1.0))),
                        ])
                    }
                }
                8 => {
                    // A segment along the first edge of the outline (for a disc, a chord).
                    let (a, b) = (outline[0], outline[1]);
                    parts.insert(
                        "seg".into(),
                        table(vec![
                            ("kind", text("segment")),
                            ("a", xy(a[0], a[1])),
                            ("b", xy(b[0], b[1])),
                        ]),
                    );
                    table(vec![
                        ("kind", text("traction")),
                        ("on", text("seg")),
                        ("t", xy(d.range(-1.0, 1.0), d.range(-1.0, 1.0))),
                    ])
                }
                _ => {
                    let other = d.pick(&tags);
                    parts.insert(
                        "pair".into(),
                        table(vec![
                            ("kind", text("union")),
                            ("of", Value::Array(vec![text(&on), text(&other)])),
                        ]),
                    );
                    table(vec![
                        ("kind", text("pressure")),
                        ("on", text("pair")),
                        ("p", Value::Float(d.range(-1.0, 1.0))),
                    ])
                }
            };
            conditions.push(load);
        }
        ALL.iter()
            .copied()
            .filter(|_| d.chance(0.35))
            .collect::<Vec<_>>()
    };
    let ids = if ids.is_empty() {
        vec![d.pick(&ALL)]
    } else {
        ids
    };
    let mut kinematics = Table::new();
    kinematics.insert(
        "ids".into(),
        Value::Array(ids.iter().map(|i| text(i)).collect()),
    );
    if ids.contains(&"rbsm") && d.chance(0.3) {
        kinematics.insert(
            "rbsm".into(),
            table(vec![("kth_factor", Value::Float(d.range(0.0, 10.0)))]),
        );
    }
    if ids.contains(&"spring-network") && d.chance(0.3) {
        kinematics.insert(
            "spring-network".into(),
            table(vec![("alpha", Value::Float(d.range(0.001, 2.0)))]),
        );
    }
    if ids.contains(&"fe-allman") && d.chance(0.3) {
        kinematics.insert(
            "fe-allman".into(),
            table(vec![("drill_factor", Value::Float(d.log(1e-3, 1e3)))]),
        );
    }
    case.insert("kinematics".into(), Value::Table(kinematics));
    if !parts.is_empty() {
        case.insert("parts".into(), Value::Table(parts));
    }
    case.insert("conditions".into(), Value::Array(conditions));
    if d.chance(0.15) {
        case.insert(
            "output".into(),
            table(vec![
                ("vtu", Value::Boolean(true)),
                ("triangles", Value::Boolean(d.chance(0.5))),
            ]),
        );
    }
    (case, expect)
}

/// The `[analysis]` table of a small incremental case: every control (load factor, opening,
/// dissipation, sequential) with random values of its keys, kept to a few steps or events; the
/// opening's points inside the box, or one in ten a million mm away.
fn incremental_analysis(
    d: &mut Draw,
    pull: &str,
    component: &str,
    energy: f64,
    pulled: f64,
    lo: [f64; 2],
    hi: [f64; 2],
) -> (Value, bool) {
    let control = d.pick(&[
        "load-factor",
        "load-factor",
        "opening",
        "dissipation",
        "sequential",
    ]);
    let mut a = vec![
        ("kind", text("incremental")),
        ("control", text(control)),
        ("load", text(pull)),
        ("load_component", text(component)),
        ("save_every", Value::Integer(d.int(1, 3) as i64)),
    ];
    let max_steps = d.int(1, if control == "sequential" { 8 } else { 4 });
    let mut far = false;
    a.push(("max_steps", Value::Integer(max_steps as i64)));
    let (step, last) = match control {
        "load-factor" => (0.25, 1.0),
        "opening" => {
            far = d.chance(0.1);
            for key in ["a", "b"] {
                let p = if far {
                    [hi[0] + 1e6, hi[1] + d.range(-1.0, 1.0)]
                } else {
                    [d.range(lo[0], hi[0]), d.range(lo[1], hi[1])]
                };
                a.push((key, xy(p[0], p[1])));
            }
            a.push(("component", text(d.pick(&["u", "v"]))));
            let span = (hi[0] - lo[0]).max(hi[1] - lo[1]);
            let w = pulled.abs().max(1e-9 * span);
            (w / 4.0, w)
        }
        "dissipation" => (energy * d.log(1e-3, 1e-1), energy),
        _ => (0.0, 1.0),
    };
    if control == "sequential" {
        for (key, hi) in [
            ("teeth_damage", 30),
            ("teeth_stress", 30),
            ("max_update", 300),
        ] {
            if d.chance(0.5) {
                a.push((
                    key,
                    Value::Integer(d.int(usize::from(key != "max_update"), hi) as i64),
                ));
            }
        }
        if d.chance(0.5) {
            a.push(("max_drop", Value::Float(d.range(1.05, 3.0))));
        }
        if d.chance(0.3) {
            a.push(("delta", Value::Float(d.range(0.0, 0.05))));
        }
        if d.chance(0.3) {
            a.push(("process_zone", Value::Float(d.range(1.0, 3.0))));
        }
    } else {
        a.push(("step", Value::Float(step)));
        if d.chance(0.3) {
            a.push(("max_step", Value::Float(step * d.range(1.0, 4.0))));
        }
        if d.chance(0.2) {
            a.push(("implex", Value::Boolean(d.chance(0.5))));
        }
        if control == "dissipation" && d.chance(0.3) {
            a.push(("local_control", Value::Boolean(d.chance(0.5))));
        }
    }
    match d.int(0, 2) {
        0 => a.push(("final", Value::Float(last))),
        1 => a.push(("stop_load_fraction", Value::Float(d.range(0.01, 0.9)))),
        _ => {}
    }
    (table(a), far)
}

/// One step of a path into a TOML document.
#[derive(Debug, Clone)]
enum Seg {
    Key(String),
    Index(usize),
}

/// Every path to a value of `v` (tables, arrays and leaves).
fn paths(v: &Value, prefix: &mut Vec<Seg>, out: &mut Vec<Vec<Seg>>) {
    match v {
        Value::Table(t) => {
            for (k, x) in t {
                prefix.push(Seg::Key(k.clone()));
                out.push(prefix.clone());
                paths(x, prefix, out);
                prefix.pop();
            }
        }
        Value::Array(a) => {
            for (k, x) in a.iter().enumerate() {
                prefix.push(Seg::Index(k));
                out.push(prefix.clone());
                paths(x, prefix, out);
                prefix.pop();
            }
        }
        _ => {}
    }
}

/// The parent container of `path` and the last step.
fn parent_mut<'v>(root: &'v mut Value, path: &[Seg]) -> &'v mut Value {
    let mut v = root;
    for s in &path[..path.len() - 1] {
        v = match (s, v) {
            (Seg::Key(k), Value::Table(t)) => t.get_mut(k).unwrap(),
            (Seg::Index(i), Value::Array(a)) => &mut a[*i],
            _ => unreachable!("paths() follows the document"),
        };
    }
    v
}

/// A human-readable path: `domain.holes[1].radius`.
fn path_text(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) if s.is_empty() => s.push_str(k),
            Seg::Key(k) => {
                s.push('.');
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// What a mutation did, for the checks.
#[derive(Debug, Clone, Default)]
struct Mutation {
    /// `dropped `domain.radius``, `` `material.E` = Float(NaN)``, …
    description: String,
    /// The keys along its path (`domain`, `holes`, `radius`).
    keys: Vec<String>,
    /// The case cannot be valid (a value of the wrong type, NaN or inf): the error must name one
    /// of `keys`. Otherwise (a dropped key, a huge, tiny or zero number) the case may be valid and
    /// may fail elsewhere; the error must then name its section, part or condition.
    invalid: bool,
    /// The mutation wrote NaN or inf (which the error may then quote).
    non_finite: bool,
    /// The case before the mutation (TOML).
    before: String,
}

/// Whether the case before the mutation already failed with this error (a hole outside the
/// domain is reported before a NaN in a condition: errors come in the order of the checks).
fn same_error_before(dir: &Scratch, before: &str, message: &str) -> bool {
    let path = dir.path("before.toml");
    std::fs::write(&path, before).unwrap();
    let opts = Options {
        quiet: true,
        ..Options::default()
    };
    rbsm_cli::check(&path, &opts).is_err_and(|e| {
        e.to_string()
            == message
                .replace("case0.toml", "before.toml")
                .replace("case1.toml", "before.toml")
    })
}

/// Applies one random mutation to `case`.
fn mutate(d: &mut Draw, case: &mut Table) -> Mutation {
    let before = toml::to_string(case).unwrap();
    let mut root = Value::Table(std::mem::take(case));
    let mut all = Vec::new();
    paths(&root, &mut Vec::new(), &mut all);
    let path = d.pick(&all);
    let keys: Vec<String> = path
        .iter()
        .filter_map(|s| match s {
            Seg::Key(k) => Some(k.clone()),
            Seg::Index(_) => None,
        })
        .collect();
    let what = d.int(0, 11);
    let replacement = match what {
        0 => None,
        1 => Some(Value::String("oops".into())),
        2 => Some(Value::Float(f64::NAN)),
        3 => Some(Value::Float(f64::INFINITY)),
        4 => Some(Value::Float(f64::NEG_INFINITY)),
        5 => Some(Value::Float(d.pick(&[1e300, -1e300, 1e30, f64::MAX]))),
        6 => Some(Value::Float(d.pick(&[1e-300, 5e-324, -1e-300, 1e-30]))),
        7 => Some(Value::Float(d.pick(&[0.0, -0.0]))),
        8 => Some(Value::Integer(d.pick(&[i64::MAX, i64::MIN, -1, 0]))),
        9 => Some(Value::Array(Vec::new())),
        10 => Some(Value::Boolean(true)),
        _ => Some(Value::Table(Table::new())),
    };
    let parent = parent_mut(&mut root, &path);
    let description = match (&replacement, path.last().unwrap(), parent) {
        (None, Seg::Key(k), Value::Table(t)) => {
            t.remove(k);
            format!("dropped `{}`", path_text(&path))
        }
        (None, Seg::Index(i), Value::Array(a)) => {
            a.remove(*i);
            format!("dropped `{}`", path_text(&path))
        }
        (Some(r), Seg::Key(k), Value::Table(t)) => {
            t.insert(k.clone(), r.clone());
            format!("`{}` = {r:?}", path_text(&path))
        }
        (Some(r), Seg::Index(i), Value::Array(a)) => {
            a[*i] = r.clone();
            format!("`{}` = {r:?}", path_text(&path))
        }
        _ => unreachable!("a path ends in a key of a table or an index of an array"),
    };
    let Value::Table(t) = root else {
        unreachable!("the root stays a table")
    };
    *case = t;
    Mutation {
        description,
        keys,
        invalid: matches!(what, 1..=4 | 10 | 11),
        non_finite: matches!(what, 2..=4),
        before,
    }
}

/// Whether a message shows a NaN or an infinity.
fn mentions_non_finite(message: &str) -> bool {
    message
        .split(|c: char| !(c.is_alphanumeric() || c == '-' || c == '.'))
        .any(|w| {
            matches!(
                w.trim_start_matches('-'),
                "NaN" | "nan" | "inf" | "infinity"
            )
        })
}

/// The outcome of one case, for the tally.
fn outcome(r: &Result<rbsm_cli::Report, CliError>) -> String {
    match r {
        Ok(_) => "solved".into(),
        Err(e) => {
            let debug = format!("{e:?}");
            let variant: String = debug.chars().take_while(|c| c.is_alphanumeric()).collect();
            if let CliError::Tessellation(g) = e {
                // The geometry's own variant: a refusal of a valid domain shows by name.
                let inner: String = format!("{g:?}")
                    .chars()
                    .take_while(|c| c.is_alphanumeric())
                    .collect();
                return format!("error {variant}({inner})");
            }
            format!("error {variant}")
        }
    }
}

/// Checks a solved run's outputs: residuals, no NaN or inf, the FE patch test; `Ok` holds the
/// number of FE CP rows the patch test checked (0 without one).
fn check_outputs(out: &Path, expect: &Expect) -> Result<usize, String> {
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for m in summary["models"].as_array().unwrap() {
        if let Some(r) = m.get("residual") {
            let r = r.as_f64().ok_or(format!("residual {r}"))?;
            if r.is_nan() || r >= 1e-8 {
                return Err(format!("{}: relative residual {r:e}", m["id"]));
            }
        }
    }
    for e in std::fs::read_dir(out).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if !(name.ends_with(".csv") || name.ends_with(".vtu")) {
            continue;
        }
        let t = std::fs::read_to_string(&p).unwrap();
        let bad = t
            .split(|c: char| c == ',' || c == ';' || c.is_whitespace() || c == '<' || c == '>')
            .find(|f| f.parse::<f64>().is_ok_and(|x| !x.is_finite()));
        if let Some(f) = bad {
            return Err(format!("{name}: `{f}`"));
        }
    }
    let mut checked = 0;
    if let Some((b, e, nu, plane_strain)) = expect.affine {
        let (exx, eyy, gxy) = (b[0][0], b[1][1], b[0][1] + b[1][0]);
        let mu = e / (2.0 * (1.0 + nu));
        let (sxx, syy) = if plane_strain {
            let lambda = e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
            (
                lambda * (exx + eyy) + 2.0 * mu * exx,
                lambda * (exx + eyy) + 2.0 * mu * eyy,
            )
        } else {
            let c = e / (1.0 - nu * nu);
            (c * (exx + nu * eyy), c * (eyy + nu * exx))
        };
        let sxy = mu * gxy;
        let norm = sxx.abs().max(syy.abs()).max(sxy.abs());
        let cps = Csv::read(&out.join("contact_points.csv"));
        for row in &cps.rows {
            if !FE.contains(&row["model"].as_str()) {
                continue;
            }
            for (key, want) in [
                ("sigma_xx_mpa", sxx),
                ("sigma_yy_mpa", syy),
                ("sigma_xy_mpa", sxy),
            ] {
                let got = Csv::f(row, key);
                let error = (got - want).abs();
                if error.is_nan() || error > 1e-8 * norm {
                    return Err(format!(
                        "{} cp {}: {key} = {got:e}, exact {want:e} (error {:.1e} of |σ|)",
                        row["model"],
                        row["cp"],
                        (got - want).abs() / norm
                    ));
                }
            }
            checked += 1;
        }
    }
    Ok(checked)
}

/// The variants an error of a case may be: validation errors, never an I/O or output one (a
/// NaN refused by a writer, a failed write) on a machine with room to write.
fn typed(e: &CliError) -> bool {
    matches!(
        e,
        CliError::Syntax { .. }
            | CliError::Material(_)
            | CliError::Domain(_)
            | CliError::Tessellation(_)
            | CliError::Kinematics(_)
            | CliError::Invalid { .. }
            | CliError::UnknownPart { .. }
            | CliError::EmptySelection { .. }
            | CliError::Condition { .. }
            | CliError::Solve { .. }
            | CliError::TooLarge { .. }
            | CliError::Damage(_)
            | CliError::CannotCrack { .. }
            | CliError::Incremental { .. }
            | CliError::Stopped { .. }
            | CliError::NothingLoaded { .. }
            | CliError::ReadPoints { .. }
            | CliError::PointsFile { .. }
            | CliError::PointsGeometry { .. }
    )
}

/// What a message must not show: a number of more than 25 digits (a huge float printed in
/// full) that `source` does not hold, or the `Debug` text of an internal type (`NonPositivePivot { index: 6001 }`,
/// `Some(…)`).
fn unreadable(message: &str, source: &str) -> Option<String> {
    // A number quoted from the case file as written there (toml's snippet of the line) is the
    // user's own text.
    if let Some(run) = message
        .split(|c: char| !c.is_ascii_digit())
        .find(|run| run.len() > 25 && !source.contains(*run))
    {
        return Some(format!("a number of {} digits", run.len()));
    }
    let words: Vec<&str> = message.split_whitespace().collect();
    for (i, w) in words.iter().enumerate() {
        let ident: String = w.chars().take_while(char::is_ascii_alphanumeric).collect();
        let camel = ident.len() > 3
            && ident.starts_with(|c: char| c.is_ascii_uppercase())
            && ident.chars().skip(1).any(|c| c.is_ascii_uppercase())
            && ident.chars().any(|c| c.is_ascii_lowercase());
        let rest = &w[ident.len()..];
        if (camel && (rest.starts_with('(') || words.get(i + 1) == Some(&"{")))
            || matches!(ident.as_str(), "Some" | "Ok" | "Err") && rest.starts_with('(')
        {
            return Some(format!("Rust debug text `{w}`"));
        }
    }
    None
}

/// Whether an error message names where in the case it is: a section, a condition, a part or
/// a kinematics.
fn names_its_place(message: &str) -> bool {
    [
        "[",
        "conditions",
        "part `",
        "kinematics `",
        "the case is too large",
    ]
    .iter()
    .any(|w| message.contains(w))
}

/// Runs one case; `Err` describes a broken invariant, `Ok` holds the FE CP rows the patch test
/// checked.
fn run_case(
    dir: &Scratch,
    k: usize,
    text: &str,
    expect: &Expect,
    mutation: &Mutation,
) -> (String, Result<usize, String>) {
    let case = dir.path(&format!("case{}.toml", k % 2));
    std::fs::write(&case, text).unwrap();
    let out = dir.path("out");
    let opts = Options {
        quiet: true,
        ..Options::default()
    };
    let bound = bound_mb(&case, &opts, 1);
    let (r, m) = measured(|| catch_unwind(AssertUnwindSafe(|| rbsm_cli::run(&case, &out, &opts))));
    let seconds = m.seconds;
    let Ok(r) = r else {
        return ("panic".into(), Err("panicked".into()));
    };
    let tally = outcome(&r);
    if let Err(why) = m.check(k, bound) {
        return (tally, Err(why));
    }
    if mutation.description.is_empty() {
        let refused = |want: &str| match &r {
            Ok(_) => Err(format!("{want}, but it ran")),
            Err(_) => Ok(()),
        };
        if expect.unloaded
            && let Err(why) = refused("the reference load is 0")
        {
            return (tally, Err(why));
        }
        if expect.far_opening
            && let Err(why) = refused("the opening's points are a million mm outside")
        {
            return (tally, Err(why));
        }
        if expect.unloaded
            && let Err(e) = &r
            && !matches!(e, CliError::NothingLoaded { .. })
            && e.to_string()
                .contains("does not change with the load factor")
        {
            return (tally, Err(format!("not refused as unloaded: {e}")));
        }
    }
    if std::env::var_os("RBSM_FUZZ_VERBOSE").is_some() {
        match &r {
            Ok(rep) => eprintln!(
                "case {k} ({seconds:.3} s; {}): {}",
                expect.shape,
                rep.lines.join("; ")
            ),
            Err(e) => eprintln!("case {k} ({seconds:.3} s; {}): {e}", expect.shape),
        }
    }
    let verdict = match &r {
        Ok(_) => check_outputs(&out, expect),
        Err(e) if !typed(e) => Err(format!("untyped error: {e}")),
        Err(e) => {
            let m = e.to_string();
            let keys = &mutation.keys;
            let names_a_key = keys.iter().any(|k| m.contains(k.as_str()));
            if m.trim().is_empty() {
                Err("an empty error message".into())
            } else if let Some(why) = unreadable(&m, text) {
                Err(format!("{why} in the message: {m}"))
            } else if mentions_non_finite(&m) && !mutation.non_finite && !m.contains("not finite") {
                Err(format!("the error shows a non-finite number: {m}"))
            } else if (mutation.invalid || matches!(e, CliError::Syntax { .. }))
                && !names_a_key
                && !same_error_before(dir, &mutation.before, &m)
            {
                Err(format!("the error names none of {keys:?}: {m}"))
            } else if !names_a_key && !names_its_place(&m) {
                Err(format!(
                    "the error names no section, part or condition: {m}"
                ))
            } else {
                Ok(0)
            }
        }
    };
    (tally, verdict)
}

/// One fuzz case at a time in this process, so that its peak resident memory is its own.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// The time cap of one case (s).
const TIME_CAP: f64 = 120.0;

/// The slowest case and the largest peak over its bound, over every family (for the report).
static WORST: std::sync::Mutex<(f64, f64, f64)> = std::sync::Mutex::new((0.0, 0.0, 0.0));

/// What a case cost.
struct Measured {
    seconds: f64,
    /// The peak resident memory above the resident memory before the case (MB), where the
    /// system lets the peak be reset (`/proc/self/clear_refs`).
    peak_mb: Option<f64>,
}

impl Measured {
    /// The case within the time cap and, in long runs (or with `RBSM_FUZZ_RSS`), its peak
    /// within `bound_mb`.
    fn check(&self, k: usize, bound_mb: f64) -> Result<(), String> {
        {
            let mut w = WORST
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            w.0 = w.0.max(self.seconds);
            if let Some(p) = self.peak_mb {
                w.1 = w.1.max(p);
                w.2 = w.2.max(p / bound_mb);
            }
        }
        if self.seconds > TIME_CAP {
            return Err(format!(
                "case {k} took {:.1} s, above the cap of {TIME_CAP} s",
                self.seconds
            ));
        }
        let strict = cases() > CASES || std::env::var_os("RBSM_FUZZ_RSS").is_some();
        match self.peak_mb {
            Some(p) if strict && p > bound_mb => Err(format!(
                "case {k}: peak resident memory {p:.1} MB above the estimate {bound_mb:.1} MB"
            )),
            _ => Ok(()),
        }
    }
}

/// Runs `f` alone, timing it and measuring its peak resident memory.
fn measured<T>(f: impl FnOnce() -> T) -> (T, Measured) {
    let _alone = ONE_AT_A_TIME
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    // "5" resets VmHWM to the current VmRSS (Linux 4.0 and later).
    let reset = std::fs::write("/proc/self/clear_refs", "5").is_ok();
    let before = rbsm_cli::memory::resident_mb();
    let started = std::time::Instant::now();
    let r = f();
    let seconds = started.elapsed().as_secs_f64();
    let peak_mb = match (reset, before, rbsm_cli::memory::peak_resident_mb()) {
        (true, Some(b), Some(p)) => Some((p - b).max(0.0)),
        _ => None,
    };
    (r, Measured { seconds, peak_mb })
}

/// The memory a case may take: the estimate of `rbsm run` for it, times `jobs` seeds at once;
/// [`rbsm_cli::memory::BASE_MB`] for a case refused before the estimate.
fn bound_mb(case: &Path, opts: &Options, jobs: usize) -> f64 {
    let base = rbsm_cli::memory::BASE_MB;
    rbsm_cli::memory_estimate(case, opts)
        .map_or(base, |m| base + jobs as f64 * (m.estimate_mb - base))
}

/// Prints the slowest case and the largest peak (for the report of a long run).
fn report_worst(family: &str) {
    let w = *WORST
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    eprintln!(
        "fuzz {family}: slowest case so far {:.2} s; largest peak resident memory {:.1} MB, at most {:.2} of its estimate",
        w.0, w.1, w.2
    );
}

/// A scratch folder in memory where there is one (`/dev/shm`): the runs' `fsync`s then cost
/// nothing, and the cases run twice as fast.
fn scratch(family: &str) -> Scratch {
    let shm = Path::new("/dev/shm");
    if !shm.is_dir() {
        return Scratch::new(&format!("fuzz-{family}"));
    }
    let p = shm.join(format!("rbsm-cli-fuzz-{}-{family}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    std::fs::create_dir_all(&p).unwrap();
    Scratch(p)
}

/// Runs `n` cases of one family from `seed`; panics listing every failure.
fn fuzz(family: &str, seed: u64, malformed: bool) {
    let total = cases() / 2;
    let max_cells = if cases() > CASES {
        MAX_CELLS_LONG
    } else {
        MAX_CELLS
    };
    let dir = scratch(family);
    let mut tally: BTreeMap<String, usize> = BTreeMap::new();
    let mut failures = Vec::new();
    // The well-formed cases run with the FE patch test, and those whose stresses it checked.
    let (mut patch_cases, mut patch_checked) = (0usize, 0usize);
    // The range of L / s the cases reached.
    let (mut finest, mut coarsest) = (0.0f64, f64::INFINITY);
    for k in 0..total {
        if only().is_some_and(|o| o != k) {
            continue;
        }
        let mut d = Draw::new(seed.wrapping_add(k as u64));
        let (mut case, mut expect) = well_formed(&mut d, max_cells);
        let mutation = if malformed {
            // A mutated case makes no promise about stresses.
            expect.affine = None;
            mutate(&mut d, &mut case)
        } else {
            Mutation::default()
        };
        let text = toml::to_string(&case).unwrap();
        let (t, verdict) = run_case(&dir, k, &text, &expect, &mutation);
        // The meshing guarantee: a valid domain is never refused for its geometry.
        let refused = GEOMETRY_REFUSALS
            .iter()
            .any(|v| t == format!("error Tessellation({v})"));
        let verdict = match verdict {
            Ok(_) if refused && !malformed => Err(format!("a valid domain refused: {t}")),
            v => v,
        };
        *tally.entry(t).or_default() += 1;
        patch_cases += usize::from(expect.affine.is_some());
        (finest, coarsest) = (finest.max(expect.l_over_s), coarsest.min(expect.l_over_s));
        patch_checked += usize::from(verdict.as_ref().is_ok_and(|&rows| rows > 0));
        if (k + 1) % 1000 == 0 {
            eprintln!(
                "fuzz {family}: {} cases, {} failures so far",
                k + 1,
                failures.len()
            );
        }
        if let Err(why) = verdict {
            // At once, so that a long run shows its failures while it goes on.
            eprintln!("FAILED case {k} ({family}) {}: {why}", mutation.description);
            failures.push(format!(
                "case {k} ({family}, RBSM_FUZZ_ONLY={k}) {}: {why}\n{text}",
                mutation.description
            ));
        }
    }
    eprintln!(
        "fuzz {family}: {total} cases: {tally:?}; {patch_checked} of {patch_cases} patch-test cases checked; L/s from {coarsest:.1} to {finest:.1}"
    );
    report_worst(family);
    assert!(
        failures.is_empty(),
        "{} of {total} {family} cases broke an invariant:\n{}",
        failures.len(),
        failures.join("\n---\n")
    );
    // A typed error is a valid outcome of one case, not of most: a regression that refuses
    // valid cases (or stops the patch test from running) must fail the run, not the tally.
    if !malformed && only().is_none() {
        let solved = tally.get("solved").copied().unwrap_or(0);
        assert!(
            solved as f64 >= MIN_SOLVED_SHARE * total as f64,
            "only {solved} of {total} well-formed cases solved (at least {:.0} % expected): {tally:?}",
            100.0 * MIN_SOLVED_SHARE
        );
        if cases() == CASES {
            assert!(
                finest >= MIN_FINEST,
                "the finest case has L/s = {finest:.1} (at least {MIN_FINEST} expected)"
            );
        }
        assert!(
            patch_checked as f64 >= MIN_PATCH_SHARE * total as f64,
            "the FE patch test checked the stresses of only {patch_checked} of {total} well-formed cases ({patch_cases} drawn)"
        );
    }
}

#[test]
fn random_well_formed_cases_solve_exactly_or_fail_with_a_typed_error() {
    fuzz("well-formed", 0x5EED_0000, false);
}

#[test]
fn random_malformed_cases_fail_with_an_error_naming_the_key() {
    fuzz("malformed", 0xBAD_0000, true);
}

/// Cases of the points and ensemble families: a tenth of [`cases`] each, at least 20.
fn family_cases() -> usize {
    (cases() / 10).max(20)
}

/// The same file damaged one way: the header dropped, columns renamed, a field NaN, 1e300, a
/// number beyond 64 bits or not a number, a row with another field count, the boundary column
/// dropped or wrong, a nucleus repeated, far outside, every row but one dropped, the file empty.
fn damage_points(d: &mut Draw, csv: &str) -> (String, &'static str) {
    let mut lines: Vec<String> = csv.lines().map(str::to_owned).collect();
    let n = lines.len();
    let row = if n > 1 { d.int(1, n - 1) } else { 0 };
    let what = d.pick(&[
        "intact",
        "intact",
        "no header",
        "renamed",
        "nan",
        "huge",
        "u128",
        "text",
        "fields",
        "no boundary",
        "wrong boundary",
        "repeated",
        "far",
        "one row",
        "empty",
    ]);
    let set = |lines: &mut Vec<String>, v: &str| {
        let mut f: Vec<String> = lines[row].split(',').map(str::to_owned).collect();
        f[0] = v.to_owned();
        lines[row] = f.join(",");
    };
    match what {
        "no header" => {
            lines.remove(0);
        }
        "renamed" => lines[0] = lines[0].replace("x_mm", "x"),
        "nan" if row > 0 => set(&mut lines, "nan"),
        "huge" if row > 0 => set(&mut lines, "1e300"),
        "u128" if row > 0 => set(&mut lines, "340282366920938463463374607431768211455"),
        "text" if row > 0 => set(&mut lines, "oops"),
        "fields" if row > 0 => lines[row].push_str(",1,2"),
        "no boundary" => {
            for l in &mut lines {
                let f: Vec<&str> = l.split(',').collect();
                *l = f[..2].join(",");
            }
        }
        "wrong boundary" if row > 0 => {
            let f: Vec<&str> = lines[row].split(',').collect();
            lines[row] = format!("{},{},top", f[0], f[1]);
        }
        "repeated" if row > 0 => lines.push(lines[row].clone()),
        "far" => lines.push("1000000.5,-1000000.5,".into()),
        "one row" => lines.truncate(2),
        "empty" => lines.clear(),
        _ => {}
    }
    let mut text = lines.join("\n");
    if !text.is_empty() {
        text.push('\n');
    }
    (text, what)
}

/// Whether an error is one a points file may give: typed, and naming the tessellation (or the
/// geometry it made: a condition's part, a kinematics).
fn points_error_ok(e: &CliError, source: &str) -> Result<(), String> {
    let m = e.to_string();
    if !typed(e)
        && !matches!(
            e,
            CliError::PointsFile { .. } | CliError::PointsGeometry { .. }
        )
    {
        return Err(format!("untyped error: {m}"));
    }
    if let Some(why) = unreadable(&m, source) {
        return Err(format!("{why} in the message: {m}"));
    }
    if !names_its_place(&m) {
        return Err(format!(
            "the error names no section, part or condition: {m}"
        ));
    }
    Ok(())
}

#[test]
fn random_points_files_solve_or_fail_with_a_typed_error_naming_the_line() {
    let dir = scratch("points");
    let total = family_cases();
    let (mut tally, mut failures): (BTreeMap<String, usize>, Vec<String>) = Default::default();
    let opts = Options {
        quiet: true,
        ..Options::default()
    };
    for k in 0..total {
        if only().is_some_and(|o| o != k) {
            continue;
        }
        let mut d = Draw::new(0x9017_0000 + k as u64);
        // The nuclei of a case's own tessellation, as `rbsm mesh` writes them (the first of up
        // to five draws that tessellates).
        let first = dir.path("first.toml");
        let mesh = dir.path("mesh");
        let mut drawn = None;
        for _ in 0..5 {
            let (case, expect) = well_formed(&mut d, MAX_CELLS);
            std::fs::write(&first, toml::to_string(&case).unwrap()).unwrap();
            if let Ok(Ok(_)) =
                catch_unwind(AssertUnwindSafe(|| rbsm_cli::mesh(&first, &mesh, &opts)))
            {
                drawn = Some((case, expect));
                break;
            }
        }
        let Some((mut case, expect)) = drawn else {
            *tally.entry("no mesh".into()).or_default() += 1;
            continue;
        };
        let nuclei = std::fs::read_to_string(mesh.join("nuclei.csv")).unwrap();
        let (text, what) = damage_points(&mut d, &nuclei);
        std::fs::write(dir.path("nuclei.csv"), &text).unwrap();
        case.insert(
            "tessellation".into(),
            table(vec![
                ("kind", text_value("points")),
                ("file", text_value("nuclei.csv")),
            ]),
        );
        let path = dir.path("case.toml");
        let body = toml::to_string(&case).unwrap();
        std::fs::write(&path, &body).unwrap();
        let out = dir.path("out");
        let bound = bound_mb(&path, &opts, 1);
        let (r, m) =
            measured(|| catch_unwind(AssertUnwindSafe(|| rbsm_cli::run(&path, &out, &opts))));
        let verdict = match &r {
            Err(_) => Err("panicked".to_owned()),
            Ok(r) => m.check(k, bound).and_then(|()| match r {
                Ok(_)
                    if matches!(
                        what,
                        "no header" | "renamed" | "nan" | "text" | "fields" | "empty"
                    ) =>
                {
                    Err(format!("a points file with `{what}` ran"))
                }
                Ok(_) => check_outputs(
                    &out,
                    &Expect {
                        affine: None,
                        ..expect.clone()
                    },
                )
                .map(|_| ()),
                Err(e) => points_error_ok(e, &body),
            }),
        };
        let t = r.as_ref().map_or("panic".to_owned(), outcome);
        *tally.entry(format!("{what}: {t}")).or_default() += 1;
        if let Err(why) = verdict {
            eprintln!("FAILED points case {k} ({what}): {why}");
            failures.push(format!(
                "points case {k} (RBSM_FUZZ_ONLY={k}, {what}): {why}\n{body}"
            ));
        }
    }
    eprintln!("fuzz points: {total} cases: {tally:?}");
    report_worst("points");
    assert!(failures.is_empty(), "{}", failures.join("\n---\n"));
}

/// The `--seeds`, `--shard` and `--jobs` of an ensemble: mostly small and valid, or one of the
/// hostile values (the whole 64-bit range, 4·10⁹ seeds, a number beyond 64 bits, reversed,
/// empty, text; a shard beyond its count, of 0 or 2^64 − 1 shards; 0 or 100 000 jobs).
fn ensemble_flags(d: &mut Draw) -> (String, Option<String>, Option<usize>) {
    let seeds = if d.chance(0.6) {
        let a = d.int(0, 50);
        format!("{a}..{}", a + d.int(0, 2))
    } else {
        d.pick(&[
            "0..18446744073709551615",
            "1..4000000000",
            "18446744073709551615",
            "18446744073709551614..18446744073709551615",
            "1..18446744073709551616",
            "5..4",
            "",
            "a..b",
            "3..=4",
            "7",
        ])
        .to_owned()
    };
    let shard = match d.int(0, 9) {
        0..=5 => None,
        6 => Some("0/2".to_owned()),
        7 => Some("1/2".to_owned()),
        _ => Some(
            d.pick(&[
                "2/2",
                "0/0",
                "0/18446744073709551615",
                "x",
                "1/99999999999999999999",
            ])
            .to_owned(),
        ),
    };
    let jobs = match d.int(0, 9) {
        0..=4 => None,
        5 => Some(1),
        6 => Some(2),
        7 => Some(0),
        _ => Some(100_000),
    };
    (seeds, shard, jobs)
}

#[test]
fn random_ensemble_flags_run_or_are_refused_up_front() {
    let dir = scratch("ensemble");
    let total = family_cases();
    let (mut tally, mut failures): (BTreeMap<String, usize>, Vec<String>) = Default::default();
    for k in 0..total {
        if only().is_some_and(|o| o != k) {
            continue;
        }
        let mut d = Draw::new(0xE45E_0000 + k as u64);
        let (mut case, _) = well_formed(&mut d, 60.0);
        case.remove("analysis");
        if let Some(m) = case.get_mut("material").and_then(Value::as_table_mut) {
            m.remove("damage");
        }
        if let Some(t) = case.get_mut("tessellation").and_then(Value::as_table_mut) {
            t.insert("kind".into(), text_value("random"));
        }
        let (seeds, shard, jobs) = ensemble_flags(&mut d);
        let body = toml::to_string(&case).unwrap();
        let path = dir.path("case.toml");
        std::fs::write(&path, &body).unwrap();
        let out = dir.path("out");
        let flags = format!("--seeds {seeds:?} --shard {shard:?} --jobs {jobs:?}");
        let opts = Options {
            quiet: true,
            ..Options::default()
        };
        let bound = bound_mb(&path, &opts, 2) + 1.0;
        let (r, m) = measured(|| {
            catch_unwind(AssertUnwindSafe(
                || -> Result<rbsm_cli::Report, CliError> {
                    let opts = rbsm_cli::EnsembleOptions {
                        seeds: rbsm_cli::SeedRange::parse(&seeds)?,
                        kinematics: None,
                        jobs,
                        shard: shard.as_deref().map(rbsm_cli::Shard::parse).transpose()?,
                        quiet: true,
                        fail_seeds: Vec::new(),
                    };
                    rbsm_cli::ensemble(&path, &out, &opts)
                },
            ))
        });
        let verdict = match &r {
            Err(_) => Err("panicked".to_owned()),
            Ok(r) => m.check(k, bound).and_then(|()| match r {
                Ok(_) => Ok(()),
                Err(e) => {
                    let msg = e.to_string();
                    if !(typed(e) || matches!(e, CliError::SeedsFailed { .. })) {
                        Err(format!("untyped error: {msg}"))
                    } else if let Some(why) = unreadable(&msg, &body) {
                        Err(format!("{why} in the message: {msg}"))
                    } else {
                        Ok(())
                    }
                }
            }),
        };
        let t = r.as_ref().map_or("panic".to_owned(), outcome);
        *tally.entry(t).or_default() += 1;
        if let Err(why) = verdict {
            eprintln!("FAILED ensemble case {k} ({flags}): {why}");
            failures.push(format!(
                "ensemble case {k} (RBSM_FUZZ_ONLY={k}, {flags}): {why}\n{body}"
            ));
        }
    }
    eprintln!("fuzz ensemble: {total} cases: {tally:?}");
    report_worst("ensemble");
    assert!(failures.is_empty(), "{}", failures.join("\n---\n"));
}

#[test]
fn the_generator_is_pinned() {
    // The cases depend only on the seed: the first draws of case 0 stay what they were.
    let mut d = Draw::new(0x5EED_0000);
    let (case, _) = well_formed(&mut d, MAX_CELLS);
    let again = well_formed(&mut Draw::new(0x5EED_0000), MAX_CELLS).0;
    assert_eq!(case, again);
    assert!(case.contains_key("domain") && case.contains_key("conditions"));
    // The first draws of the seed, to the bit (ChaCha8 and the top 53 bits).
    let mut d = Draw::new(0x5EED_0000);
    let first: Vec<String> = (0..3).map(|_| format!("{:.17e}", d.u())).collect();
    assert_eq!(
        first,
        [
            "3.84840374775959559e-1",
            "7.37224422797944090e-1",
            "4.93971183736789943e-2"
        ]
    );
}

/// Every failure the fuzzing found, as a case of its own (the fuzz case that found it in the
/// test's doc).
mod regressions {
    use std::path::Path;

    use rbsm_cli::{CliError, Options};

    use crate::Scratch;

    /// A small polygon case with the given `[domain]` body.
    fn case(domain: &str) -> String {
        format!(
            r#"
[material]
E = 1000.0
nu = 0.25
hypothesis = "plane-stress"

[domain]
{domain}

[tessellation]
kind = "random"
s = 2.0

[[conditions]]
kind = "displacement"
on = "edge0"
u = 0.0
v = 0.0
"#
        )
    }

    fn run(name: &str, text: &str) -> CliError {
        let dir = Scratch::new(name);
        let path = dir.case("case.toml", text);
        let opts = Options {
            quiet: true,
            ..Options::default()
        };
        let e = rbsm_cli::run(Path::new(&path), &dir.path("out"), &opts).unwrap_err();
        assert_eq!(dir.entries(), ["case.toml"], "nothing written");
        e
    }

    /// Malformed cases 7, 11, 99, 107, …: a vertex at ±inf or NaN reached the memory estimate
    /// before the domain was checked, and the error was "[tessellation] s: about NaN cells".
    #[test]
    fn a_non_finite_vertex_is_refused_by_the_domain_not_the_memory_estimate() {
        let e = run(
            "reg-inf-vertex",
            &case(
                "kind = \"polygon\"\nvertices = [[0.0, 0.0], [20.0, 0.0], [20.0, inf], [0.0, 10.0]]",
            ),
        );
        let m = e.to_string();
        assert!(matches!(e, CliError::Domain(_)), "{e:?}");
        assert!(m.contains("[domain]") && m.contains("vertex 2 y"), "{m}");
        // The same for a hole's vertex and a disc's NaN radius.
        let e = run(
            "reg-nan-hole",
            &case(
                "kind = \"polygon\"\nvertices = [[0.0, 0.0], [20.0, 0.0], [20.0, 10.0], [0.0, 10.0]]\n\n[[domain.holes]]\nkind = \"polygon\"\nvertices = [[5.0, 5.0], [6.0, 5.0], [nan, 6.0]]",
            ),
        );
        assert!(matches!(e, CliError::Domain(_)), "{e:?}");
        let e = run(
            "reg-nan-radius",
            &case("kind = \"disc\"\ncentre = [0.0, 0.0]\nradius = nan").replace("edge0", "rim"),
        );
        assert!(e.to_string().contains("disc radius"), "{e}");
    }

    /// Malformed cases 160 and 232: a radius of 1e300 or a vertex at f64::MAX is finite, but the
    /// area overflowed and the error was "about inf cells … NaN bytes per cell".
    #[test]
    fn coordinates_whose_area_overflows_are_refused_by_the_domain() {
        let e = run(
            "reg-huge-hole",
            &case(
                "kind = \"polygon\"\nvertices = [[0.0, 0.0], [20.0, 0.0], [20.0, 10.0], [0.0, 10.0]]\n\n[[domain.holes]]\nkind = \"circle\"\ncentre = [5.0, 5.0]\nradius = 1e300",
            ),
        );
        let m = e.to_string();
        assert!(matches!(e, CliError::Domain(_)), "{e:?}");
        assert!(m.contains("hole0") && m.contains("too large"), "{m}");
        let e = run(
            "reg-max-vertex",
            &case(
                "kind = \"polygon\"\nvertices = [[0.0, 0.0], [1.7976931348623157e308, 0.0], [20.0, 10.0], [0.0, 10.0]]",
            ),
        );
        let m = e.to_string();
        assert!(
            m.contains("outer polygon") && m.contains("too large"),
            "{m}"
        );
    }

    const SQUARE: &str =
        "kind = \"polygon\"\nvertices = [[0.0, 0.0], [20.0, 0.0], [20.0, 10.0], [0.0, 10.0]]";

    /// Malformed cases 687 and 1926: `s = 5e-324` made area / s² infinite and the error read
    /// "about inf cells need an estimated inf MB (NaN bytes per cell)".
    #[test]
    fn an_s_whose_cell_count_overflows_is_refused_naming_s() {
        let e = run("reg-tiny-s", &case(SQUARE).replace("s = 2.0", "s = 5e-324"));
        let m = e.to_string();
        assert!(
            m.contains("[tessellation] s") && m.contains("overflows"),
            "{m}"
        );
        assert!(!m.contains("inf ") && !m.contains("NaN"), "{m}");
    }

    /// Malformed cases 838 and 1119: E = 1e300 (or f64::MAX) passed as a positive modulus and the
    /// solve ended in "relative residual NaN".
    #[test]
    fn a_modulus_beyond_double_precision_is_refused_by_the_material() {
        for e in ["1e300", "1.7976931348623157e308", "1e-300"] {
            let err = run(
                "reg-huge-e",
                &case(SQUARE).replace("E = 1000.0", &format!("E = {e}")),
            );
            let m = err.to_string();
            assert!(matches!(err, CliError::Material(_)), "{err:?}");
            assert!(
                m.contains("[material]") && m.contains("[1e-50, 1e50]"),
                "{m}"
            );
        }
    }

    /// Malformed cases 722, 1134, 1780, 2205, 2506, 2524, 2621, 3631, 4587: a prescribed value of
    /// ±1e300 (`u`, `v`, an affine `a` or `B`) overflowed the solve to a NaN residual.
    #[test]
    fn prescribed_values_beyond_double_precision_are_refused_naming_the_condition() {
        for (k, extra) in [
            "[[conditions]]\nkind = \"displacement\"\non = \"edge2\"\nv = -1e300",
            "[[conditions]]\nkind = \"affine\"\non = \"edge2\"\nB = [[0.0, 0.0], [0.0, -1e300]]",
            "[[conditions]]\nkind = \"affine\"\non = \"edge2\"\na = [1.7976931348623157e308, 0.0]\nB = [[0.0, 0.0], [0.0, 0.0]]",
            "[[conditions]]\nkind = \"traction\"\non = \"edge2\"\nt = [1e300, 0.0]",
        ]
        .iter()
        .enumerate()
        {
            let e = run(&format!("reg-huge-value-{k}"), &format!("{}\n{extra}\n", case(SQUARE)));
            let m = e.to_string();
            assert!(m.contains("conditions[1]") && m.contains("too large"), "{m}");
        }
    }

    /// Malformed case 539 of the long run: an ellipse's semi-axis of 1e30 took the default
    /// vertex count to its cap of 20 000, and the arc-length table of 2^22 points (32 MB) was
    /// built before the memory estimate, above its 16 MB; the table is now walked, not stored.
    #[test]
    fn a_huge_ellipse_is_refused_by_the_domain_without_its_arc_length_table() {
        let e = run(
            "reg-huge-ellipse",
            &case(&format!(
                "{SQUARE}\n\n[[domain.holes]]\nkind = \"ellipse\"\ncentre = [5.0, 5.0]\nsemi_axes = [1e30, 1.0]"
            )),
        );
        assert!(matches!(e, CliError::Domain(_)), "{e:?}");
        let v = rbsm_cli::case::ellipse_vertices([0.0, 0.0], [1e30, 1.0], 0.0, 20_000);
        assert_eq!(v.len(), 20_000);
        assert_eq!(v[0], [1e30, 0.0]);
    }
}
