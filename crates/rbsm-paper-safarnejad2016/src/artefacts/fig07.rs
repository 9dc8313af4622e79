//! Fig. 7 of \[SS16\]: the Mohr circle of the stress at every CP of sample 1, under uniaxial
//! tension and under pure shear: centre $(\sigma_{xx} + \sigma_{yy})/2$ and radius
//! $\sqrt{((\sigma_{xx} - \sigma_{yy})/2)^2 + \sigma_{xy}^2}$, over $\sigma_0$. A model exact in
//! uniform fields draws one circle (centre 1/2 and radius 1/2 in tension, centre 0 and radius 1
//! in pure shear); scatter fattens it into a band.

use rbsm_io::results::OutputFile;
use rbsm_io::{CsvTable, Field};

use super::{Artefact, manifest_row};
use crate::output::{ArtefactOutput, SummaryRow};
use crate::{Case, ErrorStats, PaperError, Stress, Study};

/// The file for uniaxial tension.
pub const FILE_UNIAXIAL: &str = "fig07_mohr_uniaxial.csv";
/// The file for pure shear.
pub const FILE_PURE_SHEAR: &str = "fig07_mohr_pure_shear.csv";

/// The artefact entry.
pub const ARTEFACT: Artefact = Artefact {
    id: "fig07",
    cases: &[Case::PLATE_UNIAXIAL, Case::PLATE_PURE_SHEAR],
    files: &[FILE_UNIAXIAL, FILE_PURE_SHEAR],
    build,
};

/// Centre and radius of the Mohr circle of $(\sigma_{xx}, \sigma_{yy}, \sigma_{xy})$.
pub fn mohr(s: [f64; 3]) -> (f64, f64) {
    let centre = 0.5 * (s[0] + s[1]);
    let half = 0.5 * (s[0] - s[1]);
    (centre, half.hypot(s[2]))
}

fn build(study: &Study) -> Result<ArtefactOutput, PaperError> {
    let mut files = Vec::new();
    let mut summary = Vec::new();
    let mut manifest = Vec::new();
    for (file, case, caption) in [
        (
            FILE_UNIAXIAL,
            Case::PLATE_UNIAXIAL,
            "Fig. 7: Mohr circle (centre and radius over sigma0) of every CP; sample 1; uniaxial tension along y",
        ),
        (
            FILE_PURE_SHEAR,
            Case::PLATE_PURE_SHEAR,
            "Fig. 7: Mohr circle (centre and radius over sigma0) of every CP; sample 1; pure shear",
        ),
    ] {
        let mut table = CsvTable::new(&[
            "model",
            "stress",
            "x_mm",
            "y_mm",
            "center_over_sigma0",
            "radius_over_sigma0",
        ]);
        for run in study.runs(case) {
            for stress in Stress::ALL {
                let Some(circles) = run
                    .cps
                    .iter()
                    .map(|cp| Some((mohr(cp.stress(stress)?), mohr(run.reference.at(cp.x)))))
                    .collect::<Option<Vec<((f64, f64), (f64, f64))>>>()
                else {
                    continue;
                };
                for (cp, ((c, r), _)) in run.cps.iter().zip(&circles) {
                    table.push(
                        file,
                        vec![
                            run.model.into(),
                            stress.name().into(),
                            cp.x.x.into(),
                            cp.x.y.into(),
                            Field::Float(*c),
                            Field::Float(*r),
                        ],
                    )?;
                }
                for (component, pick) in [("mohr_center", 0usize), ("mohr_radius", 1usize)] {
                    let value = |p: (f64, f64)| if pick == 0 { p.0 } else { p.1 };
                    if let Some(e) =
                        ErrorStats::of(circles.iter().map(|&(a, b)| (value(a), value(b))))
                    {
                        summary.push(SummaryRow {
                            artefact: ARTEFACT.id,
                            model: run.model.to_owned(),
                            stress: stress.name(),
                            load: case.load.name(),
                            region: "all",
                            component,
                            n_cp: e.n,
                            rms_error: e.rms,
                            max_abs_error: e.max_abs,
                            reference: run.reference.name(),
                        });
                    }
                }
            }
            manifest.push(manifest_row(
                study,
                file,
                ARTEFACT.id,
                caption,
                run,
                run.cps.len(),
            ));
        }
        files.push(OutputFile {
            name: file.to_owned(),
            table,
        });
    }
    Ok(ArtefactOutput {
        id: ARTEFACT.id,
        files,
        summary,
        manifest,
    })
}

#[cfg(test)]
mod tests {
    use super::mohr;

    #[test]
    fn mohr_circles_of_the_exact_states() {
        assert_eq!(mohr([0.0, 1.0, 0.0]), (0.5, 0.5));
        assert_eq!(mohr([1.0, -1.0, 0.0]), (0.0, 1.0));
        let (c, r) = mohr([0.0, 0.0, 2.0]);
        assert_eq!((c, r), (0.0, 2.0));
    }
}
