//! The commands themselves: help, list, mesh, check, the outputs and their formats.

use rbsm_cli::Case;
use rbsm_io::UnstructuredGrid;

use crate::{Csv, SMALL, Scratch, rbsm, texts};

#[test]
fn every_command_has_help() {
    for args in [
        vec!["--help"],
        vec!["run", "--help"],
        vec!["mesh", "--help"],
        vec!["check", "--help"],
        vec!["list", "--help"],
    ] {
        let o = rbsm(&args);
        let (out, err) = texts(&o);
        assert!(o.status.success(), "{args:?}: {err}");
        assert!(out.contains("Usage: rbsm"), "{args:?}: {out}");
    }
    let (out, _) = texts(&rbsm(&["run", "--help"]));
    for flag in ["--out", "--kinematics", "--quiet", "CASE.toml"] {
        assert!(out.contains(flag), "{flag}: {out}");
    }
    // A usage error is clap's (exit code 2), not a panic.
    let o = rbsm(&["run"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn list_shows_kinematics_parameters_domains_and_tags() {
    let o = rbsm(&["list"]);
    assert!(o.status.success());
    let (out, _) = texts(&o);
    for e in rbsm_kinematics::registry() {
        assert!(out.contains(e.id), "{}", e.id);
        for p in e.params {
            assert!(out.contains(p.name), "{}", p.name);
        }
    }
    for word in [
        "kth_factor",
        "rectangle",
        "disc",
        "polygon",
        "ellipse",
        "bottom, right, top, left",
        "rim",
        "hole<k>",
        "arc",
        "pressure",
        "traction",
        "radial",
        "affine",
    ] {
        assert!(out.contains(word), "`{word}` in:\n{out}");
    }
}

#[test]
fn mesh_writes_the_geometry_only() {
    let dir = Scratch::new("mesh");
    let case = SMALL.to_owned() + "\n[output]\nvtu = true\n";
    let path = dir.case("case.toml", &case);
    let o = rbsm(&["mesh", &path, "--out", &dir.arg("out")]);
    assert!(o.status.success(), "{}", texts(&o).1);
    let mut names: Vec<String> = std::fs::read_dir(dir.path("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        ["cells.csv", "mesh.vtu", "summary.json", "triangles.csv"]
    );
    let cells = Csv::read(&dir.path("out/cells.csv"));
    assert_eq!(
        cells.header,
        ["cell", "x_mm", "y_mm", "area_mm2", "boundary"]
    );
    let area: f64 = cells.rows.iter().map(|r| Csv::f(r, "area_mm2")).sum();
    assert!((area - 200.0).abs() < 1e-9, "{area}");
    // The corner (0, 0) carries both its edges' tags.
    let corner = cells
        .rows
        .iter()
        .find(|r| Csv::f(r, "x_mm") == 0.0 && Csv::f(r, "y_mm") == 0.0)
        .unwrap();
    assert_eq!(corner["boundary"], "bottom;left");
    let grid = UnstructuredGrid::parse(&std::fs::read_to_string(dir.path("out/mesh.vtu")).unwrap())
        .unwrap();
    assert_eq!(grid.cell_count(), cells.rows.len());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path("out/summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["command"], "mesh");
    assert_eq!(summary["counts"]["cells"], cells.rows.len());
}

#[test]
fn check_reports_without_writing() {
    let dir = Scratch::new("check");
    let path = dir.case("case.toml", SMALL);
    let o = rbsm(&["check", &path, "--kinematics", "fe-rbsm,rbsm"]);
    let (out, err) = texts(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.contains("valid"), "{out}");
    assert!(out.contains("fe-rbsm") && out.contains("rbsm:"), "{out}");
    assert!(out.contains("restrained against rigid motion"), "{out}");
    assert_eq!(dir.entries(), ["case.toml"]);
}

/// A case using the lattice, θ, a point force, a radial displacement, a segment and a union.
const FEATURES: &str = r#"
[material]
E = 2000.0
nu = 0.3
hypothesis = "plane-strain"
thickness = 2.0

[domain]
kind = "rectangle"
min = [0.0, 0.0]
max = [12.0, 6.0]

[tessellation]
kind = "lattice"
s = 1.0

[kinematics]
ids = ["fe-rbsm", "rbsm"]

[parts.clamp]
kind = "union"
of = ["left", "lower_left"]

[parts.lower_left]
kind = "segment"
a = [0.0, 0.0]
b = [2.0, 0.0]

[[conditions]]
kind = "displacement"
on = "clamp"
u = 0.0
v = 0.0
theta = 0.0

[[conditions]]
kind = "force"
at = [12.2, 3.1]
f = [0.0, -10.0]

[[conditions]]
kind = "radial"
on = "top"
at = [6.0, 6.0]
centre = [6.0, 0.0]
u_r = 0.001

[output]
contact_points = true
vtu = true
"#;

#[test]
fn lattice_theta_point_force_radial_segment_union() {
    let dir = Scratch::new("features");
    let path = dir.case("case.toml", FEATURES);
    let o = rbsm(&["run", &path, "--out", &dir.arg("out"), "-q"]);
    assert!(o.status.success(), "{}", texts(&o).1);
    let cells = Csv::read(&dir.path("out/cells.csv"));
    assert_eq!(
        cells.rows.len(),
        2 * 13 * 7,
        "13 × 7 lattice nodes, two models"
    );
    // θ is empty for the FE-RBSM, zero on the clamp for the RBSM.
    for r in &cells.rows {
        let clamped =
            Csv::f(r, "x_mm") == 0.0 || (Csv::f(r, "y_mm") == 0.0 && Csv::f(r, "x_mm") <= 2.0);
        match r["model"].as_str() {
            "fe-rbsm" => assert_eq!(r["theta_rad"], ""),
            _ if clamped => assert_eq!(Csv::f(r, "theta_rad"), 0.0),
            _ => assert!(!r["theta_rad"].is_empty()),
        }
        if clamped {
            assert_eq!((Csv::f(r, "u_mm"), Csv::f(r, "v_mm")), (0.0, 0.0));
        }
        // The radial condition: u = 0, v = u_r at (6, 6) above the centre (6, 0).
        if Csv::f(r, "x_mm") == 6.0 && Csv::f(r, "y_mm") == 6.0 {
            assert!(Csv::f(r, "u_mm").abs() < 1e-18);
            assert!((Csv::f(r, "v_mm") - 0.001).abs() < 1e-15);
        }
    }
    // The point force went to the nucleus nearest (12.2, 3.1), i.e. (12, 3): the clamp and the
    // radial support carry it together.
    let reactions = Csv::read(&dir.path("out/reactions.csv"));
    for model in ["fe-rbsm", "rbsm"] {
        let sum_v: f64 = reactions
            .rows
            .iter()
            .filter(|r| r["model"] == model && r["component"] == "v")
            .map(|r| Csv::f(r, "reaction_n"))
            .sum();
        assert!((sum_v - 10.0).abs() < 1e-9, "{model}: {sum_v}");
        let theta_rows = reactions
            .rows
            .iter()
            .filter(|r| r["model"] == model && r["component"] == "theta")
            .count();
        assert_eq!(theta_rows, usize::from(model == "rbsm"));
    }
    let radial = reactions
        .rows
        .iter()
        .find(|r| r["part"].starts_with("top@cell") && r["component"] == "v")
        .unwrap();
    assert!((Csv::f(radial, "prescribed_mm") - 0.001).abs() < 1e-15);
    // owner_tri: set for every FE-RBSM CP, empty for the RBSM's.
    let cps = Csv::read(&dir.path("out/contact_points.csv"));
    assert!(
        cps.rows
            .iter()
            .all(|r| (r["model"] == "fe-rbsm") != r["owner_tri"].is_empty())
    );
    // The RBSM's cells VTU has θ, the FE-RBSM's has not.
    let g = |name: &str| {
        UnstructuredGrid::parse(&std::fs::read_to_string(dir.path(&format!("out/{name}"))).unwrap())
            .unwrap()
    };
    assert!(g("rbsm.cells.vtu").cell_array("theta_rad").is_some());
    assert!(g("fe-rbsm.cells.vtu").cell_array("theta_rad").is_none());
}

#[test]
fn a_second_run_replaces_the_first_and_the_summary_reads_back() {
    let dir = Scratch::new("rerun");
    let path = dir.case("case.toml", SMALL);
    for ids in ["fe-rbsm,rbsm", "rbsm"] {
        let o = rbsm(&[
            "run",
            &path,
            "--out",
            &dir.arg("out"),
            "--kinematics",
            ids,
            "-q",
        ]);
        assert!(o.status.success(), "{}", texts(&o).1);
    }
    assert_eq!(
        dir.entries(),
        ["case.toml", "out"],
        "no temporary folder left"
    );
    let cells = Csv::read(&dir.path("out/cells.csv"));
    assert!(
        cells.rows.iter().all(|r| r["model"] == "rbsm"),
        "the second run's output"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path("out/summary.json")).unwrap())
            .unwrap();
    // The resolved case is a case: every default filled, read back by the same schema.
    let resolved: Case = serde_json::from_value(summary["resolved_case"].clone()).unwrap();
    assert_eq!(resolved.kinematics.ids, ["rbsm"]);
    assert_eq!(resolved.kinematics.params["rbsm"]["kth_factor"], 1.0);
    assert_eq!(
        resolved,
        resolved.resolved(None).unwrap(),
        "nothing left to fill"
    );
    let phases: Vec<&str> = summary["phases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["phase"].as_str().unwrap())
        .collect();
    for p in [
        "nuclei",
        "tessellate",
        "pattern",
        "order",
        "assemble",
        "factorize",
        "solve",
        "write cells.csv",
        "write contact_points.csv",
    ] {
        assert!(phases.contains(&p), "{p} in {phases:?}");
    }
    assert!(summary["memory"]["peak_mb"].as_f64().unwrap() > 0.0);
    assert!(
        summary["memory"]["estimate"]["estimate_mb"]
            .as_f64()
            .unwrap()
            > 0.0
    );
}
