//! One module per table and figure of \[SS16\], and one for a study the paper did not make
//! (near-hole convergence), each with its [`Artefact`] entry: the load cases it needs, the files
//! it writes and how it builds them from a [`Study`].
//!
//! | id | file(s) | what |
//! |---|---|---|
//! | `table1` | `table1_uniaxial.csv` | CP statistics, sample 1, uniaxial tension |
//! | `table2` | `table2_pure_shear.csv` | CP statistics, sample 1, pure shear |
//! | `fig07` | `fig07_mohr_uniaxial.csv`, `fig07_mohr_pure_shear.csv` | Mohr circle of every CP |
//! | `fig08` | `fig08_biaxial_x0.csv` | sample 2, biaxial, section $x = 0$ |
//! | `fig09` | `fig09_biaxial_near_hole.csv` | sample 2, biaxial, CPs within 2 mm of the hole |
//! | `fig10` | `fig10_uniaxial_x0.csv` | sample 2, uniaxial, section $x = 0$ |
//! | `fig11` | `fig11_uniaxial_x75.csv` | sample 2, uniaxial, section $x = W/4$ (75 mm) |
//! | `fig12` | `fig12_uniaxial_near_hole.csv` | sample 2, uniaxial, CPs within 2 mm of the hole |
//! | `fig13` | `fig13_brazilian_y0.csv` | sample 3, point and arc load, section $y = 0$ |
//! | `fig14` | `fig14_brazilian_y75.csv` | sample 3, point and arc load, section $y = D/4$ (75 mm) |
//! | `ensemble` | `ensemble/table1_ensemble.csv`, `ensemble/table2_ensemble.csv`, `ensemble/tables_per_mesh.csv`, `ensemble/rbsm_geometry_sensitivity.csv` | not in the paper: Tables 1–2 over seeds 1–100 of sample 1 with the paper's value's percentile; the RBSM's CP scatter against $d_{\min}/s$ and a boundary margin |
//! | `hole_convergence` | `hole_convergence.csv`, `hole_convergence_mean.csv` | not in the paper: sample 2, uniaxial, error near the hole (and at $r > 4 r_0$) against Kirsch for $s = 6, 3, 1.5$ mm on three seeds, every model |

mod cp_table;
pub mod ensemble;
pub mod fig07;
pub mod fig08;
pub mod fig09;
pub mod fig10;
pub mod fig11;
pub mod fig12;
pub mod fig13;
pub mod fig14;
pub mod hole_convergence;
mod section;
pub mod table1;
pub mod table2;

use std::fs;
use std::path::Path;

use rbsm_io::results::OutputFile;
use rbsm_io::{CsvTable, Field};

use crate::output::{
    ArtefactOutput, MANIFEST_FILE, MANIFEST_HEADER, ManifestRow, SUMMARY_FILE, SUMMARY_HEADER,
};
use crate::{Case, PaperError, Study};

/// A table or figure of the paper, or the convergence study.
#[derive(Debug, Clone, Copy)]
pub struct Artefact {
    /// Its id (`table1`, `fig08`, …), as given to `--only`.
    pub id: &'static str,
    /// The load cases it needs.
    pub cases: &'static [Case],
    /// The files it writes.
    pub files: &'static [&'static str],
    build: fn(&Study) -> Result<ArtefactOutput, PaperError>,
}

impl Artefact {
    /// Builds the artefact from a study in which its cases are prepared.
    ///
    /// # Errors
    /// [`PaperError::Io`] for a non-finite number, [`PaperError::Csv`] for a malformed
    /// transcription.
    ///
    /// # Panics
    /// If a needed case was not prepared ([`build_all`] prepares them).
    pub fn build(&self, study: &Study) -> Result<ArtefactOutput, PaperError> {
        (self.build)(study)
    }
}

/// Every artefact, in output order.
pub const ALL: &[Artefact] = &[
    table1::ARTEFACT,
    table2::ARTEFACT,
    fig07::ARTEFACT,
    fig08::ARTEFACT,
    fig09::ARTEFACT,
    fig10::ARTEFACT,
    fig11::ARTEFACT,
    fig12::ARTEFACT,
    fig13::ARTEFACT,
    fig14::ARTEFACT,
    hole_convergence::ARTEFACT,
    ensemble::ARTEFACT,
];

