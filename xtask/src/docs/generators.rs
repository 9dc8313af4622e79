//! The generators of the docs' blocks: each the Markdown table a chapter shows, made from the
//! committed CSV files of `results/` (or, for `case-file-reference`, what `rbsm schema
//! --markdown` prints). Each reproduces the columns, rounding and row order of the hand-written
//! table it replaced.

use std::path::Path;
use std::process::Command;

use super::results_files;
use super::table::{Csv, Row, Table, code, fixed, grouped, mean_std, pm, range, sci};

/// A generator: its name (the one a block's markers give), what it makes, and the function.
pub struct Generator {
    /// The name a block's markers use.
    pub name: &'static str,
    /// One line on what it makes, from which files.
    pub about: &'static str,
    /// The block's content from the workspace root: Markdown ending with one newline.
    pub run: fn(&Path) -> Result<String, String>,
}

/// Every generator, in the order of the docs.
pub const GENERATORS: &[Generator] = &[
    Generator {
        name: "table1",
        about: "Table 1 ours / the paper's, from results/table1_uniaxial.csv",
        run: |root| paper_table(root, "table1_uniaxial.csv"),
    },
    Generator {
        name: "table2",
        about: "Table 2 ours / the paper's, from results/table2_pure_shear.csv",
        run: |root| paper_table(root, "table2_pure_shear.csv"),
    },
    Generator {
        name: "tables-ensemble",
        about: "the RBSM's Tables 1-2 over 100 meshes, from results/ensemble/table{1,2}_ensemble.csv",
        run: tables_ensemble,
    },
    Generator {
        name: "hole-convergence",
        about: "near-hole rms error against s per model (raw), from results/hole_convergence_mean.csv",
        run: hole_convergence,
    },
    Generator {
        name: "hole-convergence-recovered",
        about: "near-hole rms error against s, raw and recovered, from results/hole_convergence_mean.csv",
        run: hole_convergence_recovered,
    },
    Generator {
        name: "hole-edge-bins",
        about: "the 2 mm band binned by the distance to the hole, s = 1.5 mm, from results/hole_convergence_mean.csv",
        run: hole_edge_bins,
    },
    Generator {
        name: "hole-peak",
        about: "the peak sigma_xx at theta = ±90°, from results/hole_convergence_mean.csv",
        run: hole_peak,
    },
    Generator {
        name: "fracture-quick-disc",
        about: "the quick variant's Brazilian discs, from results/fracture-quick/{summary,brazilian}.csv",
        run: |root| disc(root, "fracture-quick", false),
    },
    Generator {
        name: "fracture-disc",
        about: "the full variant's Brazilian discs, from results/fracture/{summary,brazilian}.csv",
        run: |root| disc(root, "fracture", true),
    },
    Generator {
        name: "fracture-quick-beams",
        about: "the quick variant's notched beams and Bažant's law, from results/fracture-quick/beam_size_effect.csv",
        run: quick_beams,
    },
    Generator {
        name: "fracture-beams",
        about: "the full variant's notched beams, from results/fracture/beam.csv",
        run: beams,
    },
    Generator {
        name: "fracture-strips",
        about: "the full variant's notched strips, from results/fracture/{tension_objectivity,tension}.csv",
        run: strips,
    },
    Generator {
        name: "fracture-quick-strips",
        about: "the quick variant's notched strips, from results/fracture-quick/tension_objectivity.csv",
        run: quick_strips,
    },
    Generator {
        name: "fracture-meso",
        about: "the full variant's notched beams with aggregates against their homogeneous models, from results/fracture/meso.csv",
        run: meso,
    },
    Generator {
        name: "results-files",
        about: "every CSV file of results/ with its columns and what it holds",
        run: results_files::table,
    },
    Generator {
        name: "case-file-reference",
        about: "the case file's keys, from `rbsm schema --markdown`",
        run: case_file_reference,
    },
];

/// The generator of this name.
pub fn find(name: &str) -> Option<&'static Generator> {
    GENERATORS.iter().find(|g| g.name == name)
}

/// Every generator's name.
pub fn names() -> Vec<&'static str> {
    GENERATORS.iter().map(|g| g.name).collect()
}

