//! Tables 1 and 2: statistics of the CP stresses (and, under uniaxial tension, of the CP
//! Poisson ratio) over all CPs of sample 1, ours beside the paper's.

use rbsm_io::results::OutputFile;
use rbsm_io::{CsvTable, Field};

use super::{STRESS_COMPONENTS, manifest_row};
use crate::output::{ArtefactOutput, SummaryRow};
use crate::paper::{PaperRow, lookup};
use crate::{Case, CpSample, ErrorStats, NU0, PaperError, Stats, Stress, Study};

/// The per-CP Poisson ratio under uniaxial tension along $y$, over $\nu_0$:
/// $\nu_{CP}/\nu_0 = -\varepsilon_{xx}/(\varepsilon_{yy}\nu_0)$.
pub(crate) fn nu_over_nu0(cp: &CpSample) -> f64 {
    -cp.eps[0] / cp.eps[1] / NU0
}

/// The same ratio from a stress through plane-stress Hooke's law, for the recovered stress
/// (which has no strain of its own): $\varepsilon_{xx}/\varepsilon_{yy} =
/// (\sigma_{xx} - \nu_0\sigma_{yy})/(\sigma_{yy} - \nu_0\sigma_{xx})$.
pub(crate) fn nu_over_nu0_of_stress(s: [f64; 3]) -> f64 {
    -(s[0] - NU0 * s[1]) / (s[1] - NU0 * s[0]) / NU0
}

/// Builds a statistics table.
pub(crate) fn build(
    study: &Study,
    id: &'static str,
    file: &str,
    caption: &str,
    case: Case,
    with_nu: bool,
    paper: &[PaperRow],
) -> Result<ArtefactOutput, PaperError> {
    let runs = study.runs(case);
    let mut table = CsvTable::new(&[
        "variable",
        "model",
        "stress",
        "mean",
        "std",
        "max",
        "min",
        "paper_mean",
        "paper_std",
        "paper_max",
        "paper_min",
        "n_cp",
    ]);
    let mut summary = Vec::new();
    let mut variables: Vec<(&'static str, &'static str, Option<usize>)> = Vec::new();
    if with_nu {
        variables.push(("nu", "nu_over_nu0", None));
    }
    for (k, (short, long)) in STRESS_COMPONENTS.iter().enumerate() {
        variables.push((short, long, Some(k)));
    }
    for &(short, long, component) in &variables {
        for (run, stress) in runs
            .iter()
            .flat_map(|r| Stress::ALL.into_iter().map(move |s| (r, s)))
        {
            let values: Option<Vec<f64>> = run
                .cps
                .iter()
                .map(|cp| {
                    let sigma = cp.stress(stress)?;
                    Some(match (component, stress) {
                        (Some(k), _) => sigma[k],
                        (None, Stress::Raw) => nu_over_nu0(cp),
                        (None, Stress::Recovered) => nu_over_nu0_of_stress(sigma),
                    })
                })
                .collect();
            let Some(values) = values else {
                continue;
            };
            let Some(s) = Stats::of(&values) else {
                continue;
            };
            let mut row: Vec<Field> = vec![
                long.into(),
                run.model.into(),
                stress.name().into(),
                s.mean.into(),
                s.std.into(),
                s.max.into(),
                s.min.into(),
            ];
            match lookup(paper, long, run.model).filter(|_| stress == Stress::Raw) {
                Some(p) => row.extend(p.iter().map(|&v| Field::Float(v))),
                None => row.extend([Field::Empty, Field::Empty, Field::Empty, Field::Empty]),
            }
            row.push(s.n.into());
            table.push(file, row)?;
            let errors = ErrorStats::of(run.cps.iter().zip(&values).map(|(cp, &v)| {
                let reference = component.map_or(1.0, |k| run.reference.at(cp.x)[k]);
                (v, reference)
            }));
            if let Some(e) = errors {
                summary.push(SummaryRow {
                    artefact: id,
                    model: run.model.to_owned(),
                    stress: stress.name(),
                    load: case.load.name(),
                    region: "all",
                    component: short,
                    n_cp: e.n,
                    rms_error: e.rms,
                    max_abs_error: e.max_abs,
                    reference: run.reference.name(),
                });
            }
        }
    }
    let manifest = runs
        .iter()
        .map(|run| manifest_row(study, file, id, caption, run, run.cps.len()))
        .collect();
    Ok(ArtefactOutput {
        id,
        files: vec![OutputFile {
            name: file.to_owned(),
            table,
        }],
        summary,
        manifest,
    })
}