/// The artefact with this id.
///
/// # Errors
/// [`PaperError::UnknownArtefact`] listing the valid ids.
pub fn find(id: &str) -> Result<&'static Artefact, PaperError> {
    ALL.iter()
        .find(|a| a.id == id)
        .ok_or_else(|| PaperError::UnknownArtefact {
            id: id.to_owned(),
            valid: ALL.iter().map(|a| a.id).collect::<Vec<_>>().join(", "),
        })
}

/// Prepares the cases the artefacts need and builds them, in the order given.
///
/// # Errors
/// The first failing step's error.
pub fn build_all(
    study: &mut Study,
    artefacts: &[&Artefact],
    progress: &(dyn Fn(&str) + Sync),
) -> Result<Vec<ArtefactOutput>, PaperError> {
    let cases: Vec<Case> = artefacts
        .iter()
        .flat_map(|a| a.cases.iter().copied())
        .collect();
    study.prepare(&cases, progress)?;
    artefacts
        .iter()
        .map(|a| {
            let start = std::time::Instant::now();
            let out = a.build(study)?;
            progress(&format!(
                "{}: {} in {:.2} s",
                a.id,
                out.files
                    .iter()
                    .map(|f| format!("{} ({} rows)", f.name, f.table.len()))
                    .collect::<Vec<_>>()
                    .join(", "),
                start.elapsed().as_secs_f64()
            ));
            Ok(out)
        })
        .collect()
}

/// The names and values of the three normalised stress components.
pub(crate) const STRESS_COMPONENTS: [(&str, &str); 3] = [
    ("sigma_xx", "sigma_xx_over_sigma0"),
    ("sigma_yy", "sigma_yy_over_sigma0"),
    ("sigma_xy", "sigma_xy_over_sigma0"),
];

/// A manifest row for one run's share of a file.
pub(crate) fn manifest_row(
    study: &Study,
    file: &str,
    artefact: &'static str,
    caption: &str,
    run: &crate::Run,
    n_cp: usize,
) -> ManifestRow {
    let sample = run.case.sample;
    ManifestRow {
        file: file.to_owned(),
        artefact,
        caption: caption.to_owned(),
        sample: Some(sample.number()),
        load: Some(run.case.load.name()),
        model: Some(run.model.to_owned()),
        seed: Some(study.config().seeds.of(sample)),
        s_mm: Some(sample.cell_size()),
        d_min_mm: Some(sample.d_min()),
        n_cells: Some(run.n_cells),
        n_cp: Some(n_cp),
    }
}

/// Position of an artefact id in the canonical output order (unknown ids last).
fn order_of(id: &str) -> usize {
    ALL.iter()
        .position(|a| a.id == id)
        .unwrap_or(if id == "summary" {
            ALL.len()
        } else {
            ALL.len() + 1
        })
}

