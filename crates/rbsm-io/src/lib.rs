//! Input and output for rbsm: CSV with a fixed float format, VTU grids ([`vtu`]) and atomic file
//! writing.
//!
//! CSV is written and read by the `csv` crate ([`CsvTable`], [`read_records`]): comma-separated,
//! `\n` line ends, a field quoted only when it holds a comma, a quote or a line break (a boundary
//! tag list `bottom;left` is not quoted, a title `Fig. 8, x = 0` is).
//!
//! Every writer of the workspace goes through this crate, so that
//! * floats are written as `{:.12e}` (thirteen significant digits: enough to compare results to
//!   round-off across machines, and the same text on every platform);
//! * a file appears complete or not at all: it is written under a temporary name in the same
//!   folder and renamed over the target only after a successful flush ([`write_atomic`]). A crash
//!   or an error mid-way leaves no half-written file behind.
//!
//! A folder of results is written all at once and compared with a committed one to $10^{-9}$
//! ([`results`]: the `--check` of the reproduction binaries).
//!
//! [`FailAfter`] is the seam for fault-injection tests: any writer behind a byte budget that
//! fails like a full disk once the budget is spent.

pub mod fault;
pub mod results;
pub mod vtu;

pub use fault::FailAfter;
pub use vtu::{DataArray, UnstructuredGrid, VtuError};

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
    /// A file could not be read or a folder listed (the operating system's error is the
    /// source).
    #[error("cannot read `{path}`")]
    Read {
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
    /// A CSV text cannot be read: invalid UTF-8, or a record whose field count differs from the
    /// first record's.
    #[error("`{file}`, line {line}: {why}")]
    Csv {
        /// File name (for the message).
        file: String,
        /// One-based line of the offending record.
        line: u64,
        /// What is wrong.
        why: String,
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
    /// A float written as `{:e}`, the shortest text that reads back to the same bits (for
    /// inputs written to be read again, such as nuclei); NaN and infinities are refused.
    Exact(f64),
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
    bytes: Vec<u8>,
    rows: usize,
}

/// Appends one record to `bytes` in the one CSV dialect of rbsm: `,`, `\n`, quotes only where
/// needed.
fn push_record<S: AsRef<[u8]>>(bytes: &mut Vec<u8>, record: &[S]) {
    // A small staging buffer: the writer is made per record (longer records are written through
    // in pieces), and a row of numbers is about 20 bytes a field.
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .quote_style(csv::QuoteStyle::Necessary)
        .buffer_capacity(512)
        .from_writer(bytes);
    // Writing into a `Vec` cannot fail (the only errors of `csv::Writer` are the sink's).
    w.write_record(record).expect("writing CSV to memory");
    w.flush().expect("flushing CSV to memory");
}

impl CsvTable {
    /// A table with the given column names.
    pub fn new<S: AsRef<str>>(header: &[S]) -> Self {
        let header: Vec<String> = header.iter().map(|s| s.as_ref().to_owned()).collect();
        let mut bytes = Vec::new();
        push_record(&mut bytes, &header);
        Self {
            header,
            bytes,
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
                Field::Text(s) => s,
                Field::Float(x) if x.is_finite() => fmt_f64(x),
                Field::Exact(x) if x.is_finite() => format!("{x:e}"),
                Field::Float(x) | Field::Exact(x) => {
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
        push_record(&mut self.bytes, &cells);
        self.rows += 1;
        Ok(())
    }

    /// The CSV text (header and rows, `\n` line ends).
    pub fn as_str(&self) -> &str {
        // Every field pushed was a `String`, and the writer adds only ASCII.
        std::str::from_utf8(&self.bytes).expect("CSV built from UTF-8 fields")
    }

    /// The CSV bytes of the data rows only (no header): what a streamed file appends.
    pub fn rows_bytes(&self) -> &[u8] {
        let mut header = Vec::new();
        push_record(&mut header, &self.header);
        &self.bytes[header.len()..]
    }

    /// Writes the table to `path` atomically ([`write_atomic`]).
    ///
    /// # Errors
    /// [`IoError::Write`].
    pub fn write(&self, path: &Path) -> Result<(), IoError> {
        write_atomic(path, &self.bytes)
    }
}

/// Reads CSV bytes into records of fields (the header is the first record; quotes removed,
/// `\r\n` and `\n` line ends, a missing final line end accepted, blank lines skipped). `file`
/// names the text in errors.
///
/// # Errors
/// [`IoError::Csv`] naming the line: invalid UTF-8, or a record with another field count than
/// the first.
pub fn read_records(file: &str, bytes: &[u8]) -> Result<Vec<Vec<String>>, IoError> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(bytes);
    let mut records = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| csv_error(file, &e))?;
        records.push(record.iter().map(str::to_owned).collect());
    }
    Ok(records)
}

