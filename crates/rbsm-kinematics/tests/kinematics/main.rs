//! The kinematics' integration tests, one binary: the conformance suite over the registry and
//! each formulation's own checks. `cargo test -p rbsm-kinematics --test kinematics <module>::`
//! runs one module.

mod conformance;
mod cst_equivalence;
mod fe_allman;
mod fe_quad4;
mod rbsm;
mod spring_network;
