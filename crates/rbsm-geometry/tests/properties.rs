//! Properties of the nuclei and the tessellation on every domain kind.

use proptest::prelude::*;
use rbsm_geometry::*;

fn p(x: f64, y: f64) -> Point2 {
    Point2::new(x, y)
}

fn square(side: f64) -> Domain {
    Domain::try_rectangle(-side / 2.0, -side / 2.0, side / 2.0, side / 2.0).unwrap()
}

fn plate_with_hole() -> Domain {
    Domain::try_new(
        Outline::Rectangle {
            min: p(-30.0, -30.0),
            max: p(30.0, 30.0),
        },
        vec![Hole::Circle {
            centre: p(0.0, 0.0),
            radius: 5.0,
        }],
    )
    .unwrap()
}

fn l_shape_with_square_hole() -> Domain {
    Domain::try_new(
        Outline::Polygon {
            vertices: vec![
                p(0.0, 0.0),
                p(60.0, 0.0),
                p(60.0, 30.0),
                p(30.0, 30.0),
                p(30.0, 60.0),
                p(0.0, 60.0),
            ],
        },
        vec![Hole::Polygon {
            vertices: vec![p(10.0, 10.0), p(20.0, 10.0), p(20.0, 20.0), p(10.0, 20.0)],
        }],
    )
    .unwrap()
}

fn annulus() -> Domain {
    Domain::try_new(
        Outline::Disc {
            centre: p(1.0, 2.0),
            radius: 30.0,
        },
        vec![Hole::Circle {
            centre: p(1.0, 2.0),
            radius: 12.0,
        }],
    )
    .unwrap()
}

fn domains() -> Vec<(&'static str, Domain, f64)> {
    vec![
        ("square", square(100.0), 5.0),
        ("disc", Domain::try_disc(p(0.0, 0.0), 40.0).unwrap(), 4.0),
        ("plate with hole", plate_with_hole(), 3.0),
        ("L with square hole", l_shape_with_square_hole(), 3.0),
        ("annulus", annulus(), 2.5),
    ]
}

/// Every structural property the rest of the workspace relies on.
fn check_tessellation(name: &str, t: &Tessellation) {
    let s = t.mean_cell_size();
    let nuclei = t.nuclei();
    // Cell areas sum to the area of the polygon through the boundary nuclei.
    let total: f64 = t.cell_areas().iter().sum();
    assert!(
        (total - t.area()).abs() <= 1e-12 * t.area(),
        "{name}: {total} vs {}",
        t.area()
    );
    assert!(
        t.cell_areas().iter().all(|&a| a > 0.0),
        "{name}: a cell of non-positive area"
    );
    // Sub-triangle areas sum to the triangle's area (signed, obtuse triangles included).
    for (k, tri) in t.triangles().iter().enumerate() {
        let w: f64 = (0..3)
            .map(|e| t.half_facet_weight(HalfFacetId((3 * k + e) as u32)))
            .sum();
        assert!(
            (w - tri.area).abs() <= 1e-12 * tri.area.max(s * s),
            "{name}: triangle {k}"
        );
    }
    // Facets are perpendicular to their nucleus segment and bisect it.
    let mut n_boundary = 0;
    for (f, fc) in t.facets().iter().enumerate() {
        let g = t.facet_geometry(FacetId(f as u32));
        let (xi, xj) = (t.nucleus(fc.cells[0]), t.nucleus(fc.cells[1]));
        assert!(fc.cells[0] < fc.cells[1]);
        assert!(
            ((g.ends[1] - g.ends[0]).dot(&g.normal)).abs() <= 1e-9 * s,
            "{name}: facet {f} not perpendicular"
        );
        for e in g.ends {
            let (di, dj) = ((e - xi).norm(), (e - xj).norm());
            assert!(
                (di - dj).abs() <= 1e-9 * s,
                "{name}: facet {f} does not bisect"
            );
        }
        assert!(
            ((g.ends[1] - g.ends[0]).norm() - fc.b).abs() <= 1e-9 * s,
            "{name}: facet {f} length"
        );
        if fc.half_facets[1].is_none() {
            n_boundary += 1;
        } else {
            assert_eq!(t.half_facets()[fc.half_facets[1].index()].cells, fc.cells);
        }
    }
    // Each boundary edge has exactly one half-facet; each interior edge two (one facet).
    let ring_edges: usize = t.rings().iter().map(|r| r.nuclei.len()).sum();
    let boundary_hf = t
        .neighbours()
        .iter()
        .flat_map(|n| n.iter())
        .filter(|n| n.is_none())
        .count();
    assert_eq!(boundary_hf, ring_edges, "{name}");
    assert!(n_boundary <= ring_edges);
    // Boundary edges are Gabriel: no nucleus strictly inside the diametral disc.
    for r in t.rings() {
        let m = r.nuclei.len();
        for k in 0..m {
            let (a, b) = (t.nucleus(r.nuclei[k]), t.nucleus(r.nuclei[(k + 1) % m]));
            for (i, x) in nuclei.iter().enumerate() {
                if CellId(i as u32) == r.nuclei[k] || CellId(i as u32) == r.nuclei[(k + 1) % m] {
                    continue;
                }
                assert!(
                    (a - x).dot(&(b - x)) >= -1e-12 * s * s,
                    "{name}: nucleus {i} in a diametral disc"
                );
            }
        }
    }
    // Boundary half-facets are non-negative.
    for (hf, h) in t.half_facets().iter().enumerate() {
        if t.neighbours()[hf / 3][hf % 3].is_none() {
            assert!(
                h.h >= -1e-9 * s,
                "{name}: boundary half-facet {hf} has h = {}",
                h.h
            );
        }
    }
    // Cell polygons enclose the cell area.
    for c in 0..t.cell_count() {
        let poly = t.cell_polygon(CellId(c as u32));
        let n = poly.len();
        let a: f64 = (0..n)
            .map(|k| 0.5 * (poly[k].x * poly[(k + 1) % n].y - poly[(k + 1) % n].x * poly[k].y))
            .sum();
        let want = t.cell_area(CellId(c as u32));
        assert!(
            (a - want).abs() <= 1e-9 * want.max(s * s),
            "{name}: cell {c} polygon area {a} vs {want}"
        );
    }
    // Cells' facets and neighbours are consistent.
    for c in 0..t.cell_count() as u32 {
        for nb in t.cell_neighbours(CellId(c)) {
            assert!(t.cell_neighbours(nb).any(|x| x == CellId(c)));
        }
    }
}

