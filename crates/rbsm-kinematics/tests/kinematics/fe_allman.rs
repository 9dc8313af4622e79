//! Allman's triangle (`fe-allman`): the displacement field is the one the docs state (mid-side
//! values, conformity across edges), the strain operator is its gradient, the three-point rule
//! integrates the element energy exactly, and the drilling penalty is what removes the spurious
//! equal-rotation mode (without it the stiffness has four zero eigenvalues, with it three).
//!
//! The measurements are printed: `cargo test -p rbsm-kinematics --test kinematics fe_allman:: -- --nocapture`.

use rbsm_geometry::{Domain, NucleiParams, Point2, Tessellation, TriId, Vector2};
use rbsm_kinematics::fe_allman::AllmanTriangle;
use rbsm_kinematics::{FeAllman, conformance};
use rbsm_material::ElasticLaw;

fn law() -> ElasticLaw {
    ElasticLaw::try_plane_stress(30_000.0, 0.2).unwrap()
}

/// An irregular mesh (d_min = 0.5 s: many obtuse triangles).
fn mesh() -> Tessellation {
    let d = Domain::try_rectangle(-25.0, -25.0, 25.0, 25.0).unwrap();
    let p = NucleiParams {
        s: 4.0,
        d_min: Some(0.5 * 4.0),
        seed: 3,
        boundary_margin: 0.0,
    };
    Tessellation::try_random(&d, &p).unwrap()
}

/// Every triangle, Allman's element on all three edges.
fn elements(t: &Tessellation) -> impl Iterator<Item = AllmanTriangle> + '_ {
    (0..t.triangles().len()).map(|e| AllmanTriangle::new(t, TriId(e as u32)))
}

fn random_dofs(seed: u64) -> [f64; 9] {
    let v = conformance::pseudo_random_vector(9, seed);
    std::array::from_fn(|k| v[k])
}

#[test]
fn mid_side_displacement_is_allmans() {
    let t = mesh();
    let mut worst = 0.0f64;
    for (n, e) in elements(&t).enumerate() {
        let ue = random_dofs(n as u64);
        for (i, j) in [(0, 1), (1, 2), (2, 0)] {
            let (xi, xj) = (e.x[i], e.x[j]);
            let d = xj - xi;
            let l = d.norm();
            // Outward normal of a counter-clockwise edge: to the right of i → j.
            let nu = Vector2::new(d.y, -d.x) / l;
            let ui = Vector2::new(ue[3 * i], ue[3 * i + 1]);
            let uj = Vector2::new(ue[3 * j], ue[3 * j + 1]);
            let expected = 0.5 * (ui + uj) + l / 8.0 * (ue[3 * j + 2] - ue[3 * i + 2]) * nu;
            let got = e.displacement_at(xi + 0.5 * d, &ue);
            worst = worst.max((got - expected).norm());
            // And the vertices interpolate.
            worst = worst.max((e.displacement_at(xi, &ue) - ui).norm());
        }
    }
    println!("mid-side and vertex values: worst error {worst:.2e}");
    assert!(worst < 1e-13, "{worst:e}");
}

