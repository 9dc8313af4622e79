//! `rbsm.Case` and `rbsm.Nuclei`: a case from TOML text, a file or a dict, read by the
//! command's parser, and a user's nuclei from a numpy array.

use std::path::{Path, PathBuf};

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use rbsm_cli::CliError;
use rbsm_cli::case::{Case, PointRows, TessellationSpec};

use crate::{CaseError, py_error};

/// What a case from a dict or text is called in messages.
const DICT_LABEL: &str = "<dict>";
const TEXT_LABEL: &str = "<string>";
/// What the points of [`PyNuclei`] are called in messages (row `k` is "line `k + 2`").
pub const NUCLEI_LABEL: &str = "<nuclei array>";

/// A case: the contents of a case file (see the book's chapter "The case file", or
/// `rbsm schema`), parsed and checked for syntax, unknown keys and types. The rest of the
/// validation (values out of range, parts, conditions, the restraint) happens in
/// `tessellate` and `run`, in the command's order and with its messages.
///
/// Make one with `Case.from_toml(path_or_text)` or `Case.from_dict(d)`.
#[pyclass(module = "rbsm", name = "Case", frozen)]
#[derive(Debug, Clone)]
pub struct PyCase {
    /// The parsed case (its points file read).
    pub case: Case,
    /// The file as given, `<string>` or `<dict>`: `case_file` of `summary.json`.
    pub label: String,
}

fn is_text(s: &str) -> bool {
    s.contains('\n') || s.contains('=')
}

/// Parses `text` (called `label` in messages) and reads its points file relative to `dir`.
fn parse(text: &str, label: &str, dir: &Path) -> Result<PyCase, CliError> {
    let mut case = Case::from_toml(text, label)?;
    case.read_points(dir)?;
    Ok(PyCase {
        case,
        label: label.to_owned(),
    })
}

/// A Python value of a case dict as a TOML value (`None` for a `None`, which leaves the key out).
fn toml_value(v: &Bound<'_, PyAny>, key: &str) -> PyResult<Option<toml::Value>> {
    if v.is_none() {
        return Ok(None);
    }
    if v.is_instance_of::<PyBool>() {
        return Ok(Some(toml::Value::Boolean(v.extract()?)));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(Some(toml::Value::Integer(v.extract()?)));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(Some(toml::Value::Float(v.extract()?)));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Some(toml::Value::String(v.extract()?)));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        return Ok(Some(toml::Value::Table(toml_table(d, key)?)));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for (k, item) in v.try_iter()?.enumerate() {
            match toml_value(&item?, &format!("{key}[{k}]"))? {
                Some(x) => out.push(x),
                None => {
                    return Err(PyTypeError::new_err(format!(
                        "case dict: `{key}[{k}]` is None; a list cannot hold None"
                    )));
                }
            }
        }
        return Ok(Some(toml::Value::Array(out)));
    }
    // numpy arrays and scalars (np.float64 is a float already; np.int64 and arrays are not).
    if v.hasattr("tolist")? {
        let plain = v.call_method0("tolist")?;
        if !plain.is(v) {
            return toml_value(&plain, key);
        }
    }
    Err(PyTypeError::new_err(format!(
        "case dict: `{key}` is a {}; want a bool, int, float, str, list, tuple, dict or numpy array",
        v.get_type().name()?
    )))
}

fn toml_table(d: &Bound<'_, PyDict>, prefix: &str) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let Ok(name) = k.extract::<String>() else {
            return Err(PyTypeError::new_err(format!(
                "case dict: the keys of `{prefix}` must be str, not {}",
                k.get_type().name()?
            )));
        };
        let path = if prefix.is_empty() {
            name.clone()
        } else {
            format!("{prefix}.{name}")
        };
        if let Some(x) = toml_value(&v, &path)? {
            t.insert(name, x);
        }
    }
    Ok(t)
}

