//! The 4-node element kinematics (`fe-quad4`): the CP forces assembled through the jumps are the
//! block stiffness; the force form is non-symmetric (measured) while the symmetric energy form
//! fails the patch test (measured); the CST fallbacks occur and are counted; the bilinear
//! element itself (inverse map, strain operator) is right.
//!
//! The measurements are printed: `cargo test -p rbsm-kinematics --test kinematics fe_quad4:: -- --nocapture`.

use nalgebra::{DMatrix, DVector};
use rbsm_geometry::{Domain, HalfFacetId, NucleiParams, Point2, Tessellation, Vector2};
use rbsm_kinematics::fe_quad4::{
    CpRule, carries_cp, cp_operator, cp_rules, q4_b, q4_inverse_map, q4_shape,
};
use rbsm_kinematics::{DofId, FeQuad4, Kinematics, conformance};
use rbsm_material::ElasticLaw;

fn law() -> ElasticLaw {
    ElasticLaw::try_plane_stress(30_000.0, 0.2).unwrap()
}

/// The paper's sample 1: a 100 mm square, s = 5 mm, random nuclei (d_min = 0.8 s).
fn sample1(seed: u64) -> Tessellation {
    let d = Domain::try_rectangle(-50.0, -50.0, 50.0, 50.0).unwrap();
    Tessellation::try_random(&d, &NucleiParams::new(5.0, seed)).unwrap()
}

/// Small irregular meshes (d_min = 0.5 s: many obtuse triangles), a square and a disc.
fn irregular_meshes() -> Vec<Tessellation> {
    let square = Domain::try_rectangle(-25.0, -25.0, 25.0, 25.0).unwrap();
    let disc = Domain::try_disc(Point2::new(5.0, -3.0), 22.0).unwrap();
    let mut v = Vec::new();
    for seed in [1, 2] {
        for (d, s) in [(&square, 4.0), (&disc, 3.5)] {
            let p = NucleiParams {
                s,
                d_min: Some(0.5 * s),
                seed,
                boundary_margin: 0.0,
            };
            v.push(Tessellation::try_random(d, &p).unwrap());
        }
    }
    v
}

