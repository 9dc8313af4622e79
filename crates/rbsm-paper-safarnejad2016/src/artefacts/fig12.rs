//! Fig. 12 of \[SS16\]: sample 2 under uniaxial tension along $x$; the CPs within 2 mm of the
//! hole against Kirsch, with their polar coordinates. The paper: here the RBSM is closer to
//! elasticity than the FE-RBSM.

use super::Artefact;
use super::section::{self, SectionSpec, Selection};
use crate::output::ArtefactOutput;
use crate::{Case, PaperError, Study};

/// The file written.
pub const FILE: &str = "fig12_uniaxial_near_hole.csv";

/// The artefact entry.
pub const ARTEFACT: Artefact = Artefact {
    id: "fig12",
    cases: &[Case::HOLE_UNIAXIAL],
    files: &[FILE],
    build,
};

fn build(study: &Study) -> Result<ArtefactOutput, PaperError> {
    let (selection, caption) = (
        Selection::NearHole,
        "Fig. 12: CP stresses over sigma0 of the CPs within 2 mm of the hole; against the polar \
         angle; sample 2; uniaxial tension along x; against Kirsch"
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
