//! Fig. 8 of \[SS16\]: sample 2 (plate with a hole) under equal biaxial tension; the CP stresses
//! on the section $x = 0$ (CPs within $s/2$ of it) against Kirsch's solution,
//! $\sigma_{xx} = S(1 - \tfrac{a^2}{r^2}\cos2\theta)$, $\sigma_{yy} = S(1 + \tfrac{a^2}{r^2}\cos2\theta)$,
//! $\sigma_{xy} = -S\tfrac{a^2}{r^2}\sin2\theta$. The paper: away from the hole ($r > 4r_0$) both
//! models follow elasticity. The RBSM is nearly exact there because its volumetric-strain
//! estimate is exact for an isotropic strain.

use super::Artefact;
use super::section::{self, SectionSpec, Selection};
use crate::output::ArtefactOutput;
use crate::{Case, PaperError, Study};

/// The file written.
pub const FILE: &str = "fig08_biaxial_x0.csv";

/// The artefact entry.
pub const ARTEFACT: Artefact = Artefact {
    id: "fig08",
    cases: &[Case::HOLE_BIAXIAL],
    files: &[FILE],
    build,
};

fn build(study: &Study) -> Result<ArtefactOutput, PaperError> {
    let (selection, caption) = (
        Selection::Vertical(0.0),
        "Fig. 8: CP stresses over sigma0 on the section x = 0 (CPs within s/2); sample 2; equal \
         biaxial tension; against Kirsch"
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
