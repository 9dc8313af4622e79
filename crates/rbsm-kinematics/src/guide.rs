//! # Guide: adding a kinematics
//!
//! A *kinematics* is a way of turning the DOFs of the cells into strains and stresses at contact
//! points (CPs), and forces back onto the cells. Everything else — geometry, boundary
//! conditions, assembly, the sparse factorization, CP output, the CLI and the paper's studies —
//! is generic over the [`Kinematics`](crate::Kinematics) trait. Adding one is **one new file plus
//! four registrations**, and the conformance suite ([`conformance`](crate::conformance)) tells
//! you whether it is sound. This page walks through it with the worked example of
//! [`fe_quad4`](crate::fe_quad4), the paper's 4-node element ABCD (Safarnejad & Shahbeyk 2016, the
//! paragraph after eq. (23)).
//!
//! ## 1. Decide the formulation on paper first
//! Answer these before writing code; each answer is one method of the trait.
//!
//! | question | method | `fe-quad4` |
//! |---|---|---|
//! | What DOFs does a cell carry? | `dof_components` | $u, v$ |
//! | Where are the CPs, with which normal, length and volume? | `contact_points` | the FE-RBSM's half-facets (reused from [`FeCst`](crate::FeCst)) |
//! | What is the strain at a CP? | `cp_state` | $\mathbf B_{Q4}(\xi, \eta)\bar{\mathbf u}$ of the quad of the two triangles sharing the edge; CST fallback |
//! | What force does a CP put on the jump? | `cp_force` | $A_{CP}\,\boldsymbol\sigma\mathbf n$ (the force form) |
//! | What is $\mathbf F^{\rm int}(\mathbf q)$, and is it only the CP forces? | `internal_force_into`, `forces_from_cps_only` | the CP forces through the jumps; yes |
//! | Which dense blocks make up $\mathbf K$? | `block_count`, `block_dofs_into`, `block_values_into` | one per half-facet: $A_{CP}t\,\mathbf G^T\mathbf T(\mathbf n)\mathbf D\mathbf B$ |
//! | Is $\mathbf K$ symmetric? | `symmetry` | no ([`Symmetry::NonSymmetric`](crate::Symmetry)): the solver uses a sparse LU |
//! | What does it do under an affine field? | `uniform_strain` | [`UniformStrain::Exact`](crate::UniformStrain) |
//! | What are its zero-energy modes? | `rigid_modes` | 2 translations + the rigid rotation |
//! | How is its CP stress recovered (optional, default none)? | `stress_recovery` | [`StressRecovery::Patch`](crate::StressRecovery) at its CPs ([`SamplingPoints::ContactPoints`](crate::SamplingPoints)): its strain belongs to a facet, not one triangle |
//!
//! Be honest in `symmetry` and `uniform_strain`: they are claims the suite checks. The Q4 force
//! form is an example of a trade-off the suite makes visible: it passes the patch test but is
//! non-symmetric ($\max|\mathbf K - \mathbf K^T|$ is 0.19–0.26 of $\max|\mathbf K|$), while its
//! symmetric energy form $\sum_{CP} w\,\mathbf B^T\mathbf D\mathbf B$ fails the patch test by about 6 % in
//! the displacements.
//! Declaring it `Symmetric` would fail check 3 below; declaring the energy form `Exact` would
//! fail check 4.
//!
//! ## 2. The file: `src/<name>.rs`
//! * **Module docs** that a reader can check against the paper without the code: the
//!   formulation in your own words with the paper's equation numbers, every place it departs from
//!   the printed equations and why, the properties that make it work (for `fe-quad4`: why the
//!   bilinear element passes the patch test, why the force form is not symmetric, when the CST
//!   fallback applies). Every public item documented (`missing_docs` is a workspace lint, and clippy and rustdoc run
//!   with `-D warnings`).
//! * **A unit struct** (or a struct of parameters, like [`BeamParticle`](crate::BeamParticle))
//!   implementing [`Kinematics`](crate::Kinematics), `Sync` and cheap to build.
//! * **Public helpers** for what is specific to the formulation, so that tests (and the next
//!   kinematics) can use them: `fe-quad4` exposes [`quad_of`](crate::fe_quad4::quad_of),
//!   [`q4_inverse_map`](crate::fe_quad4::q4_inverse_map), [`q4_b`](crate::fe_quad4::q4_b) and, the
//!   heart of it, [`cp_operator`](crate::fe_quad4::cp_operator): the per-CP strain operator with the
//!   [`CpRule`](crate::fe_quad4::CpRule) that produced it. It reuses the FE-RBSM's
//!   [`cst_b`](crate::fe_cst::cst_b) for the fallback.
//! * **Blocks whose index sets depend on the tessellation only.** The solver builds the sparsity
//!   pattern once from `block_dofs_into` and then calls `block_values_into` in parallel, in any
//!   order, so a block must be computable from its index alone, in $O(1)$. `fe-quad4` makes block
//!   $b$ the half-facet `HalfFacetId(b)`, with an empty index set for the few half-facets that
//!   carry no CP, so no lookup table is needed. Values are row-major, `dofs.len()²` of them.
//! * **One source of truth for the numbers.** $\mathbf K\mathbf u$ and $\mathbf F^{\rm int}(\mathbf u)$
//!   must agree to $10^{-12}$, and with `forces_from_cps_only` the CP forces must reproduce
//!   $\mathbf F^{\rm int}$ to $10^{-12}$: compute the blocks, the internal force, `cp_force` and
//!   `cp_state` from the same operator (here `cp_operator`), never from two derivations.
//! * **Scale.** The models are meant for up to $10^5$ cells: no dense matrices, no $O(N^2)$
//!   loops; parallelize per CP with `rayon` but scatter in a fixed order, so results do not depend
//!   on the thread count.
//!
//! ## 3. The registrations, in `src/lib.rs`
//! 1. `pub mod fe_quad4;` with the other modules;
//! 2. `pub use fe_quad4::FeQuad4;` with the other re-exports;
//! 3. a row in the table of the crate docs (id, module, DOFs, CPs, uniform strain);
//! 4. one entry in [`registry`](crate::registry) — the id is what case files, the CLI and the CSV
//!    `model` column use; parameters (if any) are declared with a default and a closed range,
//!    and `build_checked` receives them validated and complete:
//!
//! ```text
//! RegistryEntry {
//!     id: "fe-quad4",
//!     summary: "FE-RBSM with the 4-node element: …",
//!     params: &[],
//!     build_checked: |_| Box::new(FeQuad4),
//! },
//! ```
//!
//! (`rbsm` shows an entry with a parameter, `kth_factor`.) Insert your entry; do not reorder the
//! others.
//!
//! ## 4. Tests
//! * `tests/kinematics/conformance.rs` runs the suite on **every registry entry**, in plane stress
//!   ($E = 30\,000$ MPa, $\nu = 0.2$, $t = 1$ mm) and in plane strain ($\nu = 0.3$, $t = 2$ mm):
//!   registering is enough. Its output (`--nocapture`) is the report of each check.
//! * Your own `tests/<name>.rs` for the properties the suite cannot know: for `fe-quad4`, that
//!   the CP-force assembly equals the block stiffness, the measured asymmetry, the failure of the
//!   energy form, and how many CPs use the Q4 element rather than a CST fallback (about 91 % on
//!   the paper's sample 1).
//! * End-to-end tests in `rbsm-solver` (`tests/fe_quad4.rs`): the patch tests of the paper's
//!   sample 1 exact at every CP through the solver (here its LU path), and the measurements the
//!   formulation is for (here the error near a hole against Kirsch).
//! * Keep them fast (a few seconds in the dev profile), format with `rustfmt --edition 2024`,
//!   and keep `cargo clippy --all-targets -- -D warnings` and `cargo doc` with `-D warnings` clean.
//!
//! ## 5. What the conformance suite demands
//! [`conformance::run`](crate::conformance::run) builds the dense stiffness from your blocks on a
//! random 60 mm square with $s = 6$ mm (about 100 cells, many obtuse triangles,
//! [`suite_tessellation`](crate::conformance::suite_tessellation)) and stops at the first failed
//! check, naming it and the measured value. Relative means relative to $\max|\mathbf K|$ unless
//! said otherwise.
//!
//! | # | check | what must hold | tolerance |
//! |---|---|---|---|
//! | 1 | rigid modes | each mode of `rigid_modes` (one value per DOF) gives zero internal force and zero CP strain | force $\le 10^{-12}\max|\mathbf K|\max|\mathbf q|$; strain $\le 10^{-12}\max|\mathbf q|/s$ |
//! | 2 | null space | exactly as many zero eigenvalues (symmetric) or singular values (non-symmetric) as rigid modes: no spurious mode, none missing | zero means $\le 10^{-10}$ of the largest |
//! | 3 | symmetry | if declared `Symmetric`, $\mathbf K = \mathbf K^T$; if `NonSymmetric`, only measured | $\max|\mathbf K - \mathbf K^T| \le 10^{-12}\max|\mathbf K|$ |
//! | 4 | uniform strain | three affine fields on all DOFs ($\theta = \omega$): $\varepsilon_{xx} = 10^{-3}$; a pure shear $\gamma_{xy} = 10^{-3}$; a general gradient with a rotation — on a separate 200 mm square with $s = 6$ mm (about 1100 cells, [`uniform_strain_tessellation`](crate::conformance::uniform_strain_tessellation)) | `Exact`: every CP strain and stress within $10^{-9}$ of its largest exact component, and the internal force of every interior cell $\le 10^{-9}\max|\boldsymbol\sigma|\,s\,t$; `Mean { tol }`: the volume-weighted mean CP stress over CPs between interior cells within `tol`$\cdot\max|\boldsymbol\sigma|$; `Restricted { nu }`: `Exact` when the law's $\nu$ is `nu` (to $10^{-12}$), otherwise not checked; `Inexact` (exact for no law): not checked |
//! | 5 | CP volumes | the CP volumes tile the domain | $|\sum V_{CP} - |\Omega_h||\le 10^{-12}|\Omega_h|$ |
//! | 6 | invariance | on the nuclei rotated by 0.6 rad and moved by (250, −80) mm, $\mathbf K' = \mathbf R\mathbf K\mathbf R^T$ | $10^{-9}\max|\mathbf K|$ |
//! | 7 | consistency | $\mathbf K\mathbf u = \mathbf F^{\rm int}(\mathbf u)$ for a pseudo-random $\mathbf u$; central differences (step $10^{-3}$) of $\mathbf F^{\rm int}$ reproduce every $(n/7)$-th column of $\mathbf K$ | $10^{-12}\max|\mathbf F^{\rm int}|$; $10^{-8}\max|\mathbf K|$ |
//! | 8 | CP forces | if `forces_from_cps_only`, $\sum_{CP}\mathbf G^T\mathbf f_{CP} = \mathbf F^{\rm int}$ | $10^{-12}\max|\mathbf F^{\rm int}|$ |
//!
//! What `fe-quad4` measured in plane stress: rigid modes $10^{-16}$; 3 zero singular values, the
//! next $6.6\times10^{-3}$ of the largest; asymmetry 0.25 (reported, not a failure); uniform strain
//! $9\times10^{-14}$; volumes $6\times10^{-16}$; invariance $6\times10^{-15}$; $|\mathbf K\mathbf u -
//! \mathbf F^{\rm int}|$ $3\times10^{-16}$, finite differences $2\times10^{-13}$; CP forces exact.
//! If your kinematics cannot pass a check, do not loosen the suite: declare what it does
//! (`Mean`, `Restricted`, `Inexact`, `NonSymmetric`), and document the measured values and the reason.
//!
//! ## 6. The whole file in miniature
//! The kinematics below is `fe-quad4` again, written against the trait with only the public
//! helpers of its module: everything a force-form kinematics needs once it has a strain operator
//! per CP. It passes the suite on a small mesh and gives the same stiffness as
//! [`FeQuad4`](crate::FeQuad4).
//!
//! ```
//! use rbsm_geometry::{CellId, Domain, HalfFacetId, NucleiParams, Tessellation, Vector2};
//! use rbsm_kinematics::fe_quad4::{carries_cp, cp_operator};
//! use rbsm_kinematics::*;
//! use rbsm_material::ElasticLaw;
//!
//! /// The 4-node element kinematics, in miniature.
//! struct MyQuad4;
//!
//! /// The jump's cells (lower id first) and the unit normal between their nuclei.
//! fn jump_frame(tess: &Tessellation, hf: HalfFacetId) -> ([CellId; 2], Vector2) {
//!     let cells = tess.half_facets()[hf.index()].cells;
//!     let d = tess.nucleus(cells[1]) - tess.nucleus(cells[0]);
//!     (cells, d / d.norm())
//! }
//!
//! /// The traction σ·n of a plane stress state.
//! fn traction(s: [f64; 3], n: Vector2) -> Vector2 {
//!     Vector2::new(s[0] * n.x + s[2] * n.y, s[2] * n.x + s[1] * n.y)
//! }
//!
//! impl Kinematics for MyQuad4 {
//!     fn id(&self) -> &'static str { "my-quad4" }
//!     fn dof_components(&self) -> &'static [Component] { &[Component::U, Component::V] }
//!     fn symmetry(&self) -> Symmetry { Symmetry::NonSymmetric }
//!     fn uniform_strain(&self) -> UniformStrain { UniformStrain::Exact }
//!     fn rigid_modes(&self, tess: &Tessellation) -> Vec<RigidMode> {
//!         conformance::translation_and_rotation_modes(tess, false)
//!     }
//!     // The FE-RBSM's CPs: one per half-facet.
//!     fn contact_points(&self, tess: &Tessellation) -> Vec<ContactPoint> {
//!         FeCst.contact_points(tess)
//!     }
//!     // Block b = half-facet b (empty if it carries no CP): O(1), no lookup table.
//!     fn block_count(&self, tess: &Tessellation) -> usize { tess.half_facets().len() }
//!     fn block_dofs_into(&self, tess: &Tessellation, b: usize, dofs: &mut Vec<DofId>) {
//!         dofs.clear();
//!         let hf = HalfFacetId(b as u32);
//!         if carries_cp(tess, hf) {
//!             let op = cp_operator(tess, hf);
//!             for c in &op.cells[..op.cell_count()] {
//!                 dofs.extend([DofId(2 * c.0), DofId(2 * c.0 + 1)]);
//!             }
//!         }
//!     }
//!     // A_CP t Gᵀ T(n) D B: the CP force per unit element DOF, on the rows of the jump's cells.
//!     fn block_values_into(&self, tess: &Tessellation, law: &ElasticLaw, b: usize, k: &mut [f64]) {
//!         let hf = HalfFacetId(b as u32);
//!         if !carries_cp(tess, hf) { return; }
//!         let op = cp_operator(tess, hf);
//!         let ([i, j], n) = jump_frame(tess, hf);
//!         let w = tess.half_facets()[hf.index()].h * law.thickness();
//!         let m = 2 * op.cell_count();
//!         k.iter_mut().for_each(|v| *v = 0.0);
//!         for c in 0..m {
//!             // Column c: the traction of the strain of unit DOF c.
//!             let t = traction(law.stress([op.b[0][c], op.b[1][c], op.b[2][c]]), n);
//!             for p in 0..op.cell_count() {
//!                 let sign = if op.cells[p] == j { w } else if op.cells[p] == i { -w } else { 0.0 };
//!                 k[(2 * p) * m + c] = sign * t.x;
//!                 k[(2 * p + 1) * m + c] = sign * t.y;
//!             }
//!         }
//!     }
//!     // F_int: the CP forces through the jumps (+f on the higher cell, -f on the lower).
//!     fn internal_force_into(&self, tess: &Tessellation, law: &ElasticLaw, u: &[f64], f: &mut [f64]) {
//!         f.iter_mut().for_each(|x| *x = 0.0);
//!         for cp in self.contact_points(tess) {
//!             let force = self.cp_force(tess, law, &cp, u);
//!             let [i, j] = cp.cells.map(|c| c.index());
//!             f[2 * j] += force.x; f[2 * j + 1] += force.y;
//!             f[2 * i] -= force.x; f[2 * i + 1] -= force.y;
//!         }
//!     }
//!     fn cp_force(&self, tess: &Tessellation, law: &ElasticLaw, cp: &ContactPoint, u: &[f64]) -> Vector2 {
//!         let s = law.stress(cp_operator(tess, cp.half_facet).strain(u));
//!         cp.length * law.thickness() * traction(s, cp.normal)
//!     }
//!     fn cp_state(&self, tess: &Tessellation, law: &ElasticLaw, cp: &ContactPoint, u: &[f64]) -> CpState {
//!         let e = cp_operator(tess, cp.half_facet).strain(u);
//!         CpState::from_local_strain(law, cp.normal, to_local(cp.normal, [e[0], e[1], 0.5 * e[2]]))
//!     }
//!     fn forces_from_cps_only(&self) -> bool { true }
//! }
//!
//! // The suite, on a small mesh (the registered kinematics run it on the standard meshes).
//! let d = Domain::try_rectangle(0.0, 0.0, 40.0, 40.0).unwrap();
//! let tess = Tessellation::try_random(&d, &NucleiParams::new(6.0, 3)).unwrap();
//! let law = ElasticLaw::try_plane_stress(30_000.0, 0.2).unwrap();
//! let report = conformance::run_on(&MyQuad4, &law, &tess).expect("conforms");
//! assert_eq!(report.checks.len(), 8);
//! println!("{report}");
//!
//! // The same stiffness as the registered kinematics.
//! let k1 = conformance::dense_stiffness(&MyQuad4, &tess, &law);
//! let k2 = conformance::dense_stiffness(&FeQuad4, &tess, &law);
//! assert!((&k1 - &k2).amax() <= 1e-12 * k2.amax());
//!
//! // Registered: the CLI builds it by id.
//! let entry = lookup("fe-quad4").unwrap();
//! assert!(entry.params.is_empty());
//! assert_eq!(entry.build(&Params::new()).unwrap().id(), "fe-quad4");
//! ```
