//! Kinematics that carry a contact law: how a per-CP damage $\omega$ enters the forces and the
//! stiffness, and what energy its growth releases.
//!
//! A kinematics that can crack implements [`Cracking`] and returns itself from
//! [`crate::Kinematics::cracking`]; one that cannot returns `None`, and a case that asks it to carry a
//! damage law is a typed error (never a silent elastic answer). The kinematics supplies:
//! * the strains the law reads at every CP ([`Cracking::law_strains_into`]: $\varepsilon_N$ and
//!   the tensor shear $\varepsilon_T$ in the CP's frame) and the CP's normal modulus $E_N$
//!   ([`Cracking::normal_modulus`], for $e_0 = f_t/E_N$);
//! * the secant stiffness blocks and internal force for a damage field ([`Damage`]): every force
//!   a CP carries multiplied by $1 - \omega$, so that $\mathbf F^{\rm int} = \mathbf K_s(\omega)\mathbf q$
//!   with the same block index sets as the elastic stiffness (the solver keeps its pattern and
//!   symbolic factorization);
//! * the energy release rates $r_{cp} = -\partial U/\partial\omega_{cp}$ of the stored energy
//!   $U = \tfrac12\mathbf q^T\mathbf K_s\mathbf q$ at fixed displacements, whose integral
//!   $\int\sum_{cp} r\,d\omega$ is the dissipated energy.
//!
//! It never sees $\kappa$, loads or steps: the law (`rbsm-material`) owns the history, the
//! incremental driver (`rbsm-solver`) the steps. With $\omega = 0$ every method gives the elastic
//! result to round-off (the conformance suite checks it).
//!
//! | id | how $1-\omega$ enters | secant stiffness |
//! |---|---|---|
//! | `spring-network` | normal, shear and rotational springs | symmetric |
//! | `rbsm` | springs, beam, and the facet's flux in the cells' volumetric strain | symmetric |
//! | `fe-rbsm` | each half-facet's force $A\,\boldsymbol\sigma_e\mathbf n$ | non-symmetric (LU) |
//! | `fe-rbsm-cb` | as `fe-rbsm`, the law's length the owner triangle's width along $\mathbf n$ | non-symmetric (LU) |
//! | `fe-rbsm-iso` | the whole owner triangle, by $1 - \sum_k\alpha_k\omega_k$ over its CPs | symmetric |
//! | `fe-rbsm-hybrid` | as `fe-rbsm` while $\omega = 0$, then a spring on the CP's jump, $(1-\omega)\,l h t\,\mathbf B^T\mathbf D\mathbf B$ | non-symmetric (LU) |
//! | `fe-rbsm-hybrid-tri` | as `fe-rbsm` until one of a triangle's CPs softens, then all its CPs springs on their jumps | symmetric |

use rbsm_geometry::{FacetId, HalfFacetId, Tessellation};
use rbsm_material::ElasticLaw;

use crate::{ContactPoint, CpState, Symmetry};

/// A damage field over the CPs of one kinematics: $\omega_{cp}$ in the order of
/// [`crate::Kinematics::contact_points`], with look-ups by facet and half-facet.
#[derive(Debug, Clone, Copy)]
pub struct Damage<'a> {
    cps: &'a [ContactPoint],
    omega: &'a [f64],
    /// The stiffness factors $\varphi = E/E_{\rm ref}$ of a multi-phase body: per CP, and per
    /// cell (see [`Damage::with_phases`]); `None` for one material.
    phases: Option<(&'a [f64], &'a [f64])>,
}

impl<'a> Damage<'a> {
    /// The damage `omega[k]` of CP `cps[k]`.
    ///
    /// # Panics
    /// If the two slices differ in length.
    pub fn new(cps: &'a [ContactPoint], omega: &'a [f64]) -> Self {
        assert_eq!(cps.len(), omega.len(), "one damage value per contact point");
        Self {
            cps,
            omega,
            phases: None,
        }
    }

    /// The same damage on a multi-phase body: CP `k` has the stiffness of Young's modulus
    /// $\varphi_k E$ (`per_cp[k]`, $E$ the elastic law's) and cell $I$ that of $\varphi_I E$
    /// (`per_cell[I]`, for a kinematics with a per-cell term), the phases sharing $\nu$. A
    /// kinematics that honours them ([`Cracking::supports_phases`]) multiplies every stiffness
    /// term of a CP by $\varphi_k(1-\omega_k)$ ([`Damage::keep_of_facet`]) and every per-cell
    /// term by $\varphi_I$; with all factors 1 every result is bit-identical to [`Damage::new`]'s.
    ///
    /// # Panics
    /// If `per_cp` has not one factor per CP.
    pub fn with_phases(self, per_cp: &'a [f64], per_cell: &'a [f64]) -> Self {
        assert_eq!(per_cp.len(), self.cps.len(), "one stiffness factor per CP");
        Self {
            phases: Some((per_cp, per_cell)),
            ..self
        }
    }

