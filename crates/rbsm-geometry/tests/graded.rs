//! Graded nuclei: the size field's Lipschitz bound, the variable-radius sampler's spacing,
//! determinism and its identity with the uniform sampler where $h$ is constant, and refinement
//! regions that refine.

use rand_core::{Rng, SeedableRng};
use rbsm_geometry::*;

fn p(x: f64, y: f64) -> Point2 {
    Point2::new(x, y)
}

/// A 100 mm plate with a hole of radius 2 mm near its edge and one of 6 mm in the middle.
fn plate() -> Domain {
    Domain::try_new(
        Outline::Rectangle {
            min: p(0.0, 0.0),
            max: p(100.0, 100.0),
        },
        vec![
            Hole::Circle {
                centre: p(10.0, 50.0),
                radius: 2.0,
            },
            Hole::Circle {
                centre: p(60.0, 40.0),
                radius: 6.0,
            },
        ],
    )
    .unwrap()
}

fn disc(s: f64) -> Refinement {
    Refinement {
        shape: RefineShape::Circle {
            centre: p(70.0, 75.0),
            radius: 12.0,
        },
        s,
    }
}

#[test]
fn a_uniform_field_gives_the_uniform_sampler_bit_for_bit() {
    let d = plate();
    for seed in [1, 7] {
        let params = NucleiParams::new(3.0, seed);
        let uniform = generate_nuclei(&d, &params).unwrap();
        // No refinement; a refinement coarser than s (it never binds); no grading.
        for refine in [vec![], vec![disc(3.0)], vec![disc(5.0)]] {
            let field = SizeField::try_new(&d, 3.0, &refine, Grading::None).unwrap();
            assert!(field.is_uniform());
            assert_eq!(generate_nuclei_sized(&d, &params, &field).unwrap(), uniform);
        }
    }
}

#[test]
fn graded_nuclei_are_deterministic_per_seed() {
    let d = plate();
    let field = SizeField::try_new(&d, 3.0, &[disc(1.0)], Grading::Auto).unwrap();
    let a = generate_nuclei_sized(&d, &NucleiParams::new(3.0, 5), &field).unwrap();
    let b = generate_nuclei_sized(&d, &NucleiParams::new(3.0, 5), &field).unwrap();
    let c = generate_nuclei_sized(&d, &NucleiParams::new(3.0, 6), &field).unwrap();
    assert_eq!(a, b);
    assert_ne!(a.points, c.points);
}

#[test]
fn the_size_field_is_lipschitz_and_within_its_bounds() {
    let d = plate();
    let refine = [
        disc(0.5),
        Refinement {
            shape: RefineShape::Band {
                part: "bottom".into(),
                width: 2.0,
            },
            s: 1.0,
        },
        Refinement {
            shape: RefineShape::Polygon {
                vertices: vec![p(20.0, 20.0), p(40.0, 25.0), p(30.0, 35.0)],
            },
            s: 0.8,
        },
        Refinement {
            shape: RefineShape::Rectangle {
                min: p(80.0, 10.0),
                max: p(90.0, 30.0),
            },
            s: 1.5,
        },
    ];
    let field = SizeField::try_new(&d, 3.0, &refine, Grading::Auto).unwrap();
    assert!(!field.is_uniform());
    let mut rng = NucleiRng::seed_from_u64(3);
    let mut u = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    let mut worst: f64 = 0.0;
    for _ in 0..200_000 {
        let x = p(-10.0 + 120.0 * u(), -10.0 + 120.0 * u());
        let y = x + Vector2::new(u() - 0.5, u() - 0.5) * (20.0 * u());
        let (hx, hy) = (field.h(x), field.h(y));
        assert!(hx <= 3.0 && hx >= field.h_min(), "h = {hx} at {x:?}");
        let r = (x - y).norm();
        if r > 0.0 {
            worst = worst.max((hx - hy).abs() / r);
        }
    }
    assert!(worst <= LIPSCHITZ * (1.0 + 1e-9), "slope {worst}");
    // Inside each region h is at most its s.
    assert!(field.h(p(70.0, 75.0)) <= 0.5);
    assert!(field.h(p(50.0, 1.0)) <= 1.0);
    assert!(field.h(p(30.0, 27.0)) <= 0.8);
    assert!(field.h(p(85.0, 20.0)) <= 1.5);
}

