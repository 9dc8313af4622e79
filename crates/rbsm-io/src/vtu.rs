//! A small VTU writer (VTK XML `UnstructuredGrid`, ASCII) and a reader for the files it writes.
//!
//! ParaView and VisIt open the files directly. One [`UnstructuredGrid`] is one piece: points
//! (3D, $z = 0$ for our 2D models), cells given by their point indices (polygons for Voronoi
//! cells, vertices for contact points) and named `Float64` arrays attached to the points
//! (`PointData`) or the cells (`CellData`). Floats are written as `{:.12e}`, like every rbsm
//! output ([`crate::fmt_f64`]), and NaN or infinite values are refused.
//!
//! [`UnstructuredGrid::parse`] reads back what [`UnstructuredGrid::write_to`] writes (ASCII
//! `DataArray`s in one `Piece`); it is meant for tests and for scripts that post-process our
//! files, not as a general VTK reader.

use std::io::Write;
use std::path::Path;

use thiserror::Error;

use crate::{IoError, fmt_f64, write_atomic};

/// VTK cell type of a single point.
pub const VTK_VERTEX: u8 = 1;
/// VTK cell type of a polygon (any number of vertices, in order).
pub const VTK_POLYGON: u8 = 7;

/// Errors of the VTU writer and reader.
#[non_exhaustive]
#[derive(Debug, Error)]
pub enum VtuError {
    /// A data array has the wrong number of values for the points or cells it belongs to.
    #[error("data array `{name}` has {got} values; {want} expected ({components} per {per})")]
    Length {
        /// Array name.
        name: String,
        /// Values given.
        got: usize,
        /// Values expected.
        want: usize,
        /// Components per entry.
        components: usize,
        /// `point` or `cell`.
        per: &'static str,
    },
    /// A value to be written is NaN or infinite.
    #[error("VTU array `{name}`, value {index}: {value} is not finite")]
    NonFinite {
        /// Array name (`Points` for coordinates).
        name: String,
        /// Index of the value in the array.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A cell refers to a point that does not exist, or has no points.
    #[error("cell {cell} is invalid: {why}")]
    BadCell {
        /// Cell index.
        cell: usize,
        /// Why.
        why: String,
    },
    /// Writing failed.
    #[error(transparent)]
    Io(#[from] IoError),
    /// Writing to a stream failed.
    #[error("cannot write VTU data: {0}")]
    Stream(#[from] std::io::Error),
    /// A file being read is not what [`UnstructuredGrid::write_to`] writes.
    #[error("not a VTU file of the expected form: {0}")]
    Parse(String),
}

/// A named array of `components` values per point or per cell.
#[derive(Debug, Clone, PartialEq)]
pub struct DataArray {
    /// Its name (as ParaView shows it; give units, e.g. `sigma_xx_mpa`).
    pub name: String,
    /// Values per point or cell (1 for a scalar, 3 for a vector).
    pub components: usize,
    /// The values, entry by entry.
    pub values: Vec<f64>,
}

/// One piece of an unstructured grid: points, cells and their data.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct UnstructuredGrid {
    /// Point coordinates (mm).
    pub points: Vec<[f64; 3]>,
    /// The point indices of all cells, one after the other.
    pub connectivity: Vec<u64>,
    /// The end of each cell in `connectivity`.
    pub offsets: Vec<u64>,
    /// VTK cell types ([`VTK_POLYGON`], [`VTK_VERTEX`], …).
    pub types: Vec<u8>,
    /// Arrays with one entry per point.
    pub point_data: Vec<DataArray>,
    /// Arrays with one entry per cell.
    pub cell_data: Vec<DataArray>,
}

impl UnstructuredGrid {
    /// An empty grid.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of points.
    pub fn point_count(&self) -> usize {
        self.points.len()
    }

    /// Number of cells.
    pub fn cell_count(&self) -> usize {
        self.types.len()
    }

    /// The point indices of cell `k`.
    ///
    /// # Panics
    /// If `k` is not a cell.
    pub fn cell_points(&self, k: usize) -> &[u64] {
        let start = if k == 0 { 0 } else { self.offsets[k - 1] };
        &self.connectivity[start as usize..self.offsets[k] as usize]
    }

    /// Adds a cell of type `cell_type` on new points at `vertices` (in the plane, $z = 0$).
    pub fn add_cell_with_points(&mut self, cell_type: u8, vertices: &[[f64; 2]]) {
        let first = self.points.len() as u64;
        self.points
            .extend(vertices.iter().map(|&[x, y]| [x, y, 0.0]));
        self.connectivity
            .extend(first..first + vertices.len() as u64);
        self.offsets.push(self.connectivity.len() as u64);
        self.types.push(cell_type);
    }

    /// Adds a polygon on new points at its vertices, in order.
    pub fn add_polygon(&mut self, vertices: &[[f64; 2]]) {
        self.add_cell_with_points(VTK_POLYGON, vertices);
    }

    /// Adds a vertex cell on a new point.
    pub fn add_vertex(&mut self, point: [f64; 2]) {
        self.add_cell_with_points(VTK_VERTEX, &[point]);
    }

    /// Attaches an array with `components` values per point.
    ///
    /// # Errors
    /// [`VtuError::Length`] unless `values.len() == components · point_count()`.
    pub fn add_point_data(
        &mut self,
        name: &str,
        components: usize,
        values: Vec<f64>,
    ) -> Result<(), VtuError> {
        let array = checked_array(name, components, values, self.point_count(), "point")?;
        self.point_data.push(array);
        Ok(())
    }

    /// Attaches an array with `components` values per cell.
    ///
    /// # Errors
    /// [`VtuError::Length`] unless `values.len() == components · cell_count()`.
    pub fn add_cell_data(
        &mut self,
        name: &str,
        components: usize,
        values: Vec<f64>,
    ) -> Result<(), VtuError> {
        let array = checked_array(name, components, values, self.cell_count(), "cell")?;
        self.cell_data.push(array);
        Ok(())
    }

    /// The point array of this name.
    pub fn point_array(&self, name: &str) -> Option<&DataArray> {
        self.point_data.iter().find(|a| a.name == name)
    }

    /// The cell array of this name.
    pub fn cell_array(&self, name: &str) -> Option<&DataArray> {
        self.cell_data.iter().find(|a| a.name == name)
    }

    /// Checks cells and values before anything is written.
    fn validate(&self) -> Result<(), VtuError> {
        if self.offsets.len() != self.types.len() {
            return Err(VtuError::BadCell {
                cell: self.offsets.len().min(self.types.len()),
                why: format!(
                    "{} offsets but {} types",
                    self.offsets.len(),
                    self.types.len()
                ),
            });
        }
        let mut start = 0u64;
        for (k, &end) in self.offsets.iter().enumerate() {
            if end <= start || end as usize > self.connectivity.len() {
                return Err(VtuError::BadCell {
                    cell: k,
                    why: format!("offset {end} after {start}"),
                });
            }
            start = end;
        }
        if let Some(&p) = self
            .connectivity
            .iter()
            .find(|&&p| p as usize >= self.points.len())
        {
            return Err(VtuError::BadCell {
                cell: self.offsets.iter().position(|&e| e > p).unwrap_or(0),
                why: format!("point {p} does not exist ({} points)", self.points.len()),
            });
        }
        check_finite("Points", self.points.iter().flatten())?;
        for a in self.point_data.iter().chain(&self.cell_data) {
            check_finite(&a.name, a.values.iter())?;
        }
        Ok(())
    }

    /// Writes the grid as VTU XML (ASCII) to a stream.
    ///
    /// # Errors
    /// [`VtuError::NonFinite`], [`VtuError::BadCell`] (checked before anything is written),
    /// [`VtuError::Stream`].
    pub fn write_to<W: Write>(&self, w: &mut W) -> Result<(), VtuError> {
        self.validate()?;
        writeln!(w, "<?xml version=\"1.0\"?>")?;
        writeln!(
            w,
            "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
        )?;
        writeln!(w, "  <UnstructuredGrid>")?;
        writeln!(
            w,
            "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
            self.point_count(),
            self.cell_count()
        )?;
        for (section, arrays) in [
            ("PointData", &self.point_data),
            ("CellData", &self.cell_data),
        ] {
            writeln!(w, "      <{section}>")?;
            for a in arrays {
                write_floats(w, Some(&a.name), a.components, a.values.iter().copied())?;
            }
            writeln!(w, "      </{section}>")?;
        }
        writeln!(w, "      <Points>")?;
        write_floats(w, None, 3, self.points.iter().flatten().copied())?;
        writeln!(w, "      </Points>")?;
        writeln!(w, "      <Cells>")?;
        write_ints(
            w,
            "Int64",
            "connectivity",
            self.connectivity.iter().copied(),
        )?;
        write_ints(w, "Int64", "offsets", self.offsets.iter().copied())?;
        write_ints(
            w,
            "UInt8",
            "types",
            self.types.iter().map(|&t| u64::from(t)),
        )?;
        writeln!(w, "      </Cells>")?;
        writeln!(w, "    </Piece>")?;
        writeln!(w, "  </UnstructuredGrid>")?;
        writeln!(w, "</VTKFile>")?;
        Ok(())
    }

    /// The VTU XML text.
    ///
    /// # Errors
    /// As [`UnstructuredGrid::write_to`].
    pub fn to_xml(&self) -> Result<String, VtuError> {
        let mut bytes = Vec::new();
        self.write_to(&mut bytes)?;
        // Everything written is ASCII or a valid UTF-8 name.
        Ok(String::from_utf8(bytes).expect("the writer produces UTF-8"))
    }

    /// Writes the grid to `path` atomically ([`write_atomic`]).
    ///
    /// # Errors
    /// As [`UnstructuredGrid::write_to`], and [`VtuError::Io`].
    pub fn write(&self, path: &Path) -> Result<(), VtuError> {
        let mut bytes = Vec::new();
        self.write_to(&mut bytes)?;
        write_atomic(path, &bytes)?;
        Ok(())
    }

    /// Reads a grid written by [`UnstructuredGrid::write_to`].
    ///
    /// # Errors
    /// [`VtuError::Parse`] naming what is missing or malformed.
    pub fn parse(text: &str) -> Result<Self, VtuError> {
        let bad = |what: String| VtuError::Parse(what);
        let piece = find_tag(text, 0, "Piece").ok_or_else(|| bad("no <Piece>".into()))?;
        let n_points: usize = attribute(piece.attrs, "NumberOfPoints")
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| bad("<Piece> without NumberOfPoints".into()))?;
        let n_cells: usize = attribute(piece.attrs, "NumberOfCells")
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| bad("<Piece> without NumberOfCells".into()))?;
        let mut grid = UnstructuredGrid::new();
        let mut section = "";
        let mut pos = piece.end;
        while let Some(open) = text[pos..].find('<').map(|k| pos + k) {
            let close = text[open..]
                .find('>')
                .map(|k| open + k)
                .ok_or_else(|| bad(format!("unclosed tag at byte {open}")))?;
            let tag = &text[open + 1..close];
            pos = close + 1;
            let name = tag
                .trim_start_matches('/')
                .split_whitespace()
                .next()
                .unwrap_or("");
            match name {
                "PointData" | "CellData" | "Points" | "Cells" if !tag.starts_with('/') => {
                    section = match name {
                        "PointData" => "PointData",
                        "CellData" => "CellData",
                        "Points" => "Points",
                        _ => "Cells",
                    };
                }
                "DataArray" if !tag.starts_with('/') => {
                    let end = text[pos..]
                        .find("</DataArray>")
                        .map(|k| pos + k)
                        .ok_or_else(|| bad("unclosed <DataArray>".into()))?;
                    let body = &text[pos..end];
                    pos = end + "</DataArray>".len();
                    let array_name = attribute(tag, "Name").map(unescape).unwrap_or_default();
                    let components: usize = attribute(tag, "NumberOfComponents")
                        .map_or(Ok(1), |v| v.parse())
                        .map_err(|_| bad(format!("bad NumberOfComponents in `{array_name}`")))?;
                    match section {
                        "PointData" | "CellData" | "Points" => {
                            let values = body
                                .split_ascii_whitespace()
                                .map(|v| v.parse::<f64>())
                                .collect::<Result<Vec<f64>, _>>()
                                .map_err(|e| bad(format!("array `{array_name}`: {e}")))?;
                            match section {
                                "Points" => {
                                    if components != 3 || values.len() != 3 * n_points {
                                        return Err(bad(format!(
                                            "{} coordinates for {n_points} points",
                                            values.len()
                                        )));
                                    }
                                    grid.points =
                                        values.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
                                }
                                "PointData" => grid.point_data.push(DataArray {
                                    name: array_name,
                                    components,
                                    values,
                                }),
                                _ => grid.cell_data.push(DataArray {
                                    name: array_name,
                                    components,
                                    values,
                                }),
                            }
                        }
                        "Cells" => {
                            let ints = body
                                .split_ascii_whitespace()
                                .map(|v| v.parse::<u64>())
                                .collect::<Result<Vec<u64>, _>>()
                                .map_err(|e| bad(format!("array `{array_name}`: {e}")))?;
                            match array_name.as_str() {
                                "connectivity" => grid.connectivity = ints,
                                "offsets" => grid.offsets = ints,
                                "types" => {
                                    grid.types = ints
                                        .into_iter()
                                        .map(|t| u8::try_from(t).map_err(|e| bad(e.to_string())))
                                        .collect::<Result<_, _>>()?
                                }
                                other => return Err(bad(format!("unknown cell array `{other}`"))),
                            }
                        }
                        _ => return Err(bad("<DataArray> outside a section".into())),
                    }
                }
                "Piece" if tag.starts_with('/') => break,
                _ => {}
            }
        }
        if grid.points.len() != n_points || grid.types.len() != n_cells {
            return Err(bad(format!(
                "{} points and {} cells read; the piece declares {n_points} and {n_cells}",
                grid.points.len(),
                grid.types.len()
            )));
        }
        for a in &grid.point_data {
            if a.values.len() != a.components * n_points {
                return Err(bad(format!(
                    "point array `{}` has the wrong length",
                    a.name
                )));
            }
        }
        for a in &grid.cell_data {
            if a.values.len() != a.components * n_cells {
                return Err(bad(format!("cell array `{}` has the wrong length", a.name)));
            }
        }
        grid.validate()?;
        Ok(grid)
    }
}

