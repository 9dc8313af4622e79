//! Scale invariance: one case with every kinematics at lengths × 1e-3, 1, 1e3 and moduli × 1e-6,
//! 1, 1e6. With tractions and pressures fixed (MPa), every stress is unchanged and every
//! displacement scales as length / modulus; both are compared to 1e-10 of their largest value.
//!
//! Cells keep their numbers at every scale (the nuclei are drawn in the same order), contact
//! points do not: the Delaunay triangulation lists its triangles in another order when the
//! coordinates are scaled, so CPs are matched by their scaled position and normal.

use std::path::Path;

use crate::{Csv, Scratch};

/// A 20 × 10 mm plate with a hole, lengths × `l` and E × `m`.
fn case(l: f64, m: f64) -> String {
    let f = |x: f64| format!("{:?}", x * l);
    format!(
        r#"
[material]
E = {e:?}
nu = 0.3
hypothesis = "plane-stress"

[domain]
kind = "rectangle"
min = [{zero}, {zero}]
max = [{w}, {h}]

[[domain.holes]]
kind = "circle"
centre = [{cx}, {cy}]
radius = {r}

[tessellation]
kind = "random"
s = {s}
seed = 7

[kinematics]
ids = ["fe-rbsm", "fe-quad4", "fe-allman", "rbsm", "spring-network"]

[[conditions]]
kind = "displacement"
on = "left"
u = 0.0
v = 0.0

[[conditions]]
kind = "traction"
on = "right"
t = [1.0, 0.3]

[[conditions]]
kind = "pressure"
on = "hole0"
p = 0.2
"#,
        e = 1000.0 * m,
        zero = f(0.0),
        w = f(20.0),
        h = f(10.0),
        cx = f(12.0),
        cy = f(5.0),
        r = f(2.5),
        s = f(1.25),
    )
}

/// `(model, where) -> values` of the columns `keys`, `where` the row's index (`index = Some`)
/// or its position divided by `l` and its normal, rounded to 1e-6 mm and 1e-6.
fn table(path: &Path, index: Option<&str>, l: f64, keys: &[&str]) -> Vec<(String, Vec<f64>)> {
    let mut rows: Vec<(String, Vec<f64>)> = Csv::read(path)
        .rows
        .iter()
        .map(|r| {
            let at = match index {
                Some(i) => r[i].clone(),
                None => ["x_mm", "y_mm", "nx", "ny"]
                    .iter()
                    .map(|k| {
                        let unit = if k.ends_with("_mm") { l } else { 1.0 };
                        format!("{}", (Csv::f(r, k) / unit * 1e6).round())
                    })
                    .collect::<Vec<_>>()
                    .join(" "),
            };
            (
                format!("{} {at}", r["model"]),
                keys.iter().map(|k| Csv::f(r, k)).collect(),
            )
        })
        .collect();
    rows.sort_by(|a, b| a.0.cmp(&b.0));
    rows
}

/// The largest difference between `a` and `b × factor`, relative to the largest |a| of its model.
fn worst(a: &[(String, Vec<f64>)], b: &[(String, Vec<f64>)], factor: f64) -> f64 {
    assert_eq!(a.len(), b.len(), "the same rows");
    let model = |k: &str| k.split(' ').next().unwrap().to_owned();
    let mut norm = std::collections::HashMap::new();
    for (k, v) in a {
        let n = norm.entry(model(k)).or_insert(0.0f64);
        *n = v.iter().fold(*n, |n, x| n.max(x.abs()));
    }
    a.iter()
        .zip(b)
        .map(|((ka, va), (kb, vb))| {
            assert_eq!(ka, kb);
            let n = norm[&model(ka)];
            va.iter()
                .zip(vb)
                .map(|(x, y)| (x - y * factor).abs() / n)
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

#[test]
fn stresses_and_displacements_scale_exactly_with_lengths_and_moduli() {
    let dir = Scratch::new("scale");
    const SIGMA: [&str; 6] = [
        "sigma_n_mpa",
        "sigma_t_mpa",
        "sigma_l_mpa",
        "sigma_xx_mpa",
        "sigma_yy_mpa",
        "sigma_xy_mpa",
    ];
    let run = |l: f64, m: f64| {
        let at = |name: &str, file: &str| dir.path(name).join(file);
        let name = format!("out-{l:e}-{m:e}");
        let path = dir.case(&format!("{name}.toml"), &case(l, m));
        let o = crate::rbsm(&["run", &path, "--out", &dir.arg(&name), "-q"]);
        assert!(o.status.success(), "{}", crate::texts(&o).1);
        (
            table(&at(&name, "contact_points.csv"), None, l, &SIGMA),
            table(&at(&name, "cells.csv"), Some("cell"), l, &["u_mm", "v_mm"]),
        )
    };
    let (sigma_ref, u_ref) = run(1.0, 1.0);
    assert!(sigma_ref.len() > 1000, "{} CPs", sigma_ref.len());
    for l in [1e-3, 1.0, 1e3] {
        for m in [1e-6, 1.0, 1e6] {
            if l == 1.0 && m == 1.0 {
                continue;
            }
            let (sigma, u) = run(l, m);
            let ws = worst(&sigma_ref, &sigma, 1.0);
            let wu = worst(&u_ref, &u, m / l);
            eprintln!("lengths × {l:e}, moduli × {m:e}: stresses {ws:.1e}, displacements {wu:.1e}");
            assert!(
                ws < 1e-10,
                "lengths × {l:e}, moduli × {m:e}: stresses differ by {ws:.1e}"
            );
            assert!(
                wu < 1e-10,
                "lengths × {l:e}, moduli × {m:e}: displacements differ by {wu:.1e}"
            );
        }
    }
}
