//! What the generators share: a committed CSV read by column name, the numbers' formats of the
//! book's tables, and a Markdown table.

use std::path::Path;

/// A CSV file of `results/`, its rows read by column name.
pub struct Csv {
    /// The file, relative to the workspace (for messages).
    pub name: String,
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

/// One row of a [`Csv`].
#[derive(Clone, Copy)]
pub struct Row<'a> {
    csv: &'a Csv,
    fields: &'a [String],
}

impl Csv {
    /// Reads `results/<rel>` below `root`.
    pub fn read(root: &Path, rel: &str) -> Result<Csv, String> {
        let name = format!("results/{rel}");
        let mut r = csv::Reader::from_path(root.join(&name)).map_err(|e| format!("{name}: {e}"))?;
        let header = r
            .headers()
            .map_err(|e| format!("{name}: {e}"))?
            .iter()
            .map(str::to_owned)
            .collect();
        let rows = r
            .records()
            .map(|rec| {
                rec.map(|r| r.iter().map(str::to_owned).collect())
                    .map_err(|e| format!("{name}: {e}"))
            })
            .collect::<Result<_, _>>()?;
        Ok(Csv { name, header, rows })
    }

    /// The rows, in the file's order.
    pub fn rows(&self) -> impl Iterator<Item = Row<'_>> {
        self.rows.iter().map(move |f| Row {
            csv: self,
            fields: f,
        })
    }

    /// The rows whose columns equal the given values, at least one.
    pub fn select(&self, keys: &[(&str, &str)]) -> Result<Vec<Row<'_>>, String> {
        let rows: Vec<Row<'_>> = self
            .rows()
            .filter(|r| keys.iter().all(|(c, v)| r.get(c).is_ok_and(|x| same(x, v))))
            .collect();
        if rows.is_empty() {
            return Err(format!("{}: no row with {}", self.name, show_keys(keys)));
        }
        Ok(rows)
    }

    /// The one row whose columns equal the given values.
    pub fn one(&self, keys: &[(&str, &str)]) -> Result<Row<'_>, String> {
        match self.select(keys)?.as_slice() {
            [r] => Ok(*r),
            rows => Err(format!(
                "{}: {} rows with {}, expected one",
                self.name,
                rows.len(),
                show_keys(keys)
            )),
        }
    }
}

/// Equal as text, or as numbers where both read as numbers (`6.000000000000e0` is `6`).
fn same(field: &str, value: &str) -> bool {
    field == value
        || matches!((field.parse::<f64>(), value.parse::<f64>()), (Ok(a), Ok(b)) if a == b)
}

