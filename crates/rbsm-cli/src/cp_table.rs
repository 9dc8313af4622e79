//! The table of contact points that both kinds of run write (`contact_points.csv` of a linear
//! run, `<id>.cps.<step>.csv` of an incremental one): its common columns and one CP's row of
//! them. The linear run ([`crate::pipeline`]) appends the recovered stress, the incremental one
//! ([`crate::incremental`]) the damage state.

use rbsm_io::Field;
use rbsm_kinematics::{ContactPoint, CpState};

/// Column names of `contact_points.csv`.
pub const CONTACT_POINTS_HEADER: [&str; 19] = [
    "model",
    "cp",
    "cell_i",
    "cell_j",
    "owner_tri",
    "x_mm",
    "y_mm",
    "nx",
    "ny",
    "area_mm2",
    "eps_n",
    "eps_t",
    "eps_l",
    "sigma_n_mpa",
    "sigma_t_mpa",
    "sigma_l_mpa",
    "sigma_xx_mpa",
    "sigma_yy_mpa",
    "sigma_xy_mpa",
];

/// One CP's row of [`CONTACT_POINTS_HEADER`]: model `id`, CP index `k`, its cells, owner
/// triangle (empty for a facet CP), position, normal, area (`cp.length · thickness`), strains
/// and stresses.
pub(crate) fn cp_row(
    id: &str,
    k: usize,
    cp: &ContactPoint,
    st: &CpState,
    thickness: f64,
) -> Vec<Field> {
    vec![
        id.into(),
        k.into(),
        cp.cells[0].0.into(),
        cp.cells[1].0.into(),
        if cp.owner_tri.is_none() {
            Field::Empty
        } else {
            cp.owner_tri.0.into()
        },
        cp.x.x.into(),
        cp.x.y.into(),
        cp.normal.x.into(),
        cp.normal.y.into(),
        (cp.length * thickness).into(),
        st.eps_nlt[0].into(),
        st.eps_nlt[2].into(),
        st.eps_nlt[1].into(),
        st.sigma_nlt[0].into(),
        st.sigma_nlt[2].into(),
        st.sigma_nlt[1].into(),
        st.sigma_xy[0].into(),
        st.sigma_xy[1].into(),
        st.sigma_xy[2].into(),
    ]
}