fn checked_array(
    name: &str,
    components: usize,
    values: Vec<f64>,
    entries: usize,
    per: &'static str,
) -> Result<DataArray, VtuError> {
    if components == 0 || values.len() != components * entries {
        return Err(VtuError::Length {
            name: name.to_owned(),
            got: values.len(),
            want: components * entries,
            components,
            per,
        });
    }
    Ok(DataArray {
        name: name.to_owned(),
        components,
        values,
    })
}

fn check_finite<'a>(name: &str, values: impl Iterator<Item = &'a f64>) -> Result<(), VtuError> {
    for (index, &value) in values.enumerate() {
        if !value.is_finite() {
            return Err(VtuError::NonFinite {
                name: name.to_owned(),
                index,
                value,
            });
        }
    }
    Ok(())
}

/// Values per line of a data array: keeps lines short for text editors and diff tools.
const PER_LINE: usize = 6;

fn write_floats<W: Write>(
    w: &mut W,
    name: Option<&str>,
    components: usize,
    values: impl Iterator<Item = f64>,
) -> std::io::Result<()> {
    match name {
        Some(n) => writeln!(
            w,
            "        <DataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"{components}\" format=\"ascii\">",
            escape(n)
        )?,
        None => writeln!(
            w,
            "        <DataArray type=\"Float64\" NumberOfComponents=\"{components}\" format=\"ascii\">"
        )?,
    }
    write_values(w, values.map(fmt_f64))?;
    writeln!(w, "        </DataArray>")
}

