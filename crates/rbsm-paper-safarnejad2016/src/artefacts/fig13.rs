//! Fig. 13 of \[SS16\]: sample 3, the Brazilian disc; the CP stresses on the loaded disc's
//! horizontal diameter $y = 0$, normalised by $\sigma_0 = 2P/(\pi D t)$, for the point load
//! (against the point-load solution, $\sigma_{xx}/\sigma_0 = ((D^2 - 4x^2)/(D^2 + 4x^2))^2$ on
//! this line) and the arc load (against Hondros). The paper: the FE-RBSM scatters much less
//! than the RBSM.

use super::Artefact;
use super::section::{self, SectionSpec, Selection};
use crate::output::ArtefactOutput;
use crate::{Case, PaperError, Study};

/// The file written.
pub const FILE: &str = "fig13_brazilian_y0.csv";

/// The artefact entry.
pub const ARTEFACT: Artefact = Artefact {
    id: "fig13",
    cases: &[Case::DISC_POINT, Case::DISC_ARC],
    files: &[FILE],
    build,
};

fn build(study: &Study) -> Result<ArtefactOutput, PaperError> {
    let (selection, caption) = (
        Selection::Horizontal(0.0),
        "Fig. 13: CP stresses over sigma0 = 2P/(pi D t) on the section y = 0 (CPs within s/2); \
         sample 3 (Brazilian disc); point load against the point-load solution and arc load \
         against Hondros"
            .to_owned(),
    );
    section::build(
        study,
        &SectionSpec {
            id: ARTEFACT.id,
            file: FILE,
            caption,
            cases: ARTEFACT.cases,
            selection,
        },
    )
}