fn max_abs<'a>(v: impl IntoIterator<Item = &'a f64>) -> f64 {
    v.into_iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// The stiffness of the CP-force assembly, column by column: $\mathbf K\mathbf e_k = \sum_{CP}\mathbf G^T\mathbf f_{CP}(\mathbf e_k)$.
fn cp_stiffness(tess: &Tessellation, law: &ElasticLaw) -> DMatrix<f64> {
    let n = FeQuad4.dof_count(tess);
    let mut m = DMatrix::zeros(n, n);
    let mut e = vec![0.0; n];
    for col in 0..n {
        e[col] = 1.0;
        let f = conformance::cp_force_assembly(&FeQuad4, tess, law, &e);
        m.column_mut(col).copy_from_slice(&f);
        e[col] = 0.0;
    }
    m
}

#[test]
fn cp_force_assembly_equals_the_block_stiffness() {
    let law = law();
    for tess in irregular_meshes() {
        let k_cp = cp_stiffness(&tess, &law);
        let k_blocks = conformance::dense_stiffness(&FeQuad4, &tess, &law);
        let err = max_abs((&k_cp - &k_blocks).iter()) / max_abs(k_blocks.iter());
        let rules = cp_rules(&tess);
        let q4 = rules.iter().filter(|r| r.is_q4()).count();
        println!(
            "{} cells, {} CPs ({q4} Q4): |K_CP - K_blocks|/max|K| = {err:.2e}",
            tess.cell_count(),
            rules.len()
        );
        assert!(err < 1e-12, "CP assembly vs blocks: {err:.3e}");
    }
}

#[test]
fn blocks_are_one_per_cp_over_the_element_with_the_jump_cells() {
    let tess = sample1(1);
    let cps = FeQuad4.contact_points(&tess);
    assert_eq!(FeQuad4.block_count(&tess), tess.half_facets().len());
    let mut dofs: Vec<DofId> = Vec::new();
    let mut next_cp = cps.iter().peekable();
    for b in 0..FeQuad4.block_count(&tess) {
        FeQuad4.block_dofs_into(&tess, b, &mut dofs);
        let hf = HalfFacetId(b as u32);
        if !carries_cp(&tess, hf) {
            assert!(dofs.is_empty());
            continue;
        }
        // Blocks with DOFs are the CPs, in order.
        let cp = next_cp.next().expect("as many CP blocks as CPs");
        assert_eq!(cp.half_facet, hf);
        let expected = if cp_operator(&tess, hf).rule.is_q4() {
            8
        } else {
            6
        };
        assert_eq!(dofs.len(), expected);
        for c in cp.cells {
            assert!(dofs.contains(&DofId(2 * c.0)) && dofs.contains(&DofId(2 * c.0 + 1)));
        }
    }
    assert!(next_cp.next().is_none());
}

/// The number of CPs under each rule.
fn census(tess: &Tessellation) -> [usize; 4] {
    let mut n = [0; 4];
    for r in cp_rules(tess) {
        n[match r {
            CpRule::Q4 => 0,
            CpRule::BoundaryEdge => 1,
            CpRule::NonConvex => 2,
            CpRule::Outside => 3,
        }] += 1;
    }
    n
}

#[test]
fn cst_fallbacks_are_exercised_and_counted() {
    let mut total = [0usize; 4];
    let mut report = |name: &str, tess: &Tessellation| {
        let n = census(tess);
        let all: usize = n.iter().sum();
        println!(
            "{name}: {all} CPs: Q4 {} ({:.1} %), CST fallback: boundary edge {}, non-convex {}, outside {}",
            n[0],
            100.0 * n[0] as f64 / all as f64,
            n[1],
            n[2],
            n[3]
        );
        for k in 0..4 {
            total[k] += n[k];
        }
        n
    };
    for seed in [1, 2, 3] {
        let n = report(&format!("sample 1, seed {seed}"), &sample1(seed));
        assert!(n[0] > 0 && n[1] > 0 && n[3] > 0, "{n:?}");
    }
    for (k, tess) in irregular_meshes().iter().enumerate() {
        report(&format!("irregular mesh {k} (d_min = 0.5 s)"), tess);
    }
    // A square lattice: its Delaunay diagonals make degenerate quadrilaterals (a straight angle).
    let d = Domain::try_rectangle(-20.0, -20.0, 20.0, 20.0).unwrap();
    let n = report(
        "square lattice",
        &Tessellation::try_lattice(&d, 5.0).unwrap(),
    );
    assert!(n[2] > 0, "the lattice has degenerate quadrilaterals: {n:?}");
    assert!(total.iter().all(|&c| c > 0), "every rule occurs: {total:?}");

    // Every Q4 CP is where its reference coordinates say, inside the square; every "outside"
    // CP is outside it (or Newton failed).
    let tess = sample1(1);
    let s = tess.mean_cell_size();
    for cp in FeQuad4.contact_points(&tess) {
        let op = cp_operator(&tess, cp.half_facet);
        let x = op.cells.map(|c| {
            if c.is_none() {
                Point2::origin()
            } else {
                tess.nucleus(c)
            }
        });
        match op.rule {
            CpRule::Q4 => {
                let [xi, eta] = op.xi_eta.unwrap();
                assert!(xi.abs() <= 1.0 + 1e-9 && eta.abs() <= 1.0 + 1e-9);
                let (nn, _, _) = q4_shape(xi, eta);
                let p = (0..4).fold(Vector2::zeros(), |a, k| a + nn[k] * x[k].coords);
                assert!((p - cp.x.coords).norm() < 1e-12 * s);
            }
            CpRule::Outside => {
                let quad = rbsm_kinematics::fe_quad4::quad_of(&tess, cp.half_facet).unwrap();
                let xq = quad.map(|c| tess.nucleus(c));
                if let Some([xi, eta]) = q4_inverse_map(&xq, cp.x) {
                    assert!(xi.abs().max(eta.abs()) > 1.0);
                }
            }
            CpRule::BoundaryEdge => {
                assert!(
                    tess.neighbours()[cp.owner_tri.index()]
                        [usize::from(tess.half_facets()[cp.half_facet.index()].edge)]
                    .is_none()
                );
            }
            CpRule::NonConvex => {}
        }
    }
}

#[test]
fn the_bilinear_element_reproduces_a_bilinear_field() {
    // A rectangle 2 × 1, rotated by 0.4 rad and moved far from the origin; in its own axes
    // (x', y') the field u' = x'y', v' = 3x' - y' + x'y' is bilinear, so the element reproduces it
    // and its strain exactly: ε'xx = y', ε'yy = x' - 1, γ'xy = x' + 3 + y'.
    let (sn, cs) = 0.4f64.sin_cos();
    let origin = Vector2::new(300.0, -120.0);
    let to_global = |x: f64, y: f64| Point2::new(cs * x - sn * y, sn * x + cs * y) + origin;
    let corners = [(0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (0.0, 1.0)].map(|(x, y)| to_global(x, y));
    let (px, py) = (0.5, 0.3);
    let [xi, eta] = q4_inverse_map(&corners, to_global(px, py)).unwrap();
    assert!((xi - (px - 1.0)).abs() < 1e-13 && (eta - (2.0 * py - 1.0)).abs() < 1e-13);
    let b = q4_b(&corners, xi, eta);
    // Global nodal values of the field (rotated back).
    let local = [(0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (0.0, 1.0)];
    let mut q = [0.0; 8];
    for (a, &(x, y)) in local.iter().enumerate() {
        let (ul, vl) = (x * y, 3.0 * x - y + x * y);
        q[2 * a] = cs * ul - sn * vl;
        q[2 * a + 1] = sn * ul + cs * vl;
    }
    let e: [f64; 3] = b.map(|row| row.iter().zip(&q).map(|(b, q)| b * q).sum());
    // Rotate the exact local strain (tensor shear) to global axes.
    let el = [py, px - 1.0, 0.5 * (px + 3.0 + py)];
    let n = Vector2::new(cs, sn);
    let eg = rbsm_kinematics::to_global(n, el);
    let exact = [eg[0], eg[1], 2.0 * eg[2]];
    for m in 0..3 {
        assert!((e[m] - exact[m]).abs() < 1e-12, "{e:?} vs {exact:?}");
    }
}

#[test]
fn the_force_form_is_non_symmetric() {
    let law = law();
    for seed in [1, 2, 3] {
        let tess = sample1(seed);
        let k = conformance::dense_stiffness(&FeQuad4, &tess, &law);
        let asym = &k - k.transpose();
        let entry = max_abs(asym.iter()) / max_abs(k.iter());
        let frob = asym.norm() / k.norm();
        // The internal forces sum to zero (translations are left null vectors), but their moment
        // does not: the rigid rotation is a right null vector only.
        let modes = FeQuad4.rigid_modes(&tess);
        let left = |q: &[f64]| {
            let r = DVector::from_column_slice(q);
            (k.transpose() * &r).norm() / (k.norm() * r.norm())
        };
        let (tx, rot) = (left(&modes[0].q), left(&modes[2].q));
        println!(
            "sample 1, seed {seed}: max|K - Kᵀ|/max|K| = {entry:.3}, ‖K - Kᵀ‖/‖K‖ = {frob:.3}; \
             left residual of translation x {tx:.1e}, of the rotation {rot:.1e}"
        );
        assert!(entry > 0.1 && frob > 0.01, "{entry} {frob}");
        assert!(tx < 1e-13, "{tx:e}");
        assert!(rot > 1e-6, "{rot:e}");
    }
}

/// The uniaxial patch test of sample 1 (v = ε0 y on the top and bottom nuclei, u = 0 at the
/// bottom nucleus nearest x = 0) solved densely with a given stiffness: the largest nodal
/// displacement error relative to the largest exact displacement.
fn patch_test_error(tess: &Tessellation, k: &DMatrix<f64>, nu: f64) -> f64 {
    let eps0 = 1e-4;
    let n = k.nrows();
    let exact: Vec<f64> = tess
        .nuclei()
        .iter()
        .flat_map(|p| [-nu * eps0 * p.x, eps0 * p.y])
        .collect();
    let part = |name: &str| tess.cells_on_part(tess.part_id(name).unwrap());
    let mut fixed = vec![false; n];
    for c in part("bottom").into_iter().chain(part("top")) {
        fixed[2 * c.index() + 1] = true;
    }
    let bottom = part("bottom");
    let anchor = tess
        .nearest_cell(Point2::new(0.0, -50.0), Some(&bottom))
        .unwrap();
    fixed[2 * anchor.index()] = true;
    // The exact field has u = -ν ε0 x at the anchor; prescribe that (not 0) so that the exact
    // field satisfies the conditions.
    let free: Vec<usize> = (0..n).filter(|&d| !fixed[d]).collect();
    let kff = DMatrix::from_fn(free.len(), free.len(), |r, c| k[(free[r], free[c])]);
    let rhs = DVector::from_fn(free.len(), |r, _| {
        -(0..n)
            .filter(|&d| fixed[d])
            .map(|d| k[(free[r], d)] * exact[d])
            .sum::<f64>()
    });
    let x = kff.lu().solve(&rhs).expect("non-singular");
    let scale = max_abs(exact.iter());
    free.iter()
        .zip(x.iter())
        .map(|(&d, v)| (v - exact[d]).abs() / scale)
        .fold(0.0, f64::max)
}

#[test]
fn the_energy_form_would_fail_the_patch_test() {
    // Energy form: K_E = Σ_CP w t Bᵀ D B with the CP's sub-triangle area w = l h / 2 — symmetric,
    // but not consistent. The force form passes the same test to round-off.
    let law = law();
    let tess = sample1(1);
    let n = FeQuad4.dof_count(&tess);
    let d = law.d_matrix();
    let mut ke = DMatrix::zeros(n, n);
    for cp in FeQuad4.contact_points(&tess) {
        let op = cp_operator(&tess, cp.half_facet);
        let m = 2 * op.cell_count();
        let idx: Vec<usize> = (0..m)
            .map(|k| 2 * op.cells[k / 2].index() + k % 2)
            .collect();
        let w = cp.volume * law.thickness();
        for r in 0..m {
            for c in 0..m {
                let v: f64 = (0..3)
                    .map(|a| {
                        (0..3)
                            .map(|b| op.b[a][r] * d[a][b] * op.b[b][c])
                            .sum::<f64>()
                    })
                    .sum();
                ke[(idx[r], idx[c])] += w * v;
            }
        }
    }
    let energy_asym = max_abs((&ke - ke.transpose()).iter()) / max_abs(ke.iter());
    let kf = conformance::dense_stiffness(&FeQuad4, &tess, &law);
    let e_energy = patch_test_error(&tess, &ke, law.nu());
    let e_force = patch_test_error(&tess, &kf, law.nu());
    println!(
        "sample 1, seed 1, uniaxial patch test, largest displacement error / largest displacement: \
         energy form {e_energy:.3e} (asymmetry {energy_asym:.1e}), force form {e_force:.1e}"
    );
    assert!(energy_asym < 1e-12);
    assert!(e_force < 1e-9, "{e_force:e}");
    assert!(e_energy > 1e-3, "{e_energy:e}");
}
