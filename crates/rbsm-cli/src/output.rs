//! The output folder, written atomically, and CSV files streamed into it.
//!
//! Everything is written into a temporary folder beside the target (`.NAME.rbsm-PID.tmp`) and
//! renamed onto the target only when every file is complete, so a failed or interrupted run
//! leaves no partial output folder (only, after a hard kill, a hidden temporary one). An existing
//! target is replaced only if it is empty or holds a `summary.json` (an earlier rbsm output);
//! anything else is refused, so a mistyped `--out` never deletes a user's folder.
//!
//! Large tables (`cells.csv`, `contact_points.csv` with millions of rows) are streamed: rows
//! are formatted in parallel, a chunk at a time, by [`rbsm_io::CsvTable`] (so every float is
//! `{:.12e}` and NaN is refused) and appended to the file in order.

use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use rbsm_io::{CsvTable, Field};

use crate::error::CliError;

/// A temporary folder that becomes the output folder on [`OutputFolder::commit`]; dropped
/// without a commit, it is removed.
#[derive(Debug)]
pub struct OutputFolder {
    target: PathBuf,
    tmp: PathBuf,
    committed: bool,
}

impl OutputFolder {
    /// Checks the target and creates the temporary folder beside it (creating missing parents).
    ///
    /// # Errors
    /// [`CliError::Output`]: the target is a file, a non-empty folder that is not an rbsm
    /// output, or its parent cannot be created or written.
    pub fn create(target: &Path) -> Result<Self, CliError> {
        let name = target
            .file_name()
            .ok_or_else(|| CliError::output(target, "give a folder name, not `.`, `..` or `/`"))?
            .to_string_lossy()
            .into_owned();
        if target.exists() {
            if !target.is_dir() {
                return Err(CliError::output(target, "it exists and is not a folder"));
            }
            let mut entries = fs::read_dir(target).map_err(|e| CliError::output(target, e))?;
            if entries.next().is_some() && !target.join("summary.json").is_file() {
                return Err(CliError::output(
                    target,
                    "it exists, is not empty and holds no summary.json, so it is not an earlier rbsm output; refusing to replace it (choose another --out or remove it)",
                ));
            }
        }
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        fs::create_dir_all(&parent).map_err(|e| {
            CliError::output(
                target,
                format!("its parent `{}` cannot be created: {e}", parent.display()),
            )
        })?;
        let tmp = parent.join(format!(".{name}.rbsm-{}.tmp", std::process::id()));
        if tmp.exists() {
            fs::remove_dir_all(&tmp).map_err(|e| CliError::output(&tmp, e))?;
        }
        fs::create_dir(&tmp).map_err(|e| {
            CliError::output(
                target,
                format!("cannot create a folder in `{}`: {e}", parent.display()),
            )
        })?;
        Ok(Self {
            target: target.to_path_buf(),
            tmp,
            committed: false,
        })
    }

    /// The path of a file inside the (temporary) folder.
    pub fn file(&self, name: &str) -> PathBuf {
        self.tmp.join(name)
    }

    /// The final folder.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Renames the temporary folder onto the target (replacing an earlier output).
    ///
    /// # Errors
    /// [`CliError::Output`]; the earlier output is restored if the final rename fails.
    pub fn commit(mut self) -> Result<PathBuf, CliError> {
        let old = self.tmp.with_extension("old");
        let had_old = self.target.exists();
        if had_old {
            fs::rename(&self.target, &old).map_err(|e| CliError::output(&self.target, e))?;
        }
        if let Err(e) = fs::rename(&self.tmp, &self.target) {
            if had_old {
                let _ = fs::rename(&old, &self.target);
            }
            return Err(CliError::output(&self.target, e));
        }
        self.committed = true;
        if had_old {
            fs::remove_dir_all(&old).map_err(|e| CliError::output(&old, e))?;
        }
        Ok(self.target.clone())
    }
}

impl Drop for OutputFolder {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.tmp);
        }
    }
}

/// Rows per formatting chunk.
const CHUNK: usize = 8192;

/// A CSV file written row chunk by row chunk.
#[derive(Debug)]
pub struct CsvStream {
    w: BufWriter<File>,
    header: Vec<String>,
    path: PathBuf,
    name: String,
    rows: usize,
}

