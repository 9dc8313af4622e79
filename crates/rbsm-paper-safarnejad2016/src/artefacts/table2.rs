//! Table 2 of \[SS16\]: sample 1 under "pure shear" ($\sigma_{xx} = -\sigma_{yy}$); mean, population
//! standard deviation, maximum and minimum over all CPs of the three stress components over
//! $\sigma_0$, for each model, beside the paper's values (`data/safarnejad2016/table2.csv`).
//! The exact values are $\sigma_{xx}/\sigma_0 = 1$, $\sigma_{yy}/\sigma_0 = -1$, $\sigma_{xy} = 0$.

use super::{Artefact, cp_table};
use crate::output::ArtefactOutput;
use crate::{Case, PaperError, Study};

/// The file written.
pub const FILE: &str = "table2_pure_shear.csv";

/// The artefact entry.
pub const ARTEFACT: Artefact = Artefact {
    id: "table2",
    cases: &[Case::PLATE_PURE_SHEAR],
    files: &[FILE],
    build,
};

fn build(study: &Study) -> Result<ArtefactOutput, PaperError> {
    cp_table::build(
        study,
        ARTEFACT.id,
        FILE,
        "Table 2: statistics over all CPs of sigma/sigma0; sample 1 (100 mm square); pure shear \
         sigma_xx = -sigma_yy; ours beside the paper's",
        Case::PLATE_PURE_SHEAR,
        false,
        &crate::paper::table2()?,
    )
}