/// How the tables write a CSV's variable (`sigma_xx_over_sigma0` as `σxx/σ0`).
fn variable(v: &str) -> Result<&'static str, String> {
    Ok(match v {
        "nu_over_nu0" => "ν/ν0",
        "sigma_xx_over_sigma0" => "σxx/σ0",
        "sigma_yy_over_sigma0" => "σyy/σ0",
        "sigma_xy_over_sigma0" => "σxy/σ0",
        _ => return Err(format!("no label for the variable `{v}`")),
    })
}

/// The paper's two models, as the paper's tables name them.
const PAPER_MODELS: [(&str, &str); 2] = [("fe-rbsm", "FE-RBSM"), ("rbsm", "RBSM")];

/// The distinct values of a column, in the order of first appearance.
fn distinct(csv: &Csv, col: &str) -> Result<Vec<String>, String> {
    let mut out: Vec<String> = Vec::new();
    for r in csv.rows() {
        let v = r.get(col)?;
        if !out.iter().any(|o| o == v) {
            out.push(v.to_owned());
        }
    }
    Ok(out)
}

/// Tables 1 and 2: the raw FE-RBSM and RBSM statistics over the CPs of sample 1, ours / the
/// paper's; values of ours below 1e-6 are round-off, printed in scientific notation.
fn paper_table(root: &Path, file: &str) -> Result<String, String> {
    let csv = Csv::read(root, file)?;
    let mut t = Table::new(&["variable", "model", "mean", "std", "max", "min"]);
    let ours = |x: f64| {
        if x.abs() < 1e-6 {
            sci(x, 1)
        } else {
            fixed(x, 6)
        }
    };
    for v in distinct(&csv, "variable")? {
        for (model, label) in PAPER_MODELS {
            let r = csv.one(&[("variable", &v), ("model", model), ("stress", "raw")])?;
            let mut cells = vec![variable(&v)?.to_owned(), label.to_owned()];
            for stat in ["mean", "std", "max", "min"] {
                let paper = r.num(&format!("paper_{stat}"))?;
                cells.push(format!("{} / {}", ours(r.num(stat)?), fixed(paper, 6)));
            }
            t.row(&cells);
        }
    }
    Ok(t.finish())
}

/// The RBSM's statistics over the 100 meshes: all of Table 1, the standard deviations of
/// Table 2 (the rest is in the file).
fn tables_ensemble(root: &Path) -> Result<String, String> {
    let t1 = Csv::read(root, "ensemble/table1_ensemble.csv")?;
    let t2 = Csv::read(root, "ensemble/table2_ensemble.csv")?;
    let mut t = Table::new(&[
        "variable",
        "statistic",
        "mean of 100 meshes",
        "95 % CI of the mean",
        "5–95 % of the meshes",
        "seed 1",
        "paper",
        "paper's percentile",
    ]);
    let mut rows: Vec<(String, Row<'_>)> = Vec::new();
    for v in distinct(&t1, "variable")? {
        for stat in ["mean", "std", "max", "min"] {
            let r = t1.one(&[("variable", &v), ("model", "rbsm"), ("statistic", stat)])?;
            rows.push((variable(&v)?.to_owned(), r));
        }
    }
    for v in distinct(&t2, "variable")? {
        let r = t2.one(&[("variable", &v), ("model", "rbsm"), ("statistic", "std")])?;
        rows.push((format!("pure shear {}", variable(&v)?), r));
    }
    for (label, r) in rows {
        // A mean near zero (σxy's) gets a fifth decimal.
        let d = if r.num("mean")?.abs() < 1e-3 { 5 } else { 4 };
        let f = |col: &str| r.num(col).map(|x| fixed(x, d));
        t.row(&[
            label,
            r.get("statistic")?.to_owned(),
            f("mean")?,
            format!("{} – {}", f("ci95_low")?, f("ci95_high")?),
            format!("{} – {}", f("q05")?, f("q95")?),
            f("seed1")?,
            f("paper")?,
            fixed(r.num("paper_percentile")?, 0),
        ]);
    }
    Ok(t.finish())
}

/// The kinematics in the order of the hole tables.
const HOLE_MODELS: [&str; 5] = ["fe-rbsm", "rbsm", "fe-quad4", "fe-allman", "spring-network"];
/// The cell sizes of the convergence study.
const HOLE_SIZES: [(&str, &str); 3] = [("6", "s = 6 mm"), ("3", "s = 3 mm"), ("1.5", "s = 1.5 mm")];
/// The three components, as the CSV and the tables name them.
const COMPONENTS: [(&str, &str); 3] = [
    ("sigma_xx", "σxx"),
    ("sigma_yy", "σyy"),
    ("sigma_xy", "σxy"),
];

/// The header `| model | [stress |] A: σxx | σyy | σxy | B: σxx | … |` of a hole table.
fn hole_header(first: &[&str], groups: &[&str]) -> Vec<String> {
    let mut h: Vec<String> = first.iter().map(|s| s.to_string()).collect();
    for g in groups {
        for (i, (_, c)) in COMPONENTS.iter().enumerate() {
            h.push(if i == 0 {
                format!("{g}: {c}")
            } else {
                c.to_string()
            });
        }
    }
    h
}

/// The row of `hole_convergence_mean.csv` for a model, stress, size, region and component.
fn hole_row<'a>(
    csv: &'a Csv,
    model: &str,
    stress: &str,
    s: &str,
    region: &str,
    component: &str,
) -> Result<Row<'a>, String> {
    csv.one(&[
        ("model", model),
        ("stress", stress),
        ("s_mm", s),
        ("region", region),
        ("component", component),
    ])
}

