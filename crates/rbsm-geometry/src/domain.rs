//! Domains: an outer boundary (rectangle, disc, polygon) with circular or polygonal holes, and
//! their tagged boundary parts.
//!
//! Tags follow one scheme everywhere (case files, CSV, queries): a rectangle's edges are
//! `bottom`, `right`, `top`, `left` (counter-clockwise from the lower-left corner); a polygon's are
//! `edge0` … `edgeK`, counter-clockwise from its first vertex; a disc's circle is `rim`; hole `k`
//! is `hole{k}` as a whole and, if polygonal, `hole{k}.edge{m}` edge by edge (counter-clockwise
//! around the hole from its first vertex). A corner nucleus carries the tags of both its edges.

use crate::{GeometryError, PartId, Point2, check_finite, check_positive};

/// The outer boundary of a [`Domain`].
#[derive(Debug, Clone, PartialEq)]
pub enum Outline {
    /// An axis-aligned rectangle `[min.x, max.x] × [min.y, max.y]`.
    Rectangle {
        /// Lower-left corner (mm).
        min: Point2,
        /// Upper-right corner (mm).
        max: Point2,
    },
    /// A disc.
    Disc {
        /// Centre (mm).
        centre: Point2,
        /// Radius (mm).
        radius: f64,
    },
    /// A simple polygon, in either orientation (it is stored counter-clockwise, keeping the first
    /// vertex first).
    Polygon {
        /// Vertices (mm).
        vertices: Vec<Point2>,
    },
}

/// A hole of a [`Domain`].
#[derive(Debug, Clone, PartialEq)]
pub enum Hole {
    /// A circular hole.
    Circle {
        /// Centre (mm).
        centre: Point2,
        /// Radius (mm).
        radius: f64,
    },
    /// A polygonal hole, in either orientation.
    Polygon {
        /// Vertices (mm).
        vertices: Vec<Point2>,
    },
}

/// What a boundary part is, geometrically.
#[derive(Debug, Clone, PartialEq)]
pub enum PartKind {
    /// A straight edge from `a` to `b` (counter-clockwise around its own shape).
    Segment {
        /// Start (mm).
        a: Point2,
        /// End (mm).
        b: Point2,
    },
    /// A whole circle (a disc's rim or a circular hole).
    Circle {
        /// Centre (mm).
        centre: Point2,
        /// Radius (mm).
        radius: f64,
    },
    /// A whole polygonal hole (the union of its edges).
    PolygonHole {
        /// Hole index.
        hole: usize,
    },
}

/// A tagged part of the boundary.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundaryPart {
    /// Its tag (`bottom`, `edge2`, `rim`, `hole0`, `hole1.edge3`, …).
    pub name: String,
    /// Its geometry.
    pub kind: PartKind,
    /// The boundary component it belongs to (0 = outer boundary, 1 + k = hole k).
    pub component: usize,
}

/// The shape of one closed boundary component (stored counter-clockwise around the shape).
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Shape {
    Polygon {
        vertices: Vec<Point2>,
        /// Part of each edge `k` (from vertex k to k + 1).
        edge_parts: Vec<PartId>,
    },
    Circle {
        centre: Point2,
        radius: f64,
        part: PartId,
    },
}

/// One closed boundary component: the outer boundary or a hole.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Component {
    pub name: String,
    pub shape: Shape,
    pub is_hole: bool,
    /// The `hole{k}` part of a polygonal hole (circles are their own part).
    pub whole: Option<PartId>,
}

/// A 2D body: an outer boundary and its holes, validated.
#[derive(Debug, Clone, PartialEq)]
pub struct Domain {
    outer: Outline,
    holes: Vec<Hole>,
    pub(crate) components: Vec<Component>,
    parts: Vec<BoundaryPart>,
}

