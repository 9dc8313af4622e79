//! Fig. 9 of \[SS16\]: sample 2 under equal biaxial tension; the CPs within 2 mm of the hole
//! (steep gradient: the hoop stress is $2S$ on the hole) against Kirsch, with their polar
//! coordinates. The paper: here the RBSM, thanks to its rotations, is closer to elasticity than
//! the FE-RBSM, whose constant-strain triangles smear the gradient.

use super::Artefact;
use super::section::{self, SectionSpec, Selection};
use crate::output::ArtefactOutput;
use crate::{Case, PaperError, Study};

/// The file written.
pub const FILE: &str = "fig09_biaxial_near_hole.csv";

/// The artefact entry.
pub const ARTEFACT: Artefact = Artefact {
    id: "fig09",
    cases: &[Case::HOLE_BIAXIAL],
    files: &[FILE],
    build,
};

fn build(study: &Study) -> Result<ArtefactOutput, PaperError> {
    let (selection, caption) = (
        Selection::NearHole,
        "Fig. 9: CP stresses over sigma0 of the CPs within 2 mm of the hole; against the polar \
         angle; sample 2; equal biaxial tension; against Kirsch"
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
