//! The SVG figures: each parses as XML, holds the expected series with as many points as the
//! CSV has rows per model, and the committed figures are exactly what the committed CSV files
//! draw (the byte comparison that `cargo xtask reproduce --check` also makes).

use std::path::{Path, PathBuf};

use rbsm_paper_safarnejad2016::figures::{FIGURE_DIR, figures_from_csv, mesh_figures};
use rbsm_paper_safarnejad2016::{Scale, StudyConfig, build_tessellation};

fn results() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../results")
}

/// `(series name, data-count)` of every series group of an SVG, in document order.
fn series(svg: &str) -> Vec<(String, usize)> {
    let doc = roxmltree::Document::parse(svg).expect("the SVG is well-formed XML");
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    doc.descendants()
        .filter(|n| n.attribute("class") == Some("series"))
        .map(|n| {
            let count: usize = n.attribute("data-count").unwrap().parse().unwrap();
            // The count attribute matches the drawn elements.
            let drawn = n.children().filter(|c| c.is_element()).count();
            if n.children()
                .filter(|c| c.is_element())
                .all(|c| c.tag_name().name() != "path")
            {
                assert_eq!(drawn, count, "series {:?}", n.attribute("data-name"));
            }
            (n.attribute("data-name").unwrap().to_owned(), count)
        })
        .collect()
}

fn rows_per_model(file: &str, load: Option<&str>) -> Vec<(String, usize)> {
    let text = std::fs::read_to_string(results().join(file)).unwrap();
    let recs = rbsm_io::read_records(file, text.as_bytes()).unwrap();
    let lc = recs[0].iter().position(|h| h == "load");
    // The raw rows (the recovered ones, where drawn, are the same CPs).
    let sc = recs[0].iter().position(|h| h == "stress");
    let mut out: Vec<(String, usize)> = Vec::new();
    for r in &recs[1..] {
        if sc.is_some_and(|c| r[c] != "raw") {
            continue;
        }
        if let (Some(l), Some(c)) = (load, lc)
            && r[c] != l
        {
            continue;
        }
        if !rbsm_paper_safarnejad2016::PAPER_MODELS.contains(&r[0].as_str()) {
            continue;
        }
        match out.iter_mut().find(|(m, _)| *m == r[0]) {
            Some(e) => e.1 += 1,
            None => out.push((r[0].clone(), 1)),
        }
    }
    out
}

#[test]
fn figures_hold_every_csv_point_and_match_the_committed_svgs() {
    let config = StudyConfig::paper(Scale::Full);
    let figs = figures_from_csv(&results(), Scale::Full, config.arc_half_angle_deg).unwrap();
    assert_eq!(figs.len(), 9);
    for (name, svg) in &figs {
        let s = series(svg);
        let csv = name.replace(".svg", ".csv");
        let models = rows_per_model(&csv, None);
        if name.starts_with("fig07") {
            // One panel per model: its circles, and the exact circle.
            for (m, n) in &models {
                assert!(
                    s.contains(&(m.clone(), *n)),
                    "{name}: {m} should have {n} circles: {s:?}"
                );
            }
            assert_eq!(
                s.iter()
                    .filter(|(m, n)| m == "elasticity" && *n == 1)
                    .count(),
                models.len()
            );
        } else if name.starts_with("fig13") || name.starts_with("fig14") {
            for load in ["point", "arc"] {
                for (m, n) in rows_per_model(&csv, Some(load)) {
                    // Two panels (σxx, σyy) per load.
                    assert!(
                        s.iter().filter(|x| x.0 == m && x.1 == n).count() >= 2,
                        "{name}, {load}: {m} × {n}: {s:?}"
                    );
                }
            }
        } else {
            // Fig. 12 has a second row of panels, the recovered stresses of the same CPs.
            let panels = if name.starts_with("fig12") { 4 } else { 2 };
            for (m, n) in &models {
                assert_eq!(
                    s.iter().filter(|x| x.0 == *m && x.1 == *n).count(),
                    panels,
                    "{name}: {m} should appear in all {panels} panels with {n} points"
                );
            }
            assert!(
                s.iter().any(|x| x.0.starts_with("elasticity")),
                "{name}: no elasticity line"
            );
        }
        let committed =
            std::fs::read_to_string(results().join(FIGURE_DIR).join(name)).unwrap_or_default();
        assert!(
            committed == *svg,
            "results/figures/{name} is not what the committed CSV files draw: run `cargo xtask reproduce`"
        );
    }
}

#[test]
fn mesh_figures_draw_every_cell_and_match_the_committed_svgs() {
    let config = StudyConfig::paper(Scale::Full);
    let figs = mesh_figures(|s| build_tessellation(Scale::Full, s, config.seeds.of(s))).unwrap();
    assert_eq!(figs.len(), 4);
    for (name, svg) in &figs {
        let doc = roxmltree::Document::parse(svg).expect("well-formed XML");
        let count = |class: &str| -> usize {
            doc.descendants()
                .find(|n| n.attribute("class") == Some(class))
                .and_then(|n| n.attribute("data-count"))
                .unwrap()
                .parse()
                .unwrap()
        };
        let cells = count("cells");
        let nuclei = count("nuclei");
        if name.contains("closeup") {
            assert!(
                cells > 50 && cells < 500,
                "{name}: {cells} cells in the window"
            );
        } else {
            assert_eq!(cells, nuclei, "{name}");
        }
        assert!(count("boundary") >= 1);
        let committed =
            std::fs::read_to_string(results().join(FIGURE_DIR).join(name)).unwrap_or_default();
        assert!(
            committed == *svg,
            "results/figures/{name} differs from the regenerated tessellation: run `cargo xtask reproduce`"
        );
    }
    assert!(figs[0].1.contains("400 cells"));
}

#[test]
fn the_committed_convergence_figure_is_what_its_committed_csv_draws() {
    use rbsm_paper_safarnejad2016::artefacts::hole_convergence::MEAN_FILE;
    use rbsm_paper_safarnejad2016::figures::{HOLE_CONVERGENCE_FIGURE, hole_convergence_figure};
    // The CSV is committed: a missing one is a failure, not a test with nothing to compare.
    assert!(
        results().join(MEAN_FILE).is_file(),
        "results/{MEAN_FILE} is missing: run `cargo xtask reproduce`"
    );
    let (name, svg) = hole_convergence_figure(&results()).unwrap();
    assert_eq!(name, HOLE_CONVERGENCE_FIGURE);
    let committed =
        std::fs::read_to_string(results().join(FIGURE_DIR).join(&name)).unwrap_or_default();
    assert!(
        committed == svg,
        "results/figures/{name} is not what the committed CSV files draw: run `cargo xtask reproduce`"
    );
}
