//! Properties of the rigid-body-spring network (`spring-network`) beyond the default conformance
//! run: the suite with its uniform-strain check active (ν = 0); at α = 1 and ν = 0 it is the
//! `rbsm` kinematics; the stiffness is the Hessian of an independently written potential; the
//! affine (uniform-strain) energy is the documented estimate; an isotropic strain is exact for
//! every α; α and E_n follow from the law; the registry builds it with its parameters.

use rbsm_geometry::{CellId, Domain, FacetId, NucleiParams, Point2, Tessellation};
use rbsm_kinematics::spring_network::{ALPHA_MIN, affine_constants, affine_lame, alpha_from_nu};
use rbsm_kinematics::{
    BeamParticle, Kinematics, KinematicsError, Params, SpringNetwork, UniformStrain, conformance,
    in_plane_young, lookup,
};
use rbsm_material::{ElasticLaw, Hypothesis};

fn random_square(w: f64, s: f64, seed: u64) -> Tessellation {
    let d = Domain::try_rectangle(0.0, 0.0, w, w).unwrap();
    Tessellation::try_random(&d, &NucleiParams::new(s, seed)).unwrap()
}

fn max_abs(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, |m, x| m.max(x.abs()))
}

fn rel_diff(a: &nalgebra::DMatrix<f64>, b: &nalgebra::DMatrix<f64>) -> f64 {
    max_abs((a - b).iter().copied()) / max_abs(a.iter().copied())
}

/// ½ qᵀ K q through the internal force.
fn energy<K: Kinematics>(k: &K, tess: &Tessellation, law: &ElasticLaw, q: &[f64]) -> f64 {
    let mut f = vec![0.0; q.len()];
    k.internal_force_into(tess, law, q, &mut f);
    0.5 * q.iter().zip(&f).map(|(a, b)| a * b).sum::<f64>()
}

#[test]
fn conforms_with_the_uniform_strain_check_at_nu_zero() {
    let cases = [
        (
            SpringNetwork::default(),
            ElasticLaw::try_plane_stress(30_000.0, 0.0).unwrap(),
            true,
        ),
        (
            SpringNetwork::default(),
            ElasticLaw::try_new(20_000.0, 0.0, Hypothesis::PlaneStrain, 2.0).unwrap(),
            true,
        ),
        (
            SpringNetwork::with_alpha(1.0),
            ElasticLaw::try_plane_stress(30_000.0, 0.0).unwrap(),
            true,
        ),
        (
            SpringNetwork {
                alpha: None,
                rot_factor: 0.0,
            },
            ElasticLaw::try_plane_stress(30_000.0, 0.0).unwrap(),
            true,
        ),
        // Not exact for α ≠ 1: the rest of the suite still applies.
        (
            SpringNetwork::with_alpha(0.5),
            ElasticLaw::try_plane_stress(30_000.0, 0.0).unwrap(),
            false,
        ),
        (
            SpringNetwork::default(),
            ElasticLaw::try_plane_stress(30_000.0, -0.4).unwrap(),
            false,
        ),
        (
            SpringNetwork::default(),
            ElasticLaw::try_plane_stress(30_000.0, 0.45).unwrap(),
            false,
        ),
    ];
    for (k, law, checked) in cases {
        let report = conformance::run(&k, &law)
            .unwrap_or_else(|e| panic!("{k:?}, {:?} ν = {}: {e}", law.hypothesis(), law.nu()));
        println!("{k:?}, {:?} ν = {}:\n{report}", law.hypothesis(), law.nu());
        let line = &report
            .checks
            .iter()
            .find(|c| c.0 == "uniform strain")
            .unwrap()
            .1;
        assert_eq!(line.contains("worst relative error"), checked, "{line}");
    }
    assert_eq!(
        SpringNetwork::default().uniform_strain(),
        UniformStrain::Restricted { nu: 0.0 }
    );
    assert_eq!(
        SpringNetwork::with_alpha(0.5).uniform_strain(),
        UniformStrain::Inexact
    );
}

