//! The process zone of a sequentially linear run ([`crate::sequential`]): the events work on
//! the zone alone, and the elastic far field is checked at an interval, with a rollback to
//! the last checkpoint where it would have cracked first.
//!
//! # What an event computes on the zone
//! The zone is a set of CPs (the candidates: those whose critical load factor lay within
//! [`ProcessZone::factor`] of the smallest at the last full recovery, the damaged ones and
//! every CP an event took) and, from them, three sets of DOFs:
//! - the *rows* $R$: the DOFs of the blocks the zone's CPs change
//!   ([`rbsm_kinematics::cracking::Cracking::damage_blocks_into`]), the loaded and prescribed
//!   DOFs and the DOFs of the reported load and displacement. Every sum of the energy balance
//!   runs over them: outside them a DOF is free, unloaded and untouched by any event, so its
//!   terms are products with its equilibrium residual (round-off), not energy;
//! - the *blocks* touching $R$, whose secant values are kept (the changed ones refreshed at
//!   each event): the internal force at $R$ is their sum, $O(|R|)$;
//! - the *solution DOFs* $Q$, the DOFs of those blocks: the CPs' strains and the internal force
//!   at $R$ read $\hat{\mathbf q}$ there only.
//!
//! $\hat{\mathbf q}$ on $Q$ comes from the kept factor's update: the forward half of the
//! update's correction is supported on the elimination-tree ancestors of the touched DOFs
//! (all in $R$), so the backward half-solve restricted to the ancestors of $Q$
//! ([`rbsm_solver::selected::SparseForward::backward_on`]) gives $Q$'s values exactly — the top
//! separators and the zone, not the whole factor. Without forward halves (an LU) the update's
//! full columns are combined on $Q$'s rows only. Either is the *condensation*: the far field's
//! Schur complement onto the zone is never formed, it is applied through the kept factor.
//!
//! # The far field and the rollback
//! A *full* event solves the whole model as the uncondensed run does (with its residual check
//! and refinement, or a refactorization) and evaluates every CP: every refactorization, every
//! [`ProcessZone::check_every`]-th event, an event whose zone residual exceeds the direct
//! solve's, an event whose critical CP is not the zone's (one at its edge, whose strains $Q$
//! holds), an event whose load factor comes within [`ProcessZone::margin`] of the smallest
//! factor outside the zone at the last full recovery, and every event at which the run would
//! stop. If a CP outside the zone would crack at a load factor below $1 + m$ times the largest
//! of the events taken since the last checkpoint, the run
//! returns to that checkpoint, adds every CP within the zone factor of those events to the
//! zone, and retraces them; otherwise the state becomes the checkpoint and the zone takes the
//! CPs within its factor of the current event. The records the observer sees are the ones a
//! checkpoint has confirmed, in order, each once.

use rbsm_geometry::Tessellation;
use rbsm_kinematics::cracking::Cracking;
use rbsm_kinematics::{ContactPoint, Damage, DofId, Kinematics};
use rbsm_material::ElasticLaw;

use crate::incremental::IncrementalError;

/// The process zone's options ([`crate::sequential::SequentialOptions::condense`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ProcessZone {
    /// A CP joins the zone when its critical load factor at a full recovery is at most this
    /// times the event's (default 2).
    pub factor: f64,
    /// A full recovery (the far field's check, a checkpoint) at least every this many events
    /// (default 50).
    pub check_every: usize,
    /// The far field's margin (default 0.05): an event whose load factor times $1 + m$ reaches
    /// the smallest factor outside the zone at the last full recovery is solved on the whole
    /// model, and a CP outside the zone within $1 + m$ of an event since the checkpoint sends
    /// the run back to it.
    pub margin: f64,
}

impl Default for ProcessZone {
    fn default() -> Self {
        Self {
            factor: 2.0,
            check_every: 50,
            margin: 0.05,
        }
    }
}

impl ProcessZone {
    pub(crate) fn validate(&self) -> Result<(), IncrementalError> {
        if !(self.factor.is_finite() && self.factor >= 1.0) {
            return Err(IncrementalError::Option {
                name: "condense.factor",
                value: self.factor,
                why: "it must be finite and ≥ 1",
            });
        }
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            return Err(IncrementalError::Option {
                name: "condense.margin",
                value: self.margin,
                why: "it must be finite and ≥ 0",
            });
        }
        if self.check_every == 0 {
            return Err(IncrementalError::Option {
                name: "condense.check_every",
                value: 0.0,
                why: "it must be at least 1",
            });
        }
        Ok(())
    }
}

