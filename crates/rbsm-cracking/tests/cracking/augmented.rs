//! The RBSM's augmented form in the sequentially linear analysis
//! (`SequentialOptions::form`): the first-neighbour matrix with one pressure per cell takes the
//! assembled form's events in the same order and traces the same curve (load factor, load,
//! displacement, W, U, D to 1e-9 of their largest modulus), with the energy balanced to
//! round-off at every event: by factor updates and by refactorizing at every event, on a
//! multi-phase body, on a process zone and under a held, tied load; ν = 0 (λ = 0, not
//! quasi-definite) falls back to the assembled form bit for bit.

use std::sync::Arc;

use rbsm_cracking::condensed::ProcessZone;
use rbsm_cracking::sequential::{ConstantLoad, SequentialOptions, Tie};
use rbsm_geometry::{Domain, NucleiParams, Tessellation};
use rbsm_kinematics::{Component, DofId, lookup};
use rbsm_material::{DamageLaw, ElasticLaw, InterfaceFactors, Phase, PhaseTable, Softening};
use rbsm_solver::SolverForm;

use crate::condensed::{
    Case, Traced, assert_same_run, beam_case, check_balance, strip_case, trace,
};

/// Whether a run says it factorized the augmented form.
fn on_augmented(t: &Traced) -> bool {
    t.result
        .timings
        .iter()
        .any(|(name, _)| *name == "augmented form")
}

/// The assembled and the augmented run of `case` with the options `tune`: both balanced at
/// every event, the augmented one on its form, the same events and curve.
fn assert_forms_agree(what: &str, case: &Case, tune: impl Fn(&mut SequentialOptions)) -> Traced {
    let assembled = trace(case, |o| {
        o.max_events = 400;
        tune(o);
        o.form = SolverForm::Assembled;
    })
    .unwrap_or_else(|e| panic!("{what} assembled: {e}"));
    let augmented = trace(case, |o| {
        o.max_events = 400;
        tune(o);
        o.form = SolverForm::Augmented;
    })
    .unwrap_or_else(|e| panic!("{what} augmented: {e}"));
    println!(
        "{what}: {} events ({}), {} / {} factorizations (assembled / augmented)",
        augmented.result.steps.len(),
        augmented.result.stop_reason,
        assembled.result.factorizations,
        augmented.result.factorizations
    );
    assert!(!on_augmented(&assembled), "{what}: assembled run");
    assert!(
        on_augmented(&augmented),
        "{what}: not on the augmented form"
    );
    assert!(augmented.result.steps.len() >= 40, "{what}: too few events");
    check_balance(&format!("{what} assembled"), &assembled);
    check_balance(&format!("{what} augmented"), &augmented);
    assert_same_run(what, &assembled, &augmented);
    augmented
}

/// The strip and the beam (ν = 0.2), by updates of the kept factor (the default).
#[test]
fn the_augmented_form_takes_the_assembled_events() {
    for (specimen, build) in [
        ("strip", strip_case as fn(&str) -> Case),
        ("beam", beam_case),
    ] {
        assert_forms_agree(&format!("{specimen} rbsm"), &build("rbsm"), |o| {
            o.max_events = 300;
        });
    }
}

/// The same with a refactorization at every event (`max_update = 0`).
#[test]
fn the_augmented_form_refactorized_takes_the_assembled_events() {
    for (specimen, build) in [
        ("strip", strip_case as fn(&str) -> Case),
        ("beam", beam_case),
    ] {
        assert_forms_agree(
            &format!("{specimen} rbsm refactorized"),
            &build("rbsm"),
            |o| {
                o.max_update = 0;
                o.max_events = 40;
            },
        );
    }
}