#[test]
fn at_alpha_one_and_nu_zero_it_is_the_rbsm() {
    let tess = conformance::suite_tessellation();
    let mut worst = 0.0f64;
    for law in [
        ElasticLaw::try_plane_stress(30_000.0, 0.0).unwrap(),
        ElasticLaw::try_new(20_000.0, 0.0, Hypothesis::PlaneStrain, 2.0).unwrap(),
    ] {
        for factor in [1.0, 3.0, 0.0] {
            let rbsm = BeamParticle { kth_factor: factor };
            let ka = conformance::dense_stiffness(&rbsm, &tess, &law);
            for net in [
                SpringNetwork {
                    alpha: None,
                    rot_factor: factor,
                },
                SpringNetwork {
                    alpha: Some(1.0),
                    rot_factor: factor,
                },
            ] {
                assert_eq!(net.alpha_for(&law), 1.0);
                let kb = conformance::dense_stiffness(&net, &tess, &law);
                let d = rel_diff(&ka, &kb);
                worst = worst.max(d);
                assert!(d < 1e-14, "{net:?}: max|ΔK|/max|K| = {d:.3e}");
                // The facet forces agree too.
                let u = conformance::pseudo_random_vector(net.dof_count(&tess), 5);
                for cp in net.contact_points(&tess) {
                    let (fa, fb) = (
                        rbsm.cp_force(&tess, &law, &cp, &u),
                        net.cp_force(&tess, &law, &cp, &u),
                    );
                    assert!((fa - fb).norm() <= 1e-12 * fa.norm().max(1e-300));
                }
            }
        }
    }
    println!("α = 1, ν = 0: max|K_net − K_rbsm|/max|K| = {worst:.2e}");
}

/// The potential written from the definitions, without the crate's jump matrix.
fn potential(
    tess: &Tessellation,
    law: &ElasticLaw,
    e_n: f64,
    alpha: f64,
    kappa: f64,
    q: &[f64],
) -> f64 {
    let t = law.thickness();
    let rigid = |c: CellId, x: Point2| {
        let p = tess.nucleus(c);
        let k = 3 * c.index();
        (
            q[k] - q[k + 2] * (x.y - p.y),
            q[k + 1] + q[k + 2] * (x.x - p.x),
        )
    };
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
        let k_n = e_n * g.b * t / g.l;
        let k_theta = kappa * law.bending_modulus() * t * g.b.powi(3) / (12.0 * g.l);
        u += 0.5 * (k_n * un * un + alpha * k_n * ut * ut + k_theta * dtheta * dtheta);
    }
    u
}

#[test]
fn stiffness_is_the_hessian_of_the_potential() {
    let tess = conformance::suite_tessellation();
    let law = ElasticLaw::try_new(30_000.0, 0.25, Hypothesis::PlaneStress, 1.5).unwrap();
    for (alpha, kappa) in [(0.5, 1.0), (2.0, 3.0), (0.1, 0.0)] {
        let k = SpringNetwork {
            alpha: Some(alpha),
            rot_factor: kappa,
        };
        let e_n = k.normal_modulus(&law);
        let kd = conformance::dense_stiffness(&k, &tess, &law);
        let n = k.dof_count(&tess);
        for seed in [1, 2, 3] {
            let a = conformance::pseudo_random_vector(n, seed);
            let b = conformance::pseudo_random_vector(n, seed + 100);
            let sum: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x + y).collect();
            let pot = |q: &[f64]| potential(&tess, &law, e_n, alpha, kappa, q);
            let bilinear = pot(&sum) - pot(&a) - pot(&b);
            let va = nalgebra::DVector::from_column_slice(&a);
            let vb = nalgebra::DVector::from_column_slice(&b);
            let akb = va.dot(&(&kd * &vb));
            let aka = va.dot(&(&kd * &va));
            assert!(
                (bilinear - akb).abs() <= 1e-10 * aka.abs(),
                "{bilinear} vs {akb}"
            );
            assert!((2.0 * pot(&a) - aka).abs() <= 1e-12 * aka, "{aka}");
        }
    }
}

