//! Result folders: written all at once ([`write_folder`]) and compared with a committed folder
//! ([`compare_folders`], the `--check` of `cargo xtask reproduce` and of the fracture studies).
//!
//! # Writing
//! [`write_folder`] first writes every file into a temporary sibling folder (`.<name>.<pid>.tmp`,
//! ignored by git), each through [`write_atomic`](crate::write_atomic), and only then renames them
//! one by one into the target folder. An error while writing leaves the target untouched; a crash
//! during the renames leaves every file either old or new, never partial.
//!
//! # Checking
//! The two folders must hold the same CSV files, each with the same header and number of rows.
//! Fields that both parse as numbers must agree within $|a - b| \le 10^{-9} + 10^{-9}|b|$ ($b$
//! the committed value): the results are deterministic, and the tolerance only absorbs the last
//! bits a different CPU's vector instructions may change in the sparse factorization. Other
//! fields must be equal. The report names the worst number (file, line, column).

use std::fs;
use std::path::{Path, PathBuf};

use crate::{CsvTable, IoError, read_records};

/// One CSV file of a result folder.
#[derive(Debug, Clone)]
pub struct OutputFile {
    /// File name, relative to the results folder (at most one folder: `ensemble/…`).
    pub name: String,
    /// Its content.
    pub table: CsvTable,
}

/// The temporary sibling of a folder: `<parent>/.<name>.<pid>.tmp`.
fn staging_folder(dir: &Path) -> PathBuf {
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "results".into());
    dir.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