/// What the process zone did in a run ([`crate::sequential::run_reporting`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ZoneReport {
    /// Events solved on the zone alone.
    pub zone_events: usize,
    /// Events solved on the whole model (the far field's checks included).
    pub full_events: usize,
    /// Returns to a checkpoint.
    pub rollbacks: usize,
    /// Events retraced after the rollbacks.
    pub retraced: usize,
    /// The zone's CPs at the end.
    pub zone_cps: usize,
    /// The CPs an event evaluated at the end: the zone's, and those whose strains its
    /// solution DOFs hold.
    pub watched_cps: usize,
    /// Its solution DOFs $Q$ at the end.
    pub zone_dofs: usize,
}

/// The zone's CPs, rows, blocks and solution DOFs (the module docs).
pub(crate) struct Zone {
    /// Whether each CP is in the zone; the CPs an event evaluates (the zone's and those whose
    /// strains $Q$ holds) in increasing order.
    pub(crate) member: Vec<bool>,
    pub(crate) cps: Vec<usize>,
    /// Their contact points (in `cps`' order), for the kinematics' strains.
    pub(crate) cp_list: Vec<ContactPoint>,
    /// The rows $R$ in increasing order, and their marks.
    pub(crate) rows: Vec<usize>,
    is_row: Vec<bool>,
    /// The solution DOFs $Q$ in increasing order, and their marks.
    pub(crate) dofs: Vec<usize>,
    is_dof: Vec<bool>,
    /// The DOFs every zone must hold (loaded, prescribed, reported).
    base: Vec<usize>,
    /// Each DOF's blocks.
    dof_blocks: Vec<Vec<u32>>,
    /// The kept blocks: their DOFs and secant values; a block's position (`u32::MAX`: none).
    blocks: Vec<(usize, Vec<DofId>, Vec<f64>)>,
    block_at: Vec<u32>,
    /// The ancestors of $Q$ in the kept factor's elimination tree (decreasing), if it has one,
    /// $Q$'s free indices, and the backward solve's scratch (the permuted space).
    pub(crate) nodes: Option<Vec<u32>>,
    pub(crate) free_q: Vec<u32>,
    pub(crate) work: Vec<f64>,
}

impl Zone {
    /// An empty zone on a model of `n` DOFs whose blocks are `kin`'s, `base` the DOFs every
    /// zone holds.
    pub(crate) fn new<K: Kinematics + ?Sized>(
        kin: &K,
        tess: &Tessellation,
        ncp: usize,
        n: usize,
        nf: usize,
        base: Vec<usize>,
    ) -> Self {
        let nb = kin.block_count(tess);
        let mut dof_blocks = vec![Vec::new(); n];
        let mut dofs = Vec::new();
        for b in 0..nb {
            kin.block_dofs_into(tess, b, &mut dofs);
            for d in &dofs {
                dof_blocks[d.index()].push(b as u32);
            }
        }
        Self {
            member: vec![false; ncp],
            cps: Vec::new(),
            cp_list: Vec::new(),
            rows: Vec::new(),
            is_row: vec![false; n],
            dofs: Vec::new(),
            is_dof: vec![false; n],
            base,
            dof_blocks,
            blocks: Vec::new(),
            block_at: vec![u32::MAX; nb],
            nodes: None,
            free_q: Vec::new(),
            work: vec![0.0; nf],
        }
    }

