//! Properties of the RBSM beam-particle kinematics beyond the conformance suite: the stiffness is
//! the Hessian of an independently written potential; the volumetric strain obeys the divergence
//! identity (which fixes the factor 1/(2V)); plane strain with the mapped constants is plane
//! stress; affine fields are exact on the square lattice; the mean-stress bias on random meshes
//! is what the documentation states; the registry builds it with its parameter.

use rbsm_geometry::{CellId, Domain, FacetId, NucleiParams, Tessellation};
use rbsm_kinematics::{
    BeamParticle, Component, Kinematics, KinematicsError, Params, beam_particle, conformance,
    lookup,
};
use rbsm_material::{ElasticLaw, Hypothesis};

fn random_square(w: f64, s: f64, seed: u64) -> Tessellation {
    let d = Domain::try_rectangle(0.0, 0.0, w, w).unwrap();
    Tessellation::try_random(&d, &NucleiParams::new(s, seed)).unwrap()
}

fn max_abs(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// The potential energy written from the definitions, without the crate's jump matrix:
/// the jump is the difference of the two rigid motions at the facet midpoint.
fn potential(tess: &Tessellation, law: &ElasticLaw, kth: f64, q: &[f64]) -> f64 {
    let t = law.thickness();
    let rigid = |c: CellId, x: rbsm_geometry::Point2| {
        let p = tess.nucleus(c);
        let k = 3 * c.index();
        (
            q[k] - q[k + 2] * (x.y - p.y),
            q[k + 1] + q[k + 2] * (x.x - p.x),
        )
    };
    let mut flux = vec![0.0; tess.cell_count()];
    let mut u = 0.0;
    for (f, fc) in tess.facets().iter().enumerate() {
        let g = tess.facet_geometry(FacetId(f as u32));
        let (ui, uj) = (
            rigid(fc.cells[0], g.midpoint),
            rigid(fc.cells[1], g.midpoint),
        );
        let (jx, jy) = (uj.0 - ui.0, uj.1 - ui.1);
        let un = jx * g.normal.x + jy * g.normal.y;
        let ut = jx * g.tangent.x + jy * g.tangent.y;
        let dtheta = q[3 * fc.cells[1].index() + 2] - q[3 * fc.cells[0].index() + 2];
        let k_theta = kth * law.bending_modulus() * t * g.b.powi(3) / (12.0 * g.l);
        u += law.mu() * g.b * t / g.l * (un * un + ut * ut) + 0.5 * k_theta * dtheta * dtheta;
        for c in fc.cells {
            flux[c.index()] += g.b * t * un;
        }
    }
    for (c, fl) in flux.iter().enumerate() {
        let v = tess.cell_area(CellId(c as u32)) * t;
        let eps_v = fl / (2.0 * v);
        u += 0.5 * law.lambda() * v * eps_v * eps_v;
    }
    u
}

#[test]
fn stiffness_is_the_hessian_of_the_potential() {
    let tess = conformance::suite_tessellation();
    let law = ElasticLaw::try_new(30_000.0, 0.25, Hypothesis::PlaneStress, 1.5).unwrap();
    for kth in [1.0, 3.0] {
        let k = BeamParticle { kth_factor: kth };
        let kd = conformance::dense_stiffness(&k, &tess, &law);
        let n = k.dof_count(&tess);
        for seed in [1, 2, 3] {
            let a = conformance::pseudo_random_vector(n, seed);
            let b = conformance::pseudo_random_vector(n, seed + 100);
            // Polarisation: U(a + b) − U(a) − U(b) = aᵀ K b, and U(a) = ½ aᵀ K a.
            let sum: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x + y).collect();
            let bilinear = potential(&tess, &law, kth, &sum)
                - potential(&tess, &law, kth, &a)
                - potential(&tess, &law, kth, &b);
            let va = nalgebra::DVector::from_column_slice(&a);
            let vb = nalgebra::DVector::from_column_slice(&b);
            let akb = va.dot(&(&kd * &vb));
            let aka = va.dot(&(&kd * &va));
            let ua = potential(&tess, &law, kth, &a);
            assert!(
                (bilinear - akb).abs() <= 1e-10 * aka.abs(),
                "{bilinear} vs {akb}"
            );
            assert!((2.0 * ua - aka).abs() <= 1e-12 * aka, "{ua} vs {aka}");
        }
    }
}