#[test]
fn nuclei_keep_the_variable_minimum_distance() {
    let d = plate();
    let field = SizeField::try_new(&d, 3.0, &[disc(0.75)], Grading::Auto).unwrap();
    let nuclei = generate_nuclei_sized(&d, &NucleiParams::new(3.0, 2), &field).unwrap();
    let n = nuclei.points.len();
    let h: Vec<f64> = nuclei.points.iter().map(|x| field.h(*x)).collect();
    let mut checked = 0;
    for i in 0..n {
        for j in i + 1..n {
            // Interior nuclei against every nucleus (boundary ones follow the boundary rule).
            if !(nuclei.tags[i].is_empty() || nuclei.tags[j].is_empty()) {
                continue;
            }
            let dist = (nuclei.points[i] - nuclei.points[j]).norm();
            let need = 0.8 * h[i].min(h[j]);
            assert!(dist >= need, "nuclei {i}, {j}: {dist} < {need}");
            checked += 1;
        }
    }
    assert!(checked > 100_000);
}

/// The nuclei inside and outside a disc of radius `r` at `c`.
fn count_in(points: &[Point2], c: Point2, r: f64) -> usize {
    points.iter().filter(|x| (*x - c).norm() < r).count()
}

#[test]
fn a_refinement_region_refines() {
    let d = Domain::try_rectangle(0.0, 0.0, 100.0, 100.0).unwrap();
    let params = NucleiParams::new(3.0, 4);
    let uniform = generate_nuclei(&d, &params).unwrap();
    let field = SizeField::try_new(&d, 3.0, &[disc(1.0)], Grading::None).unwrap();
    let graded = generate_nuclei_sized(&d, &params, &field).unwrap();
    let (c, r) = (p(70.0, 75.0), 11.0);
    let area = std::f64::consts::PI * r * r;
    let (n_u, n_g) = (
        count_in(&uniform.points, c, r),
        count_in(&graded.points, c, r),
    );
    // Mean cell area: s² = 9 mm² outside, s_i² = 1 mm² inside.
    eprintln!("inside: {n_u} uniform, {n_g} graded (area/1 mm² = {area:.0})");
    assert!((n_u as f64 - area / 9.0).abs() < 0.15 * area / 9.0);
    assert!((n_g as f64 - area).abs() < 0.15 * area, "{n_g} vs {area}");
    // Far from it, the same density as the uniform mesh.
    let far = p(20.0, 20.0);
    let (f_u, f_g) = (
        count_in(&uniform.points, far, 15.0),
        count_in(&graded.points, far, 15.0),
    );
    assert!(
        (f_u as f64 - f_g as f64).abs() < 0.1 * f_u as f64,
        "{f_u} vs {f_g}"
    );
}

#[test]
fn bad_refinements_are_refused_by_name() {
    let d = plate();
    let band = Refinement {
        shape: RefineShape::Band {
            part: "hole7".into(),
            width: 1.0,
        },
        s: 1.0,
    };
    assert_eq!(
        SizeField::try_new(&d, 3.0, &[band], Grading::None).unwrap_err(),
        GeometryError::UnknownRefinePart {
            refine: 0,
            part: "hole7".into()
        }
    );
    let e = SizeField::try_new(&d, 3.0, &[disc(-1.0)], Grading::None).unwrap_err();
    assert!(e.to_string().contains("refine[0] s"), "{e}");
    let field = SizeField::try_new(&d, 3.0, &[disc(1.0)], Grading::None).unwrap();
    assert!(matches!(
        generate_nuclei_sized(&d, &NucleiParams::new(2.0, 1), &field),
        Err(GeometryError::SizeFieldMismatch { .. })
    ));
}
