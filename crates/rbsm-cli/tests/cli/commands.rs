//! The commands themselves: help, list, mesh, check, the outputs and their formats.

use rbsm_cli::Case;
use rbsm_io::UnstructuredGrid;

use crate::{CRACKING, Csv, SMALL, Scratch, rbsm, texts};

#[test]
fn every_command_has_help() {
    for args in [
        vec!["--help"],
        vec!["run", "--help"],
        vec!["mesh", "--help"],
        vec!["check", "--help"],
        vec!["list", "--help"],
        vec!["ensemble", "--help"],
        vec!["merge", "--help"],
        vec!["schema", "--help"],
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

/// A plate with a hole (random nuclei) meshed, its `nuclei.csv` read back as `kind = "points"`:
/// the same tessellation bit for bit (the same `nuclei.csv`, `cells.csv` and `triangles.csv`).
#[test]
fn nuclei_csv_read_back_as_points_gives_the_same_tessellation() {
    let dir = Scratch::new("points-round-trip");
    let domain = "[domain]\nkind = \"rectangle\"\nmin = [-15.0, -15.0]\nmax = [15.0, 15.0]\n\n[[domain.holes]]\nkind = \"circle\"\ncentre = [1.0, 0.5]\nradius = 4.0\n";
    let material = "[material]\nE = 1000.0\nnu = 0.25\nhypothesis = \"plane-stress\"\n";
    let random = dir.case(
        "random.toml",
        &format!("{material}\n{domain}\n[tessellation]\nkind = \"random\"\ns = 1.5\nseed = 11\n\n[output]\ntriangles = true\n"),
    );
    let o = rbsm(&["mesh", &random, "--out", &dir.arg("a")]);
    assert!(o.status.success(), "{}", texts(&o).1);
    std::fs::copy(dir.path("a/nuclei.csv"), dir.path("mine.csv")).unwrap();
    let points = dir.case(
        "points.toml",
        &format!("{material}\n{domain}\n[tessellation]\nkind = \"points\"\nfile = \"mine.csv\"\n\n[output]\ntriangles = true\n"),
    );
    let o = rbsm(&["mesh", &points, "--out", &dir.arg("b")]);
    assert!(o.status.success(), "{}", texts(&o).1);
    for f in ["nuclei.csv", "cells.csv", "triangles.csv"] {
        let (a, b) = (
            std::fs::read(dir.path(&format!("a/{f}"))).unwrap(),
            std::fs::read(dir.path(&format!("b/{f}"))).unwrap(),
        );
        assert!(a == b, "{f} differs");
    }
    let nuclei = Csv::read(&dir.path("a/nuclei.csv"));
    assert_eq!(nuclei.header, ["x_mm", "y_mm", "boundary"]);
    assert!(nuclei.rows.iter().any(|r| r["boundary"] == "hole0"));
    assert!(nuclei.rows.iter().any(|r| r["boundary"] == "bottom;left"));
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
        [
            "cells.csv",
            "mesh.vtu",
            "nuclei.csv",
            "summary.json",
            "triangles.csv"
        ]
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
    // Raw and recovered stresses side by side: every CP of both models has a finite recovered
    // stress, and the recovered stress is not a copy of the raw one.
    let mut differ = 0;
    for r in &cps.rows {
        for c in ["xx", "yy", "xy"] {
            let rec = Csv::f(r, &format!("sigma_{c}_rec_mpa"));
            assert!(rec.is_finite(), "{r:?}");
            differ += usize::from((rec - Csv::f(r, &format!("sigma_{c}_mpa"))).abs() > 1e-9);
        }
    }
    assert!(differ > 0);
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

#[test]
fn an_incremental_run_writes_its_steps_cracks_and_collections() {
    let dir = Scratch::new("incremental");
    let path = dir.case("case.toml", CRACKING);
    let o = rbsm(&["run", &path, "--out", &dir.arg("out"), "-q"]);
    let (out, err) = texts(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        out.contains("spring-network") && out.contains("steps"),
        "{out}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path("out/summary.json")).unwrap())
            .unwrap();
    let inc = &summary["models"][0]["incremental"];
    let n_steps = inc["steps"].as_u64().unwrap() as usize;
    assert_eq!(inc["stop_reason"], "final_value", "{inc}");
    assert!(inc["peak_load_n"].as_f64().unwrap() > 0.0);
    assert!(inc["worst_abs_balance_error"].as_f64().unwrap() < 1e-2);

    // The steps: exact header, step 0 (the origin) then one row per step, parseable, D
    // non-decreasing, balanced.
    let steps = Csv::read(&dir.path("out/spring-network.steps.csv"));
    assert_eq!(
        steps.header.join(","),
        "step,load_factor,control,reaction_n,displacement_mm,work_nmm,elastic_energy_nmm,dissipated_nmm,n_damaged,n_cracked,iterations,nonconservative_nmm,balance_error,snap_nmm"
    );
    assert_eq!(steps.rows.len(), n_steps + 1);
    assert!(n_steps >= 8, "{n_steps} steps");
    for key in &steps.header {
        assert_eq!(Csv::f(&steps.rows[0], key), 0.0, "step 0: {key}");
    }
    let mut last_d = 0.0;
    let mut peak = 0.0f64;
    for (k, r) in steps.rows.iter().enumerate() {
        assert_eq!(r["step"].parse::<usize>().unwrap(), k);
        for key in &steps.header {
            assert!(Csv::f(r, key).is_finite(), "{key}");
        }
        let d = Csv::f(r, "dissipated_nmm");
        assert!(d >= last_d, "step {k}: D {d} < {last_d}");
        last_d = d;
        assert!(Csv::f(r, "balance_error").abs() < 1e-2);
        // Load-factor control of a unit top displacement: λ = control = δ.
        let lambda = Csv::f(r, "load_factor");
        assert_eq!(lambda, Csv::f(r, "control"));
        assert!((Csv::f(r, "displacement_mm") - lambda).abs() < 1e-15);
        peak = peak.max(Csv::f(r, "reaction_n"));
    }
    assert!(last_d > 0.0, "the run cracked");
    let end = steps.rows.last().unwrap();
    assert!((Csv::f(end, "load_factor") - 0.004).abs() < 1e-15);
    assert!(Csv::f(end, "reaction_n") < peak, "past the peak");
    assert!((inc["peak_load_n"].as_f64().unwrap() / peak - 1.0).abs() < 1e-11);

    // Saved steps: every 4th, the peak and the last.
    let saved: Vec<usize> = inc["saved_steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_u64().unwrap() as usize)
        .collect();
    let peak_step = inc["peak_step"].as_u64().unwrap() as usize;
    for s in (4..=n_steps).step_by(4).chain([peak_step, n_steps]) {
        assert!(saved.contains(&s), "step {s} in {saved:?}");
    }
    for &s in &saved {
        let cps = Csv::read(&dir.path(&format!("out/spring-network.cps.{s}.csv")));
        assert_eq!(cps.header.len(), 23);
        assert_eq!(cps.header[..2], ["model", "cp"]);
        assert_eq!(
            cps.header[19..],
            ["omega", "kappa", "w_mm", "dissipated_nmm"]
        );
        assert_eq!(
            cps.rows.len() as u64,
            summary["models"][0]["contact_points"].as_u64().unwrap()
        );
        for r in &cps.rows {
            let omega = Csv::f(r, "omega");
            assert!((0.0..1.0).contains(&omega));
            assert!(Csv::f(r, "w_mm") >= 0.0);
        }
        let g = UnstructuredGrid::parse(
            &std::fs::read_to_string(dir.path(&format!("out/spring-network.cps.{s}.vtu"))).unwrap(),
        )
        .unwrap();
        let omega = &g.point_array("omega").unwrap().values;
        for (r, w) in cps.rows.iter().zip(omega) {
            assert_eq!(Csv::f(r, "omega"), *w);
        }
        let cells = UnstructuredGrid::parse(
            &std::fs::read_to_string(dir.path(&format!("out/spring-network.cells.{s}.vtu")))
                .unwrap(),
        )
        .unwrap();
        assert!(cells.cell_array("omega_max").is_some());
    }
    // The last step's CPs: the cracked count matches the steps file.
    let last = Csv::read(&dir.path(&format!("out/spring-network.cps.{n_steps}.csv")));
    let cracked = last
        .rows
        .iter()
        .filter(|r| Csv::f(r, "omega") > 0.5)
        .count();
    assert_eq!(cracked, end["n_cracked"].parse::<usize>().unwrap());

    // The collection lists the saved steps' VTU files, which exist.
    let pvd = std::fs::read_to_string(dir.path("out/spring-network.pvd")).unwrap();
    assert!(pvd.starts_with("<?xml") && pvd.contains(r#"<VTKFile type="Collection""#));
    let attr = |line: &str, key: &str| -> String {
        let start = line.find(&format!("{key}=\"")).unwrap() + key.len() + 2;
        line[start..].split('"').next().unwrap().to_owned()
    };
    let sets: Vec<(usize, String)> = pvd
        .lines()
        .filter(|l| l.trim_start().starts_with("<DataSet"))
        .map(|l| (attr(l, "timestep").parse().unwrap(), attr(l, "file")))
        .collect();
    assert_eq!(sets.len(), 2 * saved.len());
    for (t, f) in &sets {
        assert!(saved.contains(t));
        assert!(f.ends_with(&format!(".{t}.vtu")));
        assert!(dir.path(&format!("out/{f}")).is_file(), "{f}");
    }

    // The crack pattern: one line per cracked CP, and the outline.
    let svg = std::fs::read_to_string(dir.path("out/spring-network.cracks.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert_eq!(svg.matches("<line ").count(), cracked);
    assert!(svg.contains(&format!(r#"class="cracks" data-count="{cracked}""#)));
    assert!(svg.contains(r#"class="outline" data-count=""#));
    assert!(!svg.contains("NaN"));

    // The final state in cells.csv and reactions.csv: the top moved by λ, the bottom carries P.
    let cells = Csv::read(&dir.path("out/cells.csv"));
    for r in cells.rows.iter().filter(|r| r["boundary"].contains("top")) {
        assert!((Csv::f(r, "v_mm") - 0.004).abs() < 1e-15);
    }
    let reactions = Csv::read(&dir.path("out/reactions.csv"));
    let top = reactions
        .rows
        .iter()
        .find(|r| r["part"] == "top" && r["component"] == "v")
        .unwrap();
    assert!((Csv::f(top, "reaction_n") - Csv::f(end, "reaction_n")).abs() < 1e-9);
    assert!((Csv::f(top, "prescribed_mm") - 0.004).abs() < 1e-15);

    // Everything listed, nothing else; the resolved case reads back with its defaults.
    let mut listed: Vec<String> = summary["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap().to_owned())
        .chain(["summary.json".to_owned()])
        .collect();
    listed.sort();
    let mut present: Vec<String> = std::fs::read_dir(dir.path("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    present.sort();
    assert_eq!(listed, present);
    assert!(!present.contains(&"contact_points.csv".to_owned()));
    let resolved: Case = serde_json::from_value(summary["resolved_case"].clone()).unwrap();
    let a = resolved.analysis.incremental().unwrap();
    assert_eq!(a.max_step, Some(0.0005));
    assert_eq!(
        a.stop_load_fraction, None,
        "`final` given: no default fraction"
    );
    assert_eq!(resolved.material.damage.as_ref().unwrap().coh, 2.0);
    assert_eq!(resolved, resolved.resolved(None).unwrap());
}

#[test]
fn check_describes_an_incremental_analysis() {
    let dir = Scratch::new("check-incremental");
    let path = dir.case("case.toml", CRACKING);
    let o = rbsm(&[
        "check",
        &path,
        "--kinematics",
        "spring-network,rbsm,fe-rbsm",
    ]);
    let (out, err) = texts(&o);
    assert!(o.status.success(), "{err}");
    for id in ["spring-network", "rbsm", "fe-rbsm"] {
        assert!(
            out.contains(&format!("{id}: incremental, control load-factor")),
            "{out}"
        );
    }
    assert!(out.contains("the damage law admits"), "{out}");
    assert_eq!(dir.entries(), ["case.toml"]);
}

#[test]
fn an_incremental_run_under_dissipation_control_reaches_its_final_energy() {
    let dir = Scratch::new("incremental-dissipation");
    let case = CRACKING
        .replace("control = \"load-factor\"", "control = \"dissipation\"")
        .replace("step = 0.0005", "step = 0.01")
        .replace("final = 0.004", "final = 0.05")
        .replace("vtu = true", "vtu = false");
    let path = dir.case("case.toml", &case);
    let o = rbsm(&["run", &path, "--out", &dir.arg("out"), "-q"]);
    assert!(o.status.success(), "{}", texts(&o).1);
    let steps = Csv::read(&dir.path("out/spring-network.steps.csv"));
    // Step 0 is the origin; the first step goes to the elastic limit; the dissipation grows by
    // at most `step` after.
    assert_eq!(Csv::f(&steps.rows[0], "load_factor"), 0.0);
    let first = &steps.rows[1];
    assert_eq!(Csv::f(first, "control"), 0.0);
    assert!(Csv::f(first, "load_factor") > 0.0);
    for w in steps.rows[1..].windows(2) {
        let (c0, c1) = (Csv::f(&w[0], "control"), Csv::f(&w[1], "control"));
        assert!(c1 >= c0 && c1 - c0 <= 0.01 + 1e-12, "{c0} → {c1}");
        assert!(Csv::f(&w[1], "dissipated_nmm") >= Csv::f(&w[0], "dissipated_nmm"));
    }
    let end = steps.rows.last().unwrap();
    // The control ends on the final value to round-off (measured 0.05 exactly); the dissipation
    // it estimates ends within 1e-3 of it (measured 0.0500224, 4.5e-4 above), as in the
    // solver's own test of dissipation control.
    assert!((Csv::f(end, "control") / 0.05 - 1.0).abs() < 1e-9);
    assert!((Csv::f(end, "dissipated_nmm") / 0.05 - 1.0).abs() < 1e-3);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path("out/summary.json")).unwrap())
            .unwrap();
    let inc = &summary["models"][0]["incremental"];
    assert_eq!(inc["control"], "dissipation");
    assert_eq!(inc["stop_reason"], "final_value");
    assert!(!dir.path("out/spring-network.pvd").exists(), "no VTU asked");
}

/// `case` (the [`CRACKING`] square) under `control = "sequential"`: 10 + 10 teeth, no steps,
/// no `final`, per-step files every 200 events.
fn sequential(case: &str) -> String {
    case.replace(
        "control = \"load-factor\"",
        "control = \"sequential\"\nteeth_damage = 10\nteeth_stress = 10",
    )
    .replace("step = 0.0005\n", "")
    .replace("final = 0.004\n", "")
    .replace("save_every = 4", "save_every = 200")
}

#[test]
fn a_sequentially_linear_run_traces_the_whole_curve_and_balances() {
    let dir = Scratch::new("incremental-sequential");
    let case = sequential(&CRACKING.replace("vtu = true", "vtu = false"));
    let path = dir.case("case.toml", &case);
    let o = rbsm(&["check", &path]);
    let (out, err) = texts(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        out.contains("control sequential, saw-tooth of 10 damage and 10 stress levels"),
        "{out}"
    );
    let o = rbsm(&["run", &path, "--out", &dir.arg("out"), "-q"]);
    assert!(o.status.success(), "{}", texts(&o).1);
    let steps = Csv::read(&dir.path("out/spring-network.steps.csv"));
    // One event per row, one solve each; the load falls to 1 % of its peak at the end.
    let peak = steps
        .rows
        .iter()
        .map(|r| Csv::f(r, "reaction_n"))
        .fold(0.0, f64::max);
    let end = steps.rows.last().unwrap();
    assert!(Csv::f(end, "reaction_n") < 0.01 * peak);
    assert_eq!(steps.rows[0]["step"], "0");
    for w in steps.rows.windows(2) {
        assert_eq!(w[1]["iterations"], "1");
        assert!(Csv::f(&w[1], "dissipated_nmm") >= Csv::f(&w[0], "dissipated_nmm"));
        assert!(Csv::f(&w[1], "snap_nmm") >= Csv::f(&w[0], "snap_nmm"));
        assert!(Csv::f(&w[1], "balance_error").abs() < 1e-9);
    }
    // A crack across the 20 mm ligament dissipates of the order of G_F × 20 mm² = 2 N·mm; this
    // mesh and saw-tooth measured 1.393 N·mm when the load has fallen to 1 % of its peak. ±10 %
    // of that: the spread a dissipation has over mesh seeds.
    let d = Csv::f(end, "dissipated_nmm");
    assert!((d / 1.393 - 1.0).abs() < 0.10, "D = {d}, measured 1.393");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path("out/summary.json")).unwrap())
            .unwrap();
    let inc = &summary["models"][0]["incremental"];
    assert_eq!(inc["control"], "sequential");
    assert_eq!(inc["stop_reason"], "load_fraction");
}

/// The `[analysis]` options of the sequentially linear solver reach it: `delta` takes
/// near-simultaneous CPs in one event, `process_zone` runs the events on a process zone and
/// gives the events, the curve and the per-step files of the run without it.
#[test]
fn the_sequential_keys_delta_and_process_zone_reach_the_solver() {
    let dir = Scratch::new("sequential-keys");
    let base = sequential(&CRACKING.replace("vtu = true", "vtu = false"))
        .replace(
            "teeth_stress = 10",
            "teeth_stress = 10\nstop_load_fraction = 0.05",
        )
        .replace("save_every = 200", "save_every = 37");
    let with = |key: &str| base.replace("teeth_stress = 10", &format!("teeth_stress = 10\n{key}"));
    let run = |name: &str, case: &str| {
        let path = dir.case(&format!("{name}.toml"), case);
        let o = rbsm(&["run", &path, "--out", &dir.arg(name), "-q"]);
        assert!(o.status.success(), "{name}: {}", texts(&o).1);
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path(&format!("{name}/summary.json"))).unwrap(),
        )
        .unwrap();
        let steps = Csv::read(&dir.path(&format!("{name}/spring-network.steps.csv")));
        (summary, steps)
    };
    // `check` shows the options the solver was given.
    let path = dir.case("both.toml", &with("delta = 0.01\nprocess_zone = 1.05"));
    let o = rbsm(&["check", &path]);
    let (out, err) = texts(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        out.contains("every CP within 1 + delta = 1.01 of the smallest critical load factor in one event, events on a process zone of factor 1.05 (far field checked every 50 events, margin 0.05)"),
        "{out}"
    );
    let o = rbsm(&["check", &dir.case("plain.toml", &base)]);
    let (out, _) = texts(&o);
    assert!(
        !out.contains("delta") && !out.contains("process zone"),
        "{out}"
    );

    let (plain_summary, plain) = run("plain", &base);
    let (delta_summary, delta) = run("delta", &with("delta = 0.01"));
    let (zone_summary, zone) = run("zone", &with("process_zone = 1.05"));
    for s in [&plain_summary, &delta_summary, &zone_summary] {
        assert_eq!(
            s["models"][0]["incremental"]["stop_reason"],
            "load_fraction"
        );
    }
    // δ = 0.01: fewer events (measured 251 against 378), each balanced to round-off.
    assert!(
        delta.rows.len() < plain.rows.len(),
        "{} events with delta, {} without",
        delta.rows.len(),
        plain.rows.len()
    );
    for r in &delta.rows {
        assert!(Csv::f(r, "balance_error").abs() < 1e-9, "{r:?}");
    }
    let resolved = &delta_summary["resolved_case"]["analysis"];
    assert_eq!(resolved["delta"], 0.01);
    assert!(
        plain_summary["resolved_case"]["analysis"]
            .get("delta")
            .is_none()
    );
    // The process zone: the same events (the damaged and cracked counts of every record) and
    // curve (the largest difference measured 7e-13 of a column's largest value), the zone
    // used (measured 351 zone events, 45 full ones, 4 rollbacks).
    assert_eq!(zone.rows.len(), plain.rows.len());
    for key in ["n_damaged", "n_cracked"] {
        for (a, b) in plain.rows.iter().zip(&zone.rows) {
            assert_eq!(a[key], b[key], "{key} at step {}", a["step"]);
        }
    }
    for key in [
        "load_factor",
        "reaction_n",
        "displacement_mm",
        "work_nmm",
        "elastic_energy_nmm",
        "dissipated_nmm",
    ] {
        let close = columns_agree(&plain.rows, &zone.rows, key, 1e-9);
        assert!(close.is_ok(), "{key}: {close:?}");
    }
    let z = &zone_summary["models"][0]["incremental"]["process_zone"];
    assert!(
        z["zone_events"].as_u64().unwrap() > z["full_events"].as_u64().unwrap(),
        "{z}"
    );
    assert!(
        plain_summary["models"][0]["incremental"]
            .get("process_zone")
            .is_none()
    );
    // The per-step CP files and `cells.csv` hold the whole model's state, recomputed where
    // the observer saw the zone's rows only (measured 3e-11 of a column's largest value; the
    // zone's own state differed by up to 2·10³ of it in the stresses).
    let mut files: Vec<String> = std::fs::read_dir(dir.path("plain"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.starts_with("spring-network.cps.") || n == "cells.csv")
        .collect();
    files.sort();
    assert!(files.len() > 10, "{files:?}");
    for name in &files {
        let a = Csv::read(&dir.path(&format!("plain/{name}")));
        let b = Csv::read(&dir.path(&format!("zone/{name}")));
        assert_eq!(a.rows.len(), b.rows.len(), "{name}");
        for key in a.rows[0].keys() {
            if a.rows.iter().all(|r| r[key].parse::<f64>().is_ok()) {
                let close = columns_agree(&a.rows, &b.rows, key, 1e-9);
                assert!(close.is_ok(), "{name} {key}: {close:?}");
            } else {
                let text = |c: &Csv| c.rows.iter().map(|r| r[key].clone()).collect::<Vec<_>>();
                assert_eq!(text(&a), text(&b), "{name} {key}");
            }
        }
    }
}

/// Whether column `key` of `b` is within `tol` of the largest |value| of that column of `a`;
/// the worst difference otherwise.
fn columns_agree(
    a: &[std::collections::HashMap<String, String>],
    b: &[std::collections::HashMap<String, String>],
    key: &str,
    tol: f64,
) -> Result<(), f64> {
    let scale = a.iter().fold(0.0f64, |m, r| m.max(Csv::f(r, key).abs()));
    let worst = a.iter().zip(b).fold(0.0f64, |m, (x, y)| {
        m.max((Csv::f(x, key) - Csv::f(y, key)).abs())
    });
    if worst <= tol * scale {
        Ok(())
    } else {
        Err(worst / scale)
    }
}

/// The `[analysis]` options of Newton's retries reach `IncrementalOptions`: `check` describes
/// them from the options it built, and a run with them times the retries (phases
/// `incremental implex` and `incremental local control`, listed only when the solver was
/// asked for them). On this small square no step runs out of iterations, so they leave the
/// curve as it was, bit for bit.
#[test]
fn the_newton_keys_implex_and_local_control_reach_the_solver() {
    let dir = Scratch::new("newton-retries");
    let base = CRACKING
        .replace("control = \"load-factor\"", "control = \"dissipation\"")
        .replace("step = 0.0005", "step = 0.01")
        .replace("final = 0.004", "final = 0.05")
        .replace("vtu = true", "vtu = false");
    let both = base.replace(
        "step = 0.01",
        "step = 0.01\nimplex = true\nlocal_control = true",
    );
    let implex = CRACKING.replace("step = 0.0005", "step = 0.0005\nimplex = true");
    let local = base.replace("step = 0.01", "step = 0.01\nlocal_control = true");
    for (name, case, expect) in [
        (
            "both",
            &both,
            Some("retried by IMPL-EX, then local control, one it diverges on by local control"),
        ),
        (
            "local",
            &local,
            Some("a step Newton runs out of iterations or diverges on retried by local control"),
        ),
        ("implex", &implex, Some("retried by IMPL-EX;")),
        ("none", &base, None),
    ] {
        let o = rbsm(&["check", &dir.case(&format!("{name}.toml"), case)]);
        let (out, err) = texts(&o);
        assert!(o.status.success(), "{name}: {err}");
        match expect {
            Some(e) => assert!(out.contains(e), "{name}: {out}"),
            None => assert!(!out.contains("retried"), "{name}: {out}"),
        }
    }
    let mut curves = Vec::new();
    for (name, case) in [("none", &base), ("both", &both)] {
        let path = dir.case(&format!("{name}.toml"), case);
        let o = rbsm(&["run", &path, "--out", &dir.arg(name), "-q"]);
        assert!(o.status.success(), "{name}: {}", texts(&o).1);
        let summary = std::fs::read_to_string(dir.path(&format!("{name}/summary.json"))).unwrap();
        for phase in ["\"incremental implex\"", "\"incremental local control\""] {
            assert_eq!(summary.contains(phase), name == "both", "{name}: {phase}");
        }
        curves.push(
            std::fs::read_to_string(dir.path(&format!("{name}/spring-network.steps.csv"))).unwrap(),
        );
    }
    assert_eq!(curves[0], curves[1]);
}

#[test]
fn an_elastic_incremental_run_is_linear_in_the_load_factor() {
    let dir = Scratch::new("incremental-elastic");
    let case = CRACKING
        .replace(
            "[material.damage]\nlaw = \"lattice-damage\"\nf_t = 3.0\nG_F = 0.1\n",
            "",
        )
        .replace("vtu = true", "vtu = false");
    assert!(!case.contains("damage"));
    let path = dir.case("case.toml", &case);
    let o = rbsm(&["run", &path, "--out", &dir.arg("out"), "-q"]);
    assert!(o.status.success(), "{}", texts(&o).1);
    let steps = Csv::read(&dir.path("out/spring-network.steps.csv"));
    assert_eq!(steps.rows.len(), 9, "step 0, then 0.004 in steps of 0.0005");
    let first = &steps.rows[1];
    let stiffness = Csv::f(first, "reaction_n") / Csv::f(first, "load_factor");
    for r in &steps.rows[1..] {
        assert_eq!(Csv::f(r, "dissipated_nmm"), 0.0);
        assert_eq!(r["n_damaged"], "0");
        let p = Csv::f(r, "reaction_n");
        assert!((p / (stiffness * Csv::f(r, "load_factor")) - 1.0).abs() < 1e-9);
        assert!(Csv::f(r, "balance_error").abs() < 1e-9);
    }
    let svg = std::fs::read_to_string(dir.path("out/spring-network.cracks.svg")).unwrap();
    assert!(svg.contains(r#"class="cracks" data-count="0""#));
}

/// Runs `rbsm run` on `case` with the progress interval set to `interval` seconds
/// (`RBSM_PROGRESS_INTERVAL`); returns stderr.
fn run_with_progress(dir: &Scratch, case: &str, interval: &str, quiet: bool) -> String {
    let path = dir.case("case.toml", case);
    let out = dir.arg("out");
    let mut args = vec!["run", path.as_str(), "--out", out.as_str()];
    if quiet {
        args.push("-q");
    }
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_rbsm"))
        .args(&args)
        .env("RBSM_PROGRESS_INTERVAL", interval)
        .output()
        .expect("the rbsm binary runs");
    let (_, err) = texts(&o);
    assert!(o.status.success(), "{err}");
    err
}

#[test]
fn a_cracking_run_prints_progress_lines_and_none_under_quiet() {
    let case = CRACKING.replace("vtu = true", "vtu = false");
    // Every report printed (interval 0): the steps so far, the load and the dissipation.
    let dir = Scratch::new("progress-lines");
    let err = run_with_progress(&dir, &case, "0", false);
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.contains("spring-network: ") && l.contains(" steps ("))
        .collect();
    assert!(lines.len() >= 8, "{err}");
    assert!(
        lines
            .iter()
            .all(|l| l.contains("P = ") && l.contains("D = ") && l.contains("% done")),
        "{err}"
    );
    // Some reports come from inside a step, between its iterations.
    assert!(lines.iter().any(|l| l.contains("at iteration")), "{err}");
    // The same run under -q prints nothing at all.
    let dir = Scratch::new("progress-quiet");
    let err = run_with_progress(&dir, &case, "0", true);
    assert_eq!(err, "", "-q prints nothing");
    // A sequentially linear run reports its events.
    let case = sequential(&case);
    let dir = Scratch::new("progress-events");
    let err = run_with_progress(&dir, &case, "0", false);
    assert!(
        err.lines()
            .any(|l| l.contains("spring-network: ") && l.contains(" events (")),
        "{err}"
    );
}