fn csv_error(file: &str, e: &csv::Error) -> IoError {
    let line = e.position().map_or(0, csv::Position::line);
    let why = match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!("{len} fields, the first record has {expected_len}"),
        csv::ErrorKind::Utf8 { err, .. } => format!("field {} is not UTF-8", err.field() + 1),
        _ => e.to_string(),
    };
    IoError::Csv {
        file: file.to_owned(),
        line,
        why,
    }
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
    fn exact_floats_read_back_to_the_same_bits() {
        let xs = [0.1 + 0.2, -1.0 / 3.0, 150.0, 5e-324, 1.7976931348623157e308];
        let mut t = CsvTable::new(&["x"]);
        for x in xs {
            t.push("t", vec![Field::Exact(x)]).unwrap();
        }
        assert!(
            t.as_str().starts_with("x\n3.0000000000000004e-1\n"),
            "{}",
            t.as_str()
        );
        let back: Vec<f64> = read_records("t", t.as_str().as_bytes()).unwrap()[1..]
            .iter()
            .map(|r| r[0].parse().unwrap())
            .collect();
        assert_eq!(back.map_bits(), xs.map_bits());
        assert!(t.push("t", vec![Field::Exact(f64::INFINITY)]).is_err());
    }

    trait Bits {
        fn map_bits(&self) -> Vec<u64>;
    }
    impl Bits for [f64] {
        fn map_bits(&self) -> Vec<u64> {
            self.iter().map(|x| x.to_bits()).collect()
        }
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
    fn quoting_is_the_crates_and_reads_back() {
        let mut t = CsvTable::new(&["a", "b,c", "tags"]);
        t.push(
            "t",
            vec![
                Field::from("x \"y\", z"),
                Field::Float(1.5),
                Field::from("bottom;left"),
            ],
        )
        .unwrap();
        t.push(
            "t",
            vec![Field::Int(3), Field::from("line\nbreak"), Field::from("")],
        )
        .unwrap();
        assert_eq!(
            t.as_str(),
            "a,\"b,c\",tags\n\"x \"\"y\"\", z\",1.500000000000e0,bottom;left\n3,\"line\nbreak\",\n"
        );
        let rows = read_records("t", t.as_str().as_bytes()).unwrap();
        assert_eq!(rows.len(), 3);
        assert_eq!(rows[0], ["a", "b,c", "tags"]);
        assert_eq!(rows[1], ["x \"y\", z", "1.500000000000e0", "bottom;left"]);
        assert_eq!(rows[2], ["3", "line\nbreak", ""]);
        assert_eq!(t.rows_bytes(), &t.as_str().as_bytes()[13..]);
    }

    #[test]
    fn reading_accepts_crlf_and_names_the_line_of_a_ragged_record() {
        let rows = read_records("t", b"a,b\r\n1,2").unwrap();
        assert_eq!(rows, vec![vec!["a", "b"], vec!["1", "2"]]);
        let e = read_records("f.csv", b"a,b\n1,2\n3\n").unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("f.csv") && msg.contains("line 3"), "{msg}");
        let e = read_records("g.csv", b"a,b\n1,\xff\n").unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("line 2") && msg.contains("UTF-8"), "{msg}");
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
