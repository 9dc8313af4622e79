//! Where the notched strip's energy goes, per run, from the committed rows of a fracture
//! folder (`tension.csv`, `tension_steps.csv`, `tension_cracks.csv`), with the strip's mesh
//! rebuilt to give each cracked CP ($\omega > 0.5$) its geometry:
//!
//! ```sh
//! cargo run --release -p rbsm-fracture-benchmarks --example strip_cause -- results/fracture [MORE_FOLDERS...] > scratch/strip_cause.csv
//! ```
//!
//! One row per run (model, seed, s) of the FE kinematics (`fe-rbsm*`: CPs on half-facets), and
//! of `rbsm` and `spring-network` for the curve columns. Columns: the dissipation over the
//! ligament; the top displacement at the peak, at the end and at its largest, over
//! $w_f = G_F/f_t$; the least stored energy over the events; the cracked CPs, the mean of
//! their owner triangle's band width $b$ (its extent along the CP normal) over the nucleus
//! distance $l$; the law's opening $w = \omega\kappa L$ ($L$ the length the kinematics gives
//! the law: $l$, or $b$ for the crack-band variants), its median over $w_f$; the share of the
//! cracked CPs whose opening stays below $w_f$ (softened, stress above $f_t/e$, never
//! separated) and above $5w_f$ (separated, stress below 0.7 % of $f_t$). A last block fits
//! $D/(80\,t) = c\,s^p$ per model over its sizes (least squares in logs over every seed).

use std::collections::HashMap;
use std::path::Path;
use std::process::ExitCode;

use rbsm_fracture_benchmarks::strip::NotchedStrip;
use rbsm_fracture_benchmarks::{Material, Specimen};
use rbsm_kinematics::lookup;

/// A CSV file as a header and rows.
struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Csv {
    fn read(path: &Path) -> Result<Option<Self>, String> {
        let Ok(text) = std::fs::read_to_string(path) else {
            return Ok(None);
        };
        let mut lines = text.lines();
        let header = lines
            .next()
            .ok_or_else(|| format!("{}: empty", path.display()))?
            .split(',')
            .map(String::from)
            .collect();
        let rows = lines
            .map(|l| l.split(',').map(String::from).collect())
            .collect();
        Ok(Some(Self { header, rows }))
    }

    fn col(&self, name: &str) -> Result<usize, String> {
        self.header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| format!("no column `{name}`"))
    }
}

fn num(s: &str) -> Result<f64, String> {
    s.parse().map_err(|_| format!("`{s}` is not a number"))
}