fn check_min_distance(name: &str, t: &Tessellation, d_min: f64) {
    let x = t.nuclei();
    for i in 0..x.len() {
        if t.is_boundary_cell(CellId(i as u32)) {
            continue;
        }
        for j in 0..x.len() {
            if i != j {
                assert!(
                    (x[i] - x[j]).norm() >= d_min * (1.0 - 1e-12),
                    "{name}: nuclei {i}, {j} closer than d_min"
                );
            }
        }
    }
}

#[test]
fn every_domain_kind_tessellates_with_all_properties() {
    for (name, d, s) in domains() {
        let params = NucleiParams::new(s, 11);
        let t = Tessellation::try_random(&d, &params).unwrap_or_else(|e| panic!("{name}: {e}"));
        let target = (t.area() / (s * s)).round() as usize;
        assert_eq!(t.cell_count(), target, "{name}");
        check_tessellation(name, &t);
        check_min_distance(name, &t, params.d_min());
        // Obtuse triangles exist and are handled (negative half-facets inside).
        assert!(
            t.half_facets().iter().any(|h| h.h < 0.0),
            "{name}: no obtuse triangle to test"
        );
    }
}

#[test]
fn same_seed_same_nuclei_and_pinned_first_nuclei() {
    let d = square(100.0);
    let a = generate_nuclei(&d, &NucleiParams::new(5.0, 2016)).unwrap();
    let b = generate_nuclei(&d, &NucleiParams::new(5.0, 2016)).unwrap();
    assert_eq!(a, b);
    let c = generate_nuclei(&d, &NucleiParams::new(5.0, 2017)).unwrap();
    assert_ne!(a.points, c.points);
    // 80 boundary nuclei (20 per edge), then RSA; the first interior nuclei of seed 2016:
    assert_eq!(a.points.iter().filter(|_| true).count(), 400);
    assert!(
        a.tags[..80].iter().all(|t| !t.is_empty()) && a.tags[80..].iter().all(|t| t.is_empty())
    );
    let first: Vec<String> = a.points[80..83]
        .iter()
        .map(|q| format!("{:+.15e} {:+.15e}", q.x, q.y))
        .collect();
    assert_eq!(first, PINNED_GRID, "the nuclei of seed 2016 changed");
    // Plain RSA, the reference sampler, keeps the nuclei it always gave.
    let plain = rbsm_geometry::generate_nuclei_with(
        &d,
        &NucleiParams::new(5.0, 2016),
        rbsm_geometry::Sampler::Plain,
    )
    .unwrap();
    let first: Vec<String> = plain.points[80..83]
        .iter()
        .map(|q| format!("{:+.15e} {:+.15e}", q.x, q.y))
        .collect();
    assert_eq!(first, PINNED, "the plain-RSA nuclei of seed 2016 changed");
}