#[test]
fn strain_and_rotation_rows_are_the_gradient_of_the_field() {
    let t = mesh();
    let h = 1e-4;
    let mut worst = 0.0f64;
    for (n, e) in elements(&t).enumerate().step_by(7) {
        let ue = random_dofs(1000 + n as u64);
        let c = Point2::from((e.x[0].coords + e.x[1].coords + e.x[2].coords) / 3.0);
        // Inside and (obtuse-triangle CPs lie there) outside the triangle.
        for p in [c, e.x[0] + 0.7 * (e.x[1] - e.x[0]), c + 1.5 * (c - e.x[2])] {
            let g = |dx: Vector2| {
                (e.displacement_at(p + h * dx, &ue) - e.displacement_at(p - h * dx, &ue))
                    / (2.0 * h)
            };
            let (dux, duy) = (g(Vector2::x()), g(Vector2::y()));
            let fd = [dux.x, duy.y, duy.x + dux.y, 0.5 * (dux.y - duy.x)];
            let (b, rot) = e.b_and_rotation(e.barycentric(p));
            let dot = |row: &[f64; 9]| row.iter().zip(&ue).map(|(a, b)| a * b).sum::<f64>();
            let op = [dot(&b[0]), dot(&b[1]), dot(&b[2]), dot(&rot)];
            let scale = fd.iter().fold(1e-12f64, |m, v| m.max(v.abs()));
            for k in 0..4 {
                worst = worst.max((op[k] - fd[k]).abs() / scale);
            }
        }
    }
    println!("B and rotation row against finite differences: worst relative {worst:.2e}");
    assert!(worst < 1e-7, "{worst:e}");
}

#[test]
fn the_field_is_continuous_across_every_edge() {
    let t = mesh();
    let q = conformance::pseudo_random_vector(3 * t.cell_count(), 11);
    // For each interior Delaunay edge: the point 0.3 along it, seen from both triangles.
    let mut seen = std::collections::BTreeMap::new();
    let mut worst = 0.0f64;
    let mut shared = 0;
    for e in elements(&t) {
        let ue = e.local_dofs(&q);
        for (i, j) in [(0, 1), (1, 2), (2, 0)] {
            let (a, b) = (e.cells[i].min(e.cells[j]), e.cells[i].max(e.cells[j]));
            let (xa, xb) = (t.nucleus(a), t.nucleus(b));
            let u = e.displacement_at(xa + 0.3 * (xb - xa), &ue);
            if let Some(other) = seen.insert((a, b), u) {
                worst = worst.max((u - other).norm());
                shared += 1;
            }
        }
    }
    println!("{shared} interior edges: worst displacement jump {worst:.2e}");
    assert!(shared > 100);
    assert!(worst < 1e-13, "{worst:e}");
}

#[test]
fn the_mid_side_rule_integrates_the_element_energy_exactly() {
    // Against the interior three-point rule (also exact for quadratics): L = (2/3, 1/6, 1/6).
    let (t, law) = (mesh(), law());
    let d = law.d_matrix();
    let mut worst = 0.0f64;
    for e in elements(&t) {
        let k = e.stiffness(&law, 0.0);
        let mut k2 = [0.0; 81];
        for m in 0..3 {
            let mut l = [1.0 / 6.0; 3];
            l[m] = 2.0 / 3.0;
            let (b, _) = e.b_and_rotation(l);
            for r in 0..9 {
                for c in 0..9 {
                    let mut s = 0.0;
                    for p in 0..3 {
                        for q in 0..3 {
                            s += b[p][r] * d[p][q] * b[q][c];
                        }
                    }
                    k2[9 * r + c] += law.thickness() * e.area / 3.0 * s;
                }
            }
        }
        let kmax = k.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (a, b) in k.iter().zip(&k2) {
            worst = worst.max((a - b).abs() / kmax);
        }
    }
    println!("mid-side vs interior rule: worst relative {worst:.2e}");
    assert!(worst < 1e-12, "{worst:e}");
}

/// Cells none of whose Delaunay edges is interior (a corner nucleus with a single triangle):
/// with straight boundary edges their rotation enters no displacement field.
fn cells_without_interior_edges(t: &Tessellation) -> usize {
    let mut interior = vec![false; t.cell_count()];
    for (tri, nb) in t.triangles().iter().zip(t.neighbours()) {
        for k in 0..3 {
            if !nb[k].is_none() {
                interior[tri.nodes[(k + 1) % 3].index()] = true;
                interior[tri.nodes[(k + 2) % 3].index()] = true;
            }
        }
    }
    interior.iter().filter(|&&i| !i).count()
}

