"""An incremental (cracking) run: the steps table balances its energy, the per-step damage has
its shapes, and the files equal `rbsm run`'s bit for bit."""

import json

import numpy as np
import pytest

import rbsm
from conftest import STRIP, run_cli


@pytest.fixture(scope="module")
def strip():
    return rbsm.run(rbsm.Case.from_toml(STRIP))


def test_energy_balance(strip):
    m = strip["spring-network"]
    s = m.steps
    n = len(s["step"])
    assert n > 10 and m.error is None
    for name, a in s.items():
        assert a.shape == (n,), name
        assert a.dtype == (np.int64 if name in ("step", "n_damaged", "n_cracked", "iterations") else np.float64), name
    # Step 0 is the unloaded state: the curve starts from the origin.
    np.testing.assert_array_equal(s["step"], np.arange(0, n))
    for name, a in s.items():
        assert a[0] == 0, name
    work = s["work_nmm"][1:]
    # W = U + D + N step by step (D includes snap_nmm, what the relaxations after the
    # sequentially linear events released).
    residual = work - (s["elastic_energy_nmm"] + s["dissipated_nmm"] + s["nonconservative_nmm"])[1:]
    np.testing.assert_allclose(s["balance_error"][1:], residual / work, rtol=1e-9, atol=1e-12)
    assert np.abs(s["balance_error"]).max() < 1e-6
    assert np.all(s["snap_nmm"] <= s["dissipated_nmm"] + 1e-12)
    assert m.summary["incremental"]["worst_abs_balance_error"] == np.abs(s["balance_error"]).max()
    # Cracking happened: damage grows, the load peaks and falls.
    assert s["dissipated_nmm"][-1] > 0 and s["n_cracked"][-1] > 0
    peak = s["reaction_n"].max()
    assert s["reaction_n"][-1] < 0.5 * peak


def test_per_step_damage(strip):
    m = strip[0]
    k = len(m.cp_areas)
    p = len(m.saved_steps)
    assert m.saved_steps.dtype == np.int64 and p >= 2
    assert m.saved_steps[-1] == m.steps["step"][-1]
    assert m.damage.shape == (p, k) and m.kappa.shape == (p, k) and m.cp_dissipated.shape == (p, k)
    assert np.all((m.damage >= 0) & (m.damage <= 1))
    # Damage never heals; the cracked count of each saved step is the steps table's.
    assert np.all(np.diff(m.damage, axis=0) >= 0)
    for row, step in zip(m.damage, m.saved_steps):
        assert (row > 0.5).sum() == m.steps["n_cracked"][step]
    np.testing.assert_allclose(m.cp_dissipated[-1].sum(), m.steps["dissipated_nmm"][-1], rtol=1e-9)
    assert m.cp_stress_recovered is None and m.residual is None


def test_files_equal_the_command(strip, rbsm_bin, tmp_path):
    case = tmp_path / "strip.toml"
    case.write_text(STRIP)
    cli, py = tmp_path / "cli", tmp_path / "py"
    run_cli(rbsm_bin, "run", case, "--out", cli, "--quiet")
    strip.write(py)
    names = sorted(p.name for p in cli.iterdir())
    assert names == sorted(p.name for p in py.iterdir())
    for name in names:
        if name != "summary.json":
            assert (cli / name).read_bytes() == (py / name).read_bytes(), name
    a, b = (json.loads((d / "summary.json").read_text()) for d in (cli, py))
    assert a["models"] == b["models"] and a["files"] == b["files"]