fn write_ints<W: Write>(
    w: &mut W,
    ty: &str,
    name: &str,
    values: impl Iterator<Item = u64>,
) -> std::io::Result<()> {
    writeln!(
        w,
        "        <DataArray type=\"{ty}\" Name=\"{name}\" format=\"ascii\">"
    )?;
    write_values(w, values.map(|v| v.to_string()))?;
    writeln!(w, "        </DataArray>")
}

fn write_values<W: Write>(w: &mut W, values: impl Iterator<Item = String>) -> std::io::Result<()> {
    let mut in_line = 0;
    for v in values {
        if in_line == 0 {
            w.write_all(b"          ")?;
        } else {
            w.write_all(b" ")?;
        }
        w.write_all(v.as_bytes())?;
        in_line += 1;
        if in_line == PER_LINE {
            w.write_all(b"\n")?;
            in_line = 0;
        }
    }
    if in_line > 0 {
        w.write_all(b"\n")?;
    }
    Ok(())
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn unescape(s: &str) -> String {
    s.replace("&quot;", "\"")
        .replace("&gt;", ">")
        .replace("&lt;", "<")
        .replace("&amp;", "&")
}

struct Tag<'a> {
    attrs: &'a str,
    end: usize,
}

/// The first opening tag `<name ...>` at or after `from`.
fn find_tag<'a>(text: &'a str, from: usize, name: &str) -> Option<Tag<'a>> {
    let pat = format!("<{name} ");
    let start = text[from..].find(&pat)? + from;
    let end = text[start..].find('>')? + start;
    Some(Tag {
        attrs: &text[start + pat.len()..end],
        end: end + 1,
    })
}