fn kinematics_list(k: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Vec<String>>> {
    match k {
        None => Ok(None),
        Some(k) if k.is_none() => Ok(None),
        Some(k) => {
            if let Ok(s) = k.extract::<String>() {
                Ok(Some(s.split(',').map(|x| x.trim().to_owned()).collect()))
            } else {
                Ok(Some(k.extract::<Vec<String>>()?))
            }
        }
    }
}

/// `kinematics=` of `tessellate` and `run`: a str (comma-separated, as `--kinematics`), a list of
/// str, or None (the case's `[kinematics] ids`).
pub fn kinematics_arg(k: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Vec<String>>> {
    kinematics_list(k)
}

#[pymethods]
impl PyCase {
    /// A case from a case file or from its text. `path_or_text` is a `str` or `os.PathLike`:
    /// a `str` holding a newline or `=` is the text itself (called `<string>` in messages),
    /// anything else the file's path (called as given, like `rbsm run` does).
    ///
    /// A `[tessellation] kind = "points"` file is read relative to the case file's folder, or
    /// for text to `base_dir` (default: the working directory).
    ///
    /// Raises `CaseError` with the command's message (a missing file, TOML syntax, an unknown
    /// key, a missing value or a wrong type, with line and column).
    #[staticmethod]
    #[pyo3(signature = (path_or_text, base_dir = None))]
    fn from_toml(
        py: Python<'_>,
        path_or_text: &Bound<'_, PyAny>,
        base_dir: Option<PathBuf>,
    ) -> PyResult<Self> {
        if let Ok(s) = path_or_text.cast::<PyString>() {
            let s: String = s.extract()?;
            if is_text(&s) {
                let dir = base_dir.unwrap_or_default();
                return py.detach(|| parse(&s, TEXT_LABEL, &dir)).map_err(py_error);
            }
        }
        let path: PathBuf = path_or_text.extract()?;
        py.detach(|| {
            let text = std::fs::read_to_string(&path).map_err(|source| CliError::Read {
                path: path.clone(),
                source,
            })?;
            let dir = path.parent().unwrap_or_else(|| Path::new(""));
            parse(&text, &path.display().to_string(), dir)
        })
        .map_err(py_error)
    }

    /// A case from a dict with the keys of the case file (`"material"`, `"domain"`,
    /// `"tessellation"`, `"conditions"` a list of dicts, ...; values bool, int, float, str,
    /// lists, tuples, dicts or numpy arrays; a `None` value leaves its key out). The dict is
    /// written as TOML and read by the command's parser, so the checks and messages are the
    /// case file's (the line and column are those of the TOML text, which `Case.to_toml`
    /// shows). A points file is read relative to `base_dir` (default: the working directory).
    ///
    /// Raises `CaseError` (a `ValueError`) for what the case file would refuse, `TypeError`
    /// for a value that has no TOML form.
    #[staticmethod]
    #[pyo3(signature = (d, base_dir = None))]
    fn from_dict(
        py: Python<'_>,
        d: &Bound<'_, PyDict>,
        base_dir: Option<PathBuf>,
    ) -> PyResult<Self> {
        let table = toml_table(d, "")?;
        let text = toml::to_string(&table).map_err(|e| {
            CaseError::new_err(format!("{DICT_LABEL}: cannot be written as TOML: {e}"))
        })?;
        let dir = base_dir.unwrap_or_default();
        py.detach(|| parse(&text, DICT_LABEL, &dir))
            .map_err(py_error)
    }

    /// The case as TOML text; with `resolved=True`, every default filled in (what
    /// `summary.json` records as `resolved_case`), running `kinematics` if given. Raises
    /// `CaseError` if `resolved=True` and the case's values are out of range.
    #[pyo3(signature = (resolved = false, kinematics = None))]
    fn to_toml(&self, resolved: bool, kinematics: Option<&Bound<'_, PyAny>>) -> PyResult<String> {
        let ids = kinematics_list(kinematics)?;
        let case = if resolved {
            self.case.resolved(ids.as_deref()).map_err(py_error)?
        } else {
            self.case.clone()
        };
        toml::to_string(&case).map_err(|e| CaseError::new_err(e.to_string()))
    }

    /// The same case on the user's nuclei (an `rbsm.Nuclei`): `[tessellation] kind = "points"`
    /// with the array in place of a file, validated like a points file (nuclei on the
    /// boundary recognised by position, within 1e-9 s; a `boundary` list, if given, checked
    /// against those tags). Messages call the array `<nuclei array>`, nucleus `k` on "line
    /// `k + 2`", as in a file with a header.
    fn with_nuclei(&self, nuclei: &PyNuclei) -> Self {
        let mut case = self.case.clone();
        let n = nuclei.points.len().max(1) as f64;
        let s = (case.domain_area() / n).sqrt();
        case.tessellation = TessellationSpec::Points {
            file: NUCLEI_LABEL.to_owned(),
            rows: PointRows {
                path: PathBuf::from(NUCLEI_LABEL),
                points: nuclei.points.clone(),
                boundary: nuclei.boundary.clone(),
                s,
            },
        };
        Self {
            case,
            label: self.label.clone(),
        }
    }

    /// The case's title (`title = ...`), or None.
    #[getter]
    fn title(&self) -> Option<String> {
        self.case.title.clone()
    }

    /// The kinematics the case runs (`[kinematics] ids`, default `["fe-rbsm"]`).
    #[getter]
    fn kinematics(&self) -> Vec<String> {
        self.case.kinematics.ids.clone()
    }

    /// `True` for an incremental (cracking) analysis, `False` for one linear solve.
    #[getter]
    fn incremental(&self) -> bool {
        !self.case.analysis.is_linear()
    }

    /// What the case is called in messages: the file as given, `<string>` or `<dict>`.
    #[getter]
    fn source(&self) -> String {
        self.label.clone()
    }

    fn __repr__(&self) -> String {
        format!(
            "rbsm.Case({:?}, title={:?}, kinematics={:?})",
            self.label,
            self.case.title.as_deref().unwrap_or(""),
            self.case.kinematics.ids
        )
    }
}

/// A user's nuclei: `points` an `(n, 2)` array-like of coordinates (mm; converted to
/// `float64`), `boundary` an optional list of `n` str, the boundary tags of each nucleus
/// joined with `;` (`""` for an interior one), as `rbsm mesh` writes `nuclei.csv`. Use with
/// `Case.with_nuclei`, or `tessellate(case, nuclei=...)` and `run(case, nuclei=...)`.
///
/// Raises `CaseError` for a shape other than `(n, 2)` with `n >= 1`, a non-finite value, or a
/// `boundary` of another length.
#[pyclass(module = "rbsm", name = "Nuclei", frozen)]
#[derive(Debug, Clone)]
pub struct PyNuclei {
    /// The points (mm).
    pub points: Vec<[f64; 2]>,
    /// Each nucleus' tags joined with `;`, if given.
    pub boundary: Option<Vec<String>>,
}

#[pymethods]
impl PyNuclei {
    #[new]
    #[pyo3(signature = (points, boundary = None))]
    fn new(
        py: Python<'_>,
        points: &Bound<'_, PyAny>,
        boundary: Option<Vec<String>>,
    ) -> PyResult<Self> {
        let np = py.import("numpy")?;
        let a = np.call_method1("ascontiguousarray", (points, "float64"))?;
        let shape: Vec<usize> = a.getattr("shape")?.extract()?;
        if shape.len() != 2 || shape[1] != 2 || shape[0] == 0 {
            return Err(CaseError::new_err(format!(
                "{NUCLEI_LABEL}: the shape is {shape:?}; want (n, 2) with n >= 1: one row (x, y) per nucleus (mm)"
            )));
        }
        let flat: Vec<f64> = a.call_method0("ravel")?.extract()?;
        let mut pts = Vec::with_capacity(shape[0]);
        for (k, xy) in flat.chunks_exact(2).enumerate() {
            if let Some(v) = xy.iter().find(|v| !v.is_finite()) {
                return Err(CaseError::new_err(format!(
                    "{NUCLEI_LABEL}: nucleus {k} has {v}, which is not a finite number (mm)"
                )));
            }
            pts.push([xy[0], xy[1]]);
        }
        if let Some(b) = &boundary
            && b.len() != pts.len()
        {
            return Err(CaseError::new_err(format!(
                "{NUCLEI_LABEL}: `boundary` has {} entries for {} nuclei",
                b.len(),
                pts.len()
            )));
        }
        Ok(Self {
            points: pts,
            boundary,
        })
    }

    /// The points, a new `(n, 2)` `float64` array (mm).
    #[getter]
    fn points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        crate::mesh::array2(py, self.points.iter().flatten().copied().collect(), 2)
    }

    /// The boundary tags of each nucleus (joined with `;`), or None.
    #[getter]
    fn boundary(&self) -> Option<Vec<String>> {
        self.boundary.clone()
    }

    fn __len__(&self) -> usize {
        self.points.len()
    }

    fn __repr__(&self) -> String {
        format!("rbsm.Nuclei(<{} nuclei>)", self.points.len())
    }
}

/// The case of `c`, on `nuclei` if given.
pub fn with_nuclei(c: &PyCase, nuclei: Option<&PyNuclei>) -> PyCase {
    match nuclei {
        Some(n) => c.with_nuclei(n),
        None => c.clone(),
    }
}
