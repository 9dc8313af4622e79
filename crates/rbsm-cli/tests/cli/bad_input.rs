//! Bad input: a clear message on stderr, exit code 1 (never a panic), and no output folder, not
//! even a partial or temporary one.

use crate::{CRACKING, SMALL, Scratch, rbsm, texts};

/// Runs `rbsm run` on `case` and checks that it is refused with every one of `expect` in the
/// message and nothing left beside the case file. Returns stderr.
fn refused(name: &str, case: &str, expect: &[&str]) -> String {
    let dir = Scratch::new(&format!("bad-{name}"));
    let path = dir.case("case.toml", case);
    let o = rbsm(&["run", &path, "--out", &dir.arg("out"), "--quiet"]);
    let (stdout, stderr) = texts(&o);
    assert_eq!(
        o.status.code(),
        Some(1),
        "stdout: {stdout}\nstderr: {stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(stderr.starts_with("error: "), "{stderr}");
    for e in expect {
        assert!(stderr.contains(e), "expected `{e}` in: {stderr}");
    }
    assert_eq!(dir.entries(), ["case.toml"], "no output left behind");
    // `check` refuses it with the same message.
    let o = rbsm(&["check", &path, "--quiet"]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(dir.entries(), ["case.toml"]);
    stderr
}

#[test]
fn syntax_error_names_line_and_column() {
    let case = SMALL.replace("nu = 0.25", "nu = 0.25.1");
    refused("syntax", &case, &["line 4, column", "nu = 0.25.1"]);
    let case = SMALL.replace("[tessellation]", "[tessellation");
    refused("syntax-table", &case, &["line 12, column"]);
}

#[test]
fn unknown_keys_are_refused_with_their_position() {
    let case = SMALL.replace("seed = 5", "seed = 5\nsize = 3.0");
    // The position is that of the table holding the key (serde's internally tagged tables).
    let e = refused(
        "unknown-key",
        &case,
        &["unknown field `size`", "line 12", "[tessellation]"],
    );
    assert!(e.contains("`d_min`"), "lists the valid keys: {e}");
    let case = SMALL.replace("kind = \"traction\"", "kind = \"tracton\"");
    refused(
        "unknown-kind",
        &case,
        &["unknown variant `tracton`", "pressure", "line 29, column 8"],
    );
    let case = SMALL.replace(
        "[[conditions]]\nkind = \"traction\"",
        "[[condition]]\nkind = \"traction\"",
    );
    refused("unknown-section", &case, &["unknown field `condition`"]);
}

#[test]
fn missing_required_values_are_named() {
    refused(
        "missing-nu",
        &SMALL.replace("nu = 0.25\n", ""),
        &["missing field `nu`", "[material]"],
    );
    refused(
        "missing-s",
        &SMALL.replace("s = 2.0\n", ""),
        &["missing field `s`"],
    );
    refused(
        "missing-domain",
        &SMALL.replace("[domain]", "[domains]"),
        &["domains"],
    );
}

#[test]
fn out_of_range_material_constants_are_refused() {
    refused(
        "nu",
        &SMALL.replace("nu = 0.25", "nu = 0.5"),
        &["[material]", "nu = 0.5", "(-1, 0.5)"],
    );
    refused(
        "e",
        &SMALL.replace("E = 1000.0", "E = -3.0"),
        &["[material]", "E = -3", "> 0"],
    );
    refused(
        "thickness",
        &SMALL.replace(
            "hypothesis = \"plane-stress\"",
            "hypothesis = \"plane-stress\"\nthickness = 0",
        ),
        &["thickness t = 0"],
    );
    refused(
        "hypothesis",
        &SMALL.replace("plane-stress", "plane-stres"),
        &["unknown variant `plane-stres`", "plane-strain"],
    );
}

#[test]
fn holes_outside_the_domain_or_overlapping_are_refused() {
    let hole = |x: f64, r: f64| {
        format!("[[domain.holes]]\nkind = \"circle\"\ncentre = [{x}, 5.0]\nradius = {r}\n")
    };
    let with = |holes: &str| SMALL.replace("[tessellation]", &format!("{holes}\n[tessellation]"));
    refused(
        "outside",
        &with(&hole(19.0, 2.0)),
        &["[domain]", "hole0 is not strictly inside"],
    );
    refused(
        "overlap",
        &with(&(hole(8.0, 2.0) + &hole(11.0, 1.5))),
        &["[domain]", "hole0 and hole1 overlap"],
    );
    let ellipse =
        "[[domain.holes]]\nkind = \"ellipse\"\ncentre = [10.0, 5.0]\nsemi_axes = [12.0, 2.0]\n";
    refused(
        "ellipse-outside",
        &with(ellipse),
        &["hole0 is not strictly inside"],
    );
}

#[test]
fn a_part_that_selects_nothing_is_refused() {
    let case = SMALL.replace("on = \"right\"", "on = \"far\"")
        + "\n[parts.far]\nkind = \"line\"\npoint = [30.0, 0.0]\ndirection = [0.0, 1.0]\n";
    refused(
        "empty-line",
        &case,
        &[
            "conditions[2] (traction on `far`)",
            "part `far` selects no nucleus",
            "tol",
        ],
    );
    let case = SMALL.replace("on = \"right\"", "on = \"nowhere\"");
    refused(
        "unknown-part",
        &case,
        &[
            "there is no boundary part `nowhere`",
            "bottom, right, top, left",
        ],
    );
}

#[test]
fn an_unrestrained_problem_names_its_free_modes() {
    // Only u on the left: free to translate along y.
    let case = SMALL.replace("at = [0.0, 0.0]\nv = 0.0", "at = [0.0, 0.0]\nu = 0.0");
    refused(
        "unrestrained",
        &case,
        &[
            "fe-rbsm",
            "not restrained against rigid motion",
            "translation y",
        ],
    );
    // Nothing at all, for both kinematics.
    let bare = SMALL.split("[[conditions]]").next().unwrap().to_owned()
        + "[kinematics]\nids = [\"rbsm\"]\n";
    refused(
        "bare",
        &bare,
        &["rbsm", "translation x", "translation y", "rotation"],
    );
}

#[test]
fn conflicting_and_incomplete_conditions_are_refused() {
    let case =
        SMALL.to_owned() + "\n[[conditions]]\nkind = \"displacement\"\non = \"bottom\"\nu = 1.0\n";
    refused("conflict", &case, &["conditions[3]", "prescribed twice"]);
    let case = SMALL.to_owned() + "\n[[conditions]]\nkind = \"displacement\"\nu = 1.0\n";
    refused(
        "no-target",
        &case,
        &["conditions[3] (displacement)", "give the part"],
    );
    let case = SMALL.to_owned() + "\n[[conditions]]\nkind = \"displacement\"\non = \"top\"\n";
    refused("nothing", &case, &["prescribes nothing"]);
    let case = SMALL.replace("t = [1.0, 0.0]", "t = [nan, 0.0]");
    refused("nan", &case, &["NaN is not a finite number"]);
}

#[test]
fn unknown_kinematics_and_bad_parameters_are_refused() {
    refused(
        "unknown-kinematics",
        &(SMALL.to_owned() + "\n[kinematics]\nids = [\"abcd\"]\n"),
        &["[kinematics]", "unknown kinematics `abcd`", "fe-rbsm"],
    );
    refused(
        "bad-parameter",
        &(SMALL.to_owned()
            + "\n[kinematics]\nids = [\"rbsm\"]\n\n[kinematics.rbsm]\nkth_factor = -1.0\n"),
        &["kth_factor", "outside its range"],
    );
    refused(
        "unknown-parameter",
        &(SMALL.to_owned() + "\n[kinematics.fe-rbsm]\nalpha = 1.0\n"),
        &["has no parameter `alpha`"],
    );
    let dir = Scratch::new("bad-cli-kinematics");
    let path = dir.case("case.toml", SMALL);
    let o = rbsm(&[
        "run",
        &path,
        "--out",
        &dir.arg("out"),
        "--kinematics",
        "fe-rbsm,nope",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(texts(&o).1.contains("unknown kinematics `nope`"));
    assert_eq!(dir.entries(), ["case.toml"]);
}

#[test]
fn an_output_folder_that_cannot_be_written_is_refused() {
    let dir = Scratch::new("bad-output");
    let path = dir.case("case.toml", SMALL);
    std::fs::write(dir.path("file"), "a file, not a folder").unwrap();
    // Its parent is a file.
    let o = rbsm(&["run", &path, "--out", &dir.arg("file/out"), "-q"]);
    let (_, e) = texts(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("cannot write the output folder") && e.contains("file/out"),
        "{e}"
    );
    // It is a file.
    let o = rbsm(&["run", &path, "--out", &dir.arg("file"), "-q"]);
    assert!(texts(&o).1.contains("not a folder"));
    // A folder of the user's own is never replaced.
    std::fs::create_dir(dir.path("mine")).unwrap();
    std::fs::write(dir.path("mine/notes.txt"), "keep me").unwrap();
    let o = rbsm(&["run", &path, "--out", &dir.arg("mine"), "-q"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(texts(&o).1.contains("refusing to replace it"));
    assert_eq!(
        std::fs::read_to_string(dir.path("mine/notes.txt")).unwrap(),
        "keep me"
    );
    assert_eq!(dir.entries(), ["case.toml", "file", "mine"]);
}

#[test]
fn a_case_too_large_for_the_memory_is_refused_up_front() {
    // 10^12 cells: refused from the estimate, before any nucleus is placed.
    let case = SMALL
        .replace("max = [20.0, 10.0]", "max = [1.0e6, 1.0e6]")
        .replace("s = 2.0", "s = 1.0");
    refused(
        "too-large",
        &case,
        &[
            "too large for this machine",
            "1.000e12 cells",
            "MB",
            "MemAvailable",
        ],
    );
}

#[test]
fn a_missing_case_file_is_refused() {
    let o = rbsm(&["check", "/nonexistent/case.toml"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(texts(&o).1.contains("cannot read the case file"));
}

#[test]
fn bad_incremental_analysis_keys_are_named() {
    let with = |from: &str, to: &str| {
        assert!(CRACKING.contains(from), "{from}");
        CRACKING.replace(from, to)
    };
    refused(
        "inc-step",
        &with("step = 0.0005", "step = -1"),
        &["[analysis] step", "step = -1", "> 0"],
    );
    refused(
        "inc-step-nan",
        &with("step = 0.0005", "step = nan"),
        &["[analysis] step", "NaN"],
    );
    refused(
        "inc-max-step",
        &with("step = 0.0005", "step = 0.0005\nmax_step = 0.0001"),
        &["[analysis] max_step", "at least the step"],
    );
    refused(
        "inc-control",
        &with("control = \"load-factor\"", "control = \"sideways\""),
        &[
            "unknown variant `sideways`",
            "load-factor",
            "opening",
            "dissipation",
            "sequential",
        ],
    );
    refused(
        "inc-sequential-step",
        &with("control = \"load-factor\"", "control = \"sequential\""),
        &["[analysis] step", "control = \"sequential\" has no steps"],
    );
    refused(
        "inc-sequential-teeth",
        &with("step = 0.0005\n", "").replace(
            "control = \"load-factor\"",
            "control = \"sequential\"\nteeth_stress = 0",
        ),
        &["[analysis] teeth_stress", "teeth_stress = 0"],
    );
    refused(
        "inc-sequential-drop",
        &with("step = 0.0005\n", "").replace(
            "control = \"load-factor\"",
            "control = \"sequential\"\nmax_drop = 1.0",
        ),
        &["[analysis] max_drop", "max_drop = 1 must be finite and > 1"],
    );
    // The cracking solvers' opt-in options: a bad value named with the value, a key of
    // another control named with that control.
    let sequential_with = |key: &str| {
        with("step = 0.0005\n", "").replace(
            "control = \"load-factor\"",
            &format!("control = \"sequential\"\n{key}"),
        )
    };
    for (name, key, expect) in [
        (
            "inc-delta-negative",
            "delta = -0.01",
            "delta = -0.01 must be finite and ≥ 0",
        ),
        (
            "inc-delta-nan",
            "delta = nan",
            "delta = NaN must be finite and ≥ 0",
        ),
        (
            "inc-delta-inf",
            "delta = inf",
            "delta = inf must be finite and ≥ 0",
        ),
        (
            "inc-zone-below-one",
            "process_zone = 0.5",
            "process_zone = 0.5 must be finite and ≥ 1",
        ),
        (
            "inc-zone-nan",
            "process_zone = nan",
            "process_zone = NaN must be finite and ≥ 1",
        ),
    ] {
        let k = key.split(' ').next().unwrap();
        refused(
            name,
            &sequential_with(key),
            &[&format!("[analysis] {k}"), expect],
        );
    }
    for key in ["implex = true", "local_control = false"] {
        let k = key.split(' ').next().unwrap();
        refused(
            &format!("inc-{k}-with-sequential"),
            &sequential_with(key),
            &[
                &format!("[analysis] {k}"),
                &format!("`{k}` retries a Newton step; control = \"sequential\" has no iterations"),
            ],
        );
    }
    for key in ["delta = 0.01", "process_zone = 2.0"] {
        let k = key.split(' ').next().unwrap();
        refused(
            &format!("inc-{k}-without-sequential"),
            &with("step = 0.0005", &format!("step = 0.0005\n{key}")),
            &[
                &format!("[analysis] {k}"),
                &format!("`{k}` belongs to control = \"sequential\"; control = \"load-factor\""),
            ],
        );
    }
    refused(
        "inc-local-control-with-load-factor",
        &with("step = 0.0005", "step = 0.0005\nlocal_control = true"),
        &[
            "[analysis] local_control",
            "`local_control` belongs to control = \"dissipation\"",
            "control = \"load-factor\" cannot take it",
        ],
    );
    refused(
        "inc-implex-not-bool",
        &with("step = 0.0005", "step = 0.0005\nimplex = 1"),
        // The tagged `[analysis]` table: toml places the error at its header; the message
        // names the one key holding the quoted value, and its line.
        &["`implex` of [analysis]: invalid type: integer `1`, expected a boolean"],
    );
    refused(
        "inc-delta-not-number",
        &with("step = 0.0005", "step = 0.0005\ndelta = \"x\""),
        &["`delta` of [analysis]: invalid type: string \"x\", expected f64"],
    );
    refused(
        "condition-value-not-number",
        &with("v = 1.0", "v = \"up\""),
        &["`v` of [[conditions]]: invalid type: string \"up\", expected f64"],
    );
    refused(
        "inc-max-steps-float",
        &with("step = 0.0005", "step = 0.0005\nmax_steps = 2.5"),
        &["`max_steps` of [analysis]: invalid type: floating point `2.5`"],
    );
    refused(
        "inc-teeth-without-sequential",
        &with("step = 0.0005", "step = 0.0005\nteeth_damage = 5"),
        &[
            "[analysis] teeth_damage",
            "belongs to control = \"sequential\"",
        ],
    );
    refused(
        "inc-update-without-sequential",
        &with("step = 0.0005", "step = 0.0005\nmax_update = 100"),
        &[
            "[analysis] max_update",
            "belongs to control = \"sequential\"",
        ],
    );
    refused(
        "inc-no-step",
        &with("step = 0.0005\n", ""),
        &["[analysis] step", "needs `step`"],
    );
    refused(
        "inc-kind",
        &with("kind = \"incremental\"", "kind = \"cracking\""),
        &["unknown variant `cracking`", "incremental", "linear"],
    );
    refused(
        "inc-unknown-key",
        &with("save_every = 4", "save_every = 4\nsteps = 3"),
        &["unknown field `steps`", "max_steps"],
    );
    refused(
        "inc-opening-without-points",
        &with("control = \"load-factor\"", "control = \"opening\""),
        &["[analysis] a", "control = \"opening\" needs"],
    );
    refused(
        "inc-opening-same-nucleus",
        &with(
            "control = \"load-factor\"",
            "control = \"opening\"\na = [10.0, 10.0]\nb = [10.1, 10.0]\ncomponent = \"v\"",
        ),
        &["[analysis] a, b", "both nearest to nucleus"],
    );
    refused(
        "inc-points-with-dissipation",
        &with(
            "control = \"load-factor\"",
            "control = \"dissipation\"\ncomponent = \"v\"",
        ),
        &["[analysis] component", "belongs to control = \"opening\""],
    );
    refused(
        "inc-points-without-opening",
        &with("save_every = 4", "save_every = 4\nb = [1.0, 2.0]"),
        &["[analysis] b", "belongs to control = \"opening\""],
    );
    refused(
        "inc-load-part",
        &with("load = \"top\"", "load = \"roof\""),
        &[
            "[analysis] load",
            "no boundary part `roof`",
            "bottom, right, top, left",
        ],
    );
    refused(
        "inc-load-missing",
        &with("load = \"top\"\n", ""),
        &["missing field `load`"],
    );
    refused(
        "inc-fraction",
        &with("final = 0.004", "stop_load_fraction = 1.5"),
        &["[analysis] stop_load_fraction", "(0, 1)"],
    );
    refused(
        "inc-save-every",
        &with("save_every = 4", "save_every = 0"),
        &["[analysis] save_every", "at least 1"],
    );
    refused(
        "inc-max-steps",
        &with("save_every = 4", "save_every = 4\nmax_steps = 0"),
        &["[analysis] max_steps", "at least 1"],
    );
    refused(
        "inc-final",
        &with("final = 0.004", "final = -0.5"),
        &["[analysis] final", "final = -0.5"],
    );
}

#[test]
fn bad_damage_laws_and_kinematics_that_cannot_crack_are_refused() {
    let with = |from: &str, to: &str| {
        assert!(CRACKING.contains(from), "{from}");
        CRACKING.replace(from, to)
    };
    refused(
        "dmg-f-t",
        &with("f_t = 3.0", "f_t = 0"),
        &["[material.damage]", "`f_t` = 0", "> 0"],
    );
    refused(
        "dmg-g-f",
        &with("G_F = 0.1", "G_F = -0.1"),
        &["[material.damage]", "`G_F` = -0.1"],
    );
    refused(
        "dmg-ec",
        &with("G_F = 0.1", "G_F = 0.1\nec = 0.5"),
        &["[material.damage]", "`ec` = 0.5", "> 1"],
    );
    refused(
        "dmg-law",
        &with("law = \"lattice-damage\"", "law = \"mazars\""),
        &["unknown variant `mazars`", "lattice-damage"],
    );
    refused(
        "dmg-softening",
        &with("G_F = 0.1", "G_F = 0.1\nsoftening = \"bilinear\""),
        &["unknown variant `bilinear`", "exponential", "linear"],
    );
    // A CP longer than the law admits (snap-back): G_F far too small for 4 mm cells.
    refused(
        "dmg-snap-back",
        &with("G_F = 0.1", "G_F = 1e-6"),
        &[
            "[material.damage] for `spring-network`",
            "snaps back",
            "smaller cells",
        ],
    );
    // Damage needs an incremental analysis.
    let linear = CRACKING.split("[analysis]").next().unwrap().to_owned();
    refused(
        "dmg-linear",
        &linear,
        &["[material.damage]", "needs an incremental analysis"],
    );
    refused(
        "dmg-linear-explicit",
        &(linear + "[analysis]\nkind = \"linear\"\n"),
        &["[material.damage]", "needs an incremental analysis"],
    );
    // A kinematics that cannot carry the law, named with those that can.
    refused(
        "dmg-fe-quad4",
        &with(
            "ids = [\"spring-network\"]",
            "ids = [\"spring-network\", \"fe-quad4\"]",
        ),
        &[
            "kinematics `fe-quad4` cannot carry a damage law",
            "spring-network",
            "rbsm",
            "fe-rbsm",
        ],
    );
    // Also without a damage law: an incremental analysis needs a kinematics that can crack.
    let elastic = with(
        "[material.damage]\nlaw = \"lattice-damage\"\nf_t = 3.0\nG_F = 0.1\n",
        "",
    )
    .replace("ids = [\"spring-network\"]", "ids = [\"fe-quad4\"]");
    refused(
        "inc-elastic-dissipation",
        &with(
            "[material.damage]\nlaw = \"lattice-damage\"\nf_t = 3.0\nG_F = 0.1\n",
            "",
        )
        .replace("control = \"load-factor\"", "control = \"dissipation\""),
        &["[analysis] control", "needs a `[material.damage]` law"],
    );
    refused(
        "inc-elastic-fe-quad4",
        &elastic,
        &["kinematics `fe-quad4` cannot carry a damage law"],
    );
}

/// A 10 × 10 mm square on a 2.5 mm lattice of nuclei written as a points file, and the case
/// reading it.
fn points_case(dir: &Scratch, extra_rows: &str, header: &str) -> String {
    let mut text = format!("{header}\n");
    for j in 0..5 {
        for i in 0..5 {
            let tags = if header.contains("boundary") { "," } else { "" };
            text.push_str(&format!("{},{}{tags}\n", 2.5 * i as f64, 2.5 * j as f64));
        }
    }
    text.push_str(extra_rows);
    std::fs::write(dir.path("pts.csv"), text).unwrap();
    let case = SMALL
        .replace("max = [20.0, 10.0]", "max = [10.0, 10.0]")
        .replace(
            "kind = \"random\"\ns = 2.0\nseed = 5",
            "kind = \"points\"\nfile = \"pts.csv\"",
        );
    dir.case("case.toml", &case)
}

#[test]
fn a_bad_points_file_is_refused_naming_the_row() {
    let cases: [(&str, &str, &str, &[&str]); 7] = [
        (
            "dup",
            "6,6\n5,5\n",
            "x_mm,y_mm",
            &["nuclei 12 and 26 coincide", "line 14", "line 28"],
        ),
        (
            "outside",
            "5,12\n",
            "x_mm,y_mm",
            &["nucleus 25", "line 27", "not strictly inside"],
        ),
        (
            "gabriel",
            "1.25,0.5\n",
            "x_mm,y_mm",
            &["not a Gabriel edge", "bottom", "line 27"],
        ),
        (
            "number",
            "5,abc\n",
            "x_mm,y_mm",
            &["line 27", "`y_mm` = `abc`"],
        ),
        ("ragged", "5\n", "x_mm,y_mm", &["line 27", "not CSV"]),
        ("columns", "", "x,y", &["line 1", "no `x_mm` and `y_mm`"]),
        (
            "tags",
            "",
            "x_mm,y_mm,boundary",
            &["line 2", "says boundary ``", "`bottom;left`"],
        ),
    ];
    for (name, rows, header, expect) in cases {
        let dir = Scratch::new(&format!("bad-points-{name}"));
        let case = points_case(&dir, rows, header);
        let o = rbsm(&["mesh", &case, "--out", &dir.arg("out"), "--quiet"]);
        let (_, stderr) = texts(&o);
        assert_eq!(o.status.code(), Some(1), "{name}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        for e in expect {
            assert!(stderr.contains(e), "{name}: expected `{e}` in: {stderr}");
        }
        assert_eq!(dir.entries(), ["case.toml", "pts.csv"], "{name}: no output");
    }
    // A missing file names its path.
    let dir = Scratch::new("bad-points-missing");
    let case = points_case(&dir, "", "x_mm,y_mm");
    std::fs::remove_file(dir.path("pts.csv")).unwrap();
    let o = rbsm(&["check", &case, "--quiet"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(texts(&o).1.contains("pts.csv"), "{}", texts(&o).1);
}
