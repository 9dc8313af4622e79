//! The RBSM's quasi-definite augmented form against today's assembled stiffness: the same DOF
//! vector to 1e-10 (relative to its largest entry) on sample 1, on sample 2's geometry (the
//! quick-scale 100 mm plate with a hole, s = 3 mm) and with a plane-strain law, under both
//! orderings; the default form is augmented for λ > 0 and assembled for ν ≤ 0, where the
//! augmented form is refused.

use rbsm_geometry::Tessellation;
use rbsm_kinematics::BeamParticle;
use rbsm_material::{ElasticLaw, Hypothesis};
use rbsm_solver::{AugmentedSolver, FillOrdering, SolverError, SolverForm, StaticSolver};

use crate::common::{holed_plate, law, pure_shear_bcs, sample1, uniaxial_bcs};

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// Largest difference of the two forms' DOF vectors over the largest DOF, for both load cases
/// and both orderings.
fn worst_difference(t: &Tessellation, law: &ElasticLaw) -> f64 {
    let k = BeamParticle::default();
    let mut worst = 0.0f64;
    for bcs in [uniaxial_bcs(&k, t), pure_shear_bcs(&k, t)] {
        let assembled = StaticSolver::try_new_with_form(
            &k,
            t,
            &bcs,
            FillOrdering::default(),
            SolverForm::Assembled,
        )
        .unwrap()
        .solve(&k, t, law, &bcs)
        .unwrap();
        for ordering in [FillOrdering::NestedDissection, FillOrdering::Amd] {
            let solver = AugmentedSolver::try_new(&k, t, &bcs, ordering).unwrap();
            assert_eq!(solver.multipliers(), t.cell_count());
            let augmented = solver.solve(&k, t, law, &bcs).unwrap();
            let d: Vec<f64> = augmented
                .q
                .iter()
                .zip(&assembled.q)
                .map(|(a, b)| a - b)
                .collect();
            worst = worst.max(max_abs(&d) / max_abs(&assembled.q));
            let df: Vec<f64> = augmented
                .f_int
                .iter()
                .zip(&assembled.f_int)
                .map(|(a, b)| a - b)
                .collect();
            worst = worst.max(max_abs(&df) / max_abs(&assembled.f_int));
        }
    }
    worst
}

#[test]
fn augmented_form_equals_the_assembled_stiffness_on_sample_1() {
    let t = sample1(1);
    let w = worst_difference(&t, &law());
    assert!(w <= 1e-10, "sample 1: relative difference {w:e}");
}

#[test]
fn augmented_form_equals_the_assembled_stiffness_on_sample_2() {
    let t = holed_plate(3.0, 2);
    let w = worst_difference(&t, &law());
    assert!(w <= 1e-10, "sample 2: relative difference {w:e}");
}

#[test]
fn augmented_form_equals_the_assembled_stiffness_in_plane_strain() {
    let t = sample1(3);
    // ν = 0.45 in plane strain: λ = 10.3 μ, the nearly incompressible end.
    for nu in [0.2, 0.45] {
        let law = ElasticLaw::try_new(30_000.0, nu, Hypothesis::PlaneStrain, 1.0).unwrap();
        let w = worst_difference(&t, &law);
        assert!(
            w <= 1e-10,
            "plane strain ν = {nu}: relative difference {w:e}"
        );
    }
}

#[test]
fn default_form_is_augmented_for_positive_lambda_and_assembled_otherwise() {
    let t = sample1(4);
    let k = BeamParticle::default();
    let bcs = uniaxial_bcs(&k, &t);
    assert_eq!(
        SolverForm::default_for(&k, &t, &law()),
        SolverForm::Augmented
    );
    let fe = rbsm_kinematics::fe_cst::FeCst;
    assert_eq!(
        SolverForm::default_for(&fe, &t, &law()),
        SolverForm::Assembled
    );
    for nu in [0.0, -0.3] {
        let law = ElasticLaw::try_plane_stress(30_000.0, nu).unwrap();
        assert_eq!(SolverForm::default_for(&k, &t, &law), SolverForm::Assembled);
        let solver = StaticSolver::try_new(&k, &t, &law, &bcs, FillOrdering::default()).unwrap();
        assert_eq!(solver.form(), SolverForm::Assembled);
        let sol = solver.solve(&k, &t, &law, &bcs).unwrap();
        assert!(sol.residual < 1e-9, "ν = {nu}: residual {:e}", sol.residual);
        // The augmented form refuses the non-positive coefficients (typed, naming the block).
        let aug = AugmentedSolver::try_new(&k, &t, &bcs, FillOrdering::default()).unwrap();
        match aug.solve(&k, &t, &law, &bcs) {
            Err(SolverError::NotQuasiDefinite { detail }) => {
                assert!(detail.contains("coefficient"), "{detail}");
            }
            other => panic!("ν = {nu}: expected NotQuasiDefinite, got {other:?}"),
        }
    }
    // And the default solve of the RBSM uses the augmented form.
    let solver = StaticSolver::try_new(&k, &t, &law(), &bcs, FillOrdering::default()).unwrap();
    assert_eq!(solver.form(), SolverForm::Augmented);
    assert_eq!(solver.free_dofs() + t.cell_count(), solver.order());
}
