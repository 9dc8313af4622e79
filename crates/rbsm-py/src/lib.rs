//! The Python module `rbsm`: rbsm's case files, tessellations and solves from Python, with
//! numpy arrays in and out (`docs/src/python.md`).
//!
//! A thin layer over the `rbsm` command's crate (`rbsm-cli`): a case is parsed and validated by
//! the command's own code ([`rbsm_cli::Case::from_toml`], [`rbsm_cli::pipeline::load_case`],
//! [`rbsm_cli::pipeline::build`]), solved by the same calls as `rbsm run`, and written by the
//! same functions, so the messages, the numbers and the files are the command's. Nothing here
//! computes mechanics: this crate only moves data between Rust and numpy.
//!
//! * [`case`]: `rbsm.Case` (from TOML text or a file, or a dict) and `rbsm.Nuclei`;
//! * [`mesh`]: `rbsm.tessellate` and `rbsm.Tessellation`;
//! * [`run`]: `rbsm.run`, `rbsm.Result` and `rbsm.ModelResult`, `Result.write`.
//!
//! The GIL is released while a case is built, tessellated and solved; a progress callback is
//! called with the GIL held.

use pyo3::create_exception;
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rbsm_cli::CliError;

pub mod case;
pub mod mesh;
pub mod run;

create_exception!(
    rbsm,
    CaseError,
    PyValueError,
    "A case that the `rbsm` command would refuse: the message is the command's (syntax and \
     unknown keys with line and column, values out of range, parts that select nothing, a body \
     not held against rigid motion, ...)."
);

/// The Python exception of an error of the command's code: `OSError` for a file that cannot be
/// written, [`CaseError`] (a `ValueError`) for everything else, with the command's message.
pub fn py_error(e: CliError) -> PyErr {
    match e {
        CliError::Output { .. }
        | CliError::WriteFile { .. }
        | CliError::Io(_)
        | CliError::Vtu(_) => PyOSError::new_err(e.to_string()),
        _ => CaseError::new_err(e.to_string()),
    }
}

/// The registered kinematics, as `rbsm list` prints them: a list of dicts with the keys
/// `id` (str, what `[kinematics] ids` and `run(kinematics=...)` name), `summary` (str) and
/// `params` (a list of dicts `name`, `default`, `range` (a `(low, high)` tuple), `doc`), the
/// parameters of `[kinematics.<id>]`.
#[pyfunction]
fn kinematics(py: Python<'_>) -> PyResult<Vec<Bound<'_, PyDict>>> {
    rbsm_kinematics::registry()
        .iter()
        .map(|e| {
            let d = PyDict::new(py);
            d.set_item("id", e.id)?;
            d.set_item("summary", e.summary)?;
            let params = e
                .params
                .iter()
                .map(|p| {
                    let pd = PyDict::new(py);
                    pd.set_item("name", p.name)?;
                    pd.set_item("default", p.default)?;
                    pd.set_item("range", (p.range.0, p.range.1))?;
                    pd.set_item("doc", p.doc)?;
                    Ok(pd)
                })
                .collect::<PyResult<Vec<_>>>()?;
            d.set_item("params", params)?;
            Ok(d)
        })
        .collect()
}

/// The text of `rbsm list`: the kinematics with their parameters and every kind of domain,
/// hole, tessellation, part, condition, output and analysis a case can name.
#[pyfunction]
fn list_text() -> String {
    rbsm_cli::list_text()
}

/// The extension module, imported by the package `rbsm` as `rbsm._rbsm`.
#[pymodule]
fn _rbsm(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("CaseError", m.py().get_type::<CaseError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(kinematics, m)?)?;
    m.add_function(wrap_pyfunction!(list_text, m)?)?;
    m.add_class::<case::PyCase>()?;
    m.add_class::<case::PyNuclei>()?;
    m.add_function(wrap_pyfunction!(mesh::tessellate, m)?)?;
    m.add_class::<mesh::PyTessellation>()?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_class::<run::RunResult>()?;
    m.add_class::<run::PyModelResult>()?;
    Ok(())
}