    /// The stiffness factor $\varphi$ of CP `k` (1 for one material).
    #[inline]
    pub fn stiffness(&self, k: usize) -> f64 {
        self.phases.map_or(1.0, |(p, _)| p[k])
    }

    /// The stiffness factor $\varphi_I$ of cell `c` (1 for one material, or beyond the table).
    #[inline]
    pub fn cell_stiffness(&self, c: usize) -> f64 {
        self.phases
            .and_then(|(_, p)| p.get(c).copied())
            .unwrap_or(1.0)
    }

    /// Whether a stiffness factor differs from 1.
    pub fn has_phases(&self) -> bool {
        self.phases
            .is_some_and(|(a, b)| a.iter().chain(b).any(|&v| v != 1.0))
    }

    /// The CPs.
    pub fn contact_points(&self) -> &'a [ContactPoint] {
        self.cps
    }

    /// $\omega$ per CP.
    pub fn omega(&self) -> &'a [f64] {
        self.omega
    }

    /// The damage of the CP on facet `f` (facet kinematics: CP `k` is facet `k`), 0 if none.
    #[inline]
    pub fn omega_of_facet(&self, f: FacetId) -> f64 {
        let k = f.index();
        if k < self.cps.len() && self.cps[k].facet == f {
            return self.omega[k];
        }
        self.cps
            .binary_search_by_key(&f.0, |cp| cp.facet.0)
            .map_or(0.0, |k| self.omega[k])
    }

    /// The secant factor $1 - \omega$ of facet `f` (by index; facet kinematics), times the
    /// CP's stiffness factor $\varphi$ on a multi-phase body ([`Damage::with_phases`]).
    #[inline]
    pub fn keep_of_facet(&self, f: usize) -> f64 {
        match self.phases {
            None => 1.0 - self.omega_of_facet(FacetId(f as u32)),
            Some((phi, _)) => self
                .cp_of_facet(FacetId(f as u32))
                .map_or(1.0, |k| phi[k] * (1.0 - self.omega[k])),
        }
    }

    /// The secant factor $1 - \omega$ of facet `f` alone, without the stiffness factor.
    #[inline]
    pub fn damage_keep_of_facet(&self, f: usize) -> f64 {
        1.0 - self.omega_of_facet(FacetId(f as u32))
    }

    /// The CP index of facet `f` (facet kinematics), if it has one.
    #[inline]
    pub fn cp_of_facet(&self, f: FacetId) -> Option<usize> {
        let k = f.index();
        if k < self.cps.len() && self.cps[k].facet == f {
            return Some(k);
        }
        self.cps.binary_search_by_key(&f.0, |cp| cp.facet.0).ok()
    }

    /// The CP index of half-facet `hf` (the FE kinematics' CPs are the half-facets of non-zero
    /// length, in increasing id), if it has one.
    #[inline]
    pub fn cp_of_half_facet(&self, hf: HalfFacetId) -> Option<usize> {
        self.cps
            .binary_search_by_key(&hf.0, |cp| cp.half_facet.0)
            .ok()
    }

    /// The damage of the CP on half-facet `hf`, 0 if it has none.
    #[inline]
    pub fn omega_of_half_facet(&self, hf: HalfFacetId) -> f64 {
        self.cp_of_half_facet(hf).map_or(0.0, |k| self.omega[k])
    }
}

/// The length $l$ of each CP as the law sees it: the distance of its two nuclei (mm).
pub fn law_lengths(tess: &Tessellation, cps: &[ContactPoint]) -> Vec<f64> {
    cps.iter()
        .map(|cp| (tess.nucleus(cp.cells[1]) - tess.nucleus(cp.cells[0])).norm())
        .collect()
}

/// What a kinematics must supply to carry a contact law (see the module documentation).
pub trait Cracking: Sync {
    /// The CP's normal modulus under uniaxial stress $E_N$ (MPa), for $e_0 = f_t/E_N$.
    fn normal_modulus(&self, law: &ElasticLaw) -> f64;

    /// Whether CP `cp` carries the law (default: every CP). One that does not stays elastic.
    fn carries_damage(&self, cp: &ContactPoint) -> bool {
        let _ = cp;
        true
    }

    /// Whether the kinematics honours the stiffness factors of a multi-phase body
    /// ([`Damage::with_phases`]) in every method (default: no; a solver then refuses a body
    /// whose phases differ in stiffness, by a typed error).
    fn supports_phases(&self) -> bool {
        false
    }

    /// Whether the secant stiffness is symmetric for every damage field.
    fn secant_symmetry(&self) -> Symmetry;

    /// The length $l$ each CP's law reads (the opening is $w = \omega\kappa l$), one per CP of
    /// `cps`. Default: the distance of its two nuclei ([`law_lengths`]); a crack-band kinematics
    /// returns the width of the band its element smears a crack over.
    fn law_lengths(&self, tess: &Tessellation, cps: &[ContactPoint]) -> Vec<f64> {
        law_lengths(tess, cps)
    }

