"""A user's array of nuclei round-trips: the tessellation of a case, handed back as nuclei,
gives the same tessellation and the same solution bit for bit, as `rbsm mesh` then
`[tessellation] kind = "points"` does with files."""

import numpy as np

import rbsm
from conftest import CASES, SAMPLE1

ARRAYS = ("nuclei", "cell_areas", "cell_vertices", "cell_offsets", "facets", "facet_ends", "triangles", "circumcentres")


def same_tessellation(a, b):
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert a.boundary == b.boundary


def test_round_trip_with_and_without_tags():
    case = rbsm.Case.from_toml(SAMPLE1)
    t = rbsm.tessellate(case)
    n = t.to_nuclei()
    assert len(n) == t.cell_count and n.points.shape == (t.cell_count, 2)
    same_tessellation(t, rbsm.tessellate(case.with_nuclei(n)))
    # Tags are recognised by position; a plain (n, 2) array is enough.
    same_tessellation(t, rbsm.tessellate(case, nuclei=rbsm.Nuclei(t.nuclei)))
    a = rbsm.run(case, kinematics="fe-rbsm")
    b = rbsm.run(case, kinematics="fe-rbsm", nuclei=rbsm.Nuclei(t.nuclei))
    np.testing.assert_array_equal(a[0].dofs, b[0].dofs)
    np.testing.assert_array_equal(a[0].cp_stress, b[0].cp_stress)


def test_a_users_lattice_equals_the_points_file():
    # data/cases/hexagonal_points.toml reads hexagonal_nuclei.csv; the same points as an array.
    case = rbsm.Case.from_toml(CASES / "hexagonal_points.toml")
    rows = np.genfromtxt(CASES / "hexagonal_nuclei.csv", delimiter=",", names=True, dtype=None, encoding="utf-8")
    pts = np.column_stack([rows["x_mm"], rows["y_mm"]])
    same_tessellation(rbsm.tessellate(case), rbsm.tessellate(case, nuclei=rbsm.Nuclei(pts)))


def test_integer_arrays_are_converted():
    n = rbsm.Nuclei(np.array([[0, 0], [1, 2]], dtype=np.int32))
    assert n.points.dtype == np.float64 and n.points.tolist() == [[0.0, 0.0], [1.0, 2.0]]