/// $\kappa$ of the exponential law at damage $\omega$ for length `len`: the root of
/// $(1-\omega)E\kappa = f_t\exp(-\omega\kappa L/w_f)$ (increasing in $\kappa$), by bisection.
fn kappa_of(omega: f64, e: f64, f_t: f64, w_f: f64, len: f64) -> f64 {
    let g = |k: f64| (1.0 - omega) * e * k - f_t * (-omega * k * len / w_f).exp();
    let (mut lo, mut hi) = (0.0, f_t / e);
    while g(hi) < 0.0 {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

type Key = (String, String, String);

fn run(folders: &[String]) -> Result<(), String> {
    let m = Material::concrete(1.0);
    let w_f = m.g_f / m.f_t;
    let mut runs: Vec<(Key, Vec<String>)> = Vec::new();
    let mut steps: HashMap<Key, Vec<[f64; 3]>> = HashMap::new();
    let mut cracks: HashMap<Key, Vec<[f64; 3]>> = HashMap::new();
    for dir in folders {
        let dir = Path::new(dir);
        let Some(t) = Csv::read(&dir.join("tension.csv"))? else {
            continue;
        };
        let (cm, cs, cz) = (t.col("model")?, t.col("seed")?, t.col("s_mm")?);
        let key = |r: &Vec<String>| (r[cm].clone(), r[cs].clone(), r[cz].clone());
        let cd = t.col("dissipated_per_ligament_n_per_mm")?;
        for r in &t.rows {
            runs.push((key(r), vec![r[cd].clone()]));
        }
        if let Some(st) = Csv::read(&dir.join("tension_steps.csv"))? {
            let (d, u, p) = (
                st.col("displacement_mm")?,
                st.col("stored_nmm")?,
                st.col("load_n")?,
            );
            for r in &st.rows {
                steps
                    .entry(key(r))
                    .or_default()
                    .push([num(&r[d])?, num(&r[u])?, num(&r[p])?]);
            }
        }
        if let Some(cr) = Csv::read(&dir.join("tension_cracks.csv"))? {
            let (x, y, o) = (cr.col("x_mm")?, cr.col("y_mm")?, cr.col("omega")?);
            for r in &cr.rows {
                cracks
                    .entry(key(r))
                    .or_default()
                    .push([num(&r[x])?, num(&r[y])?, num(&r[o])?]);
            }
        }
    }
    println!(
        "model,seed,s_mm,dissipated_per_ligament_n_per_mm,disp_at_peak_over_wf,disp_end_over_wf,disp_max_over_wf,stored_min_nmm,dissipated_over_peak_energy,n_cracked,band_over_length_mean,band_mean_mm,length_mean_mm,opening_median_over_wf,share_below_wf,share_above_5wf"
    );
    let mut fit: HashMap<String, Vec<(f64, f64)>> = HashMap::new();
    for (key, row) in &runs {
        let (model, seed, s) = key;
        let d_lig = num(&row[0])?;
        fit.entry(model.clone()).or_default().push((num(s)?, d_lig));
        let curve = steps.get(key).map(Vec::as_slice).unwrap_or(&[]);
        let peak = curve
            .iter()
            .max_by(|a, b| a[2].total_cmp(&b[2]))
            .map_or(f64::NAN, |p| p[0]);
        let end = curve.last().map_or(f64::NAN, |p| p[0]);
        let dmax = curve.iter().fold(f64::NAN, |m, p| m.max(p[0]));
        let p_max = curve.iter().fold(f64::NAN, |m, p| m.max(p[2]));
        // D over the elastic energy at the peak, ½ P_max δ_peak (t = 1 mm, ligament 80 mm).
        let d_over_peak = 80.0 * d_lig / (0.5 * p_max * peak);
        let umin = curve.iter().fold(f64::NAN, |m, p| m.min(p[1]));
        let mut geo = [f64::NAN; 6];
        let mut n = 0;
        if model.starts_with("fe-rbsm") {
            let strip =
                NotchedStrip::try_new(num(s)?, num(seed)? as u64).map_err(|e| e.to_string())?;
            let tess = strip.tessellation();
            let kin = lookup(model)
                .and_then(|e| e.build(&Default::default()))
                .map_err(|e| e.to_string())?;
            let crack = kin
                .cracking()
                .ok_or_else(|| format!("`{model}` carries no law"))?;
            let cps = kin.contact_points(tess);
            let law_len = crack.law_lengths(tess, &cps);
            let round = |v: f64| (v * 1e6).round() as i64;
            let at: HashMap<(i64, i64), usize> = cps
                .iter()
                .enumerate()
                .map(|(k, cp)| ((round(cp.x.x), round(cp.x.y)), k))
                .collect();
            let (mut ratio, mut band, mut len, mut open) = (0.0, 0.0, 0.0, Vec::new());
            for c in cracks.get(key).map(Vec::as_slice).unwrap_or(&[]) {
                let Some(&k) = at.get(&(round(c[0]), round(c[1]))) else {
                    return Err(format!("{model} {seed} {s}: no CP at ({}, {})", c[0], c[1]));
                };
                let cp = &cps[k];
                let b = rbsm_kinematics::fe_cst_band::band_width(tess, cp.owner_tri, cp.normal);
                let l = (tess.nucleus(cp.cells[1]) - tess.nucleus(cp.cells[0])).norm();
                ratio += b / l;
                band += b;
                len += l;
                let kap = kappa_of(c[2], m.e, m.f_t, w_f, law_len[k]);
                open.push(c[2] * kap * law_len[k] / w_f);
                n += 1;
            }
            if n > 0 {
                let nf = n as f64;
                let below = open.iter().filter(|w| **w < 1.0).count() as f64 / nf;
                let above = open.iter().filter(|w| **w > 5.0).count() as f64 / nf;
                geo = [ratio / nf, band / nf, len / nf, median(open), below, above];
            }
        }
        let f = |v: f64| {
            if v.is_finite() {
                format!("{v:.4e}")
            } else {
                String::new()
            }
        };
        println!(
            "{model},{seed},{s},{},{},{},{},{},{},{n},{}",
            f(d_lig),
            f(peak / w_f),
            f(end / w_f),
            f(dmax / w_f),
            f(umin),
            f(d_over_peak),
            geo.map(f).join(",")
        );
    }
    println!();
    println!("model,points,exponent_p,prefactor_c_n_per_mm,d_at_2mm,d_at_0.5mm");
    let mut models: Vec<_> = fit.into_iter().collect();
    models.sort_by(|a, b| a.0.cmp(&b.0));
    let mut fits = Vec::new();
    for (model, pts) in models {
        let mut sizes: Vec<f64> = pts.iter().map(|p| p.0).collect();
        sizes.sort_by(f64::total_cmp);
        sizes.dedup();
        let means: Vec<(f64, f64)> = sizes
            .iter()
            .map(|&s| {
                let v: Vec<f64> = pts.iter().filter(|p| p.0 == s).map(|p| p.1).collect();
                (s, v.iter().sum::<f64>() / v.len() as f64)
            })
            .collect();
        fits.push((format!("{model} (runs)"), pts));
        fits.push((format!("{model} (seed means)"), means));
    }
    for (model, pts) in fits {
        let good: Vec<(f64, f64)> = pts
            .iter()
            .filter(|p| p.1 > 0.0)
            .map(|p| (p.0.ln(), p.1.ln()))
            .collect();
        let nn = good.len() as f64;
        let (mx, my) = (
            good.iter().map(|p| p.0).sum::<f64>() / nn,
            good.iter().map(|p| p.1).sum::<f64>() / nn,
        );
        let sxx: f64 = good.iter().map(|p| (p.0 - mx).powi(2)).sum();
        let sxy: f64 = good.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
        if sxx <= 0.0 {
            continue;
        }
        let p = sxy / sxx;
        let c = (my - p * mx).exp();
        println!(
            "{model},{},{p:.3},{c:.4e},{:.4e},{:.4e}",
            good.len(),
            c * 2f64.powf(p),
            c * 0.5f64.powf(p)
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.is_empty() {
        eprintln!("usage: strip_cause FOLDER [FOLDER...]");
        return ExitCode::FAILURE;
    }
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("strip_cause: {e}");
            ExitCode::FAILURE
        }
    }
}