/// `x` in bold where `bold`.
fn bold_if(x: String, bold: bool) -> String {
    if bold { format!("**{x}**") } else { x }
}

/// A value to three decimals, as an integer of thousandths (what the table shows, to compare).
fn shown(x: f64) -> i64 {
    (x * 1000.0).round() as i64
}

/// The raw near-hole errors of every model, mean ± std over the seeds, bold the smallest per
/// column.
fn hole_convergence(root: &Path) -> Result<String, String> {
    let csv = Csv::read(root, "hole_convergence_mean.csv")?;
    let groups: Vec<&str> = HOLE_SIZES.iter().map(|(_, g)| *g).collect();
    let mut t = Table::new(&hole_header(&["model"], &groups));
    let mut cells: Vec<Vec<(f64, f64)>> = Vec::new();
    for model in HOLE_MODELS {
        let mut row = Vec::new();
        for (s, _) in HOLE_SIZES {
            for (c, _) in COMPONENTS {
                let r = hole_row(&csv, model, "raw", s, "near_2mm", c)?;
                row.push((r.num("rms_error_mean")?, r.num("rms_error_std")?));
            }
        }
        cells.push(row);
    }
    let ncol = cells[0].len();
    let best: Vec<i64> = (0..ncol)
        .map(|j| {
            cells
                .iter()
                .map(|r| shown(r[j].0))
                .min()
                .unwrap_or(i64::MAX)
        })
        .collect();
    for (model, row) in HOLE_MODELS.iter().zip(&cells) {
        let mut out = vec![code(model)];
        for (j, (m, s)) in row.iter().enumerate() {
            out.push(format!(
                "{} ± {}",
                bold_if(fixed(*m, 3), shown(*m) == best[j]),
                fixed(*s, 3)
            ));
        }
        t.row(&out);
    }
    Ok(t.finish())
}

/// Raw and recovered near-hole errors, bold where at or below the raw RBSM's.
fn hole_convergence_recovered(root: &Path) -> Result<String, String> {
    let csv = Csv::read(root, "hole_convergence_mean.csv")?;
    let groups: Vec<&str> = HOLE_SIZES.iter().map(|(_, g)| *g).collect();
    let mut t = Table::new(&hole_header(&["model", "stress"], &groups));
    let order = ["rbsm", "fe-rbsm", "fe-quad4", "fe-allman", "spring-network"];
    for model in order {
        for stress in ["raw", "recovered"] {
            let mut out = vec![code(model), stress.to_owned()];
            for (s, _) in HOLE_SIZES {
                for (c, _) in COMPONENTS {
                    let r = hole_row(&csv, model, stress, s, "near_2mm", c)?;
                    let rbsm =
                        hole_row(&csv, "rbsm", "raw", s, "near_2mm", c)?.num("rms_error_mean")?;
                    let m = r.num("rms_error_mean")?;
                    let bold = (model, stress) != ("rbsm", "raw") && shown(m) <= shown(rbsm);
                    out.push(format!(
                        "{} ± {}",
                        bold_if(fixed(m, 3), bold),
                        fixed(r.num("rms_error_std")?, 3)
                    ));
                }
            }
            t.row(&out);
        }
    }
    Ok(t.finish())
}

