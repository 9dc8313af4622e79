//! Sample 1 of \[SS16\]: the 100 mm square without a hole, $s = 5$ mm, under uniaxial tension
//! along $y$ (Table 1) and "pure shear" $\sigma_{xx} = -\sigma_{yy}$ (Table 2), both with roller
//! conditions so the uniform stress state is the exact solution.

use rbsm_analytic::Stress;
use rbsm_geometry::{CellId, Domain, GeometryError, Point2, Tessellation};
use rbsm_kinematics::{Component, Kinematics};
use rbsm_material::ElasticLaw;
use rbsm_solver::{BoundaryConditions, solve};

use crate::solved::{CaseError, Solved, cells};
use crate::{EPS0, Load, Reference, Scale};

/// The square $[-L/2, L/2]^2$.
pub(crate) fn domain(scale: Scale) -> Result<Domain, GeometryError> {
    let h = 0.5 * scale.plate_side();
    Domain::try_rectangle(-h, -h, h, h)
}

/// Solves one load of sample 1 and normalises it by the reaction on the loaded edge.
pub(crate) fn solve_load(
    kin: &dyn Kinematics,
    tess: &Tessellation,
    law: &ElasticLaw,
    scale: Scale,
    load: Load,
) -> Result<Solved, CaseError> {
    let side = scale.plate_side();
    let mut bcs = BoundaryConditions::new(kin, tess);
    let (top, bottom) = (cells(tess, "top"), cells(tess, "bottom"));
    let (left, right) = (cells(tess, "left"), cells(tess, "right"));
    match load {
        Load::Uniaxial => {
            // v = ε0 y on the top and bottom nuclei, u free; u = 0 at the bottom nucleus nearest
            // x = 0 against the rigid translation. The lateral edges are free.
            let g = [[0.0, 0.0], [0.0, EPS0]];
            bcs.fix_affine(tess, &bottom, Component::V, [0.0; 2], g)?;
            bcs.fix_affine(tess, &top, Component::V, [0.0; 2], g)?;
            let anchor = nearest(tess, Point2::new(0.0, -0.5 * side), &bottom);
            bcs.fix(&[anchor], Component::U, 0.0)?;
            let sol = solve(kin, tess, law, &bcs)?;
            let sigma0 = sol.reaction(&top, Component::V) / (side * law.thickness());
            Ok(Solved {
                solution: sol,
                sigma0,
                reference: Reference::Uniform(Stress::new(0.0, 1.0, 0.0)),
            })
        }
        Load::PureShear => {
            // u = ε0 x on the lateral edges, v = −ε0 y on the top and bottom (corners both).
            let g = [[EPS0, 0.0], [0.0, -EPS0]];
            for side_cells in [&left, &right] {
                bcs.fix_affine(tess, side_cells, Component::U, [0.0; 2], g)?;
            }
            for side_cells in [&bottom, &top] {
                bcs.fix_affine(tess, side_cells, Component::V, [0.0; 2], g)?;
            }
            let sol = solve(kin, tess, law, &bcs)?;
            let sigma0 = sol.reaction(&right, Component::U) / (side * law.thickness());
            Ok(Solved {
                solution: sol,
                sigma0,
                reference: Reference::Uniform(Stress::new(1.0, -1.0, 0.0)),
            })
        }
        other => unreachable!("sample 1 has no load `{}`", other.name()),
    }
}

/// The cell of `among` nearest to `p`.
///
/// # Panics
/// If `among` is empty (every boundary part of a generated tessellation has nuclei).
pub(crate) fn nearest(tess: &Tessellation, p: Point2, among: &[CellId]) -> CellId {
    tess.nearest_cell(p, Some(among))
        .expect("a boundary part of a generated tessellation has nuclei")
}