impl Domain {
    /// Validates and builds a domain.
    ///
    /// # Errors
    /// Non-finite coordinates, non-positive sizes, degenerate or self-intersecting polygons, holes
    /// not strictly inside the outer boundary, overlapping or touching holes.
    pub fn try_new(outer: Outline, holes: Vec<Hole>) -> Result<Self, GeometryError> {
        let mut parts = Vec::new();
        let mut components = Vec::new();
        let add = |parts: &mut Vec<BoundaryPart>, name: String, kind: PartKind, component| {
            parts.push(BoundaryPart {
                name,
                kind,
                component,
            });
            PartId((parts.len() - 1) as u16)
        };
        // Outer boundary.
        let outer_shape = match &outer {
            Outline::Rectangle { min, max } => {
                for (w, v) in [("min", min), ("max", max)] {
                    check_finite(|| format!("rectangle {w}.x"), v.x)?;
                    check_finite(|| format!("rectangle {w}.y"), v.y)?;
                }
                check_positive(|| "rectangle width".into(), max.x - min.x)?;
                check_positive(|| "rectangle height".into(), max.y - min.y)?;
                let v = vec![
                    *min,
                    Point2::new(max.x, min.y),
                    *max,
                    Point2::new(min.x, max.y),
                ];
                let names = ["bottom", "right", "top", "left"];
                let edge_parts = (0..4)
                    .map(|k| {
                        add(
                            &mut parts,
                            names[k].into(),
                            PartKind::Segment {
                                a: v[k],
                                b: v[(k + 1) % 4],
                            },
                            0,
                        )
                    })
                    .collect();
                Shape::Polygon {
                    vertices: v,
                    edge_parts,
                }
            }
            Outline::Disc { centre, radius } => {
                check_finite(|| "disc centre x".into(), centre.x)?;
                check_finite(|| "disc centre y".into(), centre.y)?;
                check_positive(|| "disc radius".into(), *radius)?;
                let part = add(
                    &mut parts,
                    "rim".into(),
                    PartKind::Circle {
                        centre: *centre,
                        radius: *radius,
                    },
                    0,
                );
                Shape::Circle {
                    centre: *centre,
                    radius: *radius,
                    part,
                }
            }
            Outline::Polygon { vertices } => {
                let v = normalised_polygon("the outer polygon", vertices)?;
                let edge_parts = (0..v.len())
                    .map(|k| {
                        add(
                            &mut parts,
                            format!("edge{k}"),
                            PartKind::Segment {
                                a: v[k],
                                b: v[(k + 1) % v.len()],
                            },
                            0,
                        )
                    })
                    .collect();
                Shape::Polygon {
                    vertices: v,
                    edge_parts,
                }
            }
        };
        components.push(Component {
            name: "outer boundary".into(),
            shape: outer_shape,
            is_hole: false,
            whole: None,
        });
        // Holes.
        for (k, hole) in holes.iter().enumerate() {
            let c = 1 + k;
            let (shape, whole) = match hole {
                Hole::Circle { centre, radius } => {
                    check_finite(|| format!("hole{k} centre x"), centre.x)?;
                    check_finite(|| format!("hole{k} centre y"), centre.y)?;
                    check_positive(|| format!("hole{k} radius"), *radius)?;
                    let part = add(
                        &mut parts,
                        format!("hole{k}"),
                        PartKind::Circle {
                            centre: *centre,
                            radius: *radius,
                        },
                        c,
                    );
                    (
                        Shape::Circle {
                            centre: *centre,
                            radius: *radius,
                            part,
                        },
                        None,
                    )
                }
                Hole::Polygon { vertices } => {
                    let v = normalised_polygon(&format!("hole{k}"), vertices)?;
                    let whole = add(
                        &mut parts,
                        format!("hole{k}"),
                        PartKind::PolygonHole { hole: k },
                        c,
                    );
                    let edge_parts = (0..v.len())
                        .map(|m| {
                            add(
                                &mut parts,
                                format!("hole{k}.edge{m}"),
                                PartKind::Segment {
                                    a: v[m],
                                    b: v[(m + 1) % v.len()],
                                },
                                c,
                            )
                        })
                        .collect();
                    (
                        Shape::Polygon {
                            vertices: v,
                            edge_parts,
                        },
                        Some(whole),
                    )
                }
            };
            components.push(Component {
                name: format!("hole{k}"),
                shape,
                is_hole: true,
                whole,
            });
        }
        if parts.len() >= u16::MAX as usize {
            return Err(GeometryError::DegeneratePolygon {
                polygon: "the domain".into(),
                why: format!(
                    "{} boundary parts; at most {} are supported",
                    parts.len(),
                    u16::MAX - 1
                ),
            });
        }
        // Coordinates so large that an area or an extent overflows (a radius of 1e200, a vertex
        // at f64::MAX) are as unusable as NaN: every later length and area would be infinite.
        for (k, c) in components.iter().enumerate() {
            let (area, extent) = match &c.shape {
                Shape::Polygon { vertices, .. } => {
                    let (lo, hi) = bbox(vertices);
                    (polygon_area(vertices), (hi - lo).norm())
                }
                Shape::Circle { radius, .. } => {
                    (std::f64::consts::PI * radius * radius, 2.0 * radius)
                }
            };
            let what = if k == 0 {
                "the outer boundary".to_owned()
            } else {
                format!("hole{}", k - 1)
            };
            check_finite(
                || format!("the area of {what} (coordinates too large)"),
                area,
            )?;
            check_finite(
                || format!("the extent of {what} (coordinates too large)"),
                extent,
            )?;
        }
        // Holes strictly inside the outer boundary, and apart from each other.
        for k in 1..components.len() {
            if !strictly_inside(&components[k].shape, &components[0].shape) {
                return Err(GeometryError::HoleOutside { hole: k - 1 });
            }
            for m in 1..k {
                if shapes_overlap(&components[k].shape, &components[m].shape) {
                    return Err(GeometryError::HolesOverlap { a: m - 1, b: k - 1 });
                }
            }
        }
        Ok(Self {
            outer,
            holes,
            components,
            parts,
        })
    }