const PINNED_GRID: [&str; 3] = [
    "-4.464479708365987e1 -4.554234466635649e1",
    "-3.800203038644093e1 -4.630247880822294e1",
    "-4.490309561593023e1 -3.911312930661480e1",
];

const PINNED: [&str; 3] = [
    "-4.100022026901171e1 -4.531255241525000e1",
    "-3.784736353799056e1 -4.006242308059012e1",
    "-4.316210582421255e1 -3.876611588856929e1",
];

#[test]
fn corner_nuclei_carry_both_tags() {
    let d = square(10.0);
    let n = generate_nuclei(&d, &NucleiParams::new(1.0, 1)).unwrap();
    let names =
        |k: usize| -> Vec<&str> { n.tags[k].iter().map(|t| d.part(*t).name.as_str()).collect() };
    assert_eq!(n.points[0], p(-5.0, -5.0));
    assert_eq!(names(0), ["bottom", "left"]);
    assert_eq!(names(1), ["bottom"]);
    let l = l_shape_with_square_hole();
    let n = generate_nuclei(&l, &NucleiParams::new(3.0, 1)).unwrap();
    let k = n.points.iter().position(|q| *q == p(10.0, 10.0)).unwrap();
    let names: Vec<&str> = n.tags[k].iter().map(|t| l.part(*t).name.as_str()).collect();
    assert_eq!(names, ["hole0", "hole0.edge0", "hole0.edge3"]);
}

#[test]
fn rotated_and_translated_copies_give_the_same_cells() {
    for (name, d, s) in domains() {
        let t = Tessellation::try_random(&d, &NucleiParams::new(s, 5)).unwrap();
        let (angle, shift) = (0.7, Vector2::new(123.0, -45.0));
        let d2 = d.transformed(angle, shift).unwrap();
        let (sn, cs) = f64::sin_cos(angle);
        let x2: Vec<Point2> = t
            .nuclei()
            .iter()
            .map(|q| p(cs * q.x - sn * q.y + shift.x, sn * q.x + cs * q.y + shift.y))
            .collect();
        let tags = d2.tag_points(&x2, 1e-9 * s);
        let t2 = Tessellation::try_from_nuclei(&d2, &x2, &tags)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        for c in 0..t.cell_count() {
            let (a, b) = (
                t.cell_area(CellId(c as u32)),
                t2.cell_area(CellId(c as u32)),
            );
            assert!(
                (a - b).abs() <= 1e-9 * s * s,
                "{name}: cell {c}: {a} vs {b}"
            );
        }
        assert_eq!(t.facets().len(), t2.facets().len(), "{name}");
    }
}

#[test]
fn square_lattice_skips_zero_length_facets() {
    let d = square(20.0);
    let t = Tessellation::try_lattice(&d, 2.0).unwrap();
    assert_eq!(t.cell_count(), 121);
    check_tessellation("lattice", &t);
    // Interior cells are 2 × 2 squares with 4 facets each.
    for c in 0..t.cell_count() as u32 {
        if !t.is_boundary_cell(CellId(c)) {
            assert!((t.cell_area(CellId(c)) - 4.0).abs() < 1e-12);
            assert_eq!(t.cell_facets(CellId(c)).len(), 4);
        }
    }
    // 100 squares, each with one diagonal of zero length.
    assert_eq!(
        t.half_facets().iter().filter(|h| h.facet.is_none()).count(),
        200
    );
}

