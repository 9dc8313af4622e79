//! Sample 2 of \[SS16\]: the square with a central hole of radius $r_0 = 5$ mm, $s = 3$ mm, under
//! equal biaxial tension (Figs. 8, 9) and uniaxial tension along $x$ (Figs. 10–12).
//!
//! The paper does not say along which axis the uniaxial load acts (its figures are lost). We
//! take $x$: then the section $x = 0$ crosses the hole perpendicular to the load, where the
//! stress concentration is ($\sigma_{xx} = 3\sigma_0$ at $(0, \pm r_0)$), which is what a figure of
//! that section is for.
//!
//! The hole's boundary is the decagon through its 10 boundary nuclei. The plate is 60 hole radii
//! wide, so it behaves as an infinite one (Kirsch) to about 0.1 % at full size; on the quick
//! 100 mm plate the finite width shifts the far field by up to about 1 %.

use rbsm_analytic::{Kirsch, KirschLoad};
use rbsm_geometry::{Domain, GeometryError, Hole, Outline, Point2, Tessellation};
use rbsm_kinematics::{Component, Kinematics};
use rbsm_material::ElasticLaw;
use rbsm_solver::{BoundaryConditions, solve};

use crate::plate::nearest;
use crate::solved::{CaseError, Solved, cells};
use crate::{EPS0, HOLE_RADIUS, Load, Reference, Scale};

/// The square $[-L/2, L/2]^2$ with the hole of radius $r_0$ at the origin.
pub(crate) fn domain(scale: Scale) -> Result<Domain, GeometryError> {
    let h = 0.5 * scale.holed_plate_side();
    Domain::try_new(
        Outline::Rectangle {
            min: Point2::new(-h, -h),
            max: Point2::new(h, h),
        },
        vec![Hole::Circle {
            centre: Point2::origin(),
            radius: HOLE_RADIUS,
        }],
    )
}

/// Solves one load of sample 2 and normalises it by the reaction on the right edge.
pub(crate) fn solve_load(
    kin: &dyn Kinematics,
    tess: &Tessellation,
    law: &ElasticLaw,
    scale: Scale,
    load: Load,
) -> Result<Solved, CaseError> {
    let side = scale.holed_plate_side();
    let mut bcs = BoundaryConditions::new(kin, tess);
    let (top, bottom) = (cells(tess, "top"), cells(tess, "bottom"));
    let (left, right) = (cells(tess, "left"), cells(tess, "right"));
    let kirsch_load = match load {
        Load::Uniaxial => {
            // u = ε0 x on the lateral edges (v free); v = 0 at the left-edge nucleus nearest
            // y = 0 against the rigid translation along y.
            let g = [[EPS0, 0.0], [0.0, 0.0]];
            bcs.fix_affine(tess, &left, Component::U, [0.0; 2], g)?;
            bcs.fix_affine(tess, &right, Component::U, [0.0; 2], g)?;
            let anchor = nearest(tess, Point2::new(-0.5 * side, 0.0), &left);
            bcs.fix(&[anchor], Component::V, 0.0)?;
            KirschLoad::UniaxialX
        }
        Load::Biaxial => {
            // u = ε0 x on the lateral edges, v = ε0 y on the top and bottom (corners both).
            let g = [[EPS0, 0.0], [0.0, EPS0]];
            bcs.fix_affine(tess, &left, Component::U, [0.0; 2], g)?;
            bcs.fix_affine(tess, &right, Component::U, [0.0; 2], g)?;
            bcs.fix_affine(tess, &bottom, Component::V, [0.0; 2], g)?;
            bcs.fix_affine(tess, &top, Component::V, [0.0; 2], g)?;
            KirschLoad::EqualBiaxial
        }
        other => unreachable!("sample 2 has no load `{}`", other.name()),
    };
    let sol = solve(kin, tess, law, &bcs)?;
    let sigma0 = sol.reaction(&right, Component::U) / (side * law.thickness());
    Ok(Solved {
        solution: sol,
        sigma0,
        reference: Reference::Kirsch(Kirsch::try_new(HOLE_RADIUS, 1.0, kirsch_load)?),
    })
}
