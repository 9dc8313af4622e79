"""Bad input raises `rbsm.CaseError` (a `ValueError`) with the message of the `rbsm` command."""

import numpy as np
import pytest

import rbsm
from conftest import SAMPLE1, run_cli

GOOD = SAMPLE1.read_text()

# What goes wrong, as an edit of sample 1's text.
BAD = {
    "unknown key": ("hypothesis = \"plane-stress\"", "hypothesis = \"plane-stress\"\ncolour = 3"),
    "poisson out of range": ("nu = 0.2", "nu = 0.7"),
    "unknown kinematics": ('ids = ["fe-rbsm", "rbsm", "fe-quad4", "spring-network", "fe-allman"]', 'ids = ["fe-rsbm"]'),
    "unknown part": ('on = "top"', 'on = "tpo"'),
    "not restrained": ("u = 0.0", "v = 0.0"),
    "syntax": ("[domain]", "[domain"),
}


def test_case_error_is_a_value_error():
    assert issubclass(rbsm.CaseError, ValueError)


@pytest.mark.parametrize("what", sorted(BAD))
def test_bad_input_has_the_commands_message(what, rbsm_bin, tmp_path):
    old, new = BAD[what]
    assert old in GOOD
    path = tmp_path / "bad.toml"
    path.write_text(GOOD.replace(old, new, 1))
    cli = run_cli(rbsm_bin, "check", path, "--quiet", check=False)
    assert cli.returncode != 0
    with pytest.raises(rbsm.CaseError) as e:
        rbsm.run(rbsm.Case.from_toml(str(path)))
    # The command prints `error: rbsm check <file>: <message>`.
    assert f"error: rbsm check {path}: {e.value}\n" == cli.stderr, (str(e.value), cli.stderr)


def test_missing_file():
    with pytest.raises(rbsm.CaseError, match="cannot read the case file `no/such.toml`"):
        rbsm.Case.from_toml("no/such.toml")


def test_dict_errors_name_the_key():
    import tomllib

    d = tomllib.loads(GOOD)
    d["material"]["nu"] = 0.7
    with pytest.raises(rbsm.CaseError, match=r"\[material\]"):
        rbsm.run(rbsm.Case.from_dict(d))
    d["material"]["nu"] = 0.2
    d["material"]["colour"] = "red"
    with pytest.raises(rbsm.CaseError, match="unknown field `colour`"):
        rbsm.Case.from_dict(d)
    with pytest.raises(TypeError, match="material.E"):
        rbsm.Case.from_dict({**d, "material": {**d["material"], "E": object()}})


def test_bad_nuclei():
    with pytest.raises(rbsm.CaseError, match="want \\(n, 2\\)"):
        rbsm.Nuclei(np.zeros((4, 3)))
    with pytest.raises(rbsm.CaseError, match="not a finite number"):
        rbsm.Nuclei([[0.0, 0.0], [np.nan, 1.0]])
    with pytest.raises(rbsm.CaseError, match="entries for 2 nuclei"):
        rbsm.Nuclei([[0.0, 0.0], [1.0, 1.0]], boundary=["left"])
    # Outside the domain: the tessellation's own message, naming the nucleus.
    case = rbsm.Case.from_toml(SAMPLE1)
    t = rbsm.tessellate(case)
    pts = t.nuclei.copy()
    pts[7] = [500.0, 500.0]
    with pytest.raises(rbsm.CaseError, match="<nuclei array>"):
        rbsm.tessellate(case, nuclei=rbsm.Nuclei(pts))