    /// The rectangle `[x0, x1] × [y0, y1]` without holes.
    ///
    /// # Errors
    /// As [`Domain::try_new`].
    pub fn try_rectangle(x0: f64, y0: f64, x1: f64, y1: f64) -> Result<Self, GeometryError> {
        Self::try_new(
            Outline::Rectangle {
                min: Point2::new(x0, y0),
                max: Point2::new(x1, y1),
            },
            vec![],
        )
    }

    /// The disc of the given centre and radius without holes.
    ///
    /// # Errors
    /// As [`Domain::try_new`].
    pub fn try_disc(centre: Point2, radius: f64) -> Result<Self, GeometryError> {
        Self::try_new(Outline::Disc { centre, radius }, vec![])
    }

    /// The outer boundary as given.
    pub fn outer(&self) -> &Outline {
        &self.outer
    }

    /// The holes as given.
    pub fn holes(&self) -> &[Hole] {
        &self.holes
    }

    /// All tagged boundary parts; `PartId(k)` is `parts()[k]`.
    pub fn parts(&self) -> &[BoundaryPart] {
        &self.parts
    }

    /// The part with this tag.
    pub fn part_id(&self, name: &str) -> Option<PartId> {
        self.parts
            .iter()
            .position(|p| p.name == name)
            .map(|k| PartId(k as u16))
    }

    /// The part's record.
    ///
    /// # Panics
    /// If `id` is not a part of this domain.
    pub fn part(&self, id: PartId) -> &BoundaryPart {
        &self.parts[id.index()]
    }

    /// The exact area of the domain (circles as circles), mm².
    pub fn area(&self) -> f64 {
        let area = |s: &Shape| match s {
            Shape::Polygon { vertices, .. } => polygon_area(vertices),
            Shape::Circle { radius, .. } => std::f64::consts::PI * radius * radius,
        };
        let outer = area(&self.components[0].shape);
        outer
            - self.components[1..]
                .iter()
                .map(|c| area(&c.shape))
                .sum::<f64>()
    }

