//! `reproduce --vtk`: the ParaView files of a solved case read back with the right counts and
//! values.

use rbsm_io::UnstructuredGrid;
use rbsm_paper_safarnejad2016::{Case, Load, Sample, Scale, Study, StudyConfig};

#[test]
fn vtu_files_read_back_with_the_solution() {
    let mut config = StudyConfig::paper(Scale::Quick);
    config.models = vec!["fe-rbsm".into(), "rbsm".into()];
    let mut study = Study::try_new(config).unwrap();
    let case = Case {
        sample: Sample::Plate,
        load: Load::Uniaxial,
    };
    study.prepare(&[case], &|_| {}).unwrap();
    let dir = std::env::temp_dir().join(format!("rbsm-vtk-test-{}", std::process::id()));
    let names = study.write_vtk(&dir).unwrap();
    assert_eq!(names.len(), 4, "{names:?}");
    let tess = study.tessellation(Sample::Plate);
    for run in study.runs(case) {
        let stem = format!("sample1_uniaxial_{}", run.model);
        let cells = UnstructuredGrid::parse(
            &std::fs::read_to_string(dir.join(format!("{stem}.cells.vtu"))).unwrap(),
        )
        .unwrap();
        assert_eq!(cells.cell_count(), tess.cell_count());
        let u = cells.cell_array("displacement_mm").unwrap();
        let nc = if run.model == "rbsm" { 3 } else { 2 };
        for c in [0usize, 7, tess.cell_count() - 1] {
            assert!(
                (u.values[3 * c] - run.solution.q[nc * c]).abs()
                    <= 1e-12 * run.solution.q[nc * c].abs().max(1e-12)
            );
            assert!(
                (u.values[3 * c + 1] - run.solution.q[nc * c + 1]).abs()
                    <= 1e-12 * run.solution.q[nc * c + 1].abs().max(1e-12)
            );
        }
        assert_eq!(cells.cell_array("theta_rad").is_some(), run.model == "rbsm");
        // Uniaxial tension: the volumetric strain is (1 - ν) ε0 for the FE-RBSM in every cell.
        let ev = cells.cell_array("volumetric_strain").unwrap();
        if run.model == "fe-rbsm" {
            assert!(
                ev.values.iter().all(|v| (v - 0.8e-4).abs() < 1e-12),
                "{:?}",
                &ev.values[..3]
            );
        }
        let cps = UnstructuredGrid::parse(
            &std::fs::read_to_string(dir.join(format!("{stem}.cps.vtu"))).unwrap(),
        )
        .unwrap();
        assert_eq!(cps.point_count(), run.cps.len());
        let syy = cps.point_array("sigma_yy_mpa").unwrap();
        for (k, cp) in run.cps.iter().enumerate().step_by(97) {
            assert!((syy.values[k] / run.sigma0 - cp.sigma[1]).abs() < 1e-9);
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
