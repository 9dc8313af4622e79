//! Integration tests of the `rbsm` binary: the example cases of `data/cases/` as the README and
//! the book run them, every kind of bad input, and the output files read back.

mod bad_input;
mod commands;
mod ensemble;
mod examples;
mod faults;
mod fuzz;
mod hardening;
mod resources;
mod scale;
mod schema;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The built binary.
pub fn rbsm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rbsm"))
        .args(args)
        .output()
        .expect("the rbsm binary runs")
}

/// stdout and stderr as text.
pub fn texts(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// A fresh, empty scratch folder for one test, removed by [`Scratch::drop`].
pub struct Scratch(pub PathBuf);

impl Scratch {
    /// The folder `name` under this test run's temporary folder, emptied.
    pub fn new(name: &str) -> Self {
        let p = std::env::temp_dir().join(format!("rbsm-cli-test-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        Self(p)
    }
    /// A path inside the folder.
    pub fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
    /// A path inside the folder, as a command-line argument.
    pub fn arg(&self, name: &str) -> String {
        self.path(name).display().to_string()
    }
    /// Writes a case file and returns its path.
    pub fn case(&self, name: &str, text: &str) -> String {
        let p = self.path(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    }
    /// The names in the folder, sorted.
    pub fn entries(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The repository's `data/cases/<name>`.
pub fn example(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/cases")
        .join(name)
        .display()
        .to_string()
}

/// A CSV file as its header and rows of named fields, read by the same reader as rbsm's.
pub struct Csv {
    /// Column names.
    pub header: Vec<String>,
    /// Rows by column name.
    pub rows: Vec<HashMap<String, String>>,
}

impl Csv {
    /// Reads a file.
    pub fn read(path: &Path) -> Self {
        let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut records = rbsm_io::read_records(&path.display().to_string(), &bytes)
            .unwrap()
            .into_iter();
        let header = records.next().unwrap();
        let rows = records
            .map(|f| header.iter().cloned().zip(f).collect())
            .collect();
        Self { header, rows }
    }
    /// A field as a float.
    pub fn f(row: &HashMap<String, String>, key: &str) -> f64 {
        row[key]
            .parse()
            .unwrap_or_else(|_| panic!("{key} = `{}`", row[key]))
    }
}

/// A small valid case: a 20 × 10 mm plate, s = 2 mm, uniaxial tension along x.
pub const SMALL: &str = r#"
[material]
E = 1000.0
nu = 0.25
hypothesis = "plane-stress"

[domain]
kind = "rectangle"
min = [0.0, 0.0]
max = [20.0, 10.0]

[tessellation]
kind = "random"
s = 2.0
seed = 5

[[conditions]]
kind = "displacement"
on = "left"
u = 0.0

[[conditions]]
kind = "displacement"
on = "left"
at = [0.0, 0.0]
v = 0.0

[[conditions]]
kind = "traction"
on = "right"
t = [1.0, 0.0]
"#;

/// A small incremental (cracking) case: a 20 × 20 mm square, s = 4 mm, its top pulled up under
/// load-factor control (λ is the top displacement in mm) for a few steps past the peak.
pub const CRACKING: &str = r#"
[material]
E = 30000.0
nu = 0.2
hypothesis = "plane-stress"

[material.damage]
law = "lattice-damage"
f_t = 3.0
G_F = 0.1

[domain]
kind = "rectangle"
min = [0.0, 0.0]
max = [20.0, 20.0]

[tessellation]
kind = "random"
s = 4.0

[kinematics]
ids = ["spring-network"]

[[conditions]]
kind = "displacement"
on = "bottom"
v = 0.0

[[conditions]]
kind = "displacement"
on = "bottom"
at = [10.0, 0.0]
u = 0.0

[[conditions]]
kind = "displacement"
on = "top"
v = 1.0

[output]
vtu = true

[analysis]
kind = "incremental"
control = "load-factor"
step = 0.0005
final = 0.004
load = "top"
load_component = "v"
save_every = 4
"#;