#[test]
fn voronator_agrees_on_interior_cell_areas() {
    let d = square(60.0);
    let t = Tessellation::try_random(&d, &NucleiParams::new(3.0, 3)).unwrap();
    let coords: Vec<(f64, f64)> = t.nuclei().iter().map(|q| (q.x, q.y)).collect();
    let v = voronator::VoronoiDiagram::<voronator::delaunator::Point>::from_tuple(
        &(-30.0, -30.0),
        &(30.0, 30.0),
        &coords,
    )
    .expect("voronator triangulates");
    let mut worst = 0.0f64;
    let mut compared = 0;
    for (c, cell) in v.cells().iter().enumerate() {
        let pts = cell.points();
        let n = pts.len();
        if n < 3 {
            continue;
        }
        let a: f64 = (0..n)
            .map(|k| 0.5 * (pts[k].x * pts[(k + 1) % n].y - pts[(k + 1) % n].x * pts[k].y))
            .sum();
        worst = worst.max((a.abs() - t.cell_area(CellId(c as u32))).abs());
        compared += 1;
    }
    assert!(
        compared as f64 >= 0.95 * t.cell_count() as f64,
        "voronator gave {compared} cells"
    );
    assert!(worst <= 1e-9, "largest cell-area difference {worst} mm²");
}

#[test]
fn queries_select_what_they_say() {
    let t = Tessellation::try_random(&plate_with_hole(), &NucleiParams::new(3.0, 1)).unwrap();
    let top = t.part_id("top").unwrap();
    let cells = t.cells_on_part(top);
    assert_eq!(cells.len(), 21);
    assert!(cells.iter().all(|c| (t.nucleus(*c).y - 30.0).abs() < 1e-12));
    let hole = t.part_id("hole0").unwrap();
    assert_eq!(t.cells_on_part(hole).len(), 10);
    let arc = t.cells_on_arc(hole, p(0.0, 0.0), 0.0, std::f64::consts::PI);
    assert!(arc.len() >= 5 && arc.len() <= 6, "{}", arc.len());
    let band = select_in_band(t.nuclei().iter().copied(), &Line::vertical(0.0), 1.5);
    assert!(band.iter().all(|&k| t.nuclei()[k].x.abs() <= 1.5));
    let ring = select_near_circle(t.nuclei().iter().copied(), p(0.0, 0.0), 5.0, 2.0);
    assert!(
        ring.len() >= 10
            && ring
                .iter()
                .all(|&k| (t.nuclei()[k].coords.norm() - 5.0).abs() <= 2.0)
    );
    let c = t
        .nearest_cell(
            p(0.2, -30.0),
            Some(&t.cells_on_part(t.part_id("bottom").unwrap())),
        )
        .unwrap();
    assert!(t.nucleus(c).x.abs() < 1e-12 && t.nucleus(c).y == -30.0);
    // Boundary segments of a boundary cell: two halves of its boundary edges, domain on the left.
    let segs = t.boundary_segments(c);
    assert_eq!(segs.len(), 2);
    assert!(segs.iter().all(|sg| sg.b.x > sg.a.x));
    let total: f64 = t
        .all_boundary_segments()
        .iter()
        .map(|sg| (sg.b - sg.a).norm())
        .sum();
    let perimeter = 240.0 + 10.0 * 2.0 * 5.0 * (std::f64::consts::PI / 10.0).sin();
    assert!((total - perimeter).abs() < 1e-9);
}