#[test]
fn the_affine_energy_is_the_documented_estimate() {
    // On a large random mesh (about 3600 cells), the energy of an affine field imposed on all
    // DOFs against ½ ε : C_aff : ε |Ω| t with the affine Lamé constants E_n(1 ∓ α)/4. The
    // second-order fabric is exactly isotropic, so an isotropic strain (any α) and α = 1 (any
    // strain) agree to round-off; otherwise the fourth-order fabric of the mesh is isotropic
    // only statistically.
    let tess = random_square(300.0, 5.0, 4);
    let law = ElasticLaw::try_plane_stress(30_000.0, 0.2).unwrap();
    let fields: [(&str, [[f64; 2]; 2]); 4] = [
        ("isotropic", [[1e-3, 0.0], [0.0, 1e-3]]),
        ("uniaxial", [[1e-3, 0.0], [0.0, 0.0]]),
        ("shear", [[0.0, 5e-4], [5e-4, 0.0]]),
        ("general", [[1e-3, 4e-4], [-2e-4, -5e-4]]),
    ];
    for alpha in [1.0, 0.5, 0.25, ALPHA_MIN, 3.0] {
        let k = SpringNetwork::with_alpha(alpha);
        let e_n = k.normal_modulus(&law);
        let (lam, mu) = affine_lame(e_n, alpha);
        let mut line = format!("α = {alpha}:");
        for (name, g) in fields {
            let q = conformance::affine_field(&k, &tess, [0.2, -0.1], g);
            let e = [g[0][0], g[1][1], 0.5 * (g[0][1] + g[1][0])];
            let tr = e[0] + e[1];
            let ee = e[0] * e[0] + e[1] * e[1] + 2.0 * e[2] * e[2];
            let expected = (0.5 * lam * tr * tr + mu * ee) * tess.area() * law.thickness();
            let rel = energy(&k, &tess, &law, &q) / expected - 1.0;
            line += &format!(" {name} {rel:+.2e}");
            // The fourth-order fabric of one mesh: 0.8 % on the mesh of the plain RSA sampler,
            // 2.6 % on that of the grid sampler (the same point process, other draws).
            let limit = if name == "isotropic" || alpha == 1.0 {
                1e-12
            } else {
                0.03
            };
            assert!(rel.abs() < limit, "α = {alpha}, {name}: {rel:.3e}");
        }
        println!("{line}");
    }
    // The closed forms: α and E_n from (E, ν) give back (E, ν).
    for nu in [-0.9, -0.3, 0.0, 0.1, 0.2, 1.0 / 3.0 - 1e-3] {
        let law = ElasticLaw::try_plane_stress(30_000.0, nu).unwrap();
        let k = SpringNetwork::default();
        let (e, n) = affine_constants(k.normal_modulus(&law), k.alpha_for(&law));
        assert!((e / 30_000.0 - 1.0).abs() < 1e-14 && (n - nu).abs() < 1e-14);
        assert!((k.normal_modulus(&law) - 30_000.0 / (1.0 - nu)).abs() < 1e-10);
        let (lam, mu) = affine_lame(k.normal_modulus(&law), k.alpha_for(&law));
        assert!((lam - law.lambda()).abs() < 1e-10 && (mu - law.mu()).abs() < 1e-10);
    }
}

