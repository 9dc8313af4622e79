//! Fig. 11 of \[SS16\]: sample 2 under uniaxial tension along $x$; the CP stresses on the section
//! $x = 75$ mm (a quarter of the width from the centre; $x = 25$ mm on the quick 100 mm plate),
//! against Kirsch. The paper: the FE-RBSM scatters much less than the RBSM.

use super::Artefact;
use super::section::{self, SectionSpec, Selection};
use crate::output::ArtefactOutput;
use crate::{Case, PaperError, Study};

/// The file written.
pub const FILE: &str = "fig11_uniaxial_x75.csv";

/// The artefact entry.
pub const ARTEFACT: Artefact = Artefact {
    id: "fig11",
    cases: &[Case::HOLE_UNIAXIAL],
    files: &[FILE],
    build,
};

fn build(study: &Study) -> Result<ArtefactOutput, PaperError> {
    let scale = study.config().scale;
    let (selection, caption) = {
        let x0 = 0.25 * scale.holed_plate_side();
        (
            Selection::Vertical(x0),
            format!(
                "Fig. 11: CP stresses over sigma0 on the section x = {x0} mm (CPs within s/2); \
                 sample 2; uniaxial tension along x; against Kirsch"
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