#[test]
fn volumetric_strain_obeys_the_divergence_identity() {
    // For an affine field on an interior cell,
    // ε_V = tr ε − (1/A_I) Σ_f b_f s_f ε_nt,f, with s_f the offset of the facet midpoint from
    // the nucleus segment along the tangent of the outward normal. A factor 1/V instead of
    // 1/(2V) would give 2 tr ε at leading order.
    let tess = random_square(60.0, 5.0, 11);
    let k = BeamParticle::default();
    let grad = [[1e-3, 4e-4], [-2e-4, -5e-4]];
    let q = conformance::affine_field(&k, &tess, [0.1, 0.2], grad);
    let eps = [[1e-3, 1e-4], [1e-4, -5e-4]];
    let ev = beam_particle::volumetric_strains(&tess, &q);
    let mut worst = 0.0f64;
    let mut spread = 0.0f64;
    for c in (0..tess.cell_count() as u32).map(CellId) {
        if tess.is_boundary_cell(c) {
            continue;
        }
        let x = tess.nucleus(c);
        let mut corr = 0.0;
        for &f in tess.cell_facets(c) {
            let g = tess.facet_geometry(f);
            let sign = if tess.facets()[f.index()].cells[0] == c {
                1.0
            } else {
                -1.0
            };
            let (n, t) = (sign * g.normal, sign * g.tangent);
            let s = (g.midpoint - x).dot(&t);
            let ent = n.x * (eps[0][0] * t.x + eps[0][1] * t.y)
                + n.y * (eps[1][0] * t.x + eps[1][1] * t.y);
            corr += g.b * s * ent;
        }
        let expected = 5e-4 - corr / tess.cell_area(c);
        worst = worst.max((ev[c.index()] - expected).abs() / 5e-4);
        spread = spread.max((ev[c.index()] - 5e-4).abs() / 5e-4);
        // The one-cell function agrees with the all-cells pass.
        assert!((beam_particle::volumetric_strain(&tess, c, &q) - ev[c.index()]).abs() < 1e-18);
    }
    assert!(worst < 1e-10, "identity violated by {worst:.3e}");
    // And the estimate is genuinely inexact on a random mesh (the RBSM's scatter).
    assert!(spread > 0.05, "largest relative error only {spread:.3e}");
}

#[test]
fn plane_strain_with_mapped_constants_is_plane_stress() {
    let tess = conformance::suite_tessellation();
    let k = BeamParticle::default();
    let stress = ElasticLaw::try_new(30_000.0, 0.2, Hypothesis::PlaneStress, 1.5).unwrap();
    let strain = stress.plane_strain_equivalent().unwrap();
    assert_eq!(strain.hypothesis(), Hypothesis::PlaneStrain);
    let ka = conformance::dense_stiffness(&k, &tess, &stress);
    let kb = conformance::dense_stiffness(&k, &tess, &strain);
    let diff = max_abs((&ka - &kb).iter().copied()) / max_abs(ka.iter().copied());
    assert!(diff < 1e-13, "max|ΔK|/max|K| = {diff:.3e}");
    // The printed (plane-strain) constants used for a plane-stress law are a different model.
    let printed = ElasticLaw::try_new(30_000.0, 0.2, Hypothesis::PlaneStrain, 1.5).unwrap();
    let kc = conformance::dense_stiffness(&k, &tess, &printed);
    assert!(max_abs((&ka - &kc).iter().copied()) / max_abs(ka.iter().copied()) > 1e-2);
}

#[test]
fn affine_fields_are_exact_on_the_square_lattice() {
    let d = Domain::try_rectangle(-30.0, -30.0, 30.0, 30.0).unwrap();
    let tess = Tessellation::try_lattice(&d, 5.0).unwrap();
    let k = BeamParticle::default();
    let law = ElasticLaw::try_plane_stress(30_000.0, 0.2).unwrap();
    let cps = k.contact_points(&tess);
    // 13 × 13 nuclei: 2 · 12 · 13 lattice edges; the diagonals have no facet.
    assert_eq!(cps.len(), 312);
    let mut f = vec![0.0; k.dof_count(&tess)];
    for g in [
        [[1e-3, 0.0], [0.0, 0.0]],
        [[0.0, 5e-4], [5e-4, 0.0]],
        [[1e-3, 4e-4], [-2e-4, -5e-4]],
        [[3e-4, 7e-4], [1e-4, 6e-4]],
    ] {
        let q = conformance::affine_field(&k, &tess, [0.3, -0.2], g);
        let eps = [g[0][0], g[1][1], 0.5 * (g[0][1] + g[1][0])];
        let sig = law.stress([eps[0], eps[1], 2.0 * eps[2]]);
        let (emax, smax) = (max_abs(eps), max_abs(sig));
        let mut worst = 0.0f64;
        for ev in beam_particle::volumetric_strains(&tess, &q) {
            worst = worst.max((ev - eps[0] - eps[1]).abs() / emax);
        }
        for cp in &cps {
            let st = k.cp_state(&tess, &law, cp, &q);
            for m in 0..3 {
                worst = worst.max((st.eps_xy[m] - eps[m]).abs() / emax);
                worst = worst.max((st.sigma_xy[m] - sig[m]).abs() / smax);
            }
            // The CP force is the continuum traction on the facet.
            let force = k.cp_force(&tess, &law, cp, &q);
            let n = cp.normal;
            let a = cp.length * law.thickness();
            let tx = a * (sig[0] * n.x + sig[2] * n.y);
            let ty = a * (sig[2] * n.x + sig[1] * n.y);
            worst = worst.max(((force.x - tx).abs() + (force.y - ty).abs()) / (smax * a));
        }
        assert!(worst < 1e-9, "field {g:?}: CP error {worst:.3e}");
        k.internal_force_into(&tess, &law, &q, &mut f);
        let scale = smax * tess.mean_cell_size() * law.thickness();
        let mut residual = 0.0f64;
        let mut boundary = 0.0f64;
        for c in (0..tess.cell_count() as u32).map(CellId) {
            let r = max_abs(f[3 * c.index()..3 * c.index() + 3].iter().copied()) / scale;
            if tess.is_boundary_cell(c) {
                boundary = boundary.max(r);
            } else {
                residual = residual.max(r);
            }
        }
        assert!(
            residual < 1e-9,
            "field {g:?}: interior residual {residual:.3e}"
        );
        // The boundary cells carry the reactions of the field: not zero.
        assert!(
            boundary > 1e-3,
            "field {g:?}: boundary force {boundary:.3e}"
        );
    }
}

