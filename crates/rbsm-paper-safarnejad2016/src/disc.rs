//! Sample 3 of \[SS16\]: the Brazilian disc, $D = 300$ mm, $s = 3$ mm, compressed along $y$
//! (Figs. 13, 14), in two variants.
//!
//! * **Point load** (displacement control): the pole nuclei $(0, \pm R)$ are moved towards each
//!   other, $v = \mp\delta/2$, with $u = 0$ at both (the exact solution has $u = 0$ there, and this
//!   removes the rigid motions). $\sigma_0 = 2P/(\pi D t)$ with $P$ the computed reaction at the
//!   top pole; the reference is the point-load solution.
//! * **Arc load** (force control): a uniform radial pressure $p$ on the two arcs of half-angle
//!   $\alpha_c$ about the poles. Each boundary cell receives the nodal force $p\,t\,\ell_I$
//!   towards the centre, with $\ell_I$ the length of its boundary segments (the halves of the
//!   rim's chords next to its nucleus) inside the arc (the geometry crate's one arc rule,
//!   [`Tessellation::lengths_in_sector`], which the `rbsm` CLI uses too); so the nuclei within
//!   the arc are loaded and the lumped lengths add up to the loaded part of the rim polygon.
//!   $u = 0$ at both poles and $v = 0$ at the bottom pole hold the disc against rigid motion
//!   (the loads balance by symmetry, so these supports carry only round-off).
//!   $\sigma_0 = 2P/(\pi D t)$ with $P$ the applied vertical resultant on the top arc; the
//!   reference is Hondros' solution with the same resultant and half-angle. A rigid platen over
//!   the arc (displacement control) would not give a uniform pressure, so it is not used here.
//!
//! The rim nuclei are equally spaced, even in number and start at the top pole, so both poles
//! are nuclei and the loaded sets are mirror images of each other.

use rbsm_analytic::{BrazilianPointLoad, Hondros};
use rbsm_geometry::{CellId, Domain, GeometryError, Point2, Sector, Tessellation, Vector2};
use rbsm_kinematics::{Component, Kinematics};
use rbsm_material::ElasticLaw;
use rbsm_solver::{BoundaryConditions, solve};

use crate::solved::{CaseError, Solved, cells};
use crate::{EPS0, Load, Reference, Scale};

/// The disc of diameter $D$ at the origin.
pub(crate) fn domain(scale: Scale) -> Result<Domain, GeometryError> {
    Domain::try_disc(Point2::origin(), 0.5 * scale.disc_diameter())
}

/// The arc-load nodal forces: `(cell, force)` for every rim cell with boundary length inside
/// one of the two arcs, in increasing cell id, for the pressure `p` (MPa): the geometry crate's
/// one arc rule ([`Tessellation::lengths_in_sector`]), the force radial towards the centre.
pub(crate) fn arc_forces(
    tess: &Tessellation,
    thickness: f64,
    p: f64,
    alpha: f64,
) -> Vec<(CellId, Vector2)> {
    let centre = Point2::origin();
    // The disc's domain is built in this module, with its `rim`.
    let rim = tess.part_id("rim").expect("the disc has a rim");
    let mut lengths: Vec<(CellId, f64)> = [Vector2::new(0.0, 1.0), Vector2::new(0.0, -1.0)]
        .into_iter()
        .flat_map(|axis| {
            let sector = Sector {
                centre,
                axis,
                half_angle: alpha,
            };
            tess.lengths_in_sector(rim, &sector)
        })
        .collect();
    lengths.sort_by_key(|(c, _)| *c);
    lengths
        .into_iter()
        .map(|(cell, ell)| {
            let x = tess.nucleus(cell) - centre;
            (cell, -(p * thickness * ell) * x / x.norm())
        })
        .collect()
}

/// Solves one load of sample 3.
pub(crate) fn solve_load(
    kin: &dyn Kinematics,
    tess: &Tessellation,
    law: &ElasticLaw,
    scale: Scale,
    load: Load,
    arc_half_angle: f64,
) -> Result<Solved, CaseError> {
    let d = scale.disc_diameter();
    let r = 0.5 * d;
    let t = law.thickness();
    let rim = cells(tess, "rim");
    let top = crate::plate::nearest(tess, Point2::new(0.0, r), &rim);
    let bottom = crate::plate::nearest(tess, Point2::new(0.0, -r), &rim);
    let mut bcs = BoundaryConditions::new(kin, tess);
    bcs.fix(&[top, bottom], Component::U, 0.0)?;
    match load {
        Load::Point => {
            // Shorten the diameter by δ = ε0 D.
            let delta = EPS0 * d;
            bcs.fix(&[top], Component::V, -0.5 * delta)?;
            bcs.fix(&[bottom], Component::V, 0.5 * delta)?;
            let sol = solve(kin, tess, law, &bcs)?;
            let p = -sol.reaction(&[top], Component::V);
            let reference = BrazilianPointLoad::try_new(d, p, t)?;
            Ok(Solved {
                solution: sol,
                sigma0: reference.sigma0(),
                reference: Reference::PointLoad(reference),
            })
        }
        Load::Arc => {
            bcs.fix(&[bottom], Component::V, 0.0)?;
            // Any pressure gives the same normalised field; E0 ε0 keeps the numbers familiar.
            let p = law.e() * EPS0;
            let mut resultant = 0.0;
            for (cell, f) in arc_forces(tess, t, p, arc_half_angle) {
                bcs.add_force(cell, Component::U, f.x)?;
                bcs.add_force(cell, Component::V, f.y)?;
                if tess.nucleus(cell).y > 0.0 {
                    resultant -= f.y;
                }
            }
            let sol = solve(kin, tess, law, &bcs)?;
            let reference = Hondros::from_resultant(d, resultant, arc_half_angle, t)?;
            Ok(Solved {
                solution: sol,
                sigma0: reference.sigma0(),
                reference: Reference::Hondros(reference),
            })
        }
        other => unreachable!("sample 3 has no load `{}`", other.name()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arc_forces_add_up_to_the_arc() {
        let scale = Scale::Quick;
        let tess = Tessellation::try_random(
            &domain(scale).unwrap(),
            &rbsm_geometry::NucleiParams::new(3.0, 7),
        )
        .unwrap();
        let alpha = 5f64.to_radians();
        let r = 0.5 * scale.disc_diameter();
        let forces = arc_forces(&tess, 1.0, 1.0, alpha);
        // Mirror-symmetric sets of loaded nuclei, nearly the arc's chord as resultant.
        assert!(
            forces.len() >= 4 && forces.len().is_multiple_of(2),
            "{}",
            forces.len()
        );
        let total = forces.iter().fold(Vector2::zeros(), |acc, (_, f)| acc + f);
        assert!(total.norm() < 1e-12, "{total:?}");
        let top: f64 = forces
            .iter()
            .filter(|(c, _)| tess.nucleus(*c).y > 0.0)
            .map(|(_, f)| -f.y)
            .sum();
        let exact = 2.0 * r * alpha.sin();
        assert!((top / exact - 1.0).abs() < 2e-3, "{top} vs {exact}");
        // Every loaded nucleus lies within the arc (the arc ends fall between rim nuclei).
        for (c, _) in &forces {
            let x = tess.nucleus(*c);
            assert!(x.x.abs() <= r * alpha.sin() + 1e-9, "{x:?}");
        }
    }
}