#[test]
fn an_isotropic_strain_is_exact_for_every_alpha() {
    // The facet forces of an isotropic strain are the tractions of a uniform pressure: interior
    // cells are in equilibrium and every CP state is exact when α comes from the law.
    let tess = random_square(60.0, 5.0, 11);
    for nu in [-0.5, 0.0, 0.2, 0.3] {
        let law = ElasticLaw::try_plane_stress(30_000.0, nu).unwrap();
        let k = SpringNetwork::default();
        let q = conformance::affine_field(&k, &tess, [0.1, 0.2], [[1e-3, 3e-4], [-3e-4, 1e-3]]);
        let sig = law.stress([1e-3, 1e-3, 0.0]);
        let mut worst = 0.0f64;
        for cp in k.contact_points(&tess) {
            let st = k.cp_state(&tess, &law, &cp, &q);
            for m in 0..3 {
                worst = worst.max((st.eps_xy[m] - [1e-3, 1e-3, 0.0][m]).abs() / 1e-3);
                worst = worst.max((st.sigma_xy[m] - sig[m]).abs() / sig[0]);
            }
        }
        let mut f = vec![0.0; q.len()];
        k.internal_force_into(&tess, &law, &q, &mut f);
        let scale = sig[0] * tess.mean_cell_size() * law.thickness();
        for c in (0..tess.cell_count() as u32).map(CellId) {
            if !tess.is_boundary_cell(c) {
                worst =
                    worst.max(max_abs(f[3 * c.index()..3 * c.index() + 3].iter().copied()) / scale);
            }
        }
        assert!(worst < 1e-10, "ν = {nu}: {worst:.3e}");
    }
    // A uniaxial strain at ν = 0.2 is not: the CP stresses are not the law's.
    let law = ElasticLaw::try_plane_stress(30_000.0, 0.2).unwrap();
    let k = SpringNetwork::default();
    let q = conformance::affine_field(&k, &tess, [0.0; 2], [[0.0, 0.0], [0.0, 1e-3]]);
    let sig = law.stress([0.0, 1e-3, 0.0]);
    let worst = k
        .contact_points(&tess)
        .iter()
        .map(|cp| (k.cp_state(&tess, &law, cp, &q).sigma_xy[1] - sig[1]).abs() / sig[1])
        .fold(0.0, f64::max);
    assert!(worst > 0.1, "{worst:.3e}");
}

#[test]
fn the_law_sets_alpha_and_the_normal_modulus() {
    let ps = |nu| ElasticLaw::try_plane_stress(30_000.0, nu).unwrap();
    let k = SpringNetwork::default();
    // ν = 0.2: α = 1/3, E_n = E/(1 − ν).
    assert!((k.alpha_for(&ps(0.2)) - 1.0 / 3.0).abs() < 1e-15);
    assert!((k.normal_modulus(&ps(0.2)) - 37_500.0).abs() < 1e-9);
    // ν > 1/3 cannot be matched: α = ALPHA_MIN, the affine E is still the law's.
    for nu in [0.34, 0.45] {
        let law = ps(nu);
        assert_eq!(k.alpha_for(&law), ALPHA_MIN);
        let (e, n) = affine_constants(k.normal_modulus(&law), ALPHA_MIN);
        assert!((e / 30_000.0 - 1.0).abs() < 1e-14 && (n - 0.3328).abs() < 1e-4);
    }
    assert_eq!(alpha_from_nu(1.0 / 3.0), ALPHA_MIN);
    // Plane strain: the in-plane constants; ν = 0.2 → ν' = 0.25, α = 0.2.
    let pe = ElasticLaw::try_new(30_000.0, 0.2, Hypothesis::PlaneStrain, 1.0).unwrap();
    assert!((k.alpha_for(&pe) - 0.2).abs() < 1e-15);
    assert!((in_plane_young(&pe) - 30_000.0 / 0.96).abs() < 1e-9);
    // An explicit α overrides the law; negative means "from the law"; 0 is floored.
    assert_eq!(SpringNetwork::with_alpha(0.5).alpha_for(&ps(0.2)), 0.5);
    assert!((SpringNetwork::with_alpha(-1.0).alpha_for(&ps(0.2)) - 1.0 / 3.0).abs() < 1e-15);
    assert_eq!(
        SpringNetwork::with_alpha(0.0).alpha_for(&ps(0.2)),
        ALPHA_MIN
    );
    let (e, n) = affine_constants(SpringNetwork::with_alpha(0.5).normal_modulus(&ps(0.2)), 0.5);
    assert!((e - 30_000.0).abs() < 1e-9 && (n - 1.0 / 7.0).abs() < 1e-15);
    // The mapped plane-strain law gives the plane-stress stiffness.
    let tess = conformance::suite_tessellation();
    for net in [SpringNetwork::default(), SpringNetwork::with_alpha(0.5)] {
        let a = ElasticLaw::try_new(30_000.0, 0.2, Hypothesis::PlaneStress, 1.5).unwrap();
        let b = a.plane_strain_equivalent().unwrap();
        let d = rel_diff(
            &conformance::dense_stiffness(&net, &tess, &a),
            &conformance::dense_stiffness(&net, &tess, &b),
        );
        assert!(d < 1e-13, "{net:?}: {d:.3e}");
    }
}