    /// The smallest axis-aligned box holding the domain: `(min, max)`.
    pub fn bounding_box(&self) -> (Point2, Point2) {
        match &self.components[0].shape {
            Shape::Polygon { vertices, .. } => bbox(vertices),
            Shape::Circle { centre, radius, .. } => (
                Point2::new(centre.x - radius, centre.y - radius),
                Point2::new(centre.x + radius, centre.y + radius),
            ),
        }
    }

    /// Distance from `p` to the boundary part `id` (mm).
    ///
    /// # Panics
    /// If `id` is not a part of this domain.
    pub fn distance_to_part(&self, id: PartId, p: Point2) -> f64 {
        match &self.parts[id.index()].kind {
            PartKind::Segment { a, b } => distance_to_segment(p, *a, *b),
            PartKind::Circle { centre, radius } => ((p - centre).norm() - radius).abs(),
            PartKind::PolygonHole { hole } => match &self.components[1 + hole].shape {
                Shape::Polygon { vertices, .. } => distance_to_polygon(p, vertices),
                Shape::Circle { .. } => unreachable!("a polygon hole has a polygon shape"),
            },
        }
    }

    /// The tags of each point: the parts it lies on within `tol` mm (corners get both edges, and
    /// a polygonal hole's nuclei also get the whole `hole{k}` tag). Use it to tag users' own
    /// nuclei, or rotated copies, for [`crate::Tessellation::try_from_nuclei`].
    pub fn tag_points(&self, points: &[Point2], tol: f64) -> Vec<Vec<PartId>> {
        points
            .iter()
            .map(|&p| {
                (0..self.parts.len())
                    .map(|k| PartId(k as u16))
                    .filter(|&id| self.distance_to_part(id, p) <= tol)
                    .collect()
            })
            .collect()
    }

    /// A copy rotated by `angle` (radians, counter-clockwise about the origin) and then translated
    /// by `shift`. Rectangles become polygons (with the same edge order, so `bottom`… become
    /// `edge0`…); everything else keeps its tags.
    ///
    /// # Errors
    /// As [`Domain::try_new`] (only if the input was at the edge of validity).
    pub fn transformed(&self, angle: f64, shift: crate::Vector2) -> Result<Self, GeometryError> {
        let (s, c) = angle.sin_cos();
        let f = |p: &Point2| Point2::new(c * p.x - s * p.y + shift.x, s * p.x + c * p.y + shift.y);
        let outer = match &self.outer {
            Outline::Rectangle { .. } | Outline::Polygon { .. } => {
                let Shape::Polygon { vertices, .. } = &self.components[0].shape else {
                    unreachable!("rectangles and polygons have polygon shapes")
                };
                Outline::Polygon {
                    vertices: vertices.iter().map(f).collect(),
                }
            }
            Outline::Disc { centre, radius } => Outline::Disc {
                centre: f(centre),
                radius: *radius,
            },
        };
        let holes = self
            .holes
            .iter()
            .map(|h| match h {
                Hole::Circle { centre, radius } => Hole::Circle {
                    centre: f(centre),
                    radius: *radius,
                },
                Hole::Polygon { vertices } => Hole::Polygon {
                    vertices: vertices.iter().map(f).collect(),
                },
            })
            .collect();
        Self::try_new(outer, holes)
    }
}

