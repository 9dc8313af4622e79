//! The cracking solvers' integration tests, one binary: the law carried by each kinematics
//! through the incremental and sequentially linear solvers (`laws`), and the double-edge-notched
//! strip (`notched_strip`).
//! `cargo test -p rbsm-cracking --test cracking <module>::` runs one module.

mod common;

mod augmented;
mod condensed;
mod laws;
mod nonproportional;
mod notched_strip;
mod phases;
