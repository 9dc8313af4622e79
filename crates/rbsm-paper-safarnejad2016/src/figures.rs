//! The paper's figures as SVG, drawn **from the CSV files** (so that every marker is a number of
//! the tables), with the elasticity solution as a line computed along the section; and the three
//! tessellations (Figs 5–6) drawn from the regenerated meshes.
//!
//! Every figure uses the same axis ranges for both models, so that their scatter is compared by
//! eye. FE-RBSM points are blue circles, RBSM points red squares, elasticity a black line. The
//! figures of the paper show its two models; other kinematics appear in the CSV files only. The
//! convergence figure ([`hole_convergence_figure`], not in the paper) shows every model.

use std::path::Path;

use rbsm_analytic::{BrazilianPointLoad, Hondros, Kirsch, KirschLoad, StressField};
use rbsm_geometry::{CellId, Tessellation};
use rbsm_plot::{Chart, Figure, Marker, MeshDrawing, Series};

use crate::{HOLE_RADIUS, PaperError, Sample, Scale, Stress};

/// The folder of the figures inside the results folder.
pub const FIGURE_DIR: &str = "figures";

const COLOURS: [(&str, &str, Marker); 5] = [
    ("fe-rbsm", "#1f77b4", Marker::Circle),
    ("rbsm", "#d62728", Marker::Square),
    ("fe-quad4", "#2ca02c", Marker::Cross),
    ("spring-network", "#9467bd", Marker::Cross),
    ("fe-allman", "#ff7f0e", Marker::Circle),
];

/// Colours for models without one of their own, in order of appearance (figures that show every
/// model, such as the convergence figure).
const EXTRA_COLOURS: [&str; 5] = ["#17a589", "#8c564b", "#e377c2", "#17becf", "#bcbd22"];

fn style(model: &str) -> (&'static str, Marker) {
    COLOURS
        .iter()
        .find(|c| c.0 == model)
        .map_or(("#7f7f7f", Marker::Cross), |c| (c.1, c.2))
}

/// A CSV file as header + rows.
struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// The rows of the raw CP stresses (what the paper plots) of a file with a `stress` column,
    /// every row of one without.
    fn read(dir: &Path, name: &str) -> Result<Self, PaperError> {
        Self::read_stress(dir, name, Stress::Raw)
    }

    /// The rows of one kind of stress (every row of a file without a `stress` column).
    fn read_stress(dir: &Path, name: &str, stress: Stress) -> Result<Self, PaperError> {
        let mut t = Self::read_all(dir, name)?;
        if let Some(c) = t.header.iter().position(|h| h == "stress") {
            t.rows
                .retain(|r| r.get(c).map(String::as_str) == Some(stress.name()));
        }
        Ok(t)
    }

    fn read_all(dir: &Path, name: &str) -> Result<Self, PaperError> {
        let path = dir.join(name);
        let text = std::fs::read_to_string(&path).map_err(|source| PaperError::Read {
            path: path.clone(),
            source,
        })?;
        let mut recs = rbsm_io::read_records(name, text.as_bytes())?;
        if recs.is_empty() {
            return Err(PaperError::Csv {
                file: name.to_owned(),
                line: 1,
                why: "empty file".into(),
            });
        }
        let header = recs.remove(0);
        Ok(Self { header, rows: recs })
    }

    fn col(&self, name: &str) -> Result<usize, PaperError> {
        self.header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| PaperError::Csv {
                file: String::new(),
                line: 1,
                why: format!("no column `{name}`"),
            })
    }

    /// The paper's models present in the table, in order of first appearance (other
    /// kinematics are extra rows of the CSV files; the figures keep the paper's comparison).
    fn models(&self) -> Vec<String> {
        let mut m: Vec<String> = Vec::new();
        for r in &self.rows {
            if !m.contains(&r[0]) && crate::PAPER_MODELS.contains(&r[0].as_str()) {
                m.push(r[0].clone());
            }
        }
        m
    }

    /// `(x, y)` of the rows of `model` (and `load`, if the table has that column).
    fn points(
        &self,
        model: &str,
        load: Option<&str>,
        x: &str,
        y: &str,
    ) -> Result<Vec<(f64, f64)>, PaperError> {
        let (cx, cy) = (self.col(x)?, self.col(y)?);
        let cl = match load {
            Some(_) => Some(self.col("load")?),
            None => None,
        };
        Ok(self
            .rows
            .iter()
            .filter(|r| r[0] == model && cl.is_none_or(|c| Some(r[c].as_str()) == load))
            .map(|r| (num(&r[cx]), num(&r[cy])))
            .collect())
    }
}

