//! Every registered kinematics passes the conformance suite, in plane stress and plane strain.

use rbsm_kinematics::{conformance, registry};
use rbsm_material::{ElasticLaw, Hypothesis};

#[test]
fn every_registered_kinematics_conforms() {
    for entry in registry() {
        let k = entry.build(&Default::default()).unwrap();
        for law in [
            ElasticLaw::try_plane_stress(30_000.0, 0.2).unwrap(),
            ElasticLaw::try_new(30_000.0, 0.3, Hypothesis::PlaneStrain, 2.0).unwrap(),
        ] {
            match conformance::run(k.as_ref(), &law) {
                Ok(report) => println!("{} ({:?}):\n{report}", entry.id, law.hypothesis()),
                Err(e) => panic!("{}: {e}", entry.id),
            }
        }
    }
}