#[test]
fn the_drilling_penalty_removes_the_spurious_rotation_modes() {
    let (t, law) = (conformance::suite_tessellation(), law());
    let zero_eigenvalues = |k: &FeAllman| {
        let kd = conformance::dense_stiffness(k, &t, &law);
        let ev = kd.symmetric_eigenvalues();
        let vmax = ev.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let zero = ev.iter().filter(|x| x.abs() <= 1e-10 * vmax).count();
        (zero, kd)
    };
    let corners = cells_without_interior_edges(&t);
    let bare = |bend_boundary| FeAllman {
        drill_factor: 0.0,
        bend_boundary,
    };
    let (zero_bent, k_bent) = zero_eigenvalues(&bare(true));
    let (zero_straight, _) = zero_eigenvalues(&bare(false));
    let (zero, k) = zero_eigenvalues(&FeAllman::default());
    // The spurious mode of Allman's element: u = v = 0, θ = 1 everywhere.
    let n = t.cell_count();
    let mode = nalgebra::DVector::from_fn(3 * n, |i, _| if i % 3 == 2 { 1.0 } else { 0.0 });
    let energy = |k: &nalgebra::DMatrix<f64>| (mode.transpose() * k * &mode)[(0, 0)];
    let expected = law.mu() * law.thickness() * t.area();
    println!(
        "no penalty: {zero_bent} zero eigenvalues with Allman's element on every edge, \
         {zero_straight} with straight boundary edges ({corners} cells without an interior edge); \
         energy of the equal-rotation mode {:.1e}. Penalty β = 1: {zero} zero eigenvalues, \
         energy of the mode {:.4e} = γ t Σ A_e = {expected:.4e}",
        energy(&k_bent),
        energy(&k)
    );
    // Rigid modes + the equal-rotation mode; with straight boundary edges also the rotation of
    // every cell that has no interior edge.
    assert_eq!(zero_bent, 4);
    assert_eq!(zero_straight, 4 + corners);
    assert!(energy(&k_bent).abs() < 1e-9 * k_bent.amax());
    assert_eq!(zero, 3);
    // The mode's energy is exactly the penalty's (its displacement field is zero).
    assert!((energy(&k) - expected).abs() < 1e-9 * expected);
}

#[test]
fn registry_builds_it_with_its_penalty() {
    let e = rbsm_kinematics::lookup("fe-allman").unwrap();
    let mut p = rbsm_kinematics::Params::new();
    p.insert("drill_factor".into(), 0.0);
    assert!(e.build(&p).is_err(), "a zero penalty leaves K singular");
    p.insert("drill_factor".into(), 0.01);
    let k = e.build(&p).unwrap();
    assert_eq!(k.id(), "fe-allman");
    assert_eq!(k.dof_components().len(), 3);
}

#[test]
fn boundary_edges_stay_straight_by_default() {
    let t = mesh();
    let (mut straight, mut bent) = (0, 0);
    for (e, nb) in t.neighbours().iter().enumerate() {
        let el = AllmanTriangle::with_boundary(&t, TriId(e as u32), false);
        let ue = random_dofs(500 + e as u64);
        for k in 0..3 {
            let (i, j) = ((k + 1) % 3, (k + 2) % 3);
            let mid = el.displacement_at(el.x[i] + 0.5 * (el.x[j] - el.x[i]), &ue);
            let avg = 0.5
                * (Vector2::new(ue[3 * i], ue[3 * i + 1]) + Vector2::new(ue[3 * j], ue[3 * j + 1]));
            if nb[k].is_none() {
                assert!(
                    (mid - avg).norm() < 1e-14,
                    "boundary edge {k} of {e} is bent"
                );
                straight += 1;
            } else if (mid - avg).norm() > 1e-6 {
                bent += 1;
            }
        }
    }
    println!("{straight} straight boundary edges, {bent} bent interior edge sides");
    assert!(straight > 20 && bent > 300);
}