/// Rows of an index file: the new ones, plus the previous file's rows of artefacts not
/// regenerated, in canonical artefact order (stable within an artefact).
fn merged_index(
    name: &str,
    header: &[&str],
    key: usize,
    new_rows: Vec<(&'static str, Vec<Field>)>,
    previous: Option<&Path>,
) -> Result<CsvTable, PaperError> {
    let regenerated: Vec<&str> = new_rows.iter().map(|(a, _)| *a).collect();
    let mut rows: Vec<(usize, usize, Vec<Field>)> = Vec::new();
    if let Some(dir) = previous {
        let path = dir.join(name);
        if path.exists() {
            let text = fs::read_to_string(&path).map_err(|source| PaperError::Read {
                path: path.clone(),
                source,
            })?;
            let records = rbsm_io::read_records(name, text.as_bytes())?;
            // A file with another header (an older layout) is replaced, not merged.
            if records
                .first()
                .is_some_and(|h| h.iter().map(String::as_str).eq(header.iter().copied()))
            {
                for r in &records[1..] {
                    let artefact = r.get(key).map(String::as_str).unwrap_or_default();
                    if r.len() == header.len() && !regenerated.contains(&artefact) {
                        let fields = r.iter().map(|f| Field::Text(f.clone())).collect();
                        rows.push((order_of(artefact), rows.len(), fields));
                    }
                }
            }
        }
    }
    for (artefact, fields) in new_rows {
        rows.push((order_of(artefact), rows.len(), fields));
    }
    rows.sort_by_key(|r| (r.0, r.1));
    let mut table = CsvTable::new(header);
    for (_, _, fields) in rows {
        table.push(name, fields)?;
    }
    Ok(table)
}

/// All files of a run: every artefact's files, then `summary.csv` and `MANIFEST.csv`. With
/// `previous` (a partial run), the index files keep the rows of the artefacts not in `outputs`
/// from the files in that folder.
///
/// # Errors
/// [`PaperError::Read`] or [`PaperError::Csv`] for an unreadable previous index file;
/// [`PaperError::Io`] for a non-finite number.
pub fn assemble(
    outputs: &[ArtefactOutput],
    previous: Option<&Path>,
) -> Result<Vec<OutputFile>, PaperError> {
    let mut files: Vec<OutputFile> = outputs.iter().flat_map(|o| o.files.clone()).collect();
    let summary_rows = outputs
        .iter()
        .flat_map(|o| o.summary.iter().map(|r| (r.artefact, r.fields())))
        .collect();
    let summary = merged_index(SUMMARY_FILE, &SUMMARY_HEADER, 0, summary_rows, previous)?;
    let mut manifest_rows: Vec<(&'static str, Vec<Field>)> = outputs
        .iter()
        .flat_map(|o| o.manifest.iter().map(|r| (r.artefact, r.fields())))
        .collect();
    let summary_entry = ManifestRow {
        file: SUMMARY_FILE.into(),
        artefact: "summary",
        caption: "rms and largest error of the CP stresses against the elastic reference per \
                  artefact and model and load and region and component (in units of sigma0)"
            .into(),
        sample: None,
        load: None,
        model: None,
        seed: None,
        s_mm: None,
        d_min_mm: None,
        n_cells: None,
        n_cp: None,
    };
    manifest_rows.push(("summary", summary_entry.fields()));
    let manifest = merged_index(MANIFEST_FILE, &MANIFEST_HEADER, 1, manifest_rows, previous)?;
    files.push(OutputFile {
        name: SUMMARY_FILE.into(),
        table: summary,
    });
    files.push(OutputFile {
        name: MANIFEST_FILE.into(),
        table: manifest,
    });
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::SummaryRow;
    use rbsm_io::results::write_folder;

    fn row(artefact: &'static str, model: &str) -> SummaryRow {
        SummaryRow {
            artefact,
            stress: "raw",
            model: model.into(),
            load: "uniaxial",
            region: "all",
            component: "sigma_xx",
            n_cp: 3,
            rms_error: 0.5,
            max_abs_error: 1.0,
            reference: "uniform",
        }
    }

    fn output(id: &'static str, model: &str) -> ArtefactOutput {
        let mut t = CsvTable::new(&["a"]);
        t.push("x", vec![Field::Float(1.0)]).unwrap();
        ArtefactOutput {
            id,
            files: vec![OutputFile {
                name: format!("{id}.csv"),
                table: t,
            }],
            summary: vec![row(id, model)],
            manifest: vec![],
        }
    }

    #[test]
    fn partial_runs_merge_the_index_files() {
        let dir = std::env::temp_dir().join(format!("rbsm-paper-merge-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        let full = assemble(&[output("table1", "a"), output("fig10", "a")], None).unwrap();
        write_folder(&dir, &full).unwrap();
        // Regenerate fig10 only: table1's row stays, fig10's is replaced, order is canonical.
        let partial = assemble(&[output("fig10", "b")], Some(&dir)).unwrap();
        let summary = partial.iter().find(|f| f.name == SUMMARY_FILE).unwrap();
        let rows = rbsm_io::read_records("s", summary.table.as_str().as_bytes()).unwrap();
        assert_eq!(rows.len(), 3);
        assert_eq!((rows[1][0].as_str(), rows[1][1].as_str()), ("table1", "a"));
        assert_eq!((rows[2][0].as_str(), rows[2][1].as_str()), ("fig10", "b"));
        write_folder(&dir, &partial).unwrap();
        // No staging folder is left behind, and the untouched file is still there.
        assert!(dir.join("table1.csv").exists());
        let leftovers: Vec<_> = fs::read_dir(dir.parent().unwrap())
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| {
                e.file_name()
                    .to_string_lossy()
                    .starts_with(&format!(".{}.", dir.file_name().unwrap().to_string_lossy()))
            })
            .collect();
        assert!(leftovers.is_empty());
        fs::remove_dir_all(&dir).unwrap();
    }
}
