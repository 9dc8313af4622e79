//! A plate with a hole, from the library: tessellate, solve with two kinematics, print the
//! stress concentration.
//!
//! A 100 mm square plate with a central circular hole of radius $r_0 = 5$ mm, random nuclei of
//! mean cell size $s = 2.5$ mm (about 1 600 cells), plane stress ($E = 30\,000$ MPa, $\nu = 0.2$,
//! $t = 1$ mm), pulled along $x$ under displacement control: $u = \varepsilon_0 x$ on the lateral
//! edges ($v$ free there), $v = 0$ at the left-edge nucleus nearest $y = 0$. The far-field stress
//! is $\sigma_0 = R/(H t)$ from the reaction $R$ on the right edge; Kirsch's solution for an
//! infinite plate gives $\sigma_{xx}(0, y) = \sigma_0\,(1 + \tfrac12 (r_0/y)^2 + \tfrac32 (r_0/y)^4)$
//! on the line $x = 0$, $3\sigma_0$ at the hole's poles $(0, \pm r_0)$. The program prints the
//! largest $\sigma_{xx}/\sigma_0$ at the contact points next to the poles: below 3, since a
//! contact point's stress is an average over a cell-sized neighbourhood of a field that falls
//! from $3\sigma_0$ to $2.07\sigma_0$ within $1.2\,r_0$ (docs/src/kinematics/index.md, "Accuracy"
//! studies this convergence).
//!
//! ```sh
//! cargo run --release -p rbsm-solver --example plate_with_hole
//! ```
//!
//! The solver crate's tests run it (`tests/solver/patch.rs`), so it stays runnable.

use rbsm_geometry::{CellId, Domain, Hole, NucleiParams, Outline, Point2, Tessellation};
use rbsm_kinematics::{BeamParticle, Component, FeCst, Kinematics};
use rbsm_material::ElasticLaw;
use rbsm_solver::{BoundaryConditions, cp_states, solve};

/// Imposed strain $\varepsilon_0$.
const EPS0: f64 = 1e-4;
/// Half the plate's side (mm).
const HALF: f64 = 50.0;
/// Hole radius $r_0$ (mm).
const R0: f64 = 5.0;
/// Mean cell size $s$ (mm).
const S: f64 = 2.5;

/// The stress concentration of one kinematics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Concentration {
    /// Far-field stress $\sigma_0 = R/(H t)$ (MPa).
    pub sigma0: f64,
    /// The largest $\sigma_{xx}/\sigma_0$ at the contact points within $s$ of the hole and
    /// within $s$ of the line $x = 0$ (the poles).
    pub at_poles: f64,
}

/// Tessellates the plate and solves it with `kin`.
///
/// # Errors
/// The geometry's or the solver's errors (none for these constants).
pub fn concentration(
    kin: &dyn Kinematics,
    tess: &Tessellation,
    law: &ElasticLaw,
) -> Result<Concentration, Box<dyn std::error::Error>> {
    let cells = |name: &str| -> Vec<CellId> {
        // The rectangle's tags exist by construction.
        tess.cells_on_part(tess.part_id(name).expect("a rectangle's tag"))
    };
    let (left, right) = (cells("left"), cells("right"));
    let mut bcs = BoundaryConditions::new(kin, tess);
    let grad = [[EPS0, 0.0], [0.0, 0.0]];
    bcs.fix_affine(tess, &left, Component::U, [0.0; 2], grad)?;
    bcs.fix_affine(tess, &right, Component::U, [0.0; 2], grad)?;
    let anchor = tess
        .nearest_cell(Point2::new(-HALF, 0.0), Some(&left))
        .expect("the left edge has nuclei");
    bcs.fix(&[anchor], Component::V, 0.0)?;
    let sol = solve(kin, tess, law, &bcs)?;
    let sigma0 = sol.reaction(&right, Component::U) / (2.0 * HALF * law.thickness());
    let cps = kin.contact_points(tess);
    let states = cp_states(kin, tess, law, &cps, &sol.q);
    let at_poles = cps
        .iter()
        .zip(&states)
        .filter(|(cp, _)| cp.x.coords.norm() < R0 + S && cp.x.x.abs() < S)
        .map(|(_, st)| st.sigma_xy[0] / sigma0)
        .fold(f64::NEG_INFINITY, f64::max);
    Ok(Concentration { sigma0, at_poles })
}

/// The plate's tessellation.
///
/// # Errors
/// The geometry crate's (none for these constants).
pub fn plate() -> Result<Tessellation, rbsm_geometry::GeometryError> {
    let domain = Domain::try_new(
        Outline::Rectangle {
            min: Point2::new(-HALF, -HALF),
            max: Point2::new(HALF, HALF),
        },
        vec![Hole::Circle {
            centre: Point2::origin(),
            radius: R0,
        }],
    )?;
    Tessellation::try_random(&domain, &NucleiParams::new(S, 1))
}

/// Solves the plate with the FE-RBSM and the RBSM and prints each one's far-field stress and
/// concentration; returns them by kinematics id.
///
/// # Errors
/// Those of [`plate`] and [`concentration`].
pub fn run() -> Result<Vec<(&'static str, Concentration)>, Box<dyn std::error::Error>> {
    let tess = plate()?;
    let law = ElasticLaw::try_plane_stress(30_000.0, 0.2)?;
    println!(
        "plate 100 mm x 100 mm, hole r0 = {R0} mm, s = {S} mm: {} cells",
        tess.cell_count()
    );
    let models: [Box<dyn Kinematics>; 2] = [Box::new(FeCst), Box::new(BeamParticle::default())];
    let mut out = Vec::new();
    for kin in &models {
        let c = concentration(kin.as_ref(), &tess, &law)?;
        println!(
            "{:>8}: sigma0 = {:.4} MPa; next to the poles sigma_xx / sigma0 = {:.3} (Kirsch at the hole: 3)",
            kin.id(),
            c.sigma0,
            c.at_poles
        );
        out.push((kin.id(), c));
    }
    Ok(out)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    run().map(|_| ())
}