#[test]
fn only_the_shear_springs_tie_the_cell_rotations_to_the_translations() {
    // The reason for ALPHA_MIN: a common rotation θ = 1 of all cells with u = 0 stretches no
    // normal spring and bends no rotational spring; its energy Σ ½ k_T l² = α E_n t |Ω| vanishes
    // with α.
    let tess = conformance::suite_tessellation();
    let law = ElasticLaw::try_plane_stress(30_000.0, 0.2).unwrap();
    let mut q = vec![0.0; 3 * tess.cell_count()];
    for c in 0..tess.cell_count() {
        q[3 * c + 2] = 1.0;
    }
    for alpha in [0.5, 0.01, ALPHA_MIN] {
        let k = SpringNetwork::with_alpha(alpha);
        let expected = alpha * k.normal_modulus(&law) * law.thickness() * tess.area();
        let rel = energy(&k, &tess, &law, &q) / expected - 1.0;
        assert!(rel.abs() < 1e-12, "α = {alpha}: {rel:.3e}");
    }
}

#[test]
fn the_registry_builds_it_with_its_parameters() {
    let entry = lookup("spring-network").unwrap();
    let names: Vec<&str> = entry.params.iter().map(|p| p.name).collect();
    assert_eq!(names, ["alpha", "rot_factor"]);
    assert_eq!(entry.params[0].default, -1.0);
    assert_eq!(entry.params[1].default, 1.0);
    let tess = conformance::suite_tessellation();
    let law = ElasticLaw::try_plane_stress(30_000.0, 0.2).unwrap();
    let build = |pairs: &[(&str, f64)]| {
        let p: Params = pairs.iter().map(|(n, v)| (n.to_string(), *v)).collect();
        entry.build(&p)
    };
    let same = |built: &dyn Kinematics, direct: &SpringNetwork| {
        assert_eq!(built.id(), "spring-network");
        let d = rel_diff(
            &conformance::dense_stiffness(built, &tess, &law),
            &conformance::dense_stiffness(direct, &tess, &law),
        );
        assert!(d == 0.0, "{direct:?}: {d:.3e}");
    };
    same(build(&[]).unwrap().as_ref(), &SpringNetwork::default());
    same(
        build(&[("alpha", 0.5), ("rot_factor", 3.0)])
            .unwrap()
            .as_ref(),
        &SpringNetwork {
            alpha: Some(0.5),
            rot_factor: 3.0,
        },
    );
    same(
        build(&[("alpha", -0.5)]).unwrap().as_ref(),
        &SpringNetwork::default(),
    );
    for bad in [("alpha", -2.0), ("alpha", f64::NAN), ("rot_factor", -1.0)] {
        assert!(matches!(
            build(&[bad]),
            Err(KinematicsError::ParameterOutOfRange { .. })
        ));
    }
    assert!(matches!(
        build(&[("kth_factor", 1.0)]),
        Err(KinematicsError::UnknownParameter { .. })
    ));
}
