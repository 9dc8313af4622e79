//! Shared set-up of the solver's integration tests: the paper's sample 1 (100 mm square,
//! s = 5 mm, d_min = 0.8 s, random G-B nuclei) and its two load cases.
#![allow(dead_code)]

use rbsm_geometry::{CellId, Domain, NucleiParams, Point2, Tessellation};
use rbsm_kinematics::{Component, Kinematics};
use rbsm_material::ElasticLaw;
use rbsm_solver::BoundaryConditions;

/// The imposed strain.
pub const EPS0: f64 = 1e-4;

/// Sample 1 with the given seed.
pub fn sample1(seed: u64) -> Tessellation {
    let d = Domain::try_rectangle(-50.0, -50.0, 50.0, 50.0).unwrap();
    Tessellation::try_random(&d, &NucleiParams::new(5.0, seed)).unwrap()
}

/// The cells of a tagged boundary part.
pub fn part(t: &Tessellation, name: &str) -> Vec<CellId> {
    t.cells_on_part(t.part_id(name).unwrap())
}

/// E0 = 30 000 MPa, ν0 = 0.2, plane stress, t = 1 mm.
pub fn law() -> ElasticLaw {
    ElasticLaw::try_plane_stress(30_000.0, 0.2).unwrap()
}

/// Uniaxial tension along y: v = ε0 y on the top and bottom nuclei, u = 0 at the bottom nucleus
/// nearest x = 0 (σ0 = R/(W t) from the reaction on the top edge).
pub fn uniaxial_bcs<K: Kinematics + ?Sized>(k: &K, t: &Tessellation) -> BoundaryConditions {
    let mut bcs = BoundaryConditions::new(k, t);
    let g = [[0.0, 0.0], [0.0, EPS0]];
    let bottom = part(t, "bottom");
    bcs.fix_affine(t, &bottom, Component::V, [0.0; 2], g)
        .unwrap();
    bcs.fix_affine(t, &part(t, "top"), Component::V, [0.0; 2], g)
        .unwrap();
    let c = t
        .nearest_cell(Point2::new(0.0, -50.0), Some(&bottom))
        .unwrap();
    bcs.fix(&[c], Component::U, 0.0).unwrap();
    bcs
}

/// "Pure shear": u = ε0 x on the lateral nuclei, v = −ε0 y on the top and bottom ones.
pub fn pure_shear_bcs<K: Kinematics + ?Sized>(k: &K, t: &Tessellation) -> BoundaryConditions {
    let mut bcs = BoundaryConditions::new(k, t);
    let g = [[EPS0, 0.0], [0.0, -EPS0]];
    for side in ["left", "right"] {
        bcs.fix_affine(t, &part(t, side), Component::U, [0.0; 2], g)
            .unwrap();
    }
    for side in ["bottom", "top"] {
        bcs.fix_affine(t, &part(t, side), Component::V, [0.0; 2], g)
            .unwrap();
    }
    bcs
}

/// Mean and population standard deviation.
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    (
        m,
        (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / n).sqrt(),
    )
}