#[test]
fn bad_inputs_return_their_errors() {
    let d = square(100.0);
    let e = |params: NucleiParams| generate_nuclei(&d, &params).unwrap_err();
    assert!(matches!(
        e(NucleiParams::new(0.0, 1)),
        GeometryError::NonPositive { .. }
    ));
    assert!(matches!(
        e(NucleiParams::new(f64::NAN, 1)),
        GeometryError::NonFinite { .. }
    ));
    assert!(matches!(
        e(NucleiParams::new(200.0, 1)),
        GeometryError::CellSizeTooLarge { .. }
    ));
    let mut big = NucleiParams::new(5.0, 1);
    big.d_min = Some(4.5);
    assert!(matches!(e(big), GeometryError::MinDistanceTooLarge { .. }));
    let small_hole = Domain::try_new(
        Outline::Rectangle {
            min: p(-50.0, -50.0),
            max: p(50.0, 50.0),
        },
        vec![Hole::Circle {
            centre: p(0.0, 0.0),
            radius: 0.5,
        }],
    )
    .unwrap();
    // A circle below the spacing rule's 3 nuclei gets 6 at its own size (no longer refused).
    let n = generate_nuclei(&small_hole, &NucleiParams::new(5.0, 1)).unwrap();
    let hole = small_hole.part_id("hole0").unwrap();
    assert_eq!(n.tags.iter().filter(|t| t.contains(&hole)).count(), 6);
    assert!(matches!(
        square_lattice(&plate_with_hole(), 3.0),
        Err(GeometryError::LatticeNeedsRectangle)
    ));

    let good = generate_nuclei(&d, &NucleiParams::new(10.0, 1)).unwrap();
    let build = |pts: &[Point2], tags: &[Vec<PartId>]| {
        Tessellation::try_from_nuclei(&d, pts, tags).unwrap_err()
    };
    // Lengths differ.
    assert!(matches!(
        build(&good.points, &good.tags[1..]),
        GeometryError::TagCountMismatch { .. }
    ));
    // Duplicate interior nucleus.
    let mut pts = good.points.clone();
    let mut tags = good.tags.clone();
    pts.push(pts[50]);
    tags.push(vec![]);
    assert!(matches!(
        build(&pts, &tags),
        GeometryError::DuplicateNucleus { a: 50, .. }
    ));
    // Untagged nucleus outside.
    let mut pts = good.points.clone();
    pts[50] = p(70.0, 0.0);
    assert!(matches!(
        build(&pts, &good.tags),
        GeometryError::NucleusOutside { nucleus: 50, .. }
    ));
    // NaN.
    let mut pts = good.points.clone();
    pts[50] = p(f64::NAN, 0.0);
    assert!(matches!(
        build(&pts, &good.tags),
        GeometryError::NonFinite { .. }
    ));
    // A tag on the wrong part.
    let mut tags = good.tags.clone();
    tags[50] = vec![d.part_id("top").unwrap()];
    assert!(matches!(
        build(&good.points, &tags),
        GeometryError::NucleusOffBoundary { nucleus: 50, .. }
    ));
    // An unknown part.
    let mut tags = good.tags.clone();
    tags[50] = vec![PartId(99)];
    assert!(matches!(
        build(&good.points, &tags),
        GeometryError::UnknownPart { nucleus: 50, .. }
    ));
    // A corner without a nucleus.
    let keep: Vec<usize> = (1..good.points.len()).collect();
    let pts: Vec<Point2> = keep.iter().map(|&k| good.points[k]).collect();
    let tags: Vec<Vec<PartId>> = keep.iter().map(|&k| good.tags[k].clone()).collect();
    assert!(matches!(
        build(&pts, &tags),
        GeometryError::MissingCornerNucleus { vertex: 0, .. }
    ));
    // An interior nucleus inside a boundary edge's diametral disc: the edge is not Delaunay.
    let mut pts = good.points.clone();
    let m = Point2::from((good.points[0].coords + good.points[1].coords) / 2.0);
    let k = (0..pts.len()).find(|&k| good.tags[k].is_empty()).unwrap();
    pts[k] = p(m.x, m.y + 0.5);
    let err = build(&pts, &good.tags);
    assert!(
        matches!(
            err,
            GeometryError::BoundaryEdgeNotDelaunay { .. }
                | GeometryError::NegativeBoundaryHalfFacet { .. }
        ),
        "{err}"
    );
    // A hole 0.5 mm from an edge at s = 3 mm: the encroached subsegments are split, so the
    // boundary edges are all Gabriel and it tessellates (it was refused before).
    let tight = Domain::try_new(
        Outline::Rectangle {
            min: p(-50.0, -50.0),
            max: p(50.0, 50.0),
        },
        vec![Hole::Circle {
            centre: p(0.0, 44.5),
            radius: 5.0,
        }],
    )
    .unwrap();
    let n = generate_nuclei(&tight, &NucleiParams::new(3.0, 1)).unwrap();
    Tessellation::try_from_nuclei(&tight, &n.points, &n.tags).unwrap();
    // Collinear nuclei.
    let line = Domain::try_rectangle(0.0, 0.0, 1.0, 1.0).unwrap();
    let pts = [p(0.0, 0.0), p(0.5, 0.0), p(1.0, 0.0)];
    let tags = line.tag_points(&pts, 1e-9);
    assert!(Tessellation::try_from_nuclei(&line, &pts, &tags).is_err());
}

