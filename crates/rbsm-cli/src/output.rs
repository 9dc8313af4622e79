//! The output folder, written atomically, and CSV files streamed into it.
//!
//! Everything is written into a temporary folder beside the target (`.NAME.rbsm-PID.tmp`) and
//! renamed onto the target only when every file is complete, so a failed or interrupted run
//! leaves no partial output folder (only, after a hard kill, a hidden temporary one). An existing
//! target is replaced only if it is empty or holds a `summary.json` (an earlier rbsm output);
//! anything else is refused, so a mistyped `--out` never deletes a user's folder.
//!
//! Large tables (`cells.csv`, `contact_points.csv` with millions of rows) are streamed: rows
//! are formatted in parallel, a chunk at a time, by [`rbsm_io::CsvTable`] (the `csv` crate's
//! writer: every float is `{:.12e}`, NaN is refused, quoting is the crate's) and appended to the
//! file in order.

use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard, PoisonError};

use rayon::prelude::*;
use rbsm_io::{CsvTable, FailAfter, Field, UnstructuredGrid};

use crate::error::CliError;

/// A file of the output folder: a [`File`] behind a [`FailAfter`] budget, unlimited except
/// where a test injects a [`WriteFault`].
pub type OutputFile = FailAfter<File>;

/// A write failure injected for tests: the file `file` of the output folder fails like a full
/// disk after `after_bytes` bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WriteFault {
    /// File name inside the output folder (`cells.csv`, `fe-rbsm.cps.vtu`, …).
    pub file: String,
    /// Bytes accepted before the failure.
    pub after_bytes: u64,
}

