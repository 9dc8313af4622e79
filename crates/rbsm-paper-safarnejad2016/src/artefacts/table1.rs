//! Table 1 of \[SS16\]: sample 1 under uniaxial tension along $y$; mean, population standard
//! deviation, maximum and minimum over all CPs of $\nu_{CP}/\nu_0$ and of the three stress
//! components over $\sigma_0$, for each model, beside the paper's values
//! (`data/safarnejad2016/table1.csv`; models the paper did not run get empty paper fields).
//! The exact values are $\nu/\nu_0 = 1$, $\sigma_{yy}/\sigma_0 = 1$ and zero shear and lateral stress.

use super::{Artefact, cp_table};
use crate::output::ArtefactOutput;
use crate::{Case, PaperError, Study};

/// The file written.
pub const FILE: &str = "table1_uniaxial.csv";

/// The artefact entry.
pub const ARTEFACT: Artefact = Artefact {
    id: "table1",
    cases: &[Case::PLATE_UNIAXIAL],
    files: &[FILE],
    build,
};

fn build(study: &Study) -> Result<ArtefactOutput, PaperError> {
    cp_table::build(
        study,
        ARTEFACT.id,
        FILE,
        "Table 1: statistics over all CPs of nu/nu0 and sigma/sigma0; sample 1 (100 mm square); \
         uniaxial tension along y; ours beside the paper's",
        Case::PLATE_UNIAXIAL,
        true,
        &crate::paper::table1()?,
    )
}