/// The 2 mm band binned by the distance to the hole at s = 1.5 mm, bold where at or below the
/// raw RBSM's.
fn hole_edge_bins(root: &Path) -> Result<String, String> {
    let csv = Csv::read(root, "hole_convergence_mean.csv")?;
    let bins = [
        ("near_0_0.5mm", "d < 0.5 mm"),
        ("near_0.5_1mm", "0.5–1 mm"),
        ("near_1_2mm", "1–2 mm"),
    ];
    let groups: Vec<&str> = bins.iter().map(|(_, g)| *g).collect();
    let mut t = Table::new(&hole_header(&["model", "stress"], &groups));
    let rows = [
        ("rbsm", "raw"),
        ("fe-rbsm", "raw"),
        ("fe-rbsm", "recovered"),
        ("fe-allman", "raw"),
        ("fe-allman", "recovered"),
        ("fe-quad4", "recovered"),
    ];
    for (model, stress) in rows {
        let mut out = vec![code(model), stress.to_owned()];
        for (region, _) in bins {
            for (c, _) in COMPONENTS {
                let m = hole_row(&csv, model, stress, "1.5", region, c)?.num("rms_error_mean")?;
                let rbsm =
                    hole_row(&csv, "rbsm", "raw", "1.5", region, c)?.num("rms_error_mean")?;
                let bold = (model, stress) != ("rbsm", "raw") && shown(m) <= shown(rbsm);
                out.push(bold_if(fixed(m, 3), bold));
            }
        }
        t.row(&out);
    }
    Ok(t.finish())
}

/// The error of the peak σxx next to θ = ±90°, raw and recovered, at the three sizes.
fn hole_peak(root: &Path) -> Result<String, String> {
    let csv = Csv::read(root, "hole_convergence_mean.csv")?;
    let sizes: Vec<&str> = HOLE_SIZES.iter().map(|(s, _)| *s).collect();
    let joined = sizes.join(" / ");
    let mut t = Table::new(&[
        "model".to_owned(),
        format!("raw, s = {joined} mm"),
        format!("recovered, s = {joined} mm"),
    ]);
    for model in ["rbsm", "fe-rbsm", "fe-quad4", "fe-allman", "spring-network"] {
        let mut out = vec![code(model)];
        for stress in ["raw", "recovered"] {
            let v = sizes
                .iter()
                .map(|s| {
                    hole_row(
                        &csv,
                        model,
                        stress,
                        s,
                        "peak_sigma_xx_theta_pm90",
                        "sigma_xx",
                    )?
                    .num("rms_error_mean")
                    .map(|x| fixed(x, 3))
                })
                .collect::<Result<Vec<_>, String>>()?;
            out.push(v.join(" / "));
        }
        t.row(&out);
    }
    Ok(t.finish())
}

/// The three cracking kinematics, in the order of the fracture tables.
const CRACK_MODELS: [&str; 3] = ["spring-network", "rbsm", "fe-rbsm"];

/// Wall seconds per curve of the full variant. The runs print their wall times and do not
/// write them (they are not reproducible), so the tables' wall column is kept here, as measured
/// (see the fracture chapter): (study, kinematics, size in mm, wall per curve in s).
const WALL: &[(&str, &str, &str, &str)] = &[
    ("brazilian", "spring-network", "100", "214–283"),
    ("brazilian", "rbsm", "100", "347–429"),
    ("brazilian", "fe-rbsm", "100", "130–194"),
    ("brazilian", "fe-rbsm-cb", "100", "82–125"),
    ("brazilian", "fe-rbsm-hybrid-tri", "100", "213–263"),
    ("beam", "spring-network", "50", "5–6"),
    ("beam", "rbsm", "50", "6–7"),
    ("beam", "fe-rbsm", "50", "0.6–2.8"),
    ("beam", "fe-rbsm-cb", "50", "0.9–4.6"),
    ("beam", "fe-rbsm-hybrid-tri", "50", "24–28"),
    ("beam", "spring-network", "100", "47–130"),
    ("beam", "rbsm", "100", "77–168"),
    ("beam", "fe-rbsm", "100", "26–182"),
    ("beam", "fe-rbsm-cb", "100", "5.2–17"),
    ("beam", "fe-rbsm-hybrid-tri", "100", "133–254"),
    ("beam", "spring-network", "200", "1 112"),
    ("beam", "rbsm", "200", "1 819"),
    ("beam", "fe-rbsm", "200", "2 080"),
    ("beam", "fe-rbsm-cb", "200", "558"),
    ("beam", "fe-rbsm-hybrid-tri", "200", "2 416"),
    ("tension", "spring-network", "2", "65–68"),
    ("tension", "spring-network", "1", "316–660"),
    ("tension", "spring-network", "0.5", "3 829–4 691"),
    ("tension", "rbsm", "2", "89–94"),
    ("tension", "rbsm", "1", "290–866"),
    ("tension", "rbsm", "0.5", "3 341–5 048"),
    ("tension", "fe-rbsm", "2", "29–209"),
    ("tension", "fe-rbsm", "1", "573–1 122"),
    ("tension", "fe-rbsm", "0.5", "3 534–6 667"),
    ("tension", "fe-rbsm-cb", "2", "536–1 338"),
    ("tension", "fe-rbsm-hybrid-tri", "2", "80–203"),
    ("tension", "fe-rbsm-hybrid-tri", "1", "1 384–3 770"),
];