    /// Adds the CPs `add` (and the base DOFs): their rows, the blocks touching the rows (their
    /// values under `damage`) and those blocks' DOFs. Returns whether $Q$ grew (its tree
    /// ancestors are then stale: `nodes` is `None`).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn grow<K: Kinematics + ?Sized>(
        &mut self,
        kin: &K,
        crack: &dyn Cracking,
        tess: &Tessellation,
        law: &ElasticLaw,
        damage: &Damage<'_>,
        all_cps: &[ContactPoint],
        free: &[u32],
        add: impl IntoIterator<Item = usize>,
    ) -> bool {
        let mut new_rows = Vec::new();
        let mark_row = |d: usize, is_row: &mut Vec<bool>, new_rows: &mut Vec<usize>| {
            if !is_row[d] {
                is_row[d] = true;
                new_rows.push(d);
            }
        };
        for &d in &self.base {
            mark_row(d, &mut self.is_row, &mut new_rows);
        }
        let (mut blocks, mut dofs) = (Vec::new(), Vec::new());
        let mut added = false;
        for k in add {
            if self.member[k] {
                continue;
            }
            self.member[k] = true;
            added = true;
            crack.damage_blocks_into(tess, all_cps, k, &mut blocks);
            for &b in &blocks {
                kin.block_dofs_into(tess, b, &mut dofs);
                for d in &dofs {
                    mark_row(d.index(), &mut self.is_row, &mut new_rows);
                }
            }
        }
        if new_rows.is_empty() {
            if added {
                self.watch(kin, crack, tess, all_cps);
            }
            return false;
        }
        self.rows.extend(&new_rows);
        self.rows.sort_unstable();
        let mut grew = false;
        for &r in &new_rows {
            for bi in 0..self.dof_blocks[r].len() {
                let b = self.dof_blocks[r][bi] as usize;
                if self.block_at[b] != u32::MAX {
                    continue;
                }
                let mut bd = Vec::new();
                kin.block_dofs_into(tess, b, &mut bd);
                let mut v = vec![0.0; bd.len() * bd.len()];
                crack.secant_block_values_into(tess, law, damage, b, &mut v);
                for d in &bd {
                    if !self.is_dof[d.index()] {
                        self.is_dof[d.index()] = true;
                        self.dofs.push(d.index());
                        grew = true;
                    }
                }
                self.block_at[b] = self.blocks.len() as u32;
                self.blocks.push((b, bd, v));
            }
        }
        if grew {
            self.dofs.sort_unstable();
            self.free_q = self
                .dofs
                .iter()
                .map(|&d| free[d])
                .filter(|&f| f != u32::MAX)
                .collect();
            self.nodes = None;
        }
        self.watch(kin, crack, tess, all_cps);
        grew
    }

    /// The CPs an event evaluates: the members, and every other CP whose changed blocks lie
    /// in $Q$ (its strains are known there; one that would crack first sends the event to the
    /// whole model).
    fn watch<K: Kinematics + ?Sized>(
        &mut self,
        kin: &K,
        crack: &dyn Cracking,
        tess: &Tessellation,
        all_cps: &[ContactPoint],
    ) {
        let (mut blocks, mut dofs) = (Vec::new(), Vec::new());
        self.cps = (0..self.member.len())
            .filter(|&k| {
                self.member[k] || {
                    crack.damage_blocks_into(tess, all_cps, k, &mut blocks);
                    blocks.iter().all(|&b| {
                        kin.block_dofs_into(tess, b, &mut dofs);
                        dofs.iter().all(|d| self.is_dof[d.index()])
                    })
                }
            })
            .collect();
        self.cp_list = self.cps.iter().map(|&k| all_cps[k]).collect();
    }

    /// Refreshes the kept values of `changed` blocks under `damage`.
    pub(crate) fn refresh(
        &mut self,
        crack: &dyn Cracking,
        tess: &Tessellation,
        law: &ElasticLaw,
        damage: &Damage<'_>,
        changed: &[usize],
    ) {
        for &b in changed {
            let at = self.block_at[b];
            if at != u32::MAX {
                let v = &mut self.blocks[at as usize].2;
                crack.secant_block_values_into(tess, law, damage, b, v);
            }
        }
    }

    /// Refreshes every kept block under `damage` (after a rollback).
    pub(crate) fn refresh_all(
        &mut self,
        crack: &dyn Cracking,
        tess: &Tessellation,
        law: &ElasticLaw,
        damage: &Damage<'_>,
    ) {
        for (b, _, v) in &mut self.blocks {
            crack.secant_block_values_into(tess, law, damage, *b, v);
        }
    }

    /// The internal force $\mathbf K_s\mathbf q$ at the rows $R$ (written there; `q` read on
    /// $Q$), from the kept blocks.
    pub(crate) fn internal_force_into(&self, q: &[f64], f: &mut [f64]) {
        for &r in &self.rows {
            f[r] = 0.0;
        }
        for (_, dofs, v) in &self.blocks {
            let m = dofs.len();
            for (a, da) in dofs.iter().enumerate() {
                if !self.is_row[da.index()] {
                    continue;
                }
                let row = &v[a * m..(a + 1) * m];
                let s: f64 = row.iter().zip(dofs).map(|(k, dc)| k * q[dc.index()]).sum();
                f[da.index()] += s;
            }
        }
    }

    /// The zone's solution DOFs as full-length indices (for copying states).
    pub(crate) fn n_dofs(&self) -> usize {
        self.dofs.len()
    }
}
