//! Recovered stresses end to end (`rbsm_solver::recovery`): patch recovery of the triangle-based
//! kinematics and the Love–Weber cell average of the facet kinematics, on uniform fields, pure
//! bending and the plate with a hole (`cargo test -p rbsm-solver --test
//! solver recovery:: -- --nocapture` prints the measured errors).

use crate::common::*;

use rbsm_analytic::{Kirsch, KirschLoad};
use rbsm_geometry::{Domain, NucleiParams, Point2, Tessellation};
use rbsm_kinematics::{
    BeamParticle, Component, FeAllman, FeCst, FeQuad4, Kinematics, SpringNetwork,
};
use rbsm_material::ElasticLaw;
use rbsm_solver::recovery::{BoundaryRule, CellToCp, Degree, RecoveryOptions, recover_into};
use rbsm_solver::{BoundaryConditions, cp_states};

/// Position, raw and recovered stress of one CP (MPa).
type CpRow = (Point2, [f64; 3], [f64; 3]);

fn recovered<K: Kinematics + ?Sized>(
    k: &K,
    t: &Tessellation,
    law: &ElasticLaw,
    q: &[f64],
    options: RecoveryOptions,
) -> Vec<CpRow> {
    let cps = k.contact_points(t);
    let mut states = cp_states(k, t, law, &cps, q);
    recover_into(k, t, law, &cps, q, &mut states, options);
    cps.iter()
        .zip(&states)
        .map(|(cp, st)| {
            (
                cp.x,
                st.sigma_xy,
                st.sigma_rec_xy.expect("every CP is recovered"),
            )
        })
        .collect()
}

fn worst(values: &[CpRow], exact: impl Fn(Point2) -> [f64; 3], scale: f64) -> (f64, f64) {
    let mut out = (0.0f64, 0.0f64);
    for (x, raw, rec) in values {
        let e = exact(*x);
        for m in 0..3 {
            out.0 = out.0.max((raw[m] - e[m]).abs() / scale);
            out.1 = out.1.max((rec[m] - e[m]).abs() / scale);
        }
    }
    out
}

fn models() -> Vec<Box<dyn Kinematics>> {
    vec![
        Box::new(FeCst),
        Box::new(FeAllman::default()),
        Box::new(FeQuad4),
        Box::new(BeamParticle::default()),
        Box::new(SpringNetwork::default()),
    ]
}

/// The FE kinematics are exact in uniform fields; their recovered stress stays exact.
#[test]
fn recovered_stress_of_the_fe_kinematics_is_exact_in_uniform_fields() {
    let law = law();
    let fe: [&dyn Kinematics; 3] = [&FeCst, &FeAllman::default(), &FeQuad4];
    for seed in [1, 2] {
        let t = sample1(seed);
        for k in fe {
            for (name, bcs, expected, top) in [
                ("uniaxial", uniaxial_bcs(k, &t), [0.0, 1.0, 0.0], true),
                ("pure shear", pure_shear_bcs(k, &t), [1.0, -1.0, 0.0], false),
            ] {
                let sol = rbsm_solver::solve(k, &t, &law, &bcs).unwrap();
                let sigma0 = if top {
                    sol.reaction(&part(&t, "top"), Component::V) / 100.0
                } else {
                    sol.reaction(&part(&t, "right"), Component::U) / 100.0
                };
                for degree in [Degree::Linear, Degree::Quadratic] {
                    let options = RecoveryOptions {
                        degree,
                        ..Default::default()
                    };
                    let v = recovered(k, &t, &law, &sol.q, options);
                    let (raw, rec) = worst(&v, |_| expected.map(|e| e * sigma0), sigma0);
                    println!(
                        "{} seed {seed} {name} {degree:?}: worst raw {raw:.1e}, recovered {rec:.1e}",
                        k.id()
                    );
                    assert!(rec < 1e-12, "{} {name}: {rec:e}", k.id());
                }
            }
        }
    }
}

