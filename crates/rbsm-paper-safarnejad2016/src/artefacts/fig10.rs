//! Fig. 10 of \[SS16\]: sample 2 under uniaxial tension along $x$; the CP stresses on the section
//! $x = 0$, which crosses the hole perpendicular to the load
//! ($\sigma_{xx} = S(1 + \tfrac{a^2}{2y^2} + \tfrac{3a^4}{2y^4})$, $3S$ at the hole), against Kirsch.
//! The paper: the FE-RBSM scatters much less than the RBSM.

use super::Artefact;
use super::section::{self, SectionSpec, Selection};
use crate::output::ArtefactOutput;
use crate::{Case, PaperError, Study};

/// The file written.
pub const FILE: &str = "fig10_uniaxial_x0.csv";

/// The artefact entry.
pub const ARTEFACT: Artefact = Artefact {
    id: "fig10",
    cases: &[Case::HOLE_UNIAXIAL],
    files: &[FILE],
    build,
};

fn build(study: &Study) -> Result<ArtefactOutput, PaperError> {
    let (selection, caption) = (
        Selection::Vertical(0.0),
        "Fig. 10: CP stresses over sigma0 on the section x = 0 (CPs within s/2); sample 2; \
         uniaxial tension along x; against Kirsch"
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
