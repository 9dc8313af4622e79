//! The key property of the FE-RBSM: the stiffness assembled from the CP forces through the
//! displacement jumps equals the CST finite-element stiffness of the same triangulation, obtuse
//! triangles (negative half-facets) included. Also: the two readings the owner rule excludes
//! (absolute half-facet lengths; the triangle that geometrically contains the CP) are not the CST.

use nalgebra::DMatrix;
use rbsm_geometry::{Domain, NucleiParams, Point2, Tessellation, TriId};
use rbsm_kinematics::{FeCst, Kinematics, conformance};
use rbsm_material::ElasticLaw;

/// The CST stiffness written independently: $\nabla\varphi_k = \mathbf R_{+90°}(\mathbf x_b - \mathbf x_a)/(2A)$
/// for the counter-clockwise triangle $(k, a, b)$.
fn cst_stiffness(tess: &Tessellation, law: &ElasticLaw) -> DMatrix<f64> {
    let n = 2 * tess.cell_count();
    let d = law.d_matrix();
    let mut k = DMatrix::zeros(n, n);
    for tri in tess.triangles() {
        let x = tri.nodes.map(|c| tess.nucleus(c));
        let grad: [[f64; 2]; 3] = std::array::from_fn(|i| {
            let (a, b) = (x[(i + 1) % 3], x[(i + 2) % 3]);
            [
                -(b.y - a.y) / (2.0 * tri.area),
                (b.x - a.x) / (2.0 * tri.area),
            ]
        });
        // B columns for node i: (gx, 0, gy), (0, gy, gx).
        let bcol = |i: usize, a: usize| -> [f64; 3] {
            let [gx, gy] = grad[i];
            if a == 0 { [gx, 0.0, gy] } else { [0.0, gy, gx] }
        };
        for i in 0..3 {
            for a in 0..2 {
                for j in 0..3 {
                    for b in 0..2 {
                        let (bi, bj) = (bcol(i, a), bcol(j, b));
                        let v: f64 = (0..3)
                            .map(|r| (0..3).map(|c| bi[r] * d[r][c] * bj[c]).sum::<f64>())
                            .sum();
                        k[(2 * tri.nodes[i].index() + a, 2 * tri.nodes[j].index() + b)] +=
                            tri.area * law.thickness() * v;
                    }
                }
            }
        }
    }
    k
}

/// The stiffness of the CP-force assembly, column by column: $\mathbf K\mathbf e_k = \sum_{CP}\mathbf G^T\mathbf f_{CP}(\mathbf e_k)$.
fn cp_stiffness<K: Kinematics + ?Sized>(
    k: &K,
    tess: &Tessellation,
    law: &ElasticLaw,
) -> DMatrix<f64> {
    let n = k.dof_count(tess);
    let mut m = DMatrix::zeros(n, n);
    let mut e = vec![0.0; n];
    for col in 0..n {
        e[col] = 1.0;
        let f = conformance::cp_force_assembly(k, tess, law, &e);
        for row in 0..n {
            m[(row, col)] = f[row];
        }
        e[col] = 0.0;
    }
    m
}

fn rel_max(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    (a - b).iter().fold(0.0f64, |m, x| m.max(x.abs())) / scale
}

fn meshes() -> Vec<Tessellation> {
    let square = Domain::try_rectangle(-30.0, -30.0, 30.0, 30.0).unwrap();
    let disc = Domain::try_disc(Point2::new(5.0, -3.0), 25.0).unwrap();
    let mut v = Vec::new();
    for seed in [1, 2, 3] {
        for (d, s) in [(&square, 4.0), (&disc, 3.5)] {
            // d_min = 0.5 s: irregular meshes with many obtuse triangles.
            let p = NucleiParams {
                s,
                d_min: Some(0.5 * s),
                seed,
                boundary_margin: 0.0,
            };
            v.push(Tessellation::try_random(d, &p).unwrap());
        }
    }
    v
}

