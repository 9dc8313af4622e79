//! The paper crate's integration tests, one binary: the paper's claims, the figures, the
//! near-hole convergence study and the VTU files. `cargo test -p rbsm-paper-safarnejad2016
//! --test paper <module>::` runs one module.

mod claims;
mod ensemble;
mod figures;
mod hole_convergence;
mod vtk;