    /// The strains $(\varepsilon_N, \varepsilon_T)$ (tensor shear) the law reads at every CP
    /// of `cps`, overwriting `out`.
    fn law_strains_into(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        cps: &[ContactPoint],
        u: &[f64],
        out: &mut [[f64; 2]],
    );

    /// The secant stiffness block `block` (same DOFs as the elastic block), row-major.
    fn secant_block_values_into(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        damage: &Damage<'_>,
        block: usize,
        k: &mut [f64],
    );

    /// The blocks (of [`crate::Kinematics::block_count`]) whose secant values depend on the
    /// damage of CP `cp` (an index into `cps`), overwriting `blocks`: the blocks an event at
    /// that CP changes, for a solver that updates a kept factorization by them instead of
    /// re-assembling every block (the conformance suite checks that no other block changes).
    fn damage_blocks_into(
        &self,
        tess: &Tessellation,
        cps: &[ContactPoint],
        cp: usize,
        blocks: &mut Vec<usize>,
    );

    /// If block `block` has the form $\alpha\,\mathbf g\mathbf g^T$ under every damage field
    /// (rank one, $\mathbf g$ depending on the damage, $\alpha$ not): $\alpha$, with
    /// $\mathbf g$ over the block's DOFs written to `g` (resized). Default: no block is. A
    /// solver updating a factorization then tracks the block by one vector instead of all its
    /// DOFs (the conformance suite checks the form against the block's values).
    fn rank_one_block(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        damage: &Damage<'_>,
        block: usize,
        g: &mut Vec<f64>,
    ) -> Option<f64> {
        let _ = (tess, law, damage, block, g);
        None
    }

    /// The tangent stiffness block `block` at `u`: the secant block plus, for every CP whose
    /// damage grows with its strains, the rank-one term
    /// $(\partial\mathbf F^{\rm int}/\partial\omega_{cp})\,(\partial\omega_{cp}/\partial\mathbf u)^T$ with
    /// $\partial\omega/\partial\mathbf u = r_N\,\partial\varepsilon_N/\partial\mathbf u + r_T\,\partial\varepsilon_T/\partial\mathbf u$,
    /// `rates[cp]` $= (r_N, r_T)$ (zero for a CP that is not loading). Each term lies within the
    /// block pattern; the tangent is non-symmetric in general (LU).
    #[allow(clippy::too_many_arguments)]
    fn tangent_block_values_into(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        damage: &Damage<'_>,
        rates: &[[f64; 2]],
        u: &[f64],
        block: usize,
        k: &mut [f64],
    );

    /// The internal force $\mathbf F^{\rm int} = \mathbf K_s(\omega)\mathbf u$, overwriting `f`.
    fn secant_internal_force_into(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        damage: &Damage<'_>,
        u: &[f64],
        f: &mut [f64],
    );

    /// [`Cracking::secant_internal_force_into`] again after the damage of the CPs `changed`
    /// (indices into `cps`) moved, where only a few entries can differ: `f` holds the internal
    /// force at `u` under the damage before, and this overwrites the entries the change can
    /// reach with the values a full evaluation under `damage` gives, bit for bit, listing
    /// them in increasing order in `rows`. Returns `false` (nothing written) where the
    /// kinematics offers no such evaluation (the default): evaluate in full then.
    #[allow(clippy::too_many_arguments)]
    fn secant_internal_force_rows_into(
        &self,
        _tess: &Tessellation,
        _law: &ElasticLaw,
        _damage: &Damage<'_>,
        _cps: &[ContactPoint],
        _changed: &[usize],
        _u: &[f64],
        _f: &mut [f64],
        _rows: &mut Vec<usize>,
    ) -> bool {
        false
    }

    /// The energy release rates $r_{cp} = -\partial U/\partial\omega_{cp}$ at fixed $\mathbf u$,
    /// $U = \tfrac12\mathbf u^T\mathbf K_s(\omega)\mathbf u$, overwriting `r` (N·mm).
    fn release_rates_into(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        damage: &Damage<'_>,
        u: &[f64],
        r: &mut [f64],
    );

    /// The CP states under damage: the strains, and the stresses the damaged CP carries
    /// ($1-\omega$ times the kinematics' elastic CP stresses, computed with the damaged
    /// volumetric strain where there is one), overwriting `out`.
    fn secant_cp_states_into(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        damage: &Damage<'_>,
        u: &[f64],
        out: &mut [CpState],
    );
}

/// Scales the stresses of a CP state by `keep` $= 1 - \omega$.
pub fn scaled_stresses(mut st: CpState, keep: f64) -> CpState {
    st.sigma_nlt = st.sigma_nlt.map(|s| keep * s);
    st.sigma_xy = st.sigma_xy.map(|s| keep * s);
    st
}