/// Checks a polygon and returns it counter-clockwise, first vertex first.
fn normalised_polygon(name: &str, vertices: &[Point2]) -> Result<Vec<Point2>, GeometryError> {
    for (k, v) in vertices.iter().enumerate() {
        check_finite(|| format!("{name} vertex {k} x"), v.x)?;
        check_finite(|| format!("{name} vertex {k} y"), v.y)?;
    }
    if vertices.len() < 3 {
        return Err(GeometryError::DegeneratePolygon {
            polygon: name.into(),
            why: format!("{} vertices, at least 3 are needed", vertices.len()),
        });
    }
    let n = vertices.len();
    for k in 0..n {
        let (a, b) = (vertices[k], vertices[(k + 1) % n]);
        if (b - a).norm() == 0.0 {
            return Err(GeometryError::DegeneratePolygon {
                polygon: name.into(),
                why: format!("vertices {k} and {} coincide", (k + 1) % n),
            });
        }
    }
    for i in 0..n {
        for j in i + 1..n {
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            if adjacent {
                continue;
            }
            if segments_intersect(
                vertices[i],
                vertices[(i + 1) % n],
                vertices[j],
                vertices[(j + 1) % n],
            ) {
                return Err(GeometryError::SelfIntersecting {
                    polygon: name.into(),
                    edge_a: i,
                    edge_b: j,
                });
            }
        }
    }
    let area = polygon_area(vertices);
    let (lo, hi) = bbox(vertices);
    let scale = (hi - lo).norm();
    // Finite vertices can still overflow the area or the extent (a vertex at f64::MAX).
    check_finite(
        || format!("the area of {name} (coordinates too large)"),
        area,
    )?;
    check_finite(
        || format!("the extent of {name} (coordinates too large)"),
        scale,
    )?;
    if area.abs() <= 1e-12 * scale * scale {
        return Err(GeometryError::DegeneratePolygon {
            polygon: name.into(),
            why: "zero area".into(),
        });
    }
    let mut v = vertices.to_vec();
    if area < 0.0 {
        v[1..].reverse();
    }
    Ok(v)
}

/// Signed area (positive counter-clockwise).
pub(crate) fn polygon_area(v: &[Point2]) -> f64 {
    let n = v.len();
    let o = v[0];
    let mut a = 0.0;
    for k in 1..n - 1 {
        a += (v[k] - o).perp(&(v[k + 1] - o));
    }
    0.5 * a
}

pub(crate) fn bbox(v: &[Point2]) -> (Point2, Point2) {
    let mut lo = v[0];
    let mut hi = v[0];
    for p in v {
        lo = Point2::new(lo.x.min(p.x), lo.y.min(p.y));
        hi = Point2::new(hi.x.max(p.x), hi.y.max(p.y));
    }
    (lo, hi)
}

