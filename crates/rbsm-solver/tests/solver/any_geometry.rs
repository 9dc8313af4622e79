//! The FE patch test on the domains the geometry crate used to refuse (issue 40): a hole 1 mm
//! from the plate's edge, holes of 0.1 s, holes 0.05 s apart and from the edge, a 5° wedge, a
//! slit 0.2 s wide, an ellipse of aspect 20. An affine displacement on every boundary nucleus
//! must give the uniform stress at every CP of every FE kinematics, to 1e-10.

use rbsm_geometry::{
    CellId, Domain, Grading, Hole, NucleiParams, Outline, Point2, RefineShape, Refinement,
    SizeField, Tessellation, Vector2,
};
use rbsm_kinematics::{Component, FeAllman, FeCst, FeQuad4, Kinematics};
use rbsm_material::ElasticLaw;
use rbsm_solver::{BoundaryConditions, cp_states, solve};

fn p(x: f64, y: f64) -> Point2 {
    Point2::new(x, y)
}

fn plate(w: f64, holes: Vec<Hole>) -> Domain {
    Domain::try_new(
        Outline::Rectangle {
            min: p(0.0, 0.0),
            max: p(w, w),
        },
        holes,
    )
    .unwrap()
}

fn ellipse(c: Point2, a: f64, b: f64, angle: f64, n: usize) -> Hole {
    Hole::Polygon {
        vertices: (0..n)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / n as f64;
                let (x, y) = (a * t.cos(), b * t.sin());
                c + Vector2::new(
                    x * angle.cos() - y * angle.sin(),
                    x * angle.sin() + y * angle.cos(),
                )
            })
            .collect(),
    }
}

/// The hard domains at s = 3 mm.
fn domains() -> Vec<(&'static str, Domain)> {
    let s = 3.0;
    let wedge = 5f64.to_radians();
    vec![
        (
            "hole 1 mm from the edge",
            plate(
                60.0,
                vec![Hole::Circle {
                    centre: p(5.0, 30.0),
                    radius: 4.0,
                }],
            ),
        ),
        (
            "holes of 0.1 s, 0.05 s apart and from the edge",
            plate(
                40.0,
                vec![
                    Hole::Circle {
                        centre: p(20.0, 20.0),
                        radius: 0.1 * s,
                    },
                    Hole::Circle {
                        centre: p(20.0 + 0.1 * s + 0.05 * s + 2.0, 20.0),
                        radius: 2.0,
                    },
                    Hole::Circle {
                        centre: p(10.0, 40.0 - 0.05 * s - 3.0),
                        radius: 3.0,
                    },
                ],
            ),
        ),
        (
            "5° wedge",
            Domain::try_new(
                Outline::Polygon {
                    vertices: vec![
                        p(0.0, 0.0),
                        p(300.0, 0.0),
                        p(300.0 * wedge.cos(), 300.0 * wedge.sin()),
                    ],
                },
                vec![],
            )
            .unwrap(),
        ),
        (
            "L-panel with a slit 0.2 s wide",
            Domain::try_new(
                Outline::Polygon {
                    vertices: vec![
                        p(0.0, 0.0),
                        p(50.0, 0.0),
                        p(50.0, 25.0),
                        p(25.0, 25.0),
                        p(25.0, 50.0),
                        p(0.0, 50.0),
                    ],
                },
                vec![Hole::Polygon {
                    vertices: vec![
                        p(5.0, 10.0),
                        p(20.0, 13.0),
                        p(20.0 - 0.2 * s * 0.196, 13.0 + 0.2 * s * 0.981),
                        p(5.0 - 0.2 * s * 0.196, 10.0 + 0.2 * s * 0.981),
                    ],
                }],
            )
            .unwrap(),
        ),
        (
            "ellipse of aspect 20 near the edge",
            plate(40.0, vec![ellipse(p(20.0, 3.0), 10.0, 0.5, 0.05, 40)]),
        ),
    ]
}

/// The affine field's worst relative CP stress error of every FE kinematics on `t`.
fn patch_errors(t: &Tessellation) -> Vec<(&'static str, f64)> {
    let law = ElasticLaw::try_plane_stress(30_000.0, 0.2).unwrap();
    let b = [[1e-4, 2e-5], [-3e-5, -5e-5]];
    let (e, nu) = (law.e(), law.nu());
    let c = e / (1.0 - nu * nu);
    let want = [
        c * (b[0][0] + nu * b[1][1]),
        c * (b[1][1] + nu * b[0][0]),
        e / (2.0 * (1.0 + nu)) * (b[0][1] + b[1][0]),
    ];
    let norm = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let kinematics: [(&str, &dyn Kinematics); 3] = [
        ("fe-rbsm", &FeCst),
        ("fe-quad4", &FeQuad4),
        ("fe-allman", &FeAllman::default()),
    ];
    let boundary: Vec<CellId> = (0..t.cell_count() as u32)
        .map(CellId)
        .filter(|&c| t.is_boundary_cell(c))
        .collect();
    kinematics
        .iter()
        .map(|&(kname, k)| {
            let mut bcs = BoundaryConditions::new(k, t);
            for comp in [Component::U, Component::V] {
                bcs.fix_affine(t, &boundary, comp, [0.0; 2], b).unwrap();
            }
            let sol = solve(k, t, &law, &bcs).unwrap_or_else(|e| panic!("{kname}: {e}"));
            let cps = k.contact_points(t);
            let worst = cp_states(k, t, &law, &cps, &sol.q)
                .iter()
                .flat_map(|st| (0..3).map(move |m| (st.sigma_xy[m] - want[m]).abs()))
                .fold(0.0f64, f64::max)
                / norm;
            (kname, worst)
        })
        .collect()
}

/// A graded mesh: a 60 mm plate at s = 3 mm with a hole of radius 0.4 mm near its edge, refined
/// to 0.5 mm around the hole and graded to the local feature size.
#[test]
fn every_fe_kinematics_passes_the_patch_test_on_a_graded_mesh() {
    let d = plate(
        60.0,
        vec![
            Hole::Circle {
                centre: p(30.0, 30.0),
                radius: 0.4,
            },
            Hole::Circle {
                centre: p(3.0, 40.0),
                radius: 2.0,
            },
        ],
    );
    let refine = [Refinement {
        shape: RefineShape::Circle {
            centre: p(30.0, 30.0),
            radius: 3.0,
        },
        s: 0.5,
    }];
    let field = SizeField::try_new(&d, 3.0, &refine, Grading::Auto).unwrap();
    for seed in [1, 2] {
        let t = Tessellation::try_graded(&d, &NucleiParams::new(3.0, seed), &field).unwrap();
        for (kname, worst) in patch_errors(&t) {
            println!(
                "graded, seed {seed}, {kname}: {} cells, worst {worst:.1e}",
                t.cell_count()
            );
            assert!(worst <= 1e-10, "graded, seed {seed}, {kname}: {worst:e}");
        }
    }
}

#[test]
fn every_fe_kinematics_passes_the_patch_test_on_hard_domains() {
    for (name, d) in domains() {
        for seed in [1, 2] {
            let t = Tessellation::try_random(&d, &NucleiParams::new(3.0, seed))
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            for (kname, worst) in patch_errors(&t) {
                println!(
                    "{name}, seed {seed}, {kname}: {} cells, worst {worst:.1e}",
                    t.cell_count()
                );
                assert!(worst <= 1e-10, "{name}, seed {seed}, {kname}: {worst:e}");
            }
        }
    }
}
