//! `rbsm.tessellate` and `rbsm.Tessellation`: the nuclei, cells, facets and triangles of a case
//! as numpy arrays.

use std::sync::Arc;

use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::prelude::*;
use rbsm_cli::pipeline::{self, Options, Phases, Stage};
use rbsm_cli::progress::Progress;
use rbsm_geometry::{CellId, Tessellation};

use crate::case::{PyCase, PyNuclei, kinematics_arg, with_nuclei};
use crate::py_error;

/// `v` as an `(len / width, width)` array, without a copy.
pub fn array2<T: numpy::Element>(
    py: Python<'_>,
    v: Vec<T>,
    width: usize,
) -> PyResult<Bound<'_, PyArray2<T>>> {
    let n = v.len() / width;
    v.into_pyarray(py).reshape([n, width])
}

/// `v` as an `(len / (a b), a, b)` array, without a copy.
pub fn array3<T: numpy::Element>(
    py: Python<'_>,
    v: Vec<T>,
    a: usize,
    b: usize,
) -> PyResult<Bound<'_, PyArray3<T>>> {
    let n = v.len() / (a * b);
    v.into_pyarray(py).reshape([n, a, b])
}

/// `v` as a 1D array, without a copy.
pub fn array1<T: numpy::Element>(py: Python<'_>, v: Vec<T>) -> Bound<'_, PyArray1<T>> {
    v.into_pyarray(py)
}

/// A tessellation: `n` cells (one per nucleus), their Voronoi polygons, `f` facets and the `m`
/// Delaunay triangles of the nuclei. Every array attribute is a new numpy array each time it is
/// read (one copy from Rust's memory, no Python object per element).
///
/// * `nuclei`: `(n, 2)` float64, mm; `boundary`: `n` str, the tags of each cell joined with `;`
///   (`""` inside), as the CSVs write them;
/// * `cell_areas`: `(n,)` float64, mm²;
/// * `cell_vertices`: `(V, 2)` float64 and `cell_offsets`: `(n + 1,)` int64; cell `c`'s polygon
///   (counter-clockwise) is `cell_vertices[cell_offsets[c]:cell_offsets[c + 1]]`;
/// * `facets`: `(f, 2)` int64, the two cells of each facet (lower id first);
///   `facet_ends`: `(f, 2, 2)` float64, its two end points (mm);
/// * `triangles`: `(m, 3)` int64, the cells (nuclei) of each triangle, as `triangles.csv`;
///   `circumcentres`: `(m, 2)` float64.
#[pyclass(module = "rbsm", name = "Tessellation", frozen)]
#[derive(Debug, Clone)]
pub struct PyTessellation {
    /// The tessellation.
    pub tess: Arc<Tessellation>,
}

#[pymethods]
impl PyTessellation {
    /// The nuclei, `(n, 2)` float64 (mm).
    #[getter]
    fn nuclei<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array2(
            py,
            self.tess.nuclei().iter().flat_map(|p| [p.x, p.y]).collect(),
            2,
        )
    }

    /// The boundary tags of each cell joined with `;` (`""` for an interior cell): `n` str.
    #[getter]
    fn boundary(&self) -> Vec<String> {
        (0..self.tess.cell_count() as u32)
            .map(|c| pipeline::tags_text(&self.tess, CellId(c)))
            .collect()
    }

    /// The cell areas, `(n,)` float64 (mm²).
    #[getter]
    fn cell_areas<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.tess.cell_areas().to_vec())
    }

    /// The vertices of every cell's polygon, concatenated: `(V, 2)` float64 (mm); see
    /// `cell_offsets`.
    #[getter]
    fn cell_vertices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let mut v = Vec::new();
        for c in 0..self.tess.cell_count() as u32 {
            v.extend(
                self.tess
                    .cell_polygon(CellId(c))
                    .iter()
                    .flat_map(|p| [p.x, p.y]),
            );
        }
        array2(py, v, 2)
    }

    /// Where each cell's polygon starts in `cell_vertices`: `(n + 1,)` int64; cell `c` is
    /// `cell_vertices[cell_offsets[c]:cell_offsets[c + 1]]`.
    #[getter]
    fn cell_offsets<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let mut o = Vec::with_capacity(self.tess.cell_count() + 1);
        let mut at = 0i64;
        o.push(at);
        for c in 0..self.tess.cell_count() as u32 {
            at += self.tess.cell_polygon(CellId(c)).len() as i64;
            o.push(at);
        }
        array1(py, o)
    }

    /// The two cells of each facet (lower id first): `(f, 2)` int64.
    #[getter]
    fn facets<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<i64>>> {
        array2(
            py,
            self.tess
                .facets()
                .iter()
                .flat_map(|f| [i64::from(f.cells[0].0), i64::from(f.cells[1].0)])
                .collect(),
            2,
        )
    }

    /// The two end points of each facet: `(f, 2, 2)` float64 (mm), `[facet, end, xy]`.
    #[getter]
    fn facet_ends<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let t = &self.tess;
        let v = (0..t.facets().len() as u32)
            .flat_map(|f| {
                let e = t.facet_geometry(rbsm_geometry::FacetId(f)).ends;
                [e[0].x, e[0].y, e[1].x, e[1].y]
            })
            .collect();
        array3(py, v, 2, 2)
    }

    /// The cells (nuclei) of each Delaunay triangle: `(m, 3)` int64, the rows of
    /// `triangles.csv`.
    #[getter]
    fn triangles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<i64>>> {
        array2(
            py,
            self.tess
                .triangles()
                .iter()
                .flat_map(|t| t.nodes.map(|c| i64::from(c.0)))
                .collect(),
            3,
        )
    }

    /// The circumcentre of each triangle: `(m, 2)` float64 (mm).
    #[getter]
    fn circumcentres<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array2(
            py,
            self.tess
                .triangles()
                .iter()
                .flat_map(|t| [t.circumcentre.x, t.circumcentre.y])
                .collect(),
            2,
        )
    }

    /// The number of cells `n`.
    #[getter]
    fn cell_count(&self) -> usize {
        self.tess.cell_count()
    }

    /// The area of the model, the polygon through the boundary nuclei (mm²).
    #[getter]
    fn area(&self) -> f64 {
        self.tess.area()
    }

    /// The mean cell size $\sqrt{A/n}$ (mm).
    #[getter]
    fn mean_cell_size(&self) -> f64 {
        self.tess.mean_cell_size()
    }

    /// The nuclei as an `rbsm.Nuclei` with their boundary tags: `case.with_nuclei(t.to_nuclei())`
    /// gives this tessellation again, bit for bit.
    fn to_nuclei(&self) -> PyNuclei {
        PyNuclei {
            points: self.tess.nuclei().iter().map(|p| [p.x, p.y]).collect(),
            boundary: Some(self.boundary()),
        }
    }

    /// The cells as a `meshio.Mesh` of polygons (`mesh.write("cells.vtu")`), with the cell
    /// data `cell` and `area_mm2` and the `(n,)` or `(n, c)` arrays of the dict `cell_data`.
    /// Needs meshio (`pip install meshio`).
    #[pyo3(signature = (cell_data = None))]
    fn to_meshio<'py>(
        slf: &Bound<'py, Self>,
        cell_data: Option<&Bound<'py, pyo3::types::PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        slf.py()
            .import("rbsm._meshio")?
            .call_method1("tessellation_to_meshio", (slf, cell_data))
    }

    fn __len__(&self) -> usize {
        self.tess.cell_count()
    }

    fn __repr__(&self) -> String {
        format!(
            "rbsm.Tessellation(<{} cells, {} facets, {} triangles>)",
            self.tess.cell_count(),
            self.tess.facets().len(),
            self.tess.triangles().len()
        )
    }
}

