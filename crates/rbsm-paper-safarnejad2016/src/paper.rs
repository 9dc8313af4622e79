//! The numbers the paper reports, transcribed into `data/safarnejad2016/` (Tables 1 and 2: mean,
//! standard deviation, maximum and minimum over all CPs of one random mesh per model). They are
//! compiled into the binary, so it runs from any folder.

use crate::PaperError;

/// One row of a transcribed table.
#[derive(Debug, Clone, PartialEq)]
pub struct PaperRow {
    /// `nu_over_nu0`, `sigma_xx_over_sigma0`, `sigma_yy_over_sigma0` or `sigma_xy_over_sigma0`.
    pub variable: String,
    /// `fe-rbsm` or `rbsm`.
    pub model: String,
    /// `[mean, std, max, min]` as printed.
    pub values: [f64; 4],
}

const TABLE1: &str = include_str!("../../../data/safarnejad2016/table1.csv");
const TABLE2: &str = include_str!("../../../data/safarnejad2016/table2.csv");

fn parse(file: &str, text: &str) -> Result<Vec<PaperRow>, PaperError> {
    let records = rbsm_io::read_records(file, text.as_bytes())?;
    let want = ["variable", "model", "mean", "std", "max", "min"];
    let bad = |line: usize, why: String| PaperError::Csv {
        file: file.to_owned(),
        line,
        why,
    };
    match records.first() {
        Some(h) if h.iter().map(String::as_str).eq(want) => {}
        _ => return Err(bad(1, format!("the header must be `{}`", want.join(",")))),
    }
    records[1..]
        .iter()
        .enumerate()
        .map(|(k, r)| {
            if r.len() != want.len() {
                return Err(bad(
                    k + 2,
                    format!("{} fields, want {}", r.len(), want.len()),
                ));
            }
            let mut values = [0.0; 4];
            for (v, text) in values.iter_mut().zip(&r[2..]) {
                *v = text
                    .parse()
                    .map_err(|_| bad(k + 2, format!("`{text}` is not a number")))?;
            }
            Ok(PaperRow {
                variable: r[0].clone(),
                model: r[1].clone(),
                values,
            })
        })
        .collect()
}

/// Table 1 (uniaxial tension, sample 1).
///
/// # Errors
/// [`PaperError::Csv`] if the transcription is malformed (a test guards against it).
pub fn table1() -> Result<Vec<PaperRow>, PaperError> {
    parse("data/safarnejad2016/table1.csv", TABLE1)
}

/// Table 2 (pure shear, sample 1).
///
/// # Errors
/// As [`table1`].
pub fn table2() -> Result<Vec<PaperRow>, PaperError> {
    parse("data/safarnejad2016/table2.csv", TABLE2)
}

/// The paper's `[mean, std, max, min]` of `variable` for `model`, if it reports one.
pub fn lookup<'a>(rows: &'a [PaperRow], variable: &str, model: &str) -> Option<&'a [f64; 4]> {
    rows.iter()
        .find(|r| r.variable == variable && r.model == model)
        .map(|r| &r.values)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transcriptions_are_complete() {
        let t1 = table1().unwrap();
        assert_eq!(t1.len(), 8);
        let t2 = table2().unwrap();
        assert_eq!(t2.len(), 6);
        for (rows, vars) in [
            (
                &t1,
                &[
                    "nu_over_nu0",
                    "sigma_xx_over_sigma0",
                    "sigma_yy_over_sigma0",
                    "sigma_xy_over_sigma0",
                ][..],
            ),
            (
                &t2,
                &[
                    "sigma_xx_over_sigma0",
                    "sigma_yy_over_sigma0",
                    "sigma_xy_over_sigma0",
                ][..],
            ),
        ] {
            for v in vars {
                for m in crate::PAPER_MODELS {
                    let [mean, std, max, min] = *lookup(rows, v, m).unwrap();
                    assert!(std >= 0.0 && min <= mean && mean <= max, "{v} {m}");
                }
            }
        }
        // Spot checks against the printed tables.
        assert_eq!(lookup(&t1, "nu_over_nu0", "rbsm").unwrap()[1], 0.187267);
        assert_eq!(
            lookup(&t2, "sigma_xx_over_sigma0", "fe-rbsm").unwrap()[0],
            0.999929
        );
    }
}
