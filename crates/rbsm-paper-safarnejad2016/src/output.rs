//! What the artefacts produce and the columns of the two index files built from it
//! (`summary.csv`, `MANIFEST.csv`; assembled in canonical artefact order by
//! [`crate::artefacts::assemble`]). The folder of results is written by
//! [`rbsm_io::results::write_folder`] and checked by [`rbsm_io::results::compare_folders`].
//!
//! # Partial runs (`--only`)
//! Only the chosen artefacts are recomputed and written; their rows in `summary.csv` and
//! `MANIFEST.csv` are replaced and the other artefacts' rows are kept from the files already in
//! the folder ([`crate::artefacts::assemble`] with `previous`).

use rbsm_io::Field;
use rbsm_io::results::OutputFile;

/// The name of the summary file.
pub const SUMMARY_FILE: &str = "summary.csv";
/// The name of the manifest.
pub const MANIFEST_FILE: &str = "MANIFEST.csv";
/// The columns of `summary.csv`.
pub const SUMMARY_HEADER: [&str; 10] = [
    "artefact",
    "model",
    "stress",
    "load",
    "region",
    "component",
    "n_cp",
    "rms_error",
    "max_abs_error",
    "reference",
];
/// The columns of `MANIFEST.csv`.
pub const MANIFEST_HEADER: [&str; 11] = [
    "file", "artefact", "caption", "sample", "load", "model", "seed", "s_mm", "d_min_mm",
    "n_cells", "n_cp",
];

/// One row of `summary.csv`: the error of one model's CP stresses against the reference over
/// one region of one artefact, in units of $\sigma_0$ ($\nu_0$ for the Poisson ratio).
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryRow {
    /// Artefact id (`table1`, `fig10`, …).
    pub artefact: &'static str,
    /// Model id.
    pub model: String,
    /// Which CP stress: `raw` or `recovered` ([`crate::Stress`]).
    pub stress: &'static str,
    /// Load name.
    pub load: &'static str,
    /// `all`, `far_r_gt_4r0` or `near_2mm`.
    pub region: &'static str,
    /// `sigma_xx`, `sigma_yy`, `sigma_xy`, `nu`, `mohr_center` or `mohr_radius`.
    pub component: &'static str,
    /// Number of CPs in the region.
    pub n_cp: usize,
    /// Root mean square of the error.
    pub rms_error: f64,
    /// Largest absolute error.
    pub max_abs_error: f64,
    /// The reference's name (`uniform`, `kirsch`, `point-load`, `hondros`).
    pub reference: &'static str,
}

/// One row of `MANIFEST.csv`: what a file (or the part of it for one model and load) holds and
/// how it was made. Fields that do not apply are empty.
#[derive(Debug, Clone, PartialEq)]
pub struct ManifestRow {
    /// File name.
    pub file: String,
    /// Artefact id.
    pub artefact: &'static str,
    /// What it shows.
    pub caption: String,
    /// Sample number.
    pub sample: Option<u32>,
    /// Load name.
    pub load: Option<&'static str>,
    /// Model id.
    pub model: Option<String>,
    /// Seed of the nuclei.
    pub seed: Option<u64>,
    /// Mean cell size (mm).
    pub s_mm: Option<f64>,
    /// Minimum nucleus distance (mm).
    pub d_min_mm: Option<f64>,
    /// Number of cells.
    pub n_cells: Option<usize>,
    /// Number of CPs of this model and load in the file.
    pub n_cp: Option<usize>,
}

/// Everything one artefact produces.
#[derive(Debug, Clone)]
pub struct ArtefactOutput {
    /// Artefact id.
    pub id: &'static str,
    /// Its files.
    pub files: Vec<OutputFile>,
    /// Its rows of `summary.csv`.
    pub summary: Vec<SummaryRow>,
    /// Its rows of `MANIFEST.csv`.
    pub manifest: Vec<ManifestRow>,
}

impl SummaryRow {
    pub(crate) fn fields(&self) -> Vec<Field> {
        vec![
            self.artefact.into(),
            self.model.clone().into(),
            self.stress.into(),
            self.load.into(),
            self.region.into(),
            self.component.into(),
            self.n_cp.into(),
            self.rms_error.into(),
            self.max_abs_error.into(),
            self.reference.into(),
        ]
    }
}

impl ManifestRow {
    pub(crate) fn fields(&self) -> Vec<Field> {
        let text = |s: Option<String>| s.map_or(Field::Empty, Field::Text);
        vec![
            self.file.clone().into(),
            self.artefact.into(),
            self.caption.clone().into(),
            self.sample.map_or(Field::Empty, Field::from),
            text(self.load.map(str::to_owned)),
            text(self.model.clone()),
            self.seed
                .map_or(Field::Empty, |s| Field::Text(s.to_string())),
            self.s_mm.into(),
            self.d_min_mm.into(),
            self.n_cells.map_or(Field::Empty, Field::from),
            self.n_cp.map_or(Field::Empty, Field::from),
        ]
    }
}
