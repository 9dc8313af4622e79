"""A linear case through Python equals `rbsm run`: the files bit for bit, the arrays to the
CSVs' digits; the arrays' dtypes and shapes."""

import csv
import json

import numpy as np
import pytest

import rbsm
from conftest import SAMPLE1, run_cli


@pytest.fixture(scope="module")
def sample1():
    return rbsm.run(rbsm.Case.from_toml(str(SAMPLE1)))


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def test_files_equal_the_command_bit_for_bit(sample1, rbsm_bin, tmp_path):
    cli = tmp_path / "cli"
    py = tmp_path / "py"
    run_cli(rbsm_bin, "run", SAMPLE1, "--out", cli, "--quiet")
    assert sample1.write(py) == str(py)
    names = sorted(p.name for p in cli.iterdir())
    assert names == sorted(p.name for p in py.iterdir())
    for name in names:
        if name != "summary.json":
            assert (cli / name).read_bytes() == (py / name).read_bytes(), name
    a = json.loads((cli / "summary.json").read_text())
    b = json.loads((py / "summary.json").read_text())
    for key in ("program", "version", "command", "case_file", "counts", "models", "files", "resolved_case"):
        assert a[key] == b[key], key


def test_arrays_equal_the_csvs(sample1, rbsm_bin, tmp_path):
    out = tmp_path / "cli"
    run_cli(rbsm_bin, "run", SAMPLE1, "--out", out, "--quiet")
    # The CSVs hold 13 significant digits ({:.12e}); the arrays, rounded so, are the CSVs'.
    r13 = np.vectorize(lambda x: float(f"{x:.12e}"))
    header, rows = read_csv(out / "contact_points.csv")
    col = {h: i for i, h in enumerate(header)}
    for m in sample1:
        mine = [r for r in rows if r[col["model"]] == m.id]
        assert len(mine) == len(m.cp_areas)
        got = lambda name: np.array([float(r[col[name]]) for r in mine])
        np.testing.assert_array_equal(r13(m.cp_positions[:, 0]), got("x_mm"))
        np.testing.assert_array_equal(r13(m.cp_normals[:, 1]), got("ny"))
        np.testing.assert_array_equal(r13(m.cp_areas), got("area_mm2"))
        np.testing.assert_array_equal(r13(m.cp_strain[:, 0]), got("eps_n"))
        np.testing.assert_array_equal(r13(m.cp_stress_ntl[:, 1]), got("sigma_t_mpa"))
        for k, name in enumerate(("sigma_xx_mpa", "sigma_yy_mpa", "sigma_xy_mpa")):
            np.testing.assert_array_equal(r13(m.cp_stress[:, k]), got(name))
        if m.cp_stress_recovered is not None:
            np.testing.assert_array_equal(r13(m.cp_stress_recovered[:, 1]), got("sigma_yy_rec_mpa"))
        cells = [int(r[col["cell_i"]]) for r in mine], [int(r[col["cell_j"]]) for r in mine]
        np.testing.assert_array_equal(m.cp_cells, np.array(cells).T)
    header, rows = read_csv(out / "cells.csv")
    col = {h: i for i, h in enumerate(header)}
    for m in sample1:
        mine = [r for r in rows if r[col["model"]] == m.id]
        for k, c in enumerate(m.components):
            name = {"u": "u_mm", "v": "v_mm", "theta": "theta_rad"}[c]
            np.testing.assert_array_equal(r13(m.dofs[:, k]), [float(r[col[name]]) for r in mine])
    header, rows = read_csv(out / "reactions.csv")
    for m in sample1:
        mine = [r for r in rows if r[0] == m.id]
        assert m.reactions["part"] == [r[1] for r in mine]
        assert m.reactions["component"] == [r[2] for r in mine]
        np.testing.assert_array_equal(r13(m.reactions["reaction_n"]), [float(r[4]) for r in mine])
    header, rows = read_csv(out / "triangles.csv")
    np.testing.assert_array_equal(sample1.tessellation.triangles, np.array([[int(x) for x in r[1:]] for r in rows]))