/// The temporary folders of this process that a signal must remove (see
/// [`remove_live_folders`]). The lock also orders the signal handler against the creation of
/// files in those folders and against [`OutputFolder::commit`]'s renames: once the handler holds
/// it, nothing new appears in a folder it removes, and a committed folder is no longer listed.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn live() -> MutexGuard<'static, Vec<PathBuf>> {
    // The list stays consistent whatever panicked while holding the lock (push and retain only).
    LIVE.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Removes every temporary folder of this process (for the handler of SIGINT and SIGTERM, which
/// then exits) and returns them. The lock is kept until the process ends, so no commit
/// or new file can follow.
pub fn remove_live_folders() -> Vec<PathBuf> {
    let guard = live();
    let folders = guard.clone();
    for f in &folders {
        // A writer thread may still be appending to an open file (harmless: it is unlinked);
        // retry in case the folder was being filled while it was listed.
        for _ in 0..10 {
            if fs::remove_dir_all(f).is_ok() || !f.exists() {
                break;
            }
        }
    }
    std::mem::forget(guard);
    folders
}

/// The temporary folder of a run into `target` by process `pid`.
fn temporary_name(name: &str, pid: u32) -> String {
    format!(".{name}.rbsm-{pid}.tmp")
}

/// Whether process `pid` is known to have ended: on Linux, `/proc/<pid>` is gone. Where there is
/// no `/proc`, no process is known to have ended, so nothing is removed.
fn process_ended(pid: u32) -> bool {
    Path::new("/proc/self").exists() && !Path::new("/proc").join(pid.to_string()).exists()
}

/// Removes the temporary folders (`.NAME.rbsm-PID.tmp`) of earlier runs into `target` whose
/// process no longer exists, and says so on stderr. An `.old` folder (an earlier output set
/// aside by a commit that was killed between its two renames) is put back if the target is
/// missing, removed otherwise. Folders of running processes are left alone.
fn remove_stale(parent: &Path, name: &str, target: &Path) {
    let Ok(entries) = fs::read_dir(parent) else {
        return;
    };
    let prefix = format!(".{name}.rbsm-");
    let mut stale: Vec<(PathBuf, u32, bool)> = entries
        .filter_map(Result::ok)
        .filter_map(|e| {
            let file = e.file_name().to_string_lossy().into_owned();
            let rest = file.strip_prefix(&prefix)?;
            let (pid, old) = match (rest.strip_suffix(".tmp"), rest.strip_suffix(".old")) {
                (Some(p), _) => (p, false),
                (_, Some(p)) => (p, true),
                _ => return None,
            };
            let pid: u32 = pid.parse().ok()?;
            (pid != std::process::id() && process_ended(pid)).then(|| (e.path(), pid, old))
        })
        .collect();
    stale.sort();
    for (path, pid, old) in stale {
        if old && !target.exists() && fs::rename(&path, target).is_ok() {
            eprintln!(
                "rbsm: restored `{}` from `{}`, set aside by an earlier run (process {pid}) that no longer exists",
                target.display(),
                path.display()
            );
            continue;
        }
        match fs::remove_dir_all(&path) {
            Ok(()) => eprintln!(
                "rbsm: removed `{}`, the temporary folder of an earlier run (process {pid}) that no longer exists",
                path.display()
            ),
            Err(e) => eprintln!(
                "rbsm: cannot remove `{}`, the temporary folder of an earlier run (process {pid}): {e}",
                path.display()
            ),
        }
    }
}

/// Why `target` may not be replaced by an output folder, if it may not.
fn refusal(target: &Path) -> Result<(), CliError> {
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
    Ok(())
}

/// A temporary folder that becomes the output folder on [`OutputFolder::commit`]; dropped
/// without a commit, it is removed.
#[derive(Debug)]
pub struct OutputFolder {
    target: PathBuf,
    tmp: PathBuf,
    committed: bool,
    fault: Option<WriteFault>,
}

impl OutputFolder {
    /// Checks the target and creates the temporary folder beside it (creating missing parents),
    /// after removing stale temporary folders of earlier runs into the same target.
    ///
    /// # Errors
    /// [`CliError::Output`]: the target is a file, a non-empty folder that is not an rbsm
    /// output, or its parent cannot be created or written.
    pub fn create(target: &Path) -> Result<Self, CliError> {
        Self::create_with_fault(target, None)
    }

    /// As [`OutputFolder::create`], with a write failure injected into one of its files.
    ///
    /// # Errors
    /// As [`OutputFolder::create`].
    pub fn create_with_fault(target: &Path, fault: Option<WriteFault>) -> Result<Self, CliError> {
        let name = target
            .file_name()
            .ok_or_else(|| CliError::output(target, "give a folder name, not `.`, `..` or `/`"))?
            .to_string_lossy()
            .into_owned();
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        remove_stale(&parent, &name, target);
        refusal(target)?;
        fs::create_dir_all(&parent).map_err(|e| {
            CliError::output(
                target,
                format!("its parent `{}` cannot be created: {e}", parent.display()),
            )
        })?;
        let tmp = parent.join(temporary_name(&name, std::process::id()));
        if tmp.exists() {
            fs::remove_dir_all(&tmp).map_err(|e| CliError::output(&tmp, e))?;
        }
        let mut live = live();
        fs::create_dir(&tmp).map_err(|e| {
            CliError::output(
                target,
                format!("cannot create a folder in `{}`: {e}", parent.display()),
            )
        })?;
        live.push(tmp.clone());
        Ok(Self {
            target: target.to_path_buf(),
            tmp,
            committed: false,
            fault,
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

    /// The error for a failed write of file `name`: it names the file where it would have been
    /// (the temporary folder is removed when the run fails).
    pub fn write_error(&self, name: &str, source: std::io::Error) -> CliError {
        CliError::WriteFile {
            file: self.target.join(name),
            source,
        }
    }

    /// Creates the file `name` in the (temporary) folder.
    ///
    /// # Errors
    /// [`CliError::WriteFile`] naming the file.
    pub fn create_file(&self, name: &str) -> Result<OutputFile, CliError> {
        // Under the lock: a signal handler removing the folder sees no file appear behind it.
        let live = live();
        if !live.contains(&self.tmp) {
            return Err(self.write_error(name, std::io::ErrorKind::NotFound.into()));
        }
        let f = File::create(self.file(name)).map_err(|e| self.write_error(name, e))?;
        drop(live);
        Ok(match &self.fault {
            Some(fault) if fault.file == name => FailAfter::new(f, fault.after_bytes),
            _ => FailAfter::unlimited(f),
        })
    }

    /// Writes the file `name` in one go.
    ///
    /// # Errors
    /// [`CliError::WriteFile`] naming the file.
    pub fn write_file(&self, name: &str, bytes: &[u8]) -> Result<(), CliError> {
        let mut f = self.create_file(name)?;
        f.write_all(bytes)
            .and_then(|()| f.flush())
            .and_then(|()| f.get_ref().sync_all())
            .map_err(|e| self.write_error(name, e))
    }

    /// A CSV file `name` streamed into the folder.
    ///
    /// # Errors
    /// [`CliError::WriteFile`] naming the file.
    pub fn csv(&self, name: &str, header: &[&str]) -> Result<CsvStream, CliError> {
        CsvStream::create(self.create_file(name)?, self.target.join(name), header)
    }

    /// Writes the VTU grid `g` as the file `name`, buffered, and syncs it to disk.
    ///
    /// # Errors
    /// [`CliError::WriteFile`] naming the file; a grid that cannot be written, as its error.
    pub fn write_grid(&self, g: &UnstructuredGrid, name: &str) -> Result<(), CliError> {
        let f = self.create_file(name)?;
        let mut w = BufWriter::with_capacity(1 << 20, f);
        g.write_to(&mut w).map_err(|e| match e {
            rbsm_io::VtuError::Stream(source) => self.write_error(name, source),
            e => e.into(),
        })?;
        let f = w
            .into_inner()
            .map_err(|e| self.write_error(name, e.into_error()))?;
        f.get_ref()
            .sync_all()
            .map_err(|e| self.write_error(name, e))?;
        Ok(())
    }

    /// Renames the temporary folder onto the target (replacing an earlier output).
    ///
    /// # Errors
    /// [`CliError::Output`] if the target became something other than an earlier output during
    /// the run or a rename fails; the earlier output is restored if the final rename fails.
    pub fn commit(mut self) -> Result<PathBuf, CliError> {
        let old = self.tmp.with_extension("old");
        let mut guard = live();
        refusal(&self.target)?;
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
        guard.retain(|p| p != &self.tmp);
        if had_old {
            // The earlier output, now set aside: a signal while it is removed removes the rest.
            guard.push(old.clone());
            drop(guard);
            let removed = fs::remove_dir_all(&old).map_err(|e| CliError::output(&old, e));
            live().retain(|p| p != &old);
            removed?;
        }
        Ok(self.target.clone())
    }
}

impl Drop for OutputFolder {
    fn drop(&mut self) {
        if !self.committed {
            let mut live = live();
            let _ = fs::remove_dir_all(&self.tmp);
            live.retain(|p| p != &self.tmp);
        }
    }
}

/// Rows per formatting chunk.
const CHUNK: usize = 8192;

/// A CSV file written row chunk by row chunk.
#[derive(Debug)]
pub struct CsvStream {
    w: BufWriter<OutputFile>,
    header: Vec<String>,
    path: PathBuf,
    name: String,
    rows: usize,
}

impl CsvStream {
    /// Writes the header to `file`; `path` names it in errors.
    ///
    /// # Errors
    /// [`CliError::WriteFile`].
    pub fn create(file: OutputFile, path: PathBuf, header: &[&str]) -> Result<Self, CliError> {
        let mut s = Self {
            w: BufWriter::with_capacity(1 << 20, file),
            header: header.iter().map(|h| (*h).to_owned()).collect(),
            name: path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            path,
            rows: 0,
        };
        let t = CsvTable::new(&s.header);
        s.w.write_all(t.as_str().as_bytes())
            .map_err(|e| s.error(e))?;
        Ok(s)
    }

    fn error(&self, source: std::io::Error) -> CliError {
        CliError::WriteFile {
            file: self.path.clone(),
            source,
        }
    }

    /// Appends rows `0..n`, `row(i)` giving row `i`; rows are formatted in parallel and written
    /// in order.
    ///
    /// # Errors
    /// [`CliError::Io`] for a row of the wrong length or a non-finite float,
    /// [`CliError::WriteFile`] for a failed write.
    pub fn write_rows<F>(&mut self, n: usize, row: F) -> Result<(), CliError>
    where
        F: Fn(usize) -> Vec<Field> + Sync,
    {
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
                    .write_all(t.rows_bytes())
                    .map_err(|e| self.error(e))?;
            }
            start = end;
        }
        self.rows += n;
        Ok(())
    }

    /// Flushes and closes the file; returns the number of data rows.
    ///
    /// # Errors
    /// [`CliError::WriteFile`].
    pub fn finish(self) -> Result<usize, CliError> {
        let path = self.path;
        let error = |source| CliError::WriteFile {
            file: path.clone(),
            source,
        };
        let f = self.w.into_inner().map_err(|e| error(e.into_error()))?;
        f.get_ref().sync_all().map_err(error)?;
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
        let f = FailAfter::unlimited(File::create(&p).unwrap());
        let mut s = CsvStream::create(f, p.clone(), &["k", "x_mm"]).unwrap();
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

    /// A pid above Linux's largest (`pid_max` is at most 2^22): never a running process.
    const DEAD_PID: u32 = 4_000_000_000;

    #[test]
    fn stale_temporary_folders_of_ended_runs_are_removed_live_ones_kept() {
        let base = std::env::temp_dir().join(format!("rbsm-cli-stale-{}", std::process::id()));
        let _ = fs::remove_dir_all(&base);
        fs::create_dir_all(&base).unwrap();
        let target = base.join("out");
        let dead = base.join(temporary_name("out", DEAD_PID));
        fs::create_dir_all(&dead).unwrap();
        fs::write(dead.join("cells.csv"), "half").unwrap();
        // Process 1 always runs: its folder (however unlikely) is not ours to remove.
        let running = base.join(temporary_name("out", 1));
        fs::create_dir_all(&running).unwrap();
        // Another target's folder is left alone.
        let other = base.join(temporary_name("other", DEAD_PID));
        fs::create_dir_all(&other).unwrap();
        let f = OutputFolder::create(&target).unwrap();
        assert!(!dead.exists());
        assert_eq!(
            running.exists(),
            Path::new("/proc/1").exists() || !cfg!(target_os = "linux")
        );
        assert!(other.exists());
        drop(f);
        // An earlier output set aside by a commit killed between its renames is put back.
        fs::remove_dir_all(&running).unwrap();
        let old = base
            .join(temporary_name("out", DEAD_PID))
            .with_extension("old");
        fs::create_dir_all(&old).unwrap();
        fs::write(old.join("summary.json"), "{\"earlier\": 1}").unwrap();
        let f = OutputFolder::create(&target).unwrap();
        assert!(!old.exists());
        assert!(
            fs::read_to_string(target.join("summary.json"))
                .unwrap()
                .contains("earlier")
        );
        drop(f);
        fs::remove_dir_all(&base).unwrap();
    }

    #[test]
    fn a_target_that_became_a_file_is_not_replaced() {
        let base = std::env::temp_dir().join(format!("rbsm-cli-became-{}", std::process::id()));
        let _ = fs::remove_dir_all(&base);
        fs::create_dir_all(&base).unwrap();
        let target = base.join("out");
        let f = OutputFolder::create(&target).unwrap();
        f.write_file("summary.json", b"{}").unwrap();
        fs::write(&target, "a user's file").unwrap();
        let e = f.commit().unwrap_err().to_string();
        assert!(e.contains("not a folder"), "{e}");
        assert_eq!(fs::read_to_string(&target).unwrap(), "a user's file");
        assert_eq!(
            fs::read_dir(&base).unwrap().count(),
            1,
            "the temporary folder is gone"
        );
        fs::remove_dir_all(&base).unwrap();
    }

    #[test]
    fn an_injected_fault_names_the_file_and_leaves_no_trace() {
        let base = std::env::temp_dir().join(format!("rbsm-cli-fault-{}", std::process::id()));
        let _ = fs::remove_dir_all(&base);
        fs::create_dir_all(&base).unwrap();
        let target = base.join("out");
        let fault = WriteFault {
            file: "t.csv".into(),
            after_bytes: 10,
        };
        let f = OutputFolder::create_with_fault(&target, Some(fault)).unwrap();
        let mut s = f.csv("t.csv", &["k", "x_mm"]).unwrap();
        let e = s
            .write_rows(100, |i| vec![Field::from(i), Field::from(1.0)])
            .and_then(|()| s.finish().map(|_| ()))
            .unwrap_err();
        match &e {
            CliError::WriteFile { file, source } => {
                assert_eq!(file, &target.join("t.csv"));
                assert_eq!(source.kind(), std::io::ErrorKind::StorageFull);
            }
            other => panic!("{other:?}"),
        }
        f.write_file("u.csv", b"fine").unwrap();
        drop(f);
        assert_eq!(fs::read_dir(&base).unwrap().count(), 0);
        fs::remove_dir_all(&base).unwrap();
    }
}