/// Pure bending, $\sigma_{xx} = c\,y$: $u = c x y / E$, $v = -c(x^2 + \nu y^2)/(2E)$ on the
/// nuclei of the left and right edges, top and bottom free. The recovered stress is far closer
/// than the raw CP stress; it is not exact, because the FE solution itself is not the exact
/// field at the nuclei (the constant-strain triangle cannot represent a linear stress).
#[test]
fn pure_bending_recovered_against_raw() {
    let law = law();
    let c = 0.1; // MPa per mm: σxx = ±2 MPa at y = ±20 mm.
    let (e, nu) = (law.e(), law.nu());
    let exact_u = |p: Point2| {
        [
            c * p.x * p.y / e,
            -c * (p.x * p.x + nu * p.y * p.y) / (2.0 * e),
        ]
    };
    let exact = |p: Point2| [c * p.y, 0.0, 0.0];
    let d = Domain::try_rectangle(-40.0, -20.0, 40.0, 20.0).unwrap();
    let fe: [&dyn Kinematics; 3] = [&FeCst, &FeAllman::default(), &FeQuad4];
    for k in fe {
        let mut previous: Option<(f64, f64)> = None;
        for s in [4.0, 2.0] {
            let t = Tessellation::try_random(&d, &NucleiParams::new(s, 7)).unwrap();
            let mut bcs = BoundaryConditions::new(k, &t);
            for side in ["left", "right"] {
                for cell in part(&t, side) {
                    let u = exact_u(t.nucleus(cell));
                    bcs.fix(&[cell], Component::U, u[0]).unwrap();
                    bcs.fix(&[cell], Component::V, u[1]).unwrap();
                }
            }
            let sol = rbsm_solver::solve(k, &t, &law, &bcs).unwrap();
            let scale = c * 20.0;
            for degree in [Degree::Linear, Degree::Quadratic] {
                let options = RecoveryOptions {
                    degree,
                    ..Default::default()
                };
                let v = recovered(k, &t, &law, &sol.q, options);
                let (raw, rec) = worst(&v, exact, scale);
                let interior: Vec<_> = v
                    .iter()
                    .copied()
                    .filter(|(x, _, _)| x.x.abs() < 30.0 && x.y.abs() < 14.0)
                    .collect();
                let (raw_i, rec_i) = worst(&interior, exact, scale);
                println!(
                    "{} s = {s} {degree:?}: worst |σ − σ_exact| / max σxx: raw {raw:.2e}, recovered {rec:.2e}; interior raw {raw_i:.2e}, recovered {rec_i:.2e}",
                    k.id()
                );
                if degree == Degree::Linear {
                    assert!(rec < raw, "{}: {rec} vs {raw}", k.id());
                    if let Some((_, prev_rec)) = previous {
                        assert!(rec < prev_rec, "{}: recovered error falls with s", k.id());
                    }
                    previous = Some((raw, rec));
                }
            }
        }
    }
}