impl CsvStream {
    /// Creates the file and writes the header.
    ///
    /// # Errors
    /// [`CliError::Output`].
    pub fn create(path: &Path, header: &[&str]) -> Result<Self, CliError> {
        let f = File::create(path).map_err(|e| CliError::output(path, e))?;
        let mut s = Self {
            w: BufWriter::with_capacity(1 << 20, f),
            header: header.iter().map(|h| (*h).to_owned()).collect(),
            path: path.to_path_buf(),
            name: path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            rows: 0,
        };
        let t = CsvTable::new(&s.header);
        s.w.write_all(t.as_str().as_bytes())
            .map_err(|e| CliError::output(path, e))?;
        Ok(s)
    }

    /// Appends rows `0..n`, `row(i)` giving row `i`; rows are formatted in parallel and written
    /// in order.
    ///
    /// # Errors
    /// [`CliError::Io`] for a row of the wrong length or a non-finite float,
    /// [`CliError::Output`] for a failed write.
    pub fn write_rows<F>(&mut self, n: usize, row: F) -> Result<(), CliError>
    where
        F: Fn(usize) -> Vec<Field> + Sync,
    {
        let header_len = CsvTable::new(&self.header).as_str().len();
        let batch = CHUNK * 4 * rayon::current_num_threads().max(1);
        let mut start = 0;
        while start < n {
            let end = (start + batch).min(n);
            let tables: Vec<CsvTable> = (start..end)
                .step_by(CHUNK)
                .collect::<Vec<_>>()
                .into_par_iter()
                .map(|c0| {
                    let mut t = CsvTable::new(&self.header);
                    for i in c0..(c0 + CHUNK).min(end) {
                        t.push(&self.name, row(i))?;
                    }
                    Ok(t)
                })
                .collect::<Result<_, rbsm_io::IoError>>()?;
            for t in &tables {
                self.w
                    .write_all(&t.as_str().as_bytes()[header_len..])
                    .map_err(|e| CliError::output(&self.path, e))?;
            }
            start = end;
        }
        self.rows += n;
        Ok(())
    }

    /// Flushes and closes the file; returns the number of data rows.
    ///
    /// # Errors
    /// [`CliError::Output`].
    pub fn finish(self) -> Result<usize, CliError> {
        let f = self
            .w
            .into_inner()
            .map_err(|e| CliError::output(&self.path, e.error()))?;
        f.sync_all().map_err(|e| CliError::output(&self.path, e))?;
        Ok(self.rows)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streamed_rows_match_a_table_built_at_once() {
        let dir = std::env::temp_dir().join(format!("rbsm-cli-stream-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let p = dir.join("t.csv");
        let row = |i: usize| vec![Field::from(i), Field::from(i as f64 / 7.0)];
        let mut s = CsvStream::create(&p, &["k", "x_mm"]).unwrap();
        let n = 2 * CHUNK + 17;
        s.write_rows(n, row).unwrap();
        s.write_rows(3, row).unwrap();
        assert_eq!(s.finish().unwrap(), n + 3);
        let mut t = CsvTable::new(&["k", "x_mm"]);
        for i in (0..n).chain(0..3) {
            t.push("t", row(i)).unwrap();
        }
        assert_eq!(fs::read_to_string(&p).unwrap(), t.as_str());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn uncommitted_folder_vanishes_and_foreign_folders_are_kept() {
        let base = std::env::temp_dir().join(format!("rbsm-cli-out-{}", std::process::id()));
        let _ = fs::remove_dir_all(&base);
        fs::create_dir_all(&base).unwrap();
        let target = base.join("out");
        {
            let f = OutputFolder::create(&target).unwrap();
            fs::write(f.file("a.txt"), "x").unwrap();
        }
        assert_eq!(fs::read_dir(&base).unwrap().count(), 0, "no trace left");
        let f = OutputFolder::create(&target).unwrap();
        fs::write(f.file("summary.json"), "{}").unwrap();
        f.commit().unwrap();
        // An earlier output is replaced.
        let f = OutputFolder::create(&target).unwrap();
        fs::write(f.file("summary.json"), "{\"second\": 1}").unwrap();
        f.commit().unwrap();
        assert!(
            fs::read_to_string(target.join("summary.json"))
                .unwrap()
                .contains("second")
        );
        assert_eq!(fs::read_dir(&base).unwrap().count(), 1);
        // A folder of someone else's is not.
        let foreign = base.join("mine");
        fs::create_dir_all(&foreign).unwrap();
        fs::write(foreign.join("notes.txt"), "keep").unwrap();
        let e = OutputFolder::create(&foreign).unwrap_err().to_string();
        assert!(e.contains("refusing"), "{e}");
        fs::remove_dir_all(&base).unwrap();
    }
}