fn show_keys(keys: &[(&str, &str)]) -> String {
    keys.iter()
        .map(|(c, v)| format!("{c} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

impl Row<'_> {
    /// The field of column `col`.
    pub fn get(&self, col: &str) -> Result<&str, String> {
        let i = self
            .csv
            .header
            .iter()
            .position(|h| h == col)
            .ok_or_else(|| format!("{}: no column `{col}`", self.csv.name))?;
        Ok(self.fields.get(i).map_or("", String::as_str))
    }

    /// The field of column `col` as a number (an empty or unreadable field is an error).
    pub fn num(&self, col: &str) -> Result<f64, String> {
        let s = self.get(col)?;
        s.parse::<f64>().map_err(|_| {
            format!(
                "{}: column `{col}` holds `{s}`, not a number",
                self.csv.name
            )
        })
    }

    /// The field of column `col` as a number, `None` where it is empty.
    pub fn opt(&self, col: &str) -> Result<Option<f64>, String> {
        if self.get(col)?.is_empty() {
            Ok(None)
        } else {
            self.num(col).map(Some)
        }
    }
}

/// A minus sign as the book writes it (U+2212), for a formatted number.
fn minus(s: String) -> String {
    match s.strip_prefix('-') {
        Some(rest)
            if rest.chars().any(|c| c.is_ascii_digit() && c != '0') || rest.contains('e') =>
        {
            format!("−{rest}")
        }
        // `-0.000` prints as `0.000`.
        Some(rest) => rest.to_owned(),
        None => s,
    }
}

/// `x` with `d` decimals, minus as U+2212.
pub fn fixed(x: f64, d: usize) -> String {
    minus(format!("{x:.d$}"))
}

/// `x` with `d` decimals and its integer part grouped by thousands with spaces (`1 605.5`).
pub fn grouped(x: f64, d: usize) -> String {
    let s = fixed(x, d);
    let (sign, body) = match s.strip_prefix('−') {
        Some(b) => ("−", b),
        None => ("", s.as_str()),
    };
    let (int, frac) = body.split_once('.').map_or((body, ""), |(i, f)| (i, f));
    let mut out = String::new();
    for (i, c) in int.chars().enumerate() {
        if i > 0 && (int.len() - i) % 3 == 0 {
            out.push(' ');
        }
        out.push(c);
    }
    if !frac.is_empty() {
        out.push('.');
        out.push_str(frac);
    }
    format!("{sign}{out}")
}

/// `x` in scientific notation with `d` decimals (`6.7e-15`), minus as U+2212.
pub fn sci(x: f64, d: usize) -> String {
    minus(format!("{x:.d$e}"))
}

/// `mean ± std`, both with `d` decimals.
pub fn pm(mean: f64, std: f64, d: usize) -> String {
    format!("{} ± {}", fixed(mean, d), fixed(std, d))
}

/// `a–b` (en dash), or `a` alone where the two are equal.
pub fn range(a: String, b: String) -> String {
    if a == b { a } else { format!("{a}–{b}") }
}

/// A Markdown table: a header row, the separator `|---|…`, the rows; each line ends with a
/// newline.
pub struct Table {
    text: String,
    columns: usize,
}

impl Table {
    /// A table with these column titles.
    pub fn new<S: AsRef<str>>(header: &[S]) -> Table {
        let mut t = Table {
            text: String::new(),
            columns: header.len(),
        };
        t.line(header);
        t.text.push('|');
        t.text.push_str(&"---|".repeat(header.len()));
        t.text.push('\n');
        t
    }

    fn line<S: AsRef<str>>(&mut self, cells: &[S]) {
        self.text.push('|');
        for c in cells {
            self.text.push(' ');
            self.text.push_str(c.as_ref());
            self.text.push_str(" |");
        }
        self.text.push('\n');
    }

    /// Appends a row (as many cells as the header has columns).
    pub fn row<S: AsRef<str>>(&mut self, cells: &[S]) {
        assert_eq!(cells.len(), self.columns, "a row of the wrong width");
        self.line(cells);
    }

    /// The table's text.
    pub fn finish(self) -> String {
        self.text
    }
}

/// The Markdown name of a kinematics (`` `rbsm` ``).
pub fn code(s: &str) -> String {
    format!("`{s}`")
}

/// The mean and the sample standard deviation (n − 1) of the values.
pub fn mean_std(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = if xs.len() > 1 {
        xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (mean, var.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_as_the_readme_writes_them() {
        assert_eq!(fixed(-0.3512, 4), "−0.3512");
        assert_eq!(fixed(-0.00001, 3), "0.000");
        assert_eq!(sci(-5.9e-16, 1), "−5.9e-16");
        assert_eq!(grouped(1605.54, 1), "1 605.5");
        assert_eq!(grouped(40167.0, 0), "40 167");
        assert_eq!(grouped(948.0, 1), "948.0");
        assert_eq!(grouped(-1234.0, 0), "−1 234");
        assert_eq!(range("1".into(), "1".into()), "1");
        let mut t = Table::new(&["a", "b"]);
        t.row(&["1", "2"]);
        assert_eq!(t.finish(), "| a | b |\n|---|---|\n| 1 | 2 |\n");
    }
}