/// The near-hole error (100 mm plate, s = 3 and 1.5 mm, CPs within 2 mm of the hole), raw and
/// recovered, for the recovery's options: the measurements behind the defaults, asserted in the
/// direction they were chosen by (the defaults' error falls with s and is not above the
/// alternatives', where measured so; the values are beside the assertions).
#[test]
fn near_hole_error_raw_and_recovered() {
    let law = law();
    type Variant = (Degree, BoundaryRule, CellToCp, bool);
    let (lin, quad) = (Degree::Linear, Degree::Quadratic);
    let (zz, own) = (BoundaryRule::InteriorNeighbours, BoundaryRule::OwnPatch);
    let (mean, fit) = (CellToCp::Mean, CellToCp::LinearFit);
    let fe_variants: [Variant; 6] = [
        (lin, zz, mean, false),
        (lin, zz, mean, true),
        (lin, own, mean, false),
        (lin, own, mean, true),
        (quad, zz, mean, false),
        (quad, own, mean, true),
    ];
    let cell_variants: [Variant; 2] = [(lin, zz, mean, false), (lin, zz, fit, false)];
    let seeds = [1, 2, 3];
    let mut tables = Vec::new();
    for s in [3.0, 1.5] {
        let mut table: Vec<(String, String, [f64; 3])> = Vec::new();
        let mut add = |model: &str, what: String, e: [f64; 3]| match table
            .iter_mut()
            .find(|r| r.0 == model && r.1 == what)
        {
            Some(r) => (0..3).for_each(|m| r.2[m] += e[m] / seeds.len() as f64),
            None => table.push((model.to_owned(), what, e.map(|v| v / seeds.len() as f64))),
        };
        for seed in seeds {
            let t = holed_plate(s, seed);
            for k in models() {
                let k = k.as_ref();
                let mut bcs = BoundaryConditions::new(k, &t);
                let g = [[EPS0, 0.0], [0.0, 0.0]];
                let (left, right) = (part(&t, "left"), part(&t, "right"));
                bcs.fix_affine(&t, &left, Component::U, [0.0; 2], g)
                    .unwrap();
                bcs.fix_affine(&t, &right, Component::U, [0.0; 2], g)
                    .unwrap();
                let anchor = t
                    .nearest_cell(Point2::new(-50.0, 0.0), Some(&left))
                    .unwrap();
                bcs.fix(&[anchor], Component::V, 0.0).unwrap();
                let sol = rbsm_solver::solve(k, &t, &law, &bcs).unwrap();
                let sigma0 = sol.reaction(&right, Component::U) / 100.0;
                let kirsch = Kirsch::try_new(R0, sigma0, KirschLoad::UniaxialX).unwrap();
                let exact = |p: Point2| {
                    let s = kirsch.stress_clamped(p.x, p.y);
                    [s.xx, s.yy, s.xy]
                };
                let variants: &[Variant] = if k.id().starts_with("fe") {
                    &fe_variants
                } else {
                    &cell_variants
                };
                for (v, &(degree, boundary, cell_to_cp, traction_free)) in
                    variants.iter().enumerate()
                {
                    let options = RecoveryOptions {
                        degree,
                        boundary,
                        cell_to_cp,
                        traction_free,
                    };
                    let values = recovered(k, &t, &law, &sol.q, options);
                    let near: Vec<_> = values
                        .iter()
                        .filter(|(x, _, _)| x.coords.norm() - R0 <= 2.0)
                        .collect();
                    let rms = |pick: fn(&CpRow) -> [f64; 3]| -> [f64; 3] {
                        std::array::from_fn(|m| {
                            (near
                                .iter()
                                .map(|r| ((pick(r)[m] - exact(r.0)[m]) / sigma0).powi(2))
                                .sum::<f64>()
                                / near.len() as f64)
                                .sqrt()
                        })
                    };
                    if v == 0 {
                        add(k.id(), "raw".into(), rms(|r| r.1));
                    }
                    let rec = rms(|r| r.2);
                    assert!(rec.iter().all(|e| e.is_finite()));
                    add(
                        k.id(),
                        format!(
                            "{degree:?}/{boundary:?}/{cell_to_cp:?}/traction-free {traction_free}"
                        ),
                        rec,
                    );
                }
            }
        }
        println!("s = {s} mm, mean over seeds {seeds:?}: rms error / σ0 within 2 mm of the hole");
        for (model, what, e) in &table {
            println!("{model:>14} {what:62} {:.3} {:.3} {:.3}", e[0], e[1], e[2]);
        }
        tables.push(table);
    }
    let row = |level: usize, model: &str, what: &str| -> [f64; 3] {
        tables[level]
            .iter()
            .find(|r| r.0 == model && r.1 == what)
            .unwrap_or_else(|| panic!("{model} {what}"))
            .2
    };
    let mean3 = |e: [f64; 3]| (e[0] + e[1] + e[2]) / 3.0;
    let fe_default = "Quadratic/InteriorNeighbours/Mean/traction-free false";
    let cell_default = "Linear/InteriorNeighbours/Mean/traction-free false";
    let fit = "Linear/InteriorNeighbours/LinearFit/traction-free false";
    // The defaults' error falls with s in every component, for every model (measured, σxx σyy
    // σxy at s = 3 → 1.5 mm: fe-rbsm 0.310 0.160 0.130 → 0.117 0.086 0.072, fe-allman 0.247
    // 0.116 0.125 → 0.085 0.058 0.059, fe-quad4 0.293 0.139 0.123 → 0.140 0.085 0.068, rbsm
    // 0.252 0.153 0.121 → 0.085 0.058 0.049, spring-network 0.268 0.162 0.127 → 0.120 0.079
    // 0.057).
    for (model, _, _) in tables[0].iter().filter(|r| r.1 == "raw") {
        let default = if model.starts_with("fe") {
            fe_default
        } else {
            cell_default
        };
        let (coarse, fine) = (row(0, model, default), row(1, model, default));
        for m in 0..3 {
            assert!(
                fine[m] < coarse[m],
                "{model} component {m}: {coarse:?} → {fine:?}"
            );
        }
    }
    // The cell average: the two cells' mean (the default) beats the linear fit in every
    // component at both sizes (measured, s = 3 / 1.5 mm: rbsm 0.252 0.153 0.121 vs 0.336 0.180
    // 0.152 / 0.085 0.058 0.049 vs 0.120 0.085 0.074; spring-network 0.268 0.162 0.127 vs 0.346
    // 0.186 0.152 / 0.120 0.079 0.057 vs 0.131 0.096 0.075).
    for level in 0..2 {
        for model in ["rbsm", "spring-network"] {
            let (d, f) = (row(level, model, cell_default), row(level, model, fit));
            for m in 0..3 {
                assert!(
                    d[m] < f[m],
                    "{model} s level {level} component {m}: {d:?} vs {f:?}"
                );
            }
        }
    }
    // The FE default (quadratic, Zienkiewicz–Zhu's boundary rule, no projection) has the lowest
    // error averaged over the three components of every variant tried, where the docs say it
    // does: fe-allman at both sizes (measured 0.163 against 0.184–0.212 at s = 3 mm, 0.067
    // against 0.074–0.092 at s = 1.5 mm) and fe-rbsm (whose quadratic falls back to linear) at
    // s = 1.5 mm (0.092 against 0.095–0.148). Not asserted, because it does not hold: fe-rbsm
    // at s = 3 mm (own patch with the projection 0.191 against 0.200) and fe-quad4 at s = 1.5
    // mm (own patch with the projection 0.083, linear 0.094, against 0.098); fe-quad4 at 3 mm
    // is asserted (0.185 against 0.195–0.220).
    for (level, model) in [
        (0, "fe-allman"),
        (1, "fe-allman"),
        (1, "fe-rbsm"),
        (0, "fe-quad4"),
    ] {
        let d = mean3(row(level, model, fe_default));
        for (m, what, e) in &tables[level] {
            if m == model && what != "raw" {
                assert!(
                    d <= mean3(*e) * (1.0 + 1e-12),
                    "{model} s level {level}: default {d} vs {what} {}",
                    mean3(*e)
                );
            }
        }
    }
}

