//! The solver's integration tests, one binary (one link of faer and the workspace instead of
//! eight): patch tests, each kinematics on the paper's samples, stress recovery, cracking and the
//! notched strip.
//! `cargo test -p rbsm-solver --test solver <module>::` runs one module.

mod common;

mod any_geometry;
mod augmented;
mod condensed;
mod cracking;
mod fe_allman;
mod fe_quad4;
mod notched_strip;
mod patch;
mod rbsm;
mod recovery;
mod spring_network;