/// The value of `key="value"` in a tag's text.
fn attribute<'a>(tag: &'a str, key: &str) -> Option<&'a str> {
    let pat = format!(" {key}=\"");
    let padded_start = if tag.starts_with(&pat[1..]) {
        Some(pat.len() - 1)
    } else {
        tag.find(&pat).map(|k| k + pat.len())
    }?;
    let len = tag[padded_start..].find('"')?;
    Some(&tag[padded_start..padded_start + len])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> UnstructuredGrid {
        let mut g = UnstructuredGrid::new();
        g.add_polygon(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
        g.add_polygon(&[[1.0, 0.0], [2.0, 0.0], [1.5, 1.0]]);
        g.add_vertex([0.25, -1.0 / 3.0]);
        g.add_cell_data(
            "displacement_mm",
            3,
            vec![1e-3, -2e-3, 0.0, 4.5e-4, 0.0, 0.0, -1.0, 1.0, 0.0],
        )
        .unwrap();
        g.add_cell_data("name with \"quotes\" & <brackets>", 1, vec![1.0, 2.0, 3.0])
            .unwrap();
        let n = g.point_count();
        g.add_point_data("sigma_xx_mpa", 1, (0..n).map(|k| k as f64 * 0.1).collect())
            .unwrap();
        g
    }

    #[test]
    fn written_grid_reads_back_exactly() {
        let g = sample();
        assert_eq!((g.point_count(), g.cell_count()), (8, 3));
        let xml = g.to_xml().unwrap();
        assert!(
            xml.contains("NumberOfPoints=\"8\" NumberOfCells=\"3\""),
            "{xml}"
        );
        assert!(xml.contains("3.333333333333e-1"), "floats as {{:.12e}}");
        let back = UnstructuredGrid::parse(&xml).unwrap();
        // `{:.12e}` keeps 13 significant digits: equal to that precision.
        assert_eq!(back.connectivity, g.connectivity);
        assert_eq!(back.offsets, vec![4, 7, 8]);
        assert_eq!(back.types, vec![VTK_POLYGON, VTK_POLYGON, VTK_VERTEX]);
        assert_eq!(back.cell_points(1), &[4, 5, 6]);
        for (a, b) in back.points.iter().flatten().zip(g.points.iter().flatten()) {
            assert!((a - b).abs() <= 1e-12 * b.abs().max(1e-300), "{a} {b}");
        }
        assert_eq!(back.cell_data.len(), 2);
        assert_eq!(
            back.cell_array("name with \"quotes\" & <brackets>")
                .unwrap()
                .values,
            vec![1.0, 2.0, 3.0]
        );
        assert_eq!(
            back.cell_array("displacement_mm").unwrap().values,
            g.cell_array("displacement_mm").unwrap().values
        );
        let s = back.point_array("sigma_xx_mpa").unwrap();
        assert_eq!(s.values.len(), 8);
        assert!((s.values[7] - 0.7).abs() < 1e-12);
    }

    #[test]
    fn bad_input_is_refused() {
        let mut g = sample();
        let e = g.add_point_data("short", 1, vec![0.0; 3]).unwrap_err();
        assert!(
            matches!(
                e,
                VtuError::Length {
                    want: 8,
                    got: 3,
                    ..
                }
            ),
            "{e}"
        );
        let e = g.add_cell_data("none", 0, vec![]).unwrap_err();
        assert!(matches!(e, VtuError::Length { .. }), "{e}");
        g.cell_data[0].values[4] = f64::NAN;
        let e = g.to_xml().unwrap_err();
        assert!(e.to_string().contains("displacement_mm"), "{e}");
        let mut g = sample();
        g.connectivity[0] = 99;
        assert!(matches!(g.to_xml(), Err(VtuError::BadCell { cell: 0, .. })));
        assert!(matches!(
            UnstructuredGrid::parse("<VTKFile>"),
            Err(VtuError::Parse(_))
        ));
        let xml = sample().to_xml().unwrap();
        let truncated = xml.replace("NumberOfPoints=\"8\"", "NumberOfPoints=\"9\"");
        assert!(matches!(
            UnstructuredGrid::parse(&truncated),
            Err(VtuError::Parse(_))
        ));
    }

    #[test]
    fn atomic_file_write() {
        let dir = std::env::temp_dir().join(format!("rbsm-vtu-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("g.vtu");
        sample().write(&p).unwrap();
        let back = UnstructuredGrid::parse(&std::fs::read_to_string(&p).unwrap()).unwrap();
        assert_eq!(back.cell_count(), 3);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