/// ν = 0 (λ = 0: the augmented form does not apply) and another kinematics: the augmented
/// form asked for falls back to the assembled one, bit for bit.
#[test]
fn where_it_does_not_apply_the_assembled_form_runs() {
    let mut rbsm = beam_case("rbsm");
    rbsm.law = ElasticLaw::try_plane_stress(30_000.0, 0.0).unwrap();
    for (what, case) in [
        ("rbsm ν = 0", rbsm),
        ("spring-network", beam_case("spring-network")),
    ] {
        let tune = |o: &mut SequentialOptions| o.max_events = 100;
        let assembled = trace(&case, tune).unwrap();
        let asked = trace(&case, |o| {
            tune(o);
            o.form = SolverForm::Augmented;
        })
        .unwrap();
        assert!(!on_augmented(&asked), "{what}");
        assert_eq!(assembled.events, asked.events, "{what}");
        assert_eq!(assembled.result.steps.len(), asked.result.steps.len());
        for (a, b) in assembled.result.steps.iter().zip(&asked.result.steps) {
            assert_eq!(
                a.load.to_bits(),
                b.load.to_bits(),
                "{what}: event {}",
                a.step
            );
            assert_eq!(a.dissipated.to_bits(), b.dissipated.to_bits(), "{what}");
        }
    }
}

/// A body of two phases (every third cell stiffer and stronger; each cell's volumetric term
/// carries its own φ_I) and the process zone: the augmented form's events are the assembled
/// form's.
#[test]
fn the_augmented_form_runs_phases_and_a_process_zone() {
    let case = beam_case("rbsm");
    let law = |f_t: f64, g_f: f64| {
        DamageLaw::try_new(f_t, g_f, 2.0, 10.0, Softening::Exponential).unwrap()
    };
    let table = PhaseTable::try_new(
        vec![
            Phase {
                name: "mortar".into(),
                young: 30_000.0,
                law: case.damage,
            },
            Phase {
                name: "aggregate".into(),
                young: 60_000.0,
                law: law(6.0, 0.2),
            },
        ],
        InterfaceFactors {
            f_t: 0.7,
            g_f: 0.7,
            ..Default::default()
        },
    )
    .unwrap();
    let phase: Vec<usize> = (0..case.tess.cell_count())
        .map(|c| usize::from(c % 3 == 0))
        .collect();
    let cps: Vec<[usize; 2]> = case
        .kin
        .contact_points(&case.tess)
        .iter()
        .map(|cp| cp.cells.map(|c| c.index()))
        .collect();
    let materials = Arc::new(table.cp_materials(30_000.0, &phase, &cps).unwrap());
    assert!(materials.cell_stiffness.iter().any(|&p| p != 1.0));
    assert_forms_agree("beam rbsm, two phases", &case, |o| {
        o.phases = Some(materials.clone());
    });
    let zoned = assert_forms_agree("beam rbsm, process zone", &case, |o| {
        o.condense = Some(ProcessZone::default());
    });
    // The zone does on the augmented form what it does on the assembled one.
    assert!(
        zoned.report.zone_events > 10 * zoned.report.full_events,
        "{:?}",
        zoned.report
    );
}

/// A 40 × 40 mm square pulled at its top, whose top cells' u are tied under a held shear
/// of 20 N (`ConstantLoad::tie`): the augmented form's events are the assembled form's.
#[test]
fn the_augmented_form_runs_a_tied_constant_load() {
    let d = Domain::try_rectangle(0.0, 0.0, 40.0, 40.0).unwrap();
    let tess = Tessellation::try_random(&d, &NucleiParams::new(4.0, 3)).unwrap();
    let kin = lookup("rbsm").unwrap().build(&Default::default()).unwrap();
    let top = crate::common::part(&tess, "top");
    let (mut bcs, load) = crate::common::pulled_at_top(kin.as_ref(), &tess, 20.0, 1.0);
    bcs.fix(&top, Component::U, 0.0).unwrap();
    let tied: Vec<DofId> = top
        .iter()
        .map(|&c| bcs.dof_id(c, Component::U).unwrap())
        .collect();
    let case = Case {
        tess,
        kin,
        law: ElasticLaw::try_plane_stress(30_000.0, 0.2).unwrap(),
        damage: DamageLaw::try_new(3.0, 0.1, 2.0, 10.0, Softening::Exponential).unwrap(),
        bcs,
        displacement: vec![(load[0].0, 1.0)],
        load,
    };
    assert_forms_agree("square rbsm, tied shear", &case, |o| {
        o.max_events = 150;
        o.constant = Some(ConstantLoad {
            tie: Some(Tie {
                dofs: tied.clone(),
                force: 20.0,
            }),
            ..Default::default()
        });
    });
}
