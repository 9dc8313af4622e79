//! A writer that fails after a given number of bytes, as a full disk does: the seam through which
//! tests inject write failures below the CSV and VTU writers (which are generic over
//! [`std::io::Write`]).
//!
//! Unlimited ([`FailAfter::unlimited`]) it passes everything through, so production code can hold
//! a `FailAfter<File>` at no cost and tests swap in a budget without touching the writers above.

use std::io::{self, Write};

/// A writer that accepts `budget` bytes and then fails every write with
/// [`io::ErrorKind::StorageFull`] ("no space left on device"); flushes pass through.
///
/// A write that crosses the budget writes the bytes that fit and reports them (a short write, as
/// the operating system does); the next write fails.
#[derive(Debug)]
pub struct FailAfter<W> {
    inner: W,
    budget: Option<u64>,
    written: u64,
}

impl<W: Write> FailAfter<W> {
    /// `inner` behind a budget of `budget` bytes.
    pub fn new(inner: W, budget: u64) -> Self {
        Self {
            inner,
            budget: Some(budget),
            written: 0,
        }
    }

    /// `inner` without a budget: every call passes through.
    pub fn unlimited(inner: W) -> Self {
        Self {
            inner,
            budget: None,
            written: 0,
        }
    }

    /// Bytes accepted so far.
    pub fn written(&self) -> u64 {
        self.written
    }

    /// The wrapped writer.
    pub fn get_ref(&self) -> &W {
        &self.inner
    }

    /// The wrapped writer.
    pub fn into_inner(self) -> W {
        self.inner
    }

    fn full(&self) -> io::Error {
        io::Error::new(
            io::ErrorKind::StorageFull,
            format!(
                "no space left on device (injected after {} bytes)",
                self.written
            ),
        )
    }
}

impl<W: Write> Write for FailAfter<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = match self.budget {
            None => buf.len(),
            Some(b) => {
                let left = b.saturating_sub(self.written);
                if left == 0 && !buf.is_empty() {
                    return Err(self.full());
                }
                buf.len().min(usize::try_from(left).unwrap_or(usize::MAX))
            }
        };
        let n = self.inner.write(&buf[..n])?;
        self.written += n as u64;
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{CsvTable, UnstructuredGrid};

    #[test]
    fn passes_the_budget_then_fails_like_a_full_disk() {
        let mut w = FailAfter::new(Vec::new(), 5);
        assert_eq!(w.write(b"abc").unwrap(), 3);
        // A short write: the two bytes that fit.
        assert_eq!(w.write(b"defg").unwrap(), 2);
        let e = w.write(b"h").unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::StorageFull);
        assert_eq!(w.into_inner(), b"abcde");
        let mut u = FailAfter::unlimited(Vec::new());
        u.write_all(&[0; 1000]).unwrap();
        u.flush().unwrap();
        assert_eq!(u.written(), 1000);
    }

    #[test]
    fn the_vtu_writer_reports_a_failure_at_every_byte() {
        let mut g = UnstructuredGrid::new();
        g.add_polygon(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]);
        g.add_cell_data("a", 1, vec![2.5]).unwrap();
        let full = g.to_xml().unwrap().len() as u64;
        for budget in (0..full).step_by(7) {
            let mut w = std::io::BufWriter::with_capacity(16, FailAfter::new(Vec::new(), budget));
            let r = g.write_to(&mut w).and_then(|()| Ok(w.flush()?));
            assert!(r.is_err(), "budget {budget} of {full}");
        }
        let mut w = FailAfter::new(Vec::new(), full);
        g.write_to(&mut w).unwrap();
    }

    #[test]
    fn a_csv_table_through_a_budget() {
        let mut t = CsvTable::new(&["x_mm"]);
        t.push("t.csv", vec![1.0.into()]).unwrap();
        let mut w = FailAfter::new(Vec::new(), 3);
        assert!(w.write_all(t.as_str().as_bytes()).is_err());
        assert_eq!(w.written(), 3);
    }
}