#[test]
fn mean_stress_bias_on_random_meshes_is_small() {
    // The declared `Mean { tol }` rests on this: under pure shear imposed on all DOFs, the
    // volume-weighted mean CP shear stress over interior cells falls short by about 0.6 % on a
    // large random mesh (the estimate of ε_V is unbiased on average, but its error correlates
    // with the facet orientation).
    let tess = random_square(200.0, 6.0, 1);
    let k = BeamParticle::default();
    let law = ElasticLaw::try_plane_stress(30_000.0, 0.2).unwrap();
    let q = conformance::affine_field(&k, &tess, [0.0; 2], [[0.0, 5e-4], [5e-4, 0.0]]);
    let exact = law.mu() * 1e-3;
    let interior = |c: CellId| !tess.is_boundary_cell(c);
    let (mut sum, mut w) = (0.0, 0.0);
    for cp in k.contact_points(&tess) {
        if interior(cp.cells[0]) && interior(cp.cells[1]) {
            sum += cp.volume * k.cp_state(&tess, &law, &cp, &q).sigma_xy[2];
            w += cp.volume;
        }
    }
    let bias = sum / w / exact - 1.0;
    println!("mean CP shear stress bias: {bias:+.4e}");
    assert!((-0.01..-0.003).contains(&bias), "bias {bias:.4e}");
}

#[test]
fn the_registry_builds_it_with_its_bending_factor() {
    let entry = lookup("rbsm").unwrap();
    assert_eq!(entry.params.len(), 1);
    assert_eq!(entry.params[0].name, "kth_factor");
    assert_eq!(entry.params[0].default, 1.0);
    let tess = conformance::suite_tessellation();
    let law = ElasticLaw::try_plane_stress(30_000.0, 0.2).unwrap();
    let default = entry.build(&Params::new()).unwrap();
    assert_eq!(default.id(), "rbsm");
    assert_eq!(
        default.dof_components(),
        &[Component::U, Component::V, Component::Theta]
    );
    assert_eq!(
        default.block_count(&tess),
        tess.facets().len() + tess.cell_count()
    );
    let mut p = Params::new();
    p.insert("kth_factor".into(), 3.0);
    let tripled = entry.build(&p).unwrap();
    // K(3) − K(1) = 2 Σ_f k_θ (e_θj − e_θi)(e_θj − e_θi)ᵀ: only θ–θ entries.
    let k1 = conformance::dense_stiffness(default.as_ref(), &tess, &law);
    let k3 = conformance::dense_stiffness(tripled.as_ref(), &tess, &law);
    let mut expected = nalgebra::DMatrix::<f64>::zeros(k1.nrows(), k1.ncols());
    for (f, fc) in tess.facets().iter().enumerate() {
        let g = tess.facet_geometry(FacetId(f as u32));
        let kt = 2.0 * law.e() * g.b.powi(3) / (12.0 * g.l);
        let [i, j] = fc.cells.map(|c| 3 * c.index() + 2);
        expected[(i, i)] += kt;
        expected[(j, j)] += kt;
        expected[(i, j)] -= kt;
        expected[(j, i)] -= kt;
    }
    let err = max_abs((&k3 - &k1 - &expected).iter().copied()) / max_abs(k1.iter().copied());
    assert!(err < 1e-13, "{err:.3e}");
    p.insert("kth_factor".into(), -1.0);
    assert!(matches!(
        entry.build(&p),
        Err(KinematicsError::ParameterOutOfRange { .. })
    ));
    let mut q = Params::new();
    q.insert("k_theta".into(), 1.0);
    assert!(matches!(
        entry.build(&q),
        Err(KinematicsError::UnknownParameter { .. })
    ));
}
