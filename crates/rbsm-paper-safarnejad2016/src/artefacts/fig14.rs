//! Fig. 14 of \[SS16\]: sample 3, the Brazilian disc; the CP stresses on the section $y = 75$ mm
//! ($y = D/4$; 25 mm on the quick 100 mm disc), for the point load and the arc load, against
//! their references. The paper: the FE-RBSM scatters much less than the RBSM.

use super::Artefact;
use super::section::{self, SectionSpec, Selection};
use crate::output::ArtefactOutput;
use crate::{Case, PaperError, Study};

/// The file written.
pub const FILE: &str = "fig14_brazilian_y75.csv";

/// The artefact entry.
pub const ARTEFACT: Artefact = Artefact {
    id: "fig14",
    cases: &[Case::DISC_POINT, Case::DISC_ARC],
    files: &[FILE],
    build,
};

fn build(study: &Study) -> Result<ArtefactOutput, PaperError> {
    let scale = study.config().scale;
    let (selection, caption) = {
        let y0 = 0.25 * scale.disc_diameter();
        (
            Selection::Horizontal(y0),
            format!(
                "Fig. 14: CP stresses over sigma0 = 2P/(pi D t) on the section y = {y0} mm (CPs \
                 within s/2); sample 3 (Brazilian disc); point load against the point-load \
                 solution and arc load against Hondros"
            ),
        )
    };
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