def test_dtypes_and_shapes(sample1):
    t = sample1.tessellation
    n, m = t.cell_count, len(t.triangles)
    assert t.nuclei.shape == (n, 2) and t.nuclei.dtype == np.float64
    assert t.cell_areas.shape == (n,) and t.cell_areas.dtype == np.float64
    assert t.cell_offsets.shape == (n + 1,) and t.cell_offsets.dtype == np.int64
    assert t.cell_vertices.shape == (t.cell_offsets[-1], 2) and t.cell_vertices.dtype == np.float64
    assert t.triangles.shape == (m, 3) and t.triangles.dtype == np.int64
    assert t.circumcentres.shape == (m, 2)
    f = len(t.facets)
    assert t.facets.shape == (f, 2) and t.facets.dtype == np.int64
    assert t.facet_ends.shape == (f, 2, 2) and t.facet_ends.dtype == np.float64
    assert len(t.boundary) == n
    np.testing.assert_allclose(t.cell_areas.sum(), t.area, rtol=1e-12)
    assert sample1.kinematics == ["fe-rbsm", "rbsm", "fe-quad4", "spring-network", "fe-allman"]
    for model in sample1:
        c = len(model.components)
        assert model.components[:2] == ["u", "v"] and c in (2, 3)
        assert model.dofs.shape == (n, c) and model.dofs.dtype == np.float64
        k = len(model.cp_areas)
        assert model.cp_cells.shape == (k, 2) and model.cp_cells.dtype == np.int64
        assert model.cp_owner_tri.shape == (k,) and model.cp_owner_tri.dtype == np.int64
        for name in ("cp_positions", "cp_normals"):
            assert getattr(model, name).shape == (k, 2) and getattr(model, name).dtype == np.float64
        for name in ("cp_strain", "cp_stress_ntl", "cp_stress"):
            assert getattr(model, name).shape == (k, 3) and getattr(model, name).dtype == np.float64
        if model.cp_stress_recovered is not None:
            assert model.cp_stress_recovered.shape == (k, 3)
        assert model.steps is None and model.damage is None and model.saved_steps is None
        assert model.residual < 1e-9
        assert model.summary["id"] == model.id
        # The same array object on every access: no copy per access.
        assert model.cp_stress is model.cp_stress
        # sample 1: sigma_yy = 3 MPa exactly for the kinematics exact under uniform strain.
        if model.id in ("fe-rbsm", "fe-quad4", "fe-allman"):
            np.testing.assert_allclose(model.cp_stress[:, 1], 3.0, rtol=1e-8)
    assert sample1["rbsm"] is sample1[1] or sample1["rbsm"].id == sample1[1].id
    with pytest.raises(KeyError):
        sample1["nope"]


def test_kinematics_override_and_registry():
    ids = [k["id"] for k in rbsm.kinematics()]
    assert {"fe-rbsm", "rbsm", "fe-quad4", "spring-network", "fe-allman"} <= set(ids)
    assert all(isinstance(p["range"], tuple) for k in rbsm.kinematics() for p in k["params"])
    r = rbsm.run(rbsm.Case.from_toml(str(SAMPLE1)), kinematics="rbsm")
    assert r.kinematics == ["rbsm"]
    assert "Kinematics" in rbsm.list_text()


def test_from_dict_equals_from_toml():
    import tomllib  # Python >= 3.11; the CI's interpreter

    d = tomllib.loads(SAMPLE1.read_text())
    a = rbsm.run(rbsm.Case.from_dict(d), kinematics=["fe-rbsm"])
    b = rbsm.run(rbsm.Case.from_toml(SAMPLE1), kinematics=["fe-rbsm"])
    np.testing.assert_array_equal(a[0].dofs, b[0].dofs)
    np.testing.assert_array_equal(a[0].cp_stress, b[0].cp_stress)


def test_progress_callback():
    lines = []
    rbsm.run(rbsm.Case.from_toml(SAMPLE1), kinematics="fe-rbsm", progress=lines.append)
    assert any(line.startswith("tessellate") for line in lines)
    assert any("done in" in line for line in lines)

    def boom(line):
        raise RuntimeError("stop")

    with pytest.raises(RuntimeError, match="stop"):
        rbsm.run(rbsm.Case.from_toml(SAMPLE1), kinematics="fe-rbsm", progress=boom)


def test_to_meshio(sample1, tmp_path):
    meshio = pytest.importorskip("meshio")
    mesh = sample1.to_meshio("rbsm")
    assert sum(len(b.data) for b in mesh.cells) == sample1.tessellation.cell_count
    mesh.write(tmp_path / "cells.vtu")
    cps = sample1.to_meshio("fe-rbsm", what="cps")
    assert len(cps.points) == len(sample1["fe-rbsm"].cp_areas)
    assert meshio.read(tmp_path / "cells.vtu").cells