#[test]
fn cp_force_assembly_equals_the_cst_stiffness() {
    let law = ElasticLaw::try_plane_stress(30_000.0, 0.2).unwrap();
    for tess in meshes() {
        let negative = tess.half_facets().iter().filter(|h| h.h < 0.0).count();
        assert!(
            negative > 20,
            "only {negative} negative half-facets: the mesh does not test obtuse triangles"
        );
        let k_cst = cst_stiffness(&tess, &law);
        let k_cp = cp_stiffness(&FeCst, &tess, &law);
        let k_blocks = conformance::dense_stiffness(&FeCst, &tess, &law);
        let e1 = rel_max(&k_cp, &k_cst);
        let e2 = rel_max(&k_blocks, &k_cst);
        let asym = rel_max(&k_cp.transpose(), &k_cp);
        assert!(
            e1 < 1e-12,
            "CP assembly vs CST: {e1:.3e} ({negative} negative half-facets)"
        );
        assert!(e2 < 1e-12, "blocks vs CST: {e2:.3e}");
        assert!(asym < 1e-12, "CP assembly asymmetry {asym:.3e}");
    }
}

/// FE-RBSM with a modified CP rule, to show what the owner rule excludes.
struct Variant {
    abs_h: bool,
    containing_triangle: bool,
}

impl Variant {
    fn triangle_containing(tess: &Tessellation, p: Point2, owner: TriId) -> TriId {
        let inside = |t: &rbsm_geometry::Triangle| {
            let x = t.nodes.map(|c| tess.nucleus(c));
            (0..3).all(|i| (x[(i + 1) % 3] - x[i]).perp(&(p - x[i])) >= 0.0)
        };
        if inside(&tess.triangles()[owner.index()]) {
            return owner;
        }
        tess.triangles()
            .iter()
            .position(inside)
            .map_or(owner, |t| TriId(t as u32))
    }
}

impl Kinematics for Variant {
    fn id(&self) -> &'static str {
        "variant"
    }
    fn dof_components(&self) -> &'static [rbsm_kinematics::Component] {
        FeCst.dof_components()
    }
    fn symmetry(&self) -> rbsm_kinematics::Symmetry {
        rbsm_kinematics::Symmetry::NonSymmetric
    }
    fn uniform_strain(&self) -> rbsm_kinematics::UniformStrain {
        FeCst.uniform_strain()
    }
    fn rigid_modes(&self, t: &Tessellation) -> Vec<rbsm_kinematics::RigidMode> {
        FeCst.rigid_modes(t)
    }
    fn contact_points(&self, t: &Tessellation) -> Vec<rbsm_kinematics::ContactPoint> {
        FeCst
            .contact_points(t)
            .into_iter()
            .map(|mut cp| {
                if self.abs_h {
                    cp.length = cp.length.abs();
                }
                if self.containing_triangle {
                    cp.owner_tri = Self::triangle_containing(t, cp.x, cp.owner_tri);
                }
                cp
            })
            .collect()
    }
    fn block_count(&self, t: &Tessellation) -> usize {
        FeCst.block_count(t)
    }
    fn block_dofs_into(&self, t: &Tessellation, b: usize, d: &mut Vec<rbsm_kinematics::DofId>) {
        FeCst.block_dofs_into(t, b, d)
    }
    fn block_values_into(&self, t: &Tessellation, l: &ElasticLaw, b: usize, k: &mut [f64]) {
        FeCst.block_values_into(t, l, b, k)
    }
    fn internal_force_into(&self, t: &Tessellation, l: &ElasticLaw, u: &[f64], f: &mut [f64]) {
        FeCst.internal_force_into(t, l, u, f)
    }
    fn cp_force(
        &self,
        t: &Tessellation,
        l: &ElasticLaw,
        cp: &rbsm_kinematics::ContactPoint,
        u: &[f64],
    ) -> rbsm_geometry::Vector2 {
        FeCst.cp_force(t, l, cp, u)
    }
    fn cp_state(
        &self,
        t: &Tessellation,
        l: &ElasticLaw,
        cp: &rbsm_kinematics::ContactPoint,
        u: &[f64],
    ) -> rbsm_kinematics::CpState {
        FeCst.cp_state(t, l, cp, u)
    }
    fn forces_from_cps_only(&self) -> bool {
        true
    }
}

