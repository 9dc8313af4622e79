//! ParaView output of a solution (`.vtu` through `rbsm-io`'s writer), shared by the `rbsm`
//! command and the paper's `reproduce --vtk`.
//!
//! * [`cells_vtu`]: the Voronoi cells as polygons, with cell data `cell` (id),
//!   `displacement_mm` (u, v, 0), `theta_rad` where the kinematics has a rotation, and
//!   `volumetric_strain`: the CP-volume-weighted mean of $\varepsilon_{xx} + \varepsilon_{yy}$
//!   over the CPs of the cell (each CP's volume shared equally by its two cells), which is defined
//!   for every kinematics.
//! * [`cps_vtu`]: the contact points as vertices with point data $\sigma_{xx}, \sigma_{yy},
//!   \sigma_{xy}, \sigma_N, \sigma_T$ (MPa).

use rbsm_geometry::{CellId, Tessellation};
use rbsm_io::{UnstructuredGrid, VtuError};
use rbsm_kinematics::{Component, ContactPoint, CpState, Kinematics};

use crate::Solution;

/// The cell polygons alone (geometry only).
pub fn cell_grid(tess: &Tessellation) -> UnstructuredGrid {
    let mut g = UnstructuredGrid::new();
    for c in 0..tess.cell_count() as u32 {
        let poly: Vec<[f64; 2]> = tess
            .cell_polygon(CellId(c))
            .iter()
            .map(|p| [p.x, p.y])
            .collect();
        g.add_polygon(&poly);
    }
    g
}

/// The cells with their displacement, rotation and volumetric strain (see the module docs).
/// `states` are the CP states of `cps` (in the same order).
///
/// # Errors
/// [`VtuError`] if an array does not match the cells (a bug) or holds a non-finite value.
pub fn cells_vtu<K: Kinematics + ?Sized>(
    kin: &K,
    tess: &Tessellation,
    sol: &Solution,
    cps: &[ContactPoint],
    states: &[CpState],
) -> Result<UnstructuredGrid, VtuError> {
    let mut g = cell_grid(tess);
    let n = tess.cell_count();
    let cells = (0..n as u32).map(CellId);
    g.add_cell_data("cell", 1, (0..n).map(|c| c as f64).collect())?;
    g.add_cell_data(
        "displacement_mm",
        3,
        cells
            .clone()
            .flat_map(|c| [sol.value(c, Component::U), sol.value(c, Component::V), 0.0])
            .collect(),
    )?;
    if kin.dof_components().contains(&Component::Theta) {
        g.add_cell_data(
            "theta_rad",
            1,
            cells.map(|c| sol.value(c, Component::Theta)).collect(),
        )?;
    }
    let (mut sum, mut vol) = (vec![0.0; n], vec![0.0; n]);
    for (cp, st) in cps.iter().zip(states) {
        for c in cp.cells {
            sum[c.index()] += 0.5 * cp.volume * (st.eps_xy[0] + st.eps_xy[1]);
            vol[c.index()] += 0.5 * cp.volume;
        }
    }
    g.add_cell_data(
        "volumetric_strain",
        1,
        sum.iter()
            .zip(&vol)
            .map(|(s, v)| if *v != 0.0 { s / v } else { 0.0 })
            .collect(),
    )?;
    Ok(g)
}

/// The contact points as vertices with their stresses (MPa), the recovered ones
/// (`sigma_*_rec_mpa`) too where every state carries one.
///
/// # Errors
/// [`VtuError`] for a non-finite value.
pub fn cps_vtu(cps: &[ContactPoint], states: &[CpState]) -> Result<UnstructuredGrid, VtuError> {
    let mut g = UnstructuredGrid::new();
    for cp in cps {
        g.add_vertex([cp.x.x, cp.x.y]);
    }
    let column = |f: fn(&CpState) -> f64| states.iter().map(f).collect::<Vec<f64>>();
    g.add_point_data("sigma_xx_mpa", 1, column(|s| s.sigma_xy[0]))?;
    g.add_point_data("sigma_yy_mpa", 1, column(|s| s.sigma_xy[1]))?;
    g.add_point_data("sigma_xy_mpa", 1, column(|s| s.sigma_xy[2]))?;
    g.add_point_data("sigma_n_mpa", 1, column(|s| s.sigma_nlt[0]))?;
    g.add_point_data("sigma_t_mpa", 1, column(|s| s.sigma_nlt[2]))?;
    // The recovered stress (`recovery`), where every CP has one.
    let recovered: Option<Vec<[f64; 3]>> = states.iter().map(|s| s.sigma_rec_xy).collect();
    if let Some(rec) = recovered.filter(|r| !r.is_empty()) {
        for (m, name) in ["sigma_xx_rec_mpa", "sigma_yy_rec_mpa", "sigma_xy_rec_mpa"]
            .into_iter()
            .enumerate()
        {
            g.add_point_data(name, 1, rec.iter().map(|r| r[m]).collect())?;
        }
    }
    Ok(g)
}