/// Whether two tessellations agree bit for bit: nuclei, tags, triangles, facets, areas.
fn assert_same_tessellation(name: &str, a: &Tessellation, b: &Tessellation) {
    let bits = |v: &[Point2]| {
        v.iter()
            .map(|p| (p.x.to_bits(), p.y.to_bits()))
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(a.nuclei()), bits(b.nuclei()), "{name}: nuclei");
    for c in 0..a.cell_count() as u32 {
        assert_eq!(
            a.cell_tags(CellId(c)),
            b.cell_tags(CellId(c)),
            "{name}: tags of {c}"
        );
    }
    assert_eq!(a.triangles(), b.triangles(), "{name}: triangles");
    assert_eq!(a.facets(), b.facets(), "{name}: facets");
    let area_bits = |t: &Tessellation| {
        t.cell_areas()
            .iter()
            .map(|x| x.to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(area_bits(a), area_bits(b), "{name}: areas");
}

#[test]
fn users_points_recognise_the_generated_boundary_and_give_the_same_tessellation() {
    for (name, domain, s) in domains() {
        let generated = generate_nuclei(&domain, &NucleiParams::new(s, 3)).unwrap();
        let from_points = nuclei_from_points(&domain, &generated.points).unwrap();
        assert_eq!(from_points.tags, generated.tags, "{name}: tags by position");
        let a = Tessellation::try_from_nuclei(&domain, &generated.points, &generated.tags).unwrap();
        let b =
            Tessellation::try_from_nuclei(&domain, &from_points.points, &from_points.tags).unwrap();
        assert_same_tessellation(name, &a, &b);
    }
    let lattice = square_lattice(&square(20.0), 2.0).unwrap();
    let from_points = nuclei_from_points(&square(20.0), &lattice.points).unwrap();
    assert_eq!(from_points.tags, lattice.tags);
}

#[test]
fn users_points_errors_name_the_point() {
    let d = square(10.0);
    let lattice = square_lattice(&d, 2.5).unwrap();
    // A duplicate: the two indices.
    let mut pts = lattice.points.clone();
    pts.push(pts[7]);
    assert_eq!(
        nuclei_from_points(&d, &pts).unwrap_err(),
        GeometryError::DuplicateNucleus {
            a: 7,
            b: pts.len() - 1,
            x: pts[7].x,
            y: pts[7].y
        }
    );
    // A point just inside an edge's diametral disc: not Gabriel, naming it.
    let mut pts = lattice.points.clone();
    let k = pts.len();
    pts.push(p(-3.75, -4.5)); // below the middle of the edge from (-5, -5) to (-2.5, -5)
    let err = nuclei_from_points(&d, &pts).unwrap_err();
    assert!(
        matches!(&err, GeometryError::NotGabriel { inside, part, .. } if *inside == k && part == "bottom"),
        "{err}"
    );
    // A point outside the domain: the tessellation names it.
    let mut pts = lattice.points.clone();
    pts.push(p(0.3, 7.0));
    let n = nuclei_from_points(&d, &pts).unwrap();
    let err = Tessellation::try_from_nuclei(&d, &n.points, &n.tags).unwrap_err();
    assert!(
        matches!(err, GeometryError::NucleusOutside { nucleus, .. } if nucleus == k),
        "{err}"
    );
    // A hole without nuclei, and a corner without one.
    let holed = plate_with_hole();
    let pts: Vec<Point2> = square_lattice(&square(60.0), 3.0).unwrap().points;
    let pts: Vec<Point2> = pts.into_iter().filter(|q| q.coords.norm() > 6.0).collect();
    let err = nuclei_from_points(&holed, &pts).unwrap_err();
    assert!(
        matches!(&err, GeometryError::TooFewBoundaryNuclei { component, n: 0 } if component == "hole0"),
        "{err}"
    );
    let pts: Vec<Point2> = lattice.points[1..].to_vec();
    let err = nuclei_from_points(&d, &pts).unwrap_err();
    assert!(
        matches!(err, GeometryError::MissingCornerNucleus { vertex: 0, .. }),
        "{err}"
    );
    assert!(matches!(
        nuclei_from_points(&d, &[p(0.0, 0.0), p(1.0, f64::NAN), p(1.0, 1.0)]).unwrap_err(),
        GeometryError::NonFinite { .. }
    ));
}

/// One random tessellation of `d` at cell size `s`, seed `seed` and minimum distance
/// `dmin · s`, with every structural property checked.
fn check_random(name: &str, d: &Domain, s: f64, seed: u64, dmin: f64) -> Result<(), String> {
    let mut params = NucleiParams::new(s, seed);
    params.d_min = Some(dmin * s);
    let t = Tessellation::try_random(d, &params)
        .map_err(|e| format!("{name} (s = {s}, seed {seed}, d_min = {dmin} s): {e}"))?;
    check_tessellation(name, &t);
    check_min_distance(name, &t, dmin * s);
    Ok(())
}

/// The corners of the property test's space, on every domain: the smallest and largest cell
/// size and minimum distance the random draws below range over (a draw reaches them only by
/// chance).
#[test]
fn every_domain_at_the_ends_of_the_size_and_distance_ranges() {
    for (name, d, _) in domains() {
        for s in [2.5, 6.0] {
            for dmin in [0.5, 0.8] {
                check_random(name, &d, s, 7, dmin).unwrap();
            }
        }
    }
}

proptest! {
    // Every case draws a seed, a cell size and a minimum distance, and checks them on every
    // one of the five domains (not one domain drawn at random: 12 cases of that left a domain
    // out with probability 5 (4/5)^12 ≈ 0.34).
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]
    #[test]
    fn random_sizes_and_seeds_on_every_domain(seed in 0u64..1_000_000, s in 2.5f64..6.0, dmin in 0.5f64..0.8) {
        for (name, d, _) in domains() {
            check_random(name, &d, s, seed, dmin).map_err(TestCaseError::fail)?;
        }
    }
}

/// The distance of the nearest interior nucleus to the square's edges (the boundary line of a
/// polygon is its edges: the boundary nuclei lie on them).
fn nearest_interior_to_edges(n: &Nuclei, half: f64) -> f64 {
    n.points
        .iter()
        .zip(&n.tags)
        .filter(|(_, t)| t.is_empty())
        .map(|(p, _)| (half - p.x.abs()).min(half - p.y.abs()))
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn boundary_margin_keeps_interior_nuclei_off_the_boundary_line_and_is_off_by_default() {
    let d = square(100.0);
    let with = |margin: f64, seed: u64| NucleiParams {
        boundary_margin: margin,
        ..NucleiParams::new(5.0, seed)
    };
    for seed in [1, 2, 3] {
        let plain = generate_nuclei(&d, &NucleiParams::new(5.0, seed)).unwrap();
        // Off by default: an explicit zero margin gives the same nuclei, bit for bit.
        assert_eq!(generate_nuclei(&d, &with(0.0, seed)).unwrap(), plain);
        // A margin of d_min / 2 = 2 mm does not bind: between boundary nuclei 5 mm apart the
        // exclusion discs (4 mm) and the edges' diametral discs already keep interior nuclei
        // sqrt(4² − 2.5²) = 3.12 mm or more from the line.
        let near = nearest_interior_to_edges(&plain, 50.0);
        assert!((3.12..4.0).contains(&near), "seed {seed}: {near}");
        assert_eq!(generate_nuclei(&d, &with(2.0, seed)).unwrap(), plain);
        // A margin of d_min = 4 mm does.
        let m = generate_nuclei(&d, &with(4.0, seed)).unwrap();
        assert_eq!(m.points.len(), plain.points.len(), "same N");
        assert!(nearest_interior_to_edges(&m, 50.0) >= 4.0, "seed {seed}");
        check_min_distance(
            "margin",
            &Tessellation::try_random(&d, &with(4.0, seed)).unwrap(),
            4.0,
        );
    }
    let e = generate_nuclei(&d, &with(-1.0, 1)).unwrap_err().to_string();
    assert!(e.contains("boundary_margin = -1"), "{e}");
}

#[test]
fn kept_facet_geometry_is_the_computed_one_bit_for_bit() {
    for (name, d, s) in domains() {
        let t = Tessellation::try_random(&d, &NucleiParams::new(s, 5)).unwrap();
        let computed: Vec<FacetGeometry> = (0..t.facets().len())
            .map(|f| t.facet_geometry(FacetId(f as u32)))
            .collect();
        t.keep_facet_geometry();
        for (f, g) in computed.iter().enumerate() {
            assert_eq!(*g, t.facet_geometry(FacetId(f as u32)), "{name}: facet {f}");
        }
    }
}