#[test]
fn absolute_lengths_or_the_containing_triangle_break_the_equivalence() {
    let law = ElasticLaw::try_plane_stress(30_000.0, 0.2).unwrap();
    let tess = &meshes()[0];
    let k_cst = cst_stiffness(tess, &law);
    for (abs_h, containing_triangle, name) in
        [(true, false, "|h|"), (false, true, "containing triangle")]
    {
        let k = cp_stiffness(
            &Variant {
                abs_h,
                containing_triangle,
            },
            tess,
            &law,
        );
        let e = rel_max(&k, &k_cst);
        let asym = rel_max(&k.transpose(), &k);
        println!("{name}: max entry error {e:.3}, asymmetry {asym:.3}");
        assert!(
            e > 0.05 && asym > 0.05,
            "{name}: error {e:.3e}, asymmetry {asym:.3e}"
        );
    }
    // And the suite notices: the CP forces no longer make up the internal force.
    let err = conformance::run_on(
        &Variant {
            abs_h: true,
            containing_triangle: false,
        },
        &law,
        tess,
    );
    let err = err.unwrap_err();
    assert_eq!(err.check, "cp forces", "{err}");
}

/// The FE-RBSM's release rate is $-\partial U/\partial\omega$ of $U = \frac12 u^T K_s u$, i.e.
/// $\frac12[\mathbf u]\cdot\mathbf f^e$, which includes the owner triangle's rotation. The
/// rotation-free share $\frac12(\sigma n)\cdot(\varepsilon n)\,lA$ sums to the same over the CPs
/// of a triangle (both give the CST energy), but differs CP by CP, so with it
/// $W - U - D$ would not be the work of the non-symmetric part.
#[test]
fn release_rates_are_minus_the_energy_derivative() {
    use rbsm_kinematics::{Cracking, Damage, Kinematics, conformance};
    let tess = conformance::suite_tessellation();
    let law = ElasticLaw::try_plane_stress(30_000.0, 0.2).unwrap();
    let k = FeCst;
    let cps = k.contact_points(&tess);
    let u = conformance::pseudo_random_vector(k.dof_count(&tess), 5);
    let zero = vec![0.0; cps.len()];
    let mut r = vec![0.0; cps.len()];
    k.release_rates_into(&tess, &law, &Damage::new(&cps, &zero), &u, &mut r);
    let lengths = rbsm_kinematics::cracking::law_lengths(&tess, &cps);
    let mut share = vec![0.0; cps.len()];
    for (c, cp) in cps.iter().enumerate() {
        let st = k.cp_state(&tess, &law, cp, &u);
        // (σ n)·(ε n) in the CP frame: σ_N ε_N + σ_T ε_T.
        share[c] = 0.5
            * (st.sigma_nlt[0] * st.eps_nlt[0] + st.sigma_nlt[2] * st.eps_nlt[2])
            * lengths[c]
            * cp.length
            * law.thickness();
    }
    // Per CP they differ by the rotation term …
    let rmax = r.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let per_cp = r
        .iter()
        .zip(&share)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / rmax;
    assert!(per_cp > 1e-3, "rotation term expected, got {per_cp:e}");
    // … which vanishes over every triangle's CPs.
    let mut by_tri = std::collections::BTreeMap::<u32, (f64, f64)>::new();
    for (c, cp) in cps.iter().enumerate() {
        let e = by_tri.entry(cp.owner_tri.0).or_default();
        e.0 += r[c];
        e.1 += share[c];
    }
    let worst = by_tri
        .values()
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / rmax;
    assert!(worst < 1e-12, "triangle sums differ by {worst:e}");
}