fn analytic(
    sample: u32,
    load: &'static str,
) -> impl Fn(rbsm_analytic::AnalyticError) -> PaperError {
    move |source| PaperError::Analytic {
        sample,
        load,
        source,
    }
}

fn num(s: &str) -> f64 {
    s.parse().unwrap_or(f64::NAN)
}

/// Common range of a set of series' y values, padded by 5 %.
fn shared_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if lo.is_finite() {
        let pad = 0.05 * (hi - lo).max(1e-3);
        Some((lo - pad, hi + pad))
    } else {
        None
    }
}

/// A section figure: σxx/σ0 and σyy/σ0 along a line, per model, with an elasticity line.
fn section_figure(
    t: &Table,
    load: Option<&str>,
    along: &str,
    title: &str,
    line: &[(f64, [f64; 2])],
    caption: &str,
) -> Result<Figure, PaperError> {
    let mut panels = Vec::new();
    for (k, comp) in ["sigma_xx_over_sigma0", "sigma_yy_over_sigma0"]
        .iter()
        .enumerate()
    {
        let label = if k == 0 { "σxx/σ0" } else { "σyy/σ0" };
        let mut c = Chart::new(
            &format!("{title}: {label}"),
            &format!("{} (mm)", &along[..1]),
            label,
        );
        for m in t.models() {
            let (colour, marker) = style(&m);
            let pts = t.points(&m, load, along, comp)?;
            c.push(Series::markers(&m, colour, marker, pts));
        }
        c.push(Series::line(
            "elasticity",
            "#000000",
            line.iter().map(|&(s, v)| (s, v[k])).collect(),
        ));
        panels.push(c);
    }
    // Same scale for every model (they share a panel) and, per component, for the figure.
    for c in &mut panels {
        c.y_range = shared_range(c.series.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
    }
    let mut f = Figure::row(panels);
    f.caption = caption.into();
    Ok(f)
}

/// Samples of a reference along a line: `(coordinate, [σxx, σyy])`, NaN where `valid` fails.
fn along_line(
    from: f64,
    to: f64,
    point: impl Fn(f64) -> (f64, f64),
    field: &dyn StressField,
    valid: impl Fn(f64, f64) -> bool,
) -> Vec<(f64, [f64; 2])> {
    let n = 600;
    (0..=n)
        .map(|k| {
            let s = from + (to - from) * k as f64 / n as f64;
            let (x, y) = point(s);
            if valid(x, y) {
                let st = field.stress(x, y);
                (s, [st.xx, st.yy])
            } else {
                (s, [f64::NAN, f64::NAN])
            }
        })
        .collect()
}

/// The section position recorded in the CSV (the mean coordinate of its CPs, to the nearest mm).
fn section_position(t: &Table, coord: &str) -> Result<f64, PaperError> {
    let c = t.col(coord)?;
    let v: Vec<f64> = t
        .rows
        .iter()
        .map(|r| num(&r[c]))
        .filter(|v| v.is_finite())
        .collect();
    // `+ 0.0` turns a rounded −0 into 0 for the captions.
    Ok((v.iter().sum::<f64>() / v.len().max(1) as f64).round() + 0.0)
}

/// The CSV files [`figures_from_csv`] draws from.
pub const FIGURE_SOURCES: [&str; 9] = [
    "fig07_mohr_uniaxial.csv",
    "fig07_mohr_pure_shear.csv",
    "fig08_biaxial_x0.csv",
    "fig09_biaxial_near_hole.csv",
    "fig10_uniaxial_x0.csv",
    "fig11_uniaxial_x75.csv",
    "fig12_uniaxial_near_hole.csv",
    "fig13_brazilian_y0.csv",
    "fig14_brazilian_y75.csv",
];

/// Every figure of Figs 7–14 drawn from the CSV files in `dir`: `(file name, SVG)`.
///
/// # Errors
/// [`PaperError::Read`] or [`PaperError::Csv`] for a missing or malformed file.
pub fn figures_from_csv(
    dir: &Path,
    scale: Scale,
    arc_half_angle_deg: f64,
) -> Result<Vec<(String, String)>, PaperError> {
    let mut out = Vec::new();
    // Fig 7: Mohr circles, one panel per model, the same scale, the exact circle.
    for (file, load, exact) in [
        ("fig07_mohr_uniaxial.csv", "uniaxial tension", (0.5, 0.5)),
        ("fig07_mohr_pure_shear.csv", "pure shear", (0.0, 1.0)),
    ] {
        let t = Table::read(dir, file)?;
        let (cc, cr) = (t.col("center_over_sigma0")?, t.col("radius_over_sigma0")?);
        let mut panels = Vec::new();
        for m in t.models() {
            let circles: Vec<(f64, f64, f64)> = t
                .rows
                .iter()
                .filter(|r| r[0] == m)
                .map(|r| (num(&r[cc]), 0.0, num(&r[cr])))
                .collect();
            let mut c = Chart::new(
                &format!("Fig. 7, {load}: {m} ({} CPs)", circles.len()),
                "σ/σ0",
                "τ/σ0",
            );
            c.push(Series::circles(&m, style(&m).0, circles));
            c.push(Series::circles(
                "elasticity",
                "#000000",
                vec![(exact.0, 0.0, exact.1)],
            ));
            c.equal_aspect = true;
            c.x_range = Some((exact.0 - 1.6 * exact.1, exact.0 + 1.6 * exact.1));
            c.y_range = Some((-1.2 * exact.1, 1.2 * exact.1));
            panels.push(c);
        }
        let mut f = Figure::row(panels);
        f.caption =
            format!("Mohr circles of the CP stresses, sample 1, {load} (exact circle in black)");
        out.push((file.replace(".csv", ".svg"), f.to_svg()));
    }
    // Figs 8, 10, 11: sections of the plate with a hole.
    for (file, load, kload, title) in [
        (
            "fig08_biaxial_x0.csv",
            "equal biaxial",
            KirschLoad::EqualBiaxial,
            "Fig. 8, biaxial",
        ),
        (
            "fig10_uniaxial_x0.csv",
            "uniaxial along x",
            KirschLoad::UniaxialX,
            "Fig. 10, uniaxial",
        ),
        (
            "fig11_uniaxial_x75.csv",
            "uniaxial along x",
            KirschLoad::UniaxialX,
            "Fig. 11, uniaxial",
        ),
    ] {
        let t = Table::read(dir, file)?;
        let xs = section_position(&t, "x_mm")?;
        let kirsch = Kirsch::try_new(HOLE_RADIUS, 1.0, kload).map_err(analytic(2, load))?;
        let half = 0.5 * scale.holed_plate_side();
        let line = along_line(
            -half,
            half,
            |y| (xs, y),
            &kirsch,
            |x, y| x.hypot(y) >= HOLE_RADIUS,
        );
        let f = section_figure(
            &t,
            None,
            "y_mm",
            &format!("{title}, x = {xs} mm"),
            &line,
            &format!(
                "Sample 2 ({load}): CPs within s/2 of x = {xs} mm; Kirsch's solution as the line"
            ),
        )?;
        out.push((file.replace(".csv", ".svg"), f.to_svg()));
    }
    // Figs 9, 12: CPs near the hole against the polar angle, Kirsch at r = r0 and r0 + 2 mm.
    for (file, load, kload, title) in [
        (
            "fig09_biaxial_near_hole.csv",
            "equal biaxial",
            KirschLoad::EqualBiaxial,
            "Fig. 9, biaxial",
        ),
        (
            "fig12_uniaxial_near_hole.csv",
            "uniaxial along x",
            KirschLoad::UniaxialX,
            "Fig. 12, uniaxial",
        ),
    ] {
        let kirsch = Kirsch::try_new(HOLE_RADIUS, 1.0, kload).map_err(analytic(2, load))?;
        let mut panels = Vec::new();
        // Fig. 12 gets a second row: the recovered stresses of the same CPs.
        let kinds: &[Stress] = if file.starts_with("fig12") {
            &Stress::ALL
        } else {
            &[Stress::Raw]
        };
        for &stress in kinds {
            let t = Table::read_stress(dir, file, stress)?;
            for (k, comp) in ["sigma_xx_over_sigma0", "sigma_yy_over_sigma0"]
                .iter()
                .enumerate()
            {
                let label = if k == 0 { "σxx/σ0" } else { "σyy/σ0" };
                let what = match stress {
                    Stress::Raw => String::new(),
                    Stress::Recovered => " (recovered)".to_owned(),
                };
                let mut c = Chart::new(
                    &format!("{title}: {label}{what}"),
                    "polar angle θ (deg)",
                    label,
                );
                for m in t.models() {
                    let (colour, marker) = style(&m);
                    c.push(Series::markers(
                        &m,
                        colour,
                        marker,
                        t.points(&m, None, "theta_deg", comp)?,
                    ));
                }
                for (r, name, colour) in [
                    (HOLE_RADIUS, "elasticity, r = r0", "#000000"),
                    (HOLE_RADIUS + 2.0, "elasticity, r = r0 + 2 mm", "#888888"),
                ] {
                    let pts = (0..=720)
                        .map(|i| {
                            let th = -180.0 + i as f64 * 0.5;
                            let (s, cth) = th.to_radians().sin_cos();
                            let st = kirsch.stress(r * cth, r * s);
                            (th, if k == 0 { st.xx } else { st.yy })
                        })
                        .collect();
                    c.push(Series::line(name, colour, pts));
                }
                c.x_range = Some((-180.0, 180.0));
                panels.push(c);
            }
        }
        for c in &mut panels {
            c.y_range = shared_range(c.series.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
        }
        let mut f = Figure {
            panels,
            columns: 2,
            caption: String::new(),
        };
        f.caption = if kinds.len() > 1 {
            format!(
                "Sample 2 ({load}): CPs within 2 mm of the hole, raw (top) and recovered (bottom); Kirsch at the hole edge and 2 mm away"
            )
        } else {
            format!(
                "Sample 2 ({load}): CPs within 2 mm of the hole against their polar angle; Kirsch's solution at the hole edge and 2 mm away"
            )
        };
        out.push((file.replace(".csv", ".svg"), f.to_svg()));
    }
    // Figs 13, 14: disc sections, point load and arc load.
    let d = scale.disc_diameter();
    let r = 0.5 * d;
    let point = BrazilianPointLoad::try_new(d, std::f64::consts::PI * d / 2.0, 1.0)
        .map_err(analytic(3, "point"))?;
    let hondros = Hondros::from_resultant(
        d,
        std::f64::consts::PI * d / 2.0,
        arc_half_angle_deg.to_radians(),
        1.0,
    )
    .map_err(analytic(3, "arc"))?;
    for (file, title) in [
        ("fig13_brazilian_y0.csv", "Fig. 13"),
        ("fig14_brazilian_y75.csv", "Fig. 14"),
    ] {
        let t = Table::read(dir, file)?;
        let ys = section_position(&t, "y_mm")?;
        let xmax = (r * r - ys * ys).max(0.0).sqrt();
        let mut panels = Vec::new();
        for (load, field, name) in [
            ("point", &point as &dyn StressField, "point load"),
            ("arc", &hondros as &dyn StressField, "arc load"),
        ] {
            let line = along_line(
                -xmax,
                xmax,
                |x| (x, ys),
                field,
                |x, y| x.hypot(y) < r * (1.0 - 1e-9),
            );
            let f = section_figure(
                &t,
                Some(load),
                "x_mm",
                &format!("{title}, {name}, y = {ys} mm"),
                &line,
                "",
            )?;
            panels.extend(f.panels);
        }
        for comp in 0..2 {
            let range = shared_range(
                [comp, comp + 2]
                    .iter()
                    .flat_map(|&p| {
                        panels[p]
                            .series
                            .iter()
                            .flat_map(|s| s.points.iter().map(|q| q.1))
                    })
                    .collect::<Vec<_>>()
                    .into_iter(),
            );
            panels[comp].y_range = range;
            panels[comp + 2].y_range = range;
        }
        let mut f = Figure {
            panels,
            columns: 2,
            caption: String::new(),
        };
        f.caption = format!(
            "Sample 3: CPs within s/2 of y = {ys} mm; diametral point load (top) and uniform pressure on two {arc_half_angle_deg}° arcs (bottom), elasticity as the line"
        );
        out.push((file.replace(".csv", ".svg"), f.to_svg()));
    }
    Ok(out)
}

/// The file of the convergence figure inside [`FIGURE_DIR`].
pub const HOLE_CONVERGENCE_FIGURE: &str = "hole_convergence.svg";

/// The near-hole convergence figure, drawn from
/// [`hole_convergence::MEAN_FILE`](crate::artefacts::hole_convergence::MEAN_FILE) in `dir`:
/// three panels ($\sigma_{xx}, \sigma_{yy}, \sigma_{xy}$), the rms error against Kirsch over the
/// CPs within 2 mm of the hole (mean over the seeds) against the mean cell size $s$, both as
/// decimal logarithms (the plots have linear axes), one line per model (every model in the file,
/// not only the paper's two) and a line of slope 1 for reference. `(file name, SVG)`.
///
/// # Errors
/// [`PaperError::Read`] or [`PaperError::Csv`] for a missing or malformed file.
pub fn hole_convergence_figure(dir: &Path) -> Result<(String, String), PaperError> {
    use crate::artefacts::hole_convergence::MEAN_FILE;
    let all = Table::read_all(dir, MEAN_FILE)?;
    let t = Table::read(dir, MEAN_FILE)?;
    let (cs, cr, cc, cm) = (
        t.col("s_mm")?,
        t.col("region")?,
        t.col("component")?,
        t.col("rms_error_mean")?,
    );
    let cn = t.col("n_seeds")?;
    let near: Vec<&Vec<String>> = t.rows.iter().filter(|r| r[cr] == "near_2mm").collect();
    let recovered = Table::read_stress(dir, MEAN_FILE, Stress::Recovered)?;
    let near_recovered: Vec<&Vec<String>> = if all.header.iter().any(|h| h == "stress") {
        recovered
            .rows
            .iter()
            .filter(|r| r[cr] == "near_2mm")
            .collect()
    } else {
        Vec::new()
    };
    let mut models: Vec<&str> = Vec::new();
    let mut sizes: Vec<f64> = Vec::new();
    for r in &near {
        if !models.contains(&r[0].as_str()) {
            models.push(&r[0]);
        }
        let s = num(&r[cs]);
        if s.is_finite() && !sizes.contains(&s) {
            sizes.push(s);
        }
    }
    sizes.sort_by(f64::total_cmp);
    let seeds = near.iter().map(|r| num(&r[cn])).fold(0.0f64, f64::max);
    let mut extra = EXTRA_COLOURS.iter().copied();
    let colours: Vec<&str> = models
        .iter()
        .map(|m| {
            if COLOURS.iter().any(|c| c.0 == *m) {
                style(m).0
            } else {
                extra.next().unwrap_or("#7f7f7f")
            }
        })
        .collect();
    let (lo, hi) = (
        sizes.first().copied().unwrap_or(1.0).log10(),
        sizes.last().copied().unwrap_or(1.0).log10(),
    );
    let mut panels = Vec::new();
    let kinds: Vec<(&[&Vec<String>], &str)> = if near_recovered.is_empty() {
        vec![(&near, "")]
    } else {
        vec![(&near, ""), (&near_recovered, " (recovered)")]
    };
    for (near, what) in kinds {
        for (comp, label) in [
            ("sigma_xx", "σxx"),
            ("sigma_yy", "σyy"),
            ("sigma_xy", "σxy"),
        ] {
            let mut c = Chart::new(
                &format!("near the hole: {label}{what}"),
                "log10(s / mm)",
                &format!("log10(rms error of {label} / σ0)"),
            );
            let mut coarsest = Vec::new();
            for (m, colour) in models.iter().zip(&colours) {
                let mut pts: Vec<(f64, f64)> = near
                    .iter()
                    .filter(|r| r[0] == *m && r[cc] == comp)
                    .map(|r| (num(&r[cs]).log10(), num(&r[cm]).log10()))
                    .collect();
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                if let Some(p) = pts.last().filter(|p| p.0 == hi && p.1.is_finite()) {
                    coarsest.push(p.1);
                }
                c.push(Series::line(m, colour, pts));
            }
            // Slope 1 through the models' mean at the coarsest mesh.
            if !coarsest.is_empty() && hi > lo {
                let y = coarsest.iter().sum::<f64>() / coarsest.len() as f64;
                c.push(Series::line(
                    "slope 1",
                    "#000000",
                    vec![(lo, y - (hi - lo)), (hi, y)],
                ));
            }
            c.x_range = Some((lo - 0.05, hi + 0.05));
            panels.push(c);
        }
    }
    let range = shared_range(
        panels
            .iter()
            .flat_map(|c| c.series.iter().flat_map(|s| s.points.iter().map(|p| p.1)))
            .collect::<Vec<_>>()
            .into_iter(),
    );
    for c in &mut panels {
        c.y_range = range;
    }
    let rows_of_panels = panels.len() / 3;
    let mut f = Figure {
        panels,
        columns: 3,
        caption: String::new(),
    };
    let listed = sizes
        .iter()
        .rev()
        .map(|s| format!("{s} mm ({:.2})", s.log10()))
        .collect::<Vec<_>>()
        .join(", ");
    f.caption = format!(
        "Sample 2, uniaxial tension along x: rms error against Kirsch of the CPs within 2 mm of \
         the hole, mean over {seeds} seed(s), against the mean cell size s = {listed}; decimal \
         logarithms on both axes{}",
        if rows_of_panels > 1 {
            "; raw (top), recovered (bottom)"
        } else {
            ""
        }
    );
    Ok((HOLE_CONVERGENCE_FIGURE.to_owned(), f.to_svg()))
}

fn drawing(tess: &Tessellation, title: &str, window: Option<(f64, f64, f64, f64)>) -> MeshDrawing {
    let cells = (0..tess.cell_count() as u32)
        .map(|c| {
            tess.cell_polygon(CellId(c))
                .iter()
                .map(|p| (p.x, p.y))
                .collect()
        })
        .collect();
    let boundary = tess
        .rings()
        .iter()
        .map(|r| {
            r.nuclei
                .iter()
                .map(|c| (tess.nucleus(*c).x, tess.nucleus(*c).y))
                .collect()
        })
        .collect();
    MeshDrawing {
        title: title.into(),
        cells,
        nuclei: tess.nuclei().iter().map(|p| (p.x, p.y)).collect(),
        boundary,
        window,
    }
}

/// Figs 5–6: the three tessellations and a close-up of the hole: `(file name, SVG)`.
pub fn mesh_figures(
    tessellation: impl Fn(Sample) -> Result<Tessellation, PaperError>,
) -> Result<Vec<(String, String)>, PaperError> {
    let plate = tessellation(Sample::Plate)?;
    let holed = tessellation(Sample::HoledPlate)?;
    let disc = tessellation(Sample::Disc)?;
    let w = 4.0 * HOLE_RADIUS;
    Ok(vec![
        (
            "fig05_sample1_mesh.svg".into(),
            drawing(
                &plate,
                &format!("Fig. 5: sample 1, {} cells", plate.cell_count()),
                None,
            )
            .to_svg(),
        ),
        (
            "fig06a_sample2_mesh.svg".into(),
            drawing(
                &holed,
                &format!("Fig. 6a: sample 2, {} cells", holed.cell_count()),
                None,
            )
            .to_svg(),
        ),
        (
            "fig06b_sample3_mesh.svg".into(),
            drawing(
                &disc,
                &format!("Fig. 6b: sample 3, {} cells", disc.cell_count()),
                None,
            )
            .to_svg(),
        ),
        (
            "fig06c_hole_closeup.svg".into(),
            drawing(
                &holed,
                "Fig. 6c: sample 2 around the hole (±20 mm)",
                Some((-w, w, -w, w)),
            )
            .to_svg(),
        ),
    ])
}

/// The figure of Tables 1–2 over the meshes (not in the paper).
pub const ENSEMBLE_TABLES_FIGURE: &str = "ensemble_tables.svg";
/// The figure of the RBSM's geometry sensitivity (not in the paper).
pub const ENSEMBLE_SENSITIVITY_FIGURE: &str = "rbsm_geometry_sensitivity.svg";

/// Box-and-whisker glyphs as one polyline series (pen lifted between glyphs): for each
/// `(x, q05, q95, min, max)` a box from the 5 % to the 95 % quantile, half-width `w`, and
/// whiskers to the extremes.
fn boxes(name: &str, colour: &str, w: f64, items: &[(f64, f64, f64, f64, f64)]) -> Series {
    let lift = (f64::NAN, f64::NAN);
    let mut pts = Vec::new();
    for &(x, q05, q95, min, max) in items {
        pts.extend([
            (x - w, q05),
            (x + w, q05),
            (x + w, q95),
            (x - w, q95),
            (x - w, q05),
            lift,
            (x, q95),
            (x, max),
            lift,
            (x, q05),
            (x, min),
            lift,
        ]);
    }
    Series::line(name, colour, pts)
}

/// The two figures of the ensemble artefact, drawn from its CSV files in `dir`
/// (`ensemble/table{1,2}_ensemble.csv`, `ensemble/rbsm_geometry_sensitivity.csv`):
///
/// * [`ENSEMBLE_TABLES_FIGURE`]: one panel per table and statistic (mean, std, max, min); per
///   variable and model, our distribution over the meshes minus the paper's value (box: 5–95 %
///   quantiles, whiskers: extremes, marker: the mean), so the paper's value is the line 0;
/// * [`ENSEMBLE_SENSITIVITY_FIGURE`]: the RBSM's mean CP standard deviation of $\sigma_{yy}$,
///   $\sigma_{xy}$ and $\nu/\nu_0$ against $d_{\min}/s$, over all CPs and over the interior, for
///   each boundary margin, with the 5–95 % quantiles over the seeds and the paper's value.
///
/// # Errors
/// [`PaperError::Read`] or [`PaperError::Csv`] for a missing or malformed file.
pub fn ensemble_figures(dir: &Path) -> Result<Vec<(String, String)>, PaperError> {
    use crate::artefacts::ensemble::{SENSITIVITY_FILE, TABLE1_FILE, TABLE2_FILE};
    let mut panels = Vec::new();
    let mut n_meshes = 0.0f64;
    for (file, title) in [
        (TABLE1_FILE, "Table 1 (uniaxial)"),
        (TABLE2_FILE, "Table 2 (pure shear)"),
    ] {
        let t = Table::read_all(dir, file)?;
        let col = |n: &str| t.col(n);
        let (cv, cm, cs) = (col("variable")?, col("model")?, col("statistic")?);
        let (cmean, cq05, cq95, cmin, cmax, cpaper, cn) = (
            col("mean")?,
            col("q05")?,
            col("q95")?,
            col("min")?,
            col("max")?,
            col("paper")?,
            col("n_meshes")?,
        );
        let mut variables: Vec<String> = Vec::new();
        for r in &t.rows {
            if !variables.contains(&r[cv]) {
                variables.push(r[cv].clone());
            }
        }
        let names: Vec<String> = variables
            .iter()
            .enumerate()
            .map(|(k, v)| {
                let short = v
                    .trim_end_matches("_over_sigma0")
                    .trim_end_matches("_over_nu0");
                format!("{} {}", k + 1, short)
            })
            .collect();
        for statistic in ["mean", "std", "max", "min"] {
            let mut c = Chart::new(
                &format!("{title}: {statistic}"),
                &format!("variable ({})", names.join(", ")),
                "ours − paper's",
            );
            for (k, model) in crate::PAPER_MODELS.iter().enumerate() {
                let (colour, marker) = style(model);
                let dx = if k == 0 { -0.15 } else { 0.15 };
                let mut items = Vec::new();
                let mut means = Vec::new();
                for (j, v) in variables.iter().enumerate() {
                    let Some(r) = t
                        .rows
                        .iter()
                        .find(|r| r[cv] == *v && r[cm] == *model && r[cs] == statistic)
                    else {
                        continue;
                    };
                    let p = num(&r[cpaper]);
                    if !p.is_finite() {
                        continue;
                    }
                    n_meshes = n_meshes.max(num(&r[cn]));
                    let x = (j + 1) as f64 + dx;
                    let d = |c: usize| num(&r[c]) - p;
                    items.push((x, d(cq05), d(cq95), d(cmin), d(cmax)));
                    means.push((x, d(cmean)));
                }
                c.push(boxes(model, colour, 0.1, &items));
                c.push(Series::markers(
                    &format!("{model} mean"),
                    colour,
                    marker,
                    means,
                ));
            }
            let n = variables.len() as f64;
            c.push(Series::line(
                "paper",
                "#000000",
                vec![(0.5, 0.0), (n + 0.5, 0.0)],
            ));
            c.x_range = Some((0.5, n + 0.5));
            panels.push(c);
        }
    }
    let mut tables = Figure {
        panels,
        columns: 4,
        caption: String::new(),
    };
    tables.caption = format!(
        "Sample 1 over {n_meshes} random meshes: each statistic of Tables 1–2 (over the CPs of one mesh) minus the paper's value; boxes 5–95 % quantiles over the meshes, whiskers min–max, markers the mean; 0 is the paper's single mesh"
    );

    let t = Table::read_all(dir, SENSITIVITY_FILE)?;
    let col = |n: &str| t.col(n);
    let (cd, cmg, crg, cv, cmean, cq05, cq95, cp) = (
        col("d_min_over_s")?,
        col("boundary_margin")?,
        col("region")?,
        col("variable")?,
        col("std_mean")?,
        col("std_q05")?,
        col("std_q95")?,
        col("paper_std")?,
    );
    let mut panels = Vec::new();
    for (variable, label) in [
        ("sigma_yy_over_sigma0", "σyy/σ0"),
        ("sigma_xy_over_sigma0", "σxy/σ0"),
        ("nu_over_nu0", "ν/ν0"),
    ] {
        let mut c = Chart::new(
            &format!("RBSM, uniaxial: std of {label}"),
            "d_min / s",
            &format!("CP standard deviation of {label}"),
        );
        let rows: Vec<&Vec<String>> = t.rows.iter().filter(|r| r[cv] == variable).collect();
        let styles = [
            ("none", "all", "no margin, all CPs", "#d62728"),
            ("none", "interior", "no margin, interior (> 2 s)", "#1f77b4"),
            ("d_min", "all", "margin d_min, all CPs", "#2ca02c"),
        ];
        for (margin, region, name, colour) in styles {
            let mine: Vec<&&Vec<String>> = rows
                .iter()
                .filter(|r| r[cmg] == margin && r[crg] == region)
                .collect();
            let pts: Vec<(f64, f64)> = mine.iter().map(|r| (num(&r[cd]), num(&r[cmean]))).collect();
            let mut bars = Vec::new();
            for r in &mine {
                let x = num(&r[cd]);
                bars.extend([(x, num(&r[cq05])), (x, num(&r[cq95])), (f64::NAN, f64::NAN)]);
            }
            c.push(Series::line(name, colour, pts.clone()));
            c.push(Series::markers(
                &format!("{name} (mean)"),
                colour,
                Marker::Circle,
                pts,
            ));
            c.push(Series::line(&format!("{name} (5–95 %)"), colour, bars));
        }
        if let Some(p) = rows.first().map(|r| num(&r[cp])).filter(|p| p.is_finite()) {
            c.push(Series::line("paper", "#000000", vec![(0.45, p), (0.85, p)]));
        }
        c.x_range = Some((0.45, 0.85));
        panels.push(c);
    }
    let mut sens = Figure::row(panels);
    sens.caption = "Sample 1, RBSM, uniaxial tension: the CP standard deviation over seeds, mean and 5–95 % quantiles, against the minimum distance; margin: interior nuclei at least d_min from the boundary line (d_min/2 gives the same meshes as none); interior: CPs farther than 2 s from the boundary".into();
    Ok(vec![
        (ENSEMBLE_TABLES_FIGURE.to_owned(), tables.to_svg()),
        (ENSEMBLE_SENSITIVITY_FIGURE.to_owned(), sens.to_svg()),
    ])
}