/// The Love–Weber stress of an affine field imposed on every DOF ($\theta = \omega$) on the
/// square lattice: exact at every cell but the corners (rbsm at the paper's ν; the spring
/// network at ν = 0, the one Poisson ratio at which its CP stress is the continuum's).
#[test]
fn cell_average_is_exact_for_affine_fields_on_the_lattice() {
    let d = Domain::try_rectangle(-20.0, -20.0, 20.0, 20.0).unwrap();
    let t = Tessellation::try_lattice(&d, 2.0).unwrap();
    let eps = [[1e-4, 0.3e-4], [0.5e-4, -0.4e-4]]; // ε + W: rotation ω = 0.1e-4
    let omega = 0.5 * (eps[1][0] - eps[0][1]);
    for (k, law) in [
        (
            Box::new(BeamParticle::default()) as Box<dyn Kinematics>,
            law(),
        ),
        (
            Box::new(SpringNetwork::default()),
            ElasticLaw::try_plane_stress(30_000.0, 0.0).unwrap(),
        ),
    ] {
        let k = k.as_ref();
        let mut q = vec![0.0; k.dof_count(&t)];
        for c in 0..t.cell_count() {
            let x = t.nucleus(rbsm_geometry::CellId(c as u32));
            q[3 * c] = eps[0][0] * x.x + eps[0][1] * x.y;
            q[3 * c + 1] = eps[1][0] * x.x + eps[1][1] * x.y;
            q[3 * c + 2] = omega;
        }
        let strain = [eps[0][0], eps[1][1], eps[0][1] + eps[1][0]];
        let exact = law.stress(strain);
        let v = recovered(k, &t, &law, &q, RecoveryOptions::default());
        let cps = k.contact_points(&t);
        let mut worst_cp = 0.0f64;
        for ((_, _, rec), cp) in v.iter().zip(&cps) {
            let corner = cp.cells.iter().any(|&c| t.cell_tags(c).len() > 1);
            if corner {
                continue;
            }
            for m in 0..3 {
                worst_cp = worst_cp.max((rec[m] - exact[m]).abs() / exact[0].abs());
            }
        }
        println!(
            "{}: worst recovered CP error off the corners {worst_cp:.1e}",
            k.id()
        );
        assert!(worst_cp < 1e-12, "{}: {worst_cp:e}", k.id());
    }
}
