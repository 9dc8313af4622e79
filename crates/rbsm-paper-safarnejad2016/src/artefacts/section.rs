//! The figures that plot CP stresses along a line or around the hole (Figs. 8–14), against the
//! reference at each CP's own position.
//!
//! Rows are grouped by model (output order) and load, and sorted along the plot's abscissa
//! ($y$ for a vertical section, $x$ for a horizontal one, the polar angle around the hole) with
//! the CP's index as tie-break, so the order is the same on every machine.

use rbsm_geometry::{Line, Point2, select_in_band, select_near_circle};
use rbsm_io::results::OutputFile;
use rbsm_io::{CsvTable, Field};

use super::{STRESS_COMPONENTS, manifest_row};
use crate::output::{ArtefactOutput, SummaryRow};
use crate::{
    Case, CpSample, ErrorStats, FAR_FIELD_FACTOR, HOLE_RADIUS, NEAR_HOLE_DISTANCE, PaperError, Run,
    Sample, Stress, Study,
};

/// Which CPs a figure shows.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Selection {
    /// The CPs within $s/2$ of a vertical line $x = x_0$ (plotted against $y$).
    Vertical(f64),
    /// The CPs within $s/2$ of a horizontal line $y = y_0$ (plotted against $x$).
    Horizontal(f64),
    /// The CPs within 2 mm of the hole's circle (plotted against the polar angle).
    NearHole,
}

/// A section figure.
pub(crate) struct SectionSpec<'a> {
    pub id: &'static str,
    pub file: &'a str,
    pub caption: String,
    pub cases: &'a [Case],
    pub selection: Selection,
}

/// The region names of `summary.csv`.
pub(crate) const ALL: &str = "all";
pub(crate) const FAR: &str = "far_r_gt_4r0";
pub(crate) const NEAR: &str = "near_2mm";

/// The CPs of `run` that `selection` picks (a section: within `half_width` of its line), sorted
/// along the figure's abscissa ($y$, $x$ or the polar angle) with the CP's index as tie-break.
pub(crate) fn select(run: &Run, selection: Selection, half_width: f64) -> Vec<usize> {
    let points = run.cps.iter().map(|cp| cp.x);
    let (mut chosen, key): (Vec<usize>, fn(&CpSample) -> f64) = match selection {
        Selection::Vertical(x0) => (
            select_in_band(points, &Line::vertical(x0), half_width),
            |cp| cp.x.y,
        ),
        Selection::Horizontal(y0) => (
            select_in_band(points, &Line::horizontal(y0), half_width),
            |cp| cp.x.x,
        ),
        Selection::NearHole => (
            select_near_circle(points, Point2::origin(), HOLE_RADIUS, NEAR_HOLE_DISTANCE),
            |cp| cp.x.y.atan2(cp.x.x),
        ),
    };
    chosen.sort_by(|&a, &b| {
        key(&run.cps[a])
            .total_cmp(&key(&run.cps[b]))
            .then(a.cmp(&b))
    });
    chosen
}

/// Whether a point of sample 2 lies in its far field, $r > 4 r_0$.
pub(crate) fn in_far_field(p: Point2) -> bool {
    p.coords.norm() > FAR_FIELD_FACTOR * HOLE_RADIUS
}

/// The error of each normalised stress component over the CPs `members` (indices into
/// `run.cps`, summed in this order) against the run's reference at each CP's own position:
/// `(component name, error)` for $\sigma_{xx}, \sigma_{yy}, \sigma_{xy}$ of the raw or the
/// recovered stress; empty if there are no members (or the stress was not recovered).
pub(crate) fn stress_errors(
    run: &Run,
    members: &[usize],
    stress: Stress,
) -> Vec<(&'static str, ErrorStats)> {
    let Some(pairs) = members
        .iter()
        .map(|&k| Some((run.cps[k].stress(stress)?, run.reference.at(run.cps[k].x))))
        .collect::<Option<Vec<([f64; 3], [f64; 3])>>>()
    else {
        return Vec::new();
    };
    STRESS_COMPONENTS
        .iter()
        .enumerate()
        .filter_map(|(c, (component, _))| {
            ErrorStats::of(pairs.iter().map(|(v, r)| (v[c], r[c]))).map(|e| (*component, e))
        })
        .collect()
}

pub(crate) fn build(study: &Study, spec: &SectionSpec<'_>) -> Result<ArtefactOutput, PaperError> {
    let near_hole = matches!(spec.selection, Selection::NearHole);
    let with_load = spec.cases.iter().any(|c| c.sample == Sample::Disc);
    let mut header: Vec<&str> = vec!["model", "stress", "x_mm", "y_mm"];
    header.extend(STRESS_COMPONENTS.iter().map(|c| c.1));
    let refs: Vec<String> = STRESS_COMPONENTS
        .iter()
        .map(|c| format!("ref_{}", c.1))
        .collect();
    header.extend(refs.iter().map(String::as_str));
    if near_hole {
        header.extend(["r_mm", "theta_deg"]);
    }
    if with_load {
        header.push("load");
    }
    let mut table = CsvTable::new(&header);
    let mut summary = Vec::new();
    let mut manifest = Vec::new();
    for model in study.model_ids() {
        for &case in spec.cases {
            let Some(run) = study.runs(case).iter().find(|r| r.model == model) else {
                continue;
            };
            let chosen = select(run, spec.selection, 0.5 * case.sample.cell_size());
            let refs: Vec<[f64; 3]> = chosen
                .iter()
                .map(|&k| run.reference.at(run.cps[k].x))
                .collect();
            for stress in Stress::ALL {
                for (&k, r) in chosen.iter().zip(&refs) {
                    let cp = &run.cps[k];
                    let Some(sigma) = cp.stress(stress) else {
                        continue;
                    };
                    let mut row: Vec<Field> = vec![
                        model.into(),
                        stress.name().into(),
                        cp.x.x.into(),
                        cp.x.y.into(),
                    ];
                    row.extend(sigma.iter().map(|&v| Field::Float(v)));
                    row.extend(r.iter().map(|&v| Field::Float(v)));
                    if near_hole {
                        row.push(cp.x.x.hypot(cp.x.y).into());
                        row.push(cp.x.y.atan2(cp.x.x).to_degrees().into());
                    }
                    if with_load {
                        row.push(case.load.name().into());
                    }
                    table.push(spec.file, row)?;
                }
            }
            // Regions of summary.csv.
            let regions: Vec<(&'static str, Vec<usize>)> = if near_hole {
                vec![(NEAR, chosen.clone())]
            } else if case.sample == Sample::HoledPlate {
                vec![
                    (ALL, chosen.clone()),
                    (
                        FAR,
                        chosen
                            .iter()
                            .copied()
                            .filter(|&k| in_far_field(run.cps[k].x))
                            .collect(),
                    ),
                ]
            } else {
                vec![(ALL, chosen.clone())]
            };
            for (region, members) in regions {
                for stress in Stress::ALL {
                    for (component, e) in stress_errors(run, &members, stress) {
                        summary.push(SummaryRow {
                            artefact: spec.id,
                            model: model.to_owned(),
                            stress: stress.name(),
                            load: case.load.name(),
                            region,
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
                spec.file,
                spec.id,
                &spec.caption,
                run,
                chosen.len(),
            ));
        }
    }
    Ok(ArtefactOutput {
        id: spec.id,
        files: vec![OutputFile {
            name: spec.file.to_owned(),
            table,
        }],
        summary,
        manifest,
    })
}