/// The tessellation of a case (what `rbsm mesh` writes), validated as the command does up to
/// the geometry: the kinematics and material, the domain, the memory estimate, the nuclei and
/// the tessellation. `nuclei` (an `rbsm.Nuclei`) replaces the case's `[tessellation]`, as
/// `case.with_nuclei(nuclei)`. The GIL is released meanwhile.
///
/// Returns an `rbsm.Tessellation`; raises `CaseError` with the command's message.
#[pyfunction]
#[pyo3(signature = (case, nuclei = None, kinematics = None))]
pub fn tessellate(
    py: Python<'_>,
    case: &PyCase,
    nuclei: Option<&PyNuclei>,
    kinematics: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyTessellation> {
    let case = with_nuclei(case, nuclei);
    let opts = Options {
        kinematics: kinematics_arg(kinematics)?,
        quiet: true,
        ..Options::default()
    };
    let tess = py
        .detach(|| {
            let progress = Progress::new(false);
            let mut phases = Phases::new(&progress);
            let (problem, _) = pipeline::load_case(&case.case, Stage::Mesh, &opts)?;
            let (tess, ..) = pipeline::build(&problem, Stage::Mesh, &mut phases)?;
            Ok(tess)
        })
        .map_err(py_error)?;
    Ok(PyTessellation {
        tess: Arc::new(tess),
    })
}