/// Whether `p` is inside the polygon (crossing number; boundary points are either).
pub(crate) fn point_in_polygon(p: Point2, v: &[Point2]) -> bool {
    let n = v.len();
    let mut inside = false;
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (v[i], v[j]);
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
            if p.x < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

pub(crate) fn distance_to_segment(p: Point2, a: Point2, b: Point2) -> f64 {
    let d = b - a;
    let t = ((p - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
    (p - (a + t * d)).norm()
}

pub(crate) fn distance_to_polygon(p: Point2, v: &[Point2]) -> f64 {
    let n = v.len();
    (0..n)
        .map(|k| distance_to_segment(p, v[k], v[(k + 1) % n]))
        .fold(f64::INFINITY, f64::min)
}

fn orient(a: Point2, b: Point2, c: Point2) -> f64 {
    (b - a).perp(&(c - a))
}

/// Whether the closed segments `pq` and `rs` intersect (touching counts).
pub(crate) fn segments_intersect(p: Point2, q: Point2, r: Point2, s: Point2) -> bool {
    let d1 = orient(r, s, p);
    let d2 = orient(r, s, q);
    let d3 = orient(p, q, r);
    let d4 = orient(p, q, s);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    let on = |a: Point2, b: Point2, c: Point2, d: f64| {
        d == 0.0
            && c.x >= a.x.min(b.x)
            && c.x <= a.x.max(b.x)
            && c.y >= a.y.min(b.y)
            && c.y <= a.y.max(b.y)
    };
    on(r, s, p, d1) || on(r, s, q, d2) || on(p, q, r, d3) || on(p, q, s, d4)
}

fn polygon_edges(v: &[Point2]) -> impl Iterator<Item = (Point2, Point2)> + '_ {
    (0..v.len()).map(move |k| (v[k], v[(k + 1) % v.len()]))
}

/// Whether shape `inner` lies strictly inside shape `outer`.
fn strictly_inside(inner: &Shape, outer: &Shape) -> bool {
    match (inner, outer) {
        (Shape::Circle { centre, radius, .. }, Shape::Polygon { vertices, .. }) => {
            point_in_polygon(*centre, vertices) && distance_to_polygon(*centre, vertices) > *radius
        }
        (
            Shape::Circle { centre, radius, .. },
            Shape::Circle {
                centre: c0,
                radius: r0,
                ..
            },
        ) => (centre - c0).norm() + radius < *r0,
        (Shape::Polygon { vertices, .. }, Shape::Circle { centre, radius, .. }) => {
            vertices.iter().all(|v| (v - centre).norm() < *radius)
        }
        (Shape::Polygon { vertices: h, .. }, Shape::Polygon { vertices: o, .. }) => {
            h.iter().all(|v| point_in_polygon(*v, o))
                && !polygon_edges(h)
                    .any(|(a, b)| polygon_edges(o).any(|(c, d)| segments_intersect(a, b, c, d)))
        }
    }
}

/// Whether two hole shapes overlap or touch.
fn shapes_overlap(a: &Shape, b: &Shape) -> bool {
    match (a, b) {
        (
            Shape::Circle {
                centre: c1,
                radius: r1,
                ..
            },
            Shape::Circle {
                centre: c2,
                radius: r2,
                ..
            },
        ) => (c1 - c2).norm() <= r1 + r2,
        (Shape::Circle { centre, radius, .. }, Shape::Polygon { vertices, .. })
        | (Shape::Polygon { vertices, .. }, Shape::Circle { centre, radius, .. }) => {
            point_in_polygon(*centre, vertices) || distance_to_polygon(*centre, vertices) <= *radius
        }
        (Shape::Polygon { vertices: p, .. }, Shape::Polygon { vertices: q, .. }) => {
            polygon_edges(p)
                .any(|(a, b)| polygon_edges(q).any(|(c, d)| segments_intersect(a, b, c, d)))
                || point_in_polygon(p[0], q)
                || point_in_polygon(q[0], p)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64) -> Point2 {
        Point2::new(x, y)
    }

    #[test]
    fn rectangle_parts_are_counter_clockwise() {
        let d = Domain::try_rectangle(-1.0, -2.0, 1.0, 2.0).unwrap();
        let names: Vec<_> = d.parts().iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["bottom", "right", "top", "left"]);
        assert!((d.area() - 8.0).abs() < 1e-15);
        assert_eq!(d.part_id("top"), Some(PartId(2)));
        assert!(d.distance_to_part(PartId(0), p(0.0, -2.0)) == 0.0);
    }

    #[test]
    fn clockwise_polygon_is_reordered_keeping_its_first_vertex() {
        let cw = vec![p(0.0, 0.0), p(0.0, 1.0), p(1.0, 1.0), p(1.0, 0.0)];
        let d = Domain::try_new(Outline::Polygon { vertices: cw }, vec![]).unwrap();
        match &d.parts()[0].kind {
            PartKind::Segment { a, b } => assert_eq!((*a, *b), (p(0.0, 0.0), p(1.0, 0.0))),
            k => panic!("{k:?}"),
        }
    }

    #[test]
    fn holes_are_tagged_and_validated() {
        let outer = Outline::Rectangle {
            min: p(-10.0, -10.0),
            max: p(10.0, 10.0),
        };
        let holes = vec![
            Hole::Circle {
                centre: p(-5.0, 0.0),
                radius: 2.0,
            },
            Hole::Polygon {
                vertices: vec![p(3.0, -1.0), p(6.0, -1.0), p(6.0, 1.0), p(3.0, 1.0)],
            },
        ];
        let d = Domain::try_new(outer.clone(), holes).unwrap();
        assert!(d.part_id("hole0").is_some());
        assert!(d.part_id("hole1").is_some());
        assert!(d.part_id("hole1.edge3").is_some());
        let a = 400.0 - std::f64::consts::PI * 4.0 - 6.0;
        assert!((d.area() - a).abs() < 1e-12);

        let err = Domain::try_new(
            outer.clone(),
            vec![Hole::Circle {
                centre: p(9.0, 0.0),
                radius: 2.0,
            }],
        )
        .unwrap_err();
        assert_eq!(err, GeometryError::HoleOutside { hole: 0 });
        let err = Domain::try_new(
            outer.clone(),
            vec![
                Hole::Circle {
                    centre: p(0.0, 0.0),
                    radius: 2.0,
                },
                Hole::Circle {
                    centre: p(3.0, 0.0),
                    radius: 1.5,
                },
            ],
        )
        .unwrap_err();
        assert_eq!(err, GeometryError::HolesOverlap { a: 0, b: 1 });
        let err = Domain::try_new(
            outer,
            vec![
                Hole::Circle {
                    centre: p(0.0, 0.0),
                    radius: 1.0,
                },
                Hole::Polygon {
                    vertices: vec![p(-3.0, -3.0), p(3.0, -3.0), p(3.0, 3.0), p(-3.0, 3.0)],
                },
            ],
        )
        .unwrap_err();
        assert_eq!(err, GeometryError::HolesOverlap { a: 0, b: 1 });
    }

    #[test]
    fn bad_shapes_are_rejected() {
        let bow = vec![p(0.0, 0.0), p(1.0, 1.0), p(1.0, 0.0), p(0.0, 1.0)];
        assert!(matches!(
            Domain::try_new(Outline::Polygon { vertices: bow }, vec![]),
            Err(GeometryError::SelfIntersecting { .. })
        ));
        assert!(matches!(
            Domain::try_new(
                Outline::Polygon {
                    vertices: vec![p(0.0, 0.0), p(1.0, 0.0)]
                },
                vec![]
            ),
            Err(GeometryError::DegeneratePolygon { .. })
        ));
        assert!(matches!(
            Domain::try_new(
                Outline::Polygon {
                    vertices: vec![p(0.0, 0.0), p(1.0, 0.0), p(2.0, 0.0)]
                },
                vec![]
            ),
            Err(GeometryError::DegeneratePolygon { .. })
        ));
        assert!(matches!(
            Domain::try_rectangle(0.0, 0.0, -1.0, 1.0),
            Err(GeometryError::NonPositive { .. })
        ));
        assert!(matches!(
            Domain::try_rectangle(0.0, f64::NAN, 1.0, 1.0),
            Err(GeometryError::NonFinite { .. })
        ));
        assert!(matches!(
            Domain::try_disc(p(0.0, 0.0), 0.0),
            Err(GeometryError::NonPositive { .. })
        ));
        assert!(matches!(
            Domain::try_disc(p(f64::INFINITY, 0.0), 1.0),
            Err(GeometryError::NonFinite { .. })
        ));
        // Finite coordinates whose area or extent overflows (found by the CLI's fuzzing).
        assert!(matches!(
            Domain::try_disc(p(0.0, 0.0), 1e300),
            Err(GeometryError::NonFinite { .. })
        ));
        let e = Domain::try_new(
            Outline::Polygon {
                vertices: vec![p(0.0, 0.0), p(f64::MAX, 0.0), p(0.0, 1.0)],
            },
            vec![],
        )
        .unwrap_err();
        assert!(
            e.to_string()
                .contains("of the outer polygon (coordinates too large)"),
            "{e}"
        );
        let e = Domain::try_new(
            Outline::Rectangle {
                min: p(-1e300, -1e300),
                max: p(1e300, 1e300),
            },
            vec![],
        )
        .unwrap_err();
        assert!(matches!(e, GeometryError::NonFinite { .. }), "{e}");
    }
}
