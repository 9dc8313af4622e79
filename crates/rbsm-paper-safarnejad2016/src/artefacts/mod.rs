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

use crate::output::ArtefactOutput;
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
) -> crate::output::ManifestRow {
    let sample = run.case.sample;
    crate::output::ManifestRow {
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