fn write_error(path: &Path, source: std::io::Error) -> IoError {
    IoError::Write {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes every file into a staging folder, then moves them into `dir` (created if missing).
/// Other files already in `dir` are left alone.
///
/// # Errors
/// [`IoError::Write`] naming the file or folder; the staging folder is removed on failure.
pub fn write_folder(dir: &Path, files: &[OutputFile]) -> Result<(), IoError> {
    fs::create_dir_all(dir).map_err(|e| write_error(dir, e))?;
    let staging = staging_folder(dir);
    let result = (|| {
        if staging.exists() {
            fs::remove_dir_all(&staging).map_err(|e| write_error(&staging, e))?;
        }
        fs::create_dir(&staging).map_err(|e| write_error(&staging, e))?;
        // A name may hold one folder (`ensemble/table1_ensemble.csv`): made in both places.
        for f in files {
            let path = staging.join(&f.name);
            if let Some(parent) = path.parent() {
                fs::create_dir_all(parent).map_err(|e| write_error(parent, e))?;
            }
            f.table.write(&path)?;
        }
        for f in files {
            let target = dir.join(&f.name);
            if let Some(parent) = target.parent() {
                fs::create_dir_all(parent).map_err(|e| write_error(parent, e))?;
            }
            fs::rename(staging.join(&f.name), &target).map_err(|e| write_error(&target, e))?;
        }
        Ok(())
    })();
    let _ = fs::remove_dir_all(&staging);
    result
}

/// Absolute part of the tolerance.
pub const ABS_TOL: f64 = 1e-9;
/// Relative part of the tolerance.
pub const REL_TOL: f64 = 1e-9;

/// The largest numeric difference found.
#[derive(Debug, Clone, PartialEq)]
pub struct Difference {
    /// File name.
    pub file: String,
    /// One-based line in the file (the header is line 1).
    pub line: usize,
    /// Column name.
    pub column: String,
    /// The committed text.
    pub committed: String,
    /// The regenerated text.
    pub fresh: String,
    /// $|a - b| / (10^{-9} + 10^{-9}|b|)$: above 1 fails.
    pub ratio: f64,
}

/// The outcome of a comparison.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CheckReport {
    /// Files compared.
    pub files: usize,
    /// Numeric fields compared.
    pub numbers: usize,
    /// Structural problems and differing text fields (each a sentence).
    pub problems: Vec<String>,
    /// The largest numeric difference, relative to the tolerance.
    pub worst: Option<Difference>,
    /// Numbers outside the tolerance.
    pub numbers_failed: usize,
}

impl CheckReport {
    /// Whether the folders agree.
    pub fn passed(&self) -> bool {
        self.problems.is_empty() && self.numbers_failed == 0
    }
}

fn csv_files(dir: &Path, skip: &[&str]) -> Result<Vec<String>, IoError> {
    let mut names = Vec::new();
    list_csv(dir, "", skip, &mut names)?;
    names.sort();
    Ok(names)
}

/// The CSV files of `dir` and of its subfolders one level down (`ensemble/…`; not the hidden
/// ones, nor those whose names start with one of `skip`), named relative to the top folder.
fn list_csv(
    dir: &Path,
    prefix: &str,
    skip: &[&str],
    names: &mut Vec<String>,
) -> Result<(), IoError> {
    let entries = fs::read_dir(dir).map_err(|source| IoError::Read {
        path: dir.to_path_buf(),
        source,
    })?;
    for e in entries {
        let e = e.map_err(|source| IoError::Read {
            path: dir.to_path_buf(),
            source,
        })?;
        let name = e.file_name().to_string_lossy().into_owned();
        let path = e.path();
        if name.ends_with(".csv") && path.is_file() {
            names.push(format!("{prefix}{name}"));
        } else if prefix.is_empty()
            && path.is_dir()
            && !name.starts_with('.')
            && !skip.iter().any(|s| name.starts_with(s))
        {
            list_csv(&path, &format!("{name}/"), skip, names)?;
        }
    }
    Ok(())
}

fn read(dir: &Path, name: &str) -> Result<Vec<Vec<String>>, IoError> {
    let path = dir.join(name);
    let text = fs::read_to_string(&path).map_err(|source| IoError::Read {
        path: path.clone(),
        source,
    })?;
    read_records(name, text.as_bytes())
}

/// Compares the CSV files of `fresh` with those of `committed`: those of the top folders and of
/// their subfolders one level down, except hidden subfolders and those whose names start with
/// one of `skip` (the paper's `results/` holds the fracture studies' folders, `&["fracture"]`,
/// which their own binary checks).
///
/// # Errors
/// [`IoError::Read`] if a folder or file cannot be read, [`IoError::Csv`] if a file is not
/// valid CSV.
pub fn compare_folders(
    committed: &Path,
    fresh: &Path,
    skip: &[&str],
) -> Result<CheckReport, IoError> {
    let mut report = CheckReport::default();
    let (old, new) = (csv_files(committed, skip)?, csv_files(fresh, skip)?);
    for name in old.iter().filter(|n| !new.contains(n)) {
        report
            .problems
            .push(format!("`{name}` is committed but no longer generated"));
    }
    for name in new.iter().filter(|n| !old.contains(n)) {
        report
            .problems
            .push(format!("`{name}` is generated but not committed"));
    }
    for name in old.iter().filter(|n| new.contains(n)) {
        report.files += 1;
        let (a, b) = (read(committed, name)?, read(fresh, name)?);
        if a.first() != b.first() {
            report.problems.push(format!(
                "`{name}`: header differs: committed `{}`, generated `{}`",
                a.first().map(|h| h.join(",")).unwrap_or_default(),
                b.first().map(|h| h.join(",")).unwrap_or_default()
            ));
            continue;
        }
        if a.len() != b.len() {
            report.problems.push(format!(
                "`{name}`: {} data rows committed, {} generated",
                a.len().saturating_sub(1),
                b.len().saturating_sub(1)
            ));
            continue;
        }
        let header = &a[0];
        for (k, (ra, rb)) in a.iter().zip(&b).enumerate().skip(1) {
            let line = k + 1;
            if ra.len() != rb.len() {
                report.problems.push(format!(
                    "`{name}` line {line}: {} fields committed, {} generated",
                    ra.len(),
                    rb.len()
                ));
                continue;
            }
            for (c, (fa, fb)) in ra.iter().zip(rb).enumerate() {
                let column = header.get(c).cloned().unwrap_or_else(|| format!("#{c}"));
                match (fa.parse::<f64>(), fb.parse::<f64>()) {
                    (Ok(va), Ok(vb)) => {
                        report.numbers += 1;
                        let ratio = (vb - va).abs() / (ABS_TOL + REL_TOL * va.abs());
                        let ratio = if ratio.is_nan() { f64::INFINITY } else { ratio };
                        if ratio > 1.0 {
                            report.numbers_failed += 1;
                        }
                        if report.worst.as_ref().is_none_or(|w| ratio > w.ratio) {
                            report.worst = Some(Difference {
                                file: name.clone(),
                                line,
                                column,
                                committed: fa.clone(),
                                fresh: fb.clone(),
                                ratio,
                            });
                        }
                    }
                    _ if fa == fb => {}
                    _ => report.problems.push(format!(
                        "`{name}` line {line}, column `{column}`: committed `{fa}`, generated `{fb}`"
                    )),
                }
            }
        }
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Field;

    fn folder(tag: &str, files: &[(&str, &str)]) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("rbsm-io-check-{tag}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        for (n, t) in files {
            fs::write(dir.join(n), t).unwrap();
        }
        dir
    }

    #[test]
    fn tolerance_and_worst_difference() {
        let a = folder("a", &[("x.csv", "m,v,w\nfe,1.0,2.0\nrb,3.0,0.0\n")]);
        // Within tolerance everywhere.
        let b = folder(
            "b",
            &[("x.csv", "m,v,w\nfe,1.0000000005,2.0\nrb,3.0,1e-10\n")],
        );
        let r = compare_folders(&a, &b, &[]).unwrap();
        assert!(r.passed(), "{r:?}");
        assert_eq!((r.files, r.numbers), (1, 4));
        // One number off: named by file, line and column.
        let c = folder("c", &[("x.csv", "m,v,w\nfe,1.0,2.0\nrb,3.0,1e-6\n")]);
        let r = compare_folders(&a, &c, &[]).unwrap();
        assert!(!r.passed());
        let w = r.worst.unwrap();
        assert_eq!(
            (w.file.as_str(), w.line, w.column.as_str()),
            ("x.csv", 3, "w")
        );
        assert_eq!(r.numbers_failed, 1);
        for d in [a, b, c] {
            fs::remove_dir_all(d).unwrap();
        }
    }

    #[test]
    fn structure_must_match() {
        let a = folder("d", &[("x.csv", "m,v\nfe,1\n"), ("y.csv", "a\n1\n")]);
        let b = folder("e", &[("x.csv", "m,v\nfe,1\nrb,2\n"), ("z.csv", "a\n1\n")]);
        let r = compare_folders(&a, &b, &[]).unwrap();
        assert_eq!(r.problems.len(), 3, "{:?}", r.problems);
        let c = folder("f", &[("x.csv", "m,v\nrb,1\n"), ("y.csv", "b\n1\n")]);
        let r = compare_folders(&a, &c, &[]).unwrap();
        assert_eq!(r.problems.len(), 2, "{:?}", r.problems);
        for d in [a, b, c] {
            fs::remove_dir_all(d).unwrap();
        }
    }

    #[test]
    fn skipped_and_hidden_subfolders_are_not_compared() {
        let a = folder("g", &[("x.csv", "m\n1\n")]);
        let b = folder("h", &[("x.csv", "m\n1\n")]);
        for (sub, d) in [("fracture-quick", &b), (".hidden", &b), ("ensemble", &a)] {
            fs::create_dir_all(d.join(sub)).unwrap();
            fs::write(d.join(sub).join("y.csv"), "m\n1\n").unwrap();
        }
        let r = compare_folders(&a, &b, &["fracture"]).unwrap();
        assert_eq!(
            r.problems,
            ["`ensemble/y.csv` is committed but no longer generated"]
        );
        let r = compare_folders(&a, &b, &[]).unwrap();
        assert_eq!(r.problems.len(), 2, "{:?}", r.problems);
        for d in [a, b] {
            fs::remove_dir_all(d).unwrap();
        }
    }

    #[test]
    fn a_folder_is_written_through_a_staging_folder_that_is_removed() {
        let dir = std::env::temp_dir().join(format!("rbsm-io-folder-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        fs::write(dir.join("kept.csv"), "a\n").unwrap();
        let mut table = CsvTable::new(&["a"]);
        table.push("x", vec![Field::Float(1.0)]).unwrap();
        let files = [
            OutputFile {
                name: "x.csv".into(),
                table: table.clone(),
            },
            OutputFile {
                name: "sub/y.csv".into(),
                table,
            },
        ];
        write_folder(&dir, &files).unwrap();
        assert_eq!(
            fs::read_to_string(dir.join("x.csv")).unwrap(),
            "a\n1.000000000000e0\n"
        );
        assert!(dir.join("sub/y.csv").exists() && dir.join("kept.csv").exists());
        assert!(!staging_folder(&dir).exists());
        fs::remove_dir_all(&dir).unwrap();
    }
}