fn wall(study: &str, model: &str, size: f64) -> Result<&'static str, String> {
    WALL.iter()
        .find(|(st, m, s, _)| *st == study && *m == model && s.parse::<f64>() == Ok(size))
        .map(|w| w.3)
        .ok_or_else(|| {
            format!("no wall time for {study}, {model}, size {size} mm in xtask's WALL (docs/generators.rs)")
        })
}

/// The per-run facts of a set of runs: cells, events (ranges over the runs) and the worst
/// balance.
struct Runs {
    cells: String,
    events: String,
    worst_balance: String,
}

/// The column `col` of the rows, as numbers.
fn column(rows: &[Row<'_>], col: &str) -> Result<Vec<f64>, String> {
    rows.iter().map(|r| r.num(col)).collect()
}

/// The range of the column `col` over the rows, `lo–hi` (one value where they agree), each
/// value formatted by `f`.
fn span(rows: &[Row<'_>], col: &str, f: impl Fn(f64) -> String) -> Result<String, String> {
    let v = column(rows, col)?;
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Ok(range(f(lo), f(hi)))
}

fn runs(rows: &[Row<'_>]) -> Result<Runs, String> {
    let worst = column(rows, "worst_balance")?
        .into_iter()
        .fold(0.0, f64::max);
    Ok(Runs {
        cells: span(rows, "n_cells", |x| grouped(x, 0))?,
        events: span(rows, "events", |x| grouped(x, 0))?,
        worst_balance: sci(worst, 1),
    })
}

/// The shortest text of a size (`2`, `0.5`).
fn size(x: f64) -> String {
    format!("{x}")
}

/// The Brazilian discs of a variant: the summary's means ± stds over the seeds; the full
/// variant adds the coverage's range, events, the worst balance and the wall time, the quick one
/// whether the dissipation grew at every event.
fn disc(root: &Path, dir: &str, full: bool) -> Result<String, String> {
    let summary = Csv::read(root, &format!("{dir}/summary.csv"))?;
    let per_run = Csv::read(root, &format!("{dir}/brazilian.csv"))?;
    let mut header = vec![
        "kinematics",
        "P_max (N)",
        "f_sp / f_t",
        "first crack \\|y\\| / R",
        "share of D within \\|x\\| < 0.15 D",
    ];
    if full {
        header.extend(["coverage", "events", "worst balance", "wall per curve (s)"]);
    } else {
        header.extend(["crack coverage of the diameter", "D monotonic"]);
    }
    let mut t = Table::new(&header);
    // The full variant's every kinematics, in the order of its rows; the quick one's three.
    let models: Vec<String> = if full {
        distinct(&per_run, "model")?
    } else {
        CRACK_MODELS.iter().map(|m| m.to_string()).collect()
    };
    for model in models.iter().map(String::as_str) {
        let q = |quantity: &str, d: usize| -> Result<String, String> {
            let get = |suffix: &str| {
                summary
                    .one(&[
                        ("study", "brazilian"),
                        ("model", model),
                        ("quantity", &format!("{quantity}_{suffix}")),
                    ])?
                    .num("value")
            };
            Ok(pm(get("mean")?, get("std")?, d))
        };
        let rows = per_run.select(&[("model", model)])?;
        let mut out = vec![
            code(model),
            q("p_max_n", 1)?,
            q("f_sp_over_f_t", 3)?,
            q("first_crack_abs_y_over_r", 3)?,
            q("central_share", 2)?,
        ];
        if full {
            let r = runs(&rows)?;
            let d = rows[0].num("diameter_mm")?;
            out.extend([
                span(&rows, "coverage", |x| fixed(x, 2))?,
                r.events,
                r.worst_balance,
                wall("brazilian", model, d)?.to_owned(),
            ]);
        } else {
            let falls = rows
                .iter()
                .filter(|r| r.get("dissipation_monotonic").is_ok_and(|m| m != "1"))
                .count();
            out.extend([
                q("coverage", 2)?,
                if falls == 0 {
                    "yes".to_owned()
                } else {
                    format!("no ({falls} of {})", rows.len())
                },
            ]);
        }
        t.row(&out);
    }
    Ok(t.finish())
}

/// Decimals that give `x` three significant digits.
fn three_digits(x: f64) -> usize {
    if x == 0.0 {
        return 3;
    }
    (2 - x.abs().log10().floor() as i64).max(0) as usize
}

/// The quick variant's beams: σ_N and the work of fracture per depth, and Bažant's law.
fn quick_beams(root: &Path) -> Result<String, String> {
    let csv = Csv::read(root, "fracture-quick/beam_size_effect.csv")?;
    let depths = distinct(&csv, "depth_mm")?
        .iter()
        .map(|d| {
            d.parse::<f64>()
                .map(size)
                .map_err(|_| format!("{}: depth `{d}`", csv.name))
        })
        .collect::<Result<Vec<_>, String>>()?;
    let mut t = Table::new(&[
        "kinematics".to_owned(),
        format!("σ_N (MPa), D = {}", depths.join(" / ")),
        "W / (t (D − a0)) (N/mm)".to_owned(),
        "Bažant's law: B, D0, rms misfit".to_owned(),
    ]);
    for model in CRACK_MODELS {
        let rows = csv.select(&[("model", model)])?;
        let sigma: Vec<String> = rows
            .iter()
            .map(|r| r.num("sigma_n_mean_mpa").map(|x| fixed(x, 3)))
            .collect::<Result<_, _>>()?;
        let work: Vec<f64> = rows
            .iter()
            .map(|r| r.num("work_of_fracture_mean_n_per_mm"))
            .collect::<Result<_, _>>()?;
        // Three decimals, four where a value is below 0.01.
        let d = if work.iter().any(|w| w.abs() < 0.01) {
            4
        } else {
            3
        };
        let work: Vec<String> = work.iter().map(|w| fixed(*w, d)).collect();
        let r = rows[0];
        let fit = match (r.opt("b")?, r.opt("d0_mm")?, r.opt("fit_rms_residual")?) {
            (Some(b), Some(d0), Some(res)) => {
                format!(
                    "{}, {} mm, {} %",
                    fixed(b, 2),
                    fixed(d0, 0),
                    fixed(100.0 * res, 1)
                )
            }
            _ => "no fit (σ_N not falling with D)".to_owned(),
        };
        t.row(&[code(model), sigma.join(" / "), work.join(" / "), fit]);
    }
    Ok(t.finish())
}

/// The full variant's beams: per depth and kinematics, over the seeds that depth ran.
fn beams(root: &Path) -> Result<String, String> {
    let csv = Csv::read(root, "fracture/beam.csv")?;
    let mut t = Table::new(&[
        "kinematics",
        "D (mm)",
        "cells",
        "events",
        "P_max (N)",
        "σ_N (MPa)",
        "W / (t (D − a0)) (N/mm)",
        "worst balance",
        "wall per curve (s)",
    ]);
    let models = distinct(&csv, "model")?;
    for depth in distinct(&csv, "depth_mm")? {
        for model in models.iter().map(String::as_str) {
            let rows = csv.select(&[("model", model), ("depth_mm", &depth)])?;
            let stat = |col: &str, d: usize, group: bool| -> Result<String, String> {
                let v = column(&rows, col)?;
                let f = |x: f64| if group { grouped(x, d) } else { fixed(x, d) };
                let (m, s) = mean_std(&v);
                Ok(if v.len() > 1 {
                    format!("{} ± {}", f(m), f(s))
                } else {
                    f(m)
                })
            };
            let r = runs(&rows)?;
            let d = rows[0].num("depth_mm")?;
            t.row(&[
                code(model),
                size(d),
                r.cells,
                r.events,
                stat("p_max_n", 1, true)?,
                stat("sigma_n_mpa", 3, false)?,
                stat("work_of_fracture_n_per_mm", 4, false)?,
                r.worst_balance,
                wall("beam", model, d)?.to_owned(),
            ]);
        }
    }
    Ok(t.finish())
}

/// The full variant's mesoscale beams: per kinematics and mesostructure, over the seeds, the
/// means ± stds of the peak load and the work of fracture with their scatter (std/mean), the
/// tortuosity, the interface shares (means), the events' range and the worst balance.
fn meso(root: &Path) -> Result<String, String> {
    let csv = Csv::read(root, "fracture/meso.csv")?;
    let mut t = Table::new(&[
        "kinematics",
        "mesostructure",
        "seeds",
        "events",
        "P_max (N)",
        "W / (t (D − a0)) (N/mm)",
        "tortuosity τ",
        "interfaces: cracked CPs / dissipation / mesh",
        "worst balance",
    ]);
    for model in distinct(&csv, "model")? {
        for tag in ["aggregates", "homogeneous"] {
            let rows = csv.select(&[("model", &model), ("mesostructure", tag)])?;
            if rows.is_empty() {
                continue;
            }
            // The runs that have the column (a beam without a crack above its notch has no
            // tortuosity).
            let values = |col: &str| -> Result<Vec<f64>, String> {
                Ok(rows
                    .iter()
                    .map(|r| r.opt(col))
                    .collect::<Result<Vec<_>, String>>()?
                    .into_iter()
                    .flatten()
                    .collect())
            };
            let stat = |col: &str, d: usize, cv: bool| -> Result<String, String> {
                let (m, s) = mean_std(&values(col)?);
                Ok(if cv {
                    format!(
                        "{} ± {} ({} %)",
                        fixed(m, d),
                        fixed(s, d),
                        fixed(100.0 * s / m, 1)
                    )
                } else {
                    pm(m, s, d)
                })
            };
            let share =
                |col: &str| -> Result<String, String> { Ok(fixed(mean_std(&values(col)?).0, 3)) };
            let r = runs(&rows)?;
            t.row(&[
                code(&model),
                tag.to_owned(),
                rows.len().to_string(),
                r.events,
                stat("p_max_n", 1, true)?,
                stat("work_of_fracture_n_per_mm", 4, true)?,
                stat("tortuosity", 3, false)?,
                format!(
                    "{} / {} / {}",
                    share("interface_share_cracked")?,
                    share("interface_share_dissipated")?,
                    share("interface_share_mesh")?
                ),
                r.worst_balance,
            ]);
        }
    }
    Ok(t.finish())
}

/// The full variant's strips: the objectivity study's means ± stds per kinematics and size,
/// with the per-run events, worst balance and wall time.
fn strips(root: &Path) -> Result<String, String> {
    let obj = Csv::read(root, "fracture/tension_objectivity.csv")?;
    let per_run = Csv::read(root, "fracture/tension.csv")?;
    let mut t = Table::new(&[
        "kinematics",
        "s (mm)",
        "cells",
        "D / (80 mm · t) (N/mm)",
        "P_max (N)",
        "band rms (mm)",
        "events",
        "worst balance",
        "wall per curve (s)",
    ]);
    for r in obj.rows() {
        let model = r.get("model")?;
        let s = r.num("s_mm")?;
        let rows = per_run.select(&[("model", model), ("s_mm", r.get("s_mm")?)])?;
        let n = runs(&rows)?;
        t.row(&[
            code(model),
            size(s),
            n.cells,
            pm(
                r.num("dissipated_per_ligament_mean_n_per_mm")?,
                r.num("dissipated_per_ligament_std_n_per_mm")?,
                4,
            ),
            format!(
                "{} ± {}",
                grouped(r.num("p_max_mean_n")?, 1),
                grouped(r.num("p_max_std_n")?, 1)
            ),
            pm(r.num("band_rms_mean_mm")?, r.num("band_rms_std_mm")?, 2),
            n.events,
            n.worst_balance,
            wall("tension", model, s)?.to_owned(),
        ]);
    }
    Ok(t.finish())
}

/// The quick variant's strips: means ± stds per kinematics and size (the dissipation to three
/// significant digits).
fn quick_strips(root: &Path) -> Result<String, String> {
    let obj = Csv::read(root, "fracture-quick/tension_objectivity.csv")?;
    let mut t = Table::new(&[
        "kinematics",
        "s (mm)",
        "D / (80 mm · t) (N/mm)",
        "P_max (N)",
        "band rms (mm)",
    ]);
    for r in obj.rows() {
        let m = r.num("dissipated_per_ligament_mean_n_per_mm")?;
        t.row(&[
            code(r.get("model")?),
            size(r.num("s_mm")?),
            pm(
                m,
                r.num("dissipated_per_ligament_std_n_per_mm")?,
                three_digits(m),
            ),
            pm(r.num("p_max_mean_n")?, r.num("p_max_std_n")?, 1),
            pm(r.num("band_rms_mean_mm")?, r.num("band_rms_std_mm")?, 1),
        ]);
    }
    Ok(t.finish())
}

/// What `rbsm schema --markdown` prints: the case file's reference, from the CLI's own
/// description of its keys. The command is `$RBSM_BIN` when that is set (CI passes the binary
/// its test step built), else `cargo run -p rbsm-cli --bin rbsm`.
fn case_file_reference(root: &Path) -> Result<String, String> {
    let (program, args): (String, Vec<&str>) = match std::env::var("RBSM_BIN") {
        Ok(bin) if !bin.is_empty() => (bin, vec!["schema", "--markdown"]),
        _ => (
            std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned()),
            vec![
                "run",
                "-q",
                "--locked",
                "-p",
                "rbsm-cli",
                "--bin",
                "rbsm",
                "--",
                "schema",
                "--markdown",
            ],
        ),
    };
    let out = Command::new(&program)
        .args(&args)
        .current_dir(root)
        .output()
        .map_err(|e| format!("could not start `{program}`: {e}"))?;
    if !out.status.success() {
        let stderr = String::from_utf8_lossy(&out.stderr);
        let tail: Vec<&str> = stderr.lines().rev().take(6).collect();
        let tail: Vec<&str> = tail.into_iter().rev().collect();
        return Err(format!(
            "`{program} {}` failed ({}); the block needs the `rbsm schema --markdown` subcommand of rbsm-cli. Its stderr ends:\n      {}",
            args.join(" "),
            out.status,
            tail.join("\n      ")
        ));
    }
    let text = String::from_utf8(out.stdout)
        .map_err(|_| "`rbsm schema --markdown` printed text that is not UTF-8".to_owned())?;
    let text = text.trim_end_matches('\n');
    if text.trim().is_empty() {
        return Err("`rbsm schema --markdown` printed nothing".to_owned());
    }
    Ok(format!("{text}\n"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generator_names_are_unique_and_marker_safe() {
        let mut names = names();
        names.sort_unstable();
        let n = names.len();
        names.dedup();
        assert_eq!(n, names.len(), "two generators share a name");
        assert!(names.iter().all(|n| {
            n.chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-')
        }));
    }

    #[test]
    fn significant_digits() {
        assert_eq!(three_digits(0.0870), 4);
        assert_eq!(three_digits(0.179), 3);
        assert_eq!(three_digits(0.0203), 4);
    }

    /// Every table generator runs on the committed CSVs and gives a table of rows of equal
    /// width (the case-file reference needs the CLI and is left to `docs --check`).
    #[test]
    fn the_tables_build_from_the_committed_csvs() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
        for g in GENERATORS
            .iter()
            .filter(|g| g.name != "case-file-reference")
        {
            let text = (g.run)(root).unwrap_or_else(|e| panic!("{}: {e}", g.name));
            assert!(
                text.ends_with('\n') && !text.ends_with("\n\n"),
                "{}",
                g.name
            );
            // Cells: the bars that are not escaped.
            let widths: Vec<usize> = text
                .lines()
                .map(|l| l.matches('|').count() - l.matches("\\|").count())
                .collect();
            assert!(widths.len() > 2, "{}", g.name);
            assert!(
                widths.iter().all(|w| *w == widths[0]),
                "{}: {widths:?}",
                g.name
            );
            assert!(text.lines().all(|l| l.starts_with('|')), "{}", g.name);
        }
    }
}
