//! `fracture --check` of a part of the quick variant: the part's runs are compared with the
//! committed rows of the same runs, and a run the committed files do not hold fails the check
//! by name.

use crate::common::fracture;

#[test]
fn a_part_of_the_quick_variant_checks_against_its_committed_rows() {
    let (ok, err) = fracture(&[
        "--quick",
        "--check",
        "--only",
        "beam",
        "--depths",
        "40",
        "--kinematics",
        "rbsm",
    ]);
    assert!(ok, "{err}");
    assert!(err.contains("check: passed: 3 files"), "{err}");
    assert!(
        err.contains("beam_size_effect.csv, summary.csv left to the check of the whole variant"),
        "{err}"
    );
}

#[test]
fn a_run_that_is_not_committed_fails_the_check_by_name() {
    let (ok, err) = fracture(&[
        "--quick",
        "--check",
        "--only",
        "tension",
        "--strip-sizes",
        "8",
        "--seeds",
        "1",
        "--kinematics",
        "fe-rbsm",
    ]);
    assert!(!ok, "{err}");
    assert!(
        err.contains("`tension.csv`: no committed rows for the run fe-rbsm, 1, 8e0"),
        "{err}"
    );
    // A selection of no run is refused, not passed.
    let (ok, err) = fracture(&["--quick", "--check", "--only", "beam", "--depths", "30"]);
    assert!(!ok, "{err}");
    assert!(
        err.contains("the selection holds no run of the fracture-quick variant"),
        "{err}"
    );
    assert!(err.contains("its beam depths: 40, 80, 160 mm"), "{err}");
}

#[test]
fn bad_part_options_are_refused_by_name() {
    let (ok, err) = fracture(&["--quick", "--check", "--beam-bearing", "0"]);
    assert!(!ok);
    assert!(
        err.contains("refuses `--bearing`, `--beam-bearing`"),
        "{err}"
    );
    let (ok, err) = fracture(&["--quick", "--check", "--delta", "0.01"]);
    assert!(!ok);
    assert!(err.contains("`--delta` (another variant)"), "{err}");
    for bad in ["1.5", "-0.01", "NaN"] {
        let (ok, err) = fracture(&["--quick", "--delta", bad, "--out", "/nonexistent"]);
        assert!(!ok);
        assert!(err.contains(&format!("`--delta {bad}`: the band")), "{err}");
    }
    let (ok, err) = fracture(&["--quick", "--delta", "0.01"]);
    assert!(!ok);
    assert!(err.contains("give it a folder of its own"), "{err}");
    let (ok, err) = fracture(&["--quick", "--kinematics", "fe", "--out", "/nonexistent"]);
    assert!(!ok);
    assert!(
        err.contains("`fe` is not one of the cracking kinematics"),
        "{err}"
    );
}
