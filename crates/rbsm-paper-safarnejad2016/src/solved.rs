//! What a sample module ([`crate::plate`], [`crate::holed_plate`], [`crate::disc`]) needs from
//! the study's side to solve one load case: the solved case it returns ([`Solved`]), how it
//! fails ([`CaseError`]) and the cells of a tagged boundary part ([`cells`]). The study
//! dispatches to the sample modules, and they import this module, not the study.

use rbsm_geometry::{CellId, Tessellation};
use rbsm_solver::Solution;

use crate::Reference;

/// A solved load case before its CPs are evaluated.
pub(crate) struct Solved {
    pub solution: Solution,
    pub sigma0: f64,
    pub reference: Reference,
}

/// What can fail while setting up or solving one case.
#[derive(Debug)]
pub(crate) enum CaseError {
    Solver(rbsm_solver::SolverError),
    Analytic(rbsm_analytic::AnalyticError),
}

impl From<rbsm_solver::SolverError> for CaseError {
    fn from(e: rbsm_solver::SolverError) -> Self {
        CaseError::Solver(e)
    }
}

impl From<rbsm_analytic::AnalyticError> for CaseError {
    fn from(e: rbsm_analytic::AnalyticError) -> Self {
        CaseError::Analytic(e)
    }
}

/// The cells of a tagged boundary part.
///
/// # Panics
/// If the domain has no such part (the samples' domains are built here with known tags).
pub(crate) fn cells(tess: &Tessellation, part: &str) -> Vec<CellId> {
    let id = tess
        .part_id(part)
        .unwrap_or_else(|| panic!("the sample's domain has a part `{part}`"));
    tess.cells_on_part(id)
}
