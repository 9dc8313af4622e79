//! Output for rbsm: CSV with a fixed float format, VTU grids ([`vtu`]) and atomic file writing.
//!
//! Every writer of the workspace goes through this crate, so that
//! * floats are written as `{:.12e}` (thirteen significant digits: enough to compare results to
//!   round-off across machines, and the same text on every platform);
//! * a file appears complete or not at all: it is written under a temporary name in the same
//!   folder and renamed over the target only after a successful flush ([`write_atomic`]). A crash
//!   or an error mid-way leaves no half-written file behind.
//!
//! [`FailAfter`] is the seam for fault-injection tests: any writer behind a byte budget that
//! fails like a full disk once the budget is spent.

pub mod fault;
pub mod vtu;

pub use fault::FailAfter;
pub use vtu::{DataArray, UnstructuredGrid, VtuError};

use std::fmt::Write as _;
use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use thiserror::Error;

/// Errors of the output crate.
#[non_exhaustive]
#[derive(Debug, Error)]
pub enum IoError {
    /// A file or folder could not be created, written or renamed.
    #[error("cannot write `{path}`: {source}")]
    Write {
        /// The file or folder concerned.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A row has a different number of fields than the header.
    #[error("CSV row {row} of `{file}` has {got} fields, the header has {want}")]
    RowLength {
        /// File name (for the message).
        file: String,
        /// Zero-based data row.
        row: usize,
        /// Fields in the row.
        got: usize,
        /// Fields in the header.
        want: usize,
    },
    /// A number to be written is NaN or infinite: results must never contain them.
    #[error("CSV `{file}`, row {row}, column `{column}`: the value {value} is not finite")]
    NonFinite {
        /// File name (for the message).
        file: String,
        /// Zero-based data row.
        row: usize,
        /// Column name.
        column: String,
        /// The value.
        value: f64,
    },
}

/// Formats a float the way every rbsm output does: `{:.12e}`.
pub fn fmt_f64(x: f64) -> String {
    format!("{x:.12e}")
}

/// Writes `bytes` to `path` atomically: to `path` + a temporary suffix in the same folder, then
/// renamed over `path`. The parent folder must exist.
///
/// # Errors
/// [`IoError::Write`] naming the path; the temporary file is removed on failure.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    let tmp = temporary_sibling(path);
    let result = (|| {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    result.map_err(|source| {
        let _ = fs::remove_file(&tmp);
        IoError::Write {
            path: path.to_path_buf(),
            source,
        }
    })
}

fn temporary_sibling(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// One field of a CSV row.
#[derive(Debug, Clone, PartialEq)]
pub enum Field {
    /// Text, written as is (quoted if it holds a comma, quote or newline).
    Text(String),
    /// A float, written as `{:.12e}`; NaN and infinities are refused.
    Float(f64),
    /// An integer.
    Int(i64),
    /// An empty field (a value that does not apply, e.g. θ of a kinematics without rotations).
    Empty,
}

impl From<&str> for Field {
    fn from(s: &str) -> Self {
        Field::Text(s.to_owned())
    }
}
impl From<String> for Field {
    fn from(s: String) -> Self {
        Field::Text(s)
    }
}
impl From<f64> for Field {
    fn from(x: f64) -> Self {
        Field::Float(x)
    }
}
impl From<usize> for Field {
    fn from(x: usize) -> Self {
        Field::Int(x as i64)
    }
}
impl From<u32> for Field {
    fn from(x: u32) -> Self {
        Field::Int(i64::from(x))
    }
}
impl From<i64> for Field {
    fn from(x: i64) -> Self {
        Field::Int(x)
    }
}
impl From<Option<f64>> for Field {
    fn from(x: Option<f64>) -> Self {
        x.map_or(Field::Empty, Field::Float)
    }
}

/// A CSV table built in memory and written atomically.
#[derive(Debug, Clone)]
pub struct CsvTable {
    header: Vec<String>,
    text: String,
    rows: usize,
}

impl CsvTable {
    /// A table with the given column names.
    pub fn new<S: AsRef<str>>(header: &[S]) -> Self {
        let header: Vec<String> = header.iter().map(|s| s.as_ref().to_owned()).collect();
        let mut text = String::new();
        push_record(&mut text, header.iter().map(|h| quote(h)));
        Self {
            header,
            text,
            rows: 0,
        }
    }

    /// The column names.
    pub fn header(&self) -> &[String] {
        &self.header
    }

    /// Number of data rows so far.
    pub fn len(&self) -> usize {
        self.rows
    }

    /// Whether the table has no data rows.
    pub fn is_empty(&self) -> bool {
        self.rows == 0
    }

    /// Appends a row.
    ///
    /// # Errors
    /// [`IoError::RowLength`] if the row does not match the header, [`IoError::NonFinite`] for a
    /// NaN or infinite float (`file` names the table in the message).
    pub fn push(&mut self, file: &str, row: Vec<Field>) -> Result<(), IoError> {
        if row.len() != self.header.len() {
            return Err(IoError::RowLength {
                file: file.to_owned(),
                row: self.rows,
                got: row.len(),
                want: self.header.len(),
            });
        }
        let mut cells = Vec::with_capacity(row.len());
        for (k, field) in row.into_iter().enumerate() {
            cells.push(match field {
                Field::Text(s) => quote(&s),
                Field::Float(x) if x.is_finite() => fmt_f64(x),
                Field::Float(x) => {
                    return Err(IoError::NonFinite {
                        file: file.to_owned(),
                        row: self.rows,
                        column: self.header[k].clone(),
                        value: x,
                    });
                }
                Field::Int(i) => i.to_string(),
                Field::Empty => String::new(),
            });
        }
        push_record(&mut self.text, cells.into_iter());
        self.rows += 1;
        Ok(())
    }

    /// The CSV text (header and rows, `\n` line ends).
    pub fn as_str(&self) -> &str {
        &self.text
    }

    /// Writes the table to `path` atomically ([`write_atomic`]).
    ///
    /// # Errors
    /// [`IoError::Write`].
    pub fn write(&self, path: &Path) -> Result<(), IoError> {
        write_atomic(path, self.text.as_bytes())
    }
}

fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

fn push_record(text: &mut String, cells: impl Iterator<Item = String>) {
    for (k, c) in cells.enumerate() {
        if k > 0 {
            text.push(',');
        }
        let _ = write!(text, "{c}");
    }
    text.push('\n');
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn float_format_is_fixed() {
        assert_eq!(fmt_f64(1.0), "1.000000000000e0");
        assert_eq!(fmt_f64(-0.000123456789012345), "-1.234567890123e-4");
    }

    #[test]
    fn table_rows_and_errors() {
        let mut t = CsvTable::new(&["model", "x_mm", "n", "theta"]);
        t.push(
            "t.csv",
            vec!["fe-rbsm".into(), 0.5.into(), 3usize.into(), Field::Empty],
        )
        .unwrap();
        t.push(
            "t.csv",
            vec!["a,b".into(), (-2.0).into(), 0usize.into(), None.into()],
        )
        .unwrap();
        assert_eq!(
            t.as_str(),
            "model,x_mm,n,theta\nfe-rbsm,5.000000000000e-1,3,\n\"a,b\",-2.000000000000e0,0,\n"
        );
        assert_eq!(t.len(), 2);
        let e = t.push("t.csv", vec!["x".into()]).unwrap_err();
        assert!(matches!(
            e,
            IoError::RowLength {
                got: 1,
                want: 4,
                ..
            }
        ));
        let e = t
            .push(
                "t.csv",
                vec!["x".into(), f64::NAN.into(), 1usize.into(), Field::Empty],
            )
            .unwrap_err();
        assert!(e.to_string().contains("x_mm"), "{e}");
        assert_eq!(t.len(), 2);
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("rbsm-io-test-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.csv");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"two");
        let names: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
        // A folder that does not exist: a typed error naming the path, nothing created.
        let bad = dir.join("missing").join("b.csv");
        let e = write_atomic(&bad, b"x").unwrap_err();
        assert!(e.to_string().contains("missing"), "{e}");
        fs::remove_dir_all(&dir).unwrap();
    }
}
