"""meshio meshes of rbsm's tessellations and results (``Tessellation.to_meshio``,
``Result.to_meshio``); meshio is imported only when they are called."""

import numpy as np


def _require_meshio():
    try:
        import meshio
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "to_meshio needs meshio: pip install meshio"
        ) from e
    return meshio


def _cell_blocks(tess):
    """The cells as meshio blocks grouped by vertex count, and each block's cell ids."""
    verts = tess.cell_vertices
    off = tess.cell_offsets
    counts = np.diff(off)
    points = np.column_stack([verts, np.zeros(len(verts))])
    blocks, ids = [], []
    for k in np.unique(counts):
        idx = np.flatnonzero(counts == k)
        conn = off[idx][:, None] + np.arange(k)[None, :]
        kind = {3: "triangle", 4: "quad"}.get(int(k), "polygon")
        blocks.append((kind, conn))
        ids.append(idx)
    return points, blocks, ids


def tessellation_to_meshio(tess, cell_data=None):
    """The cells of ``tess`` as polygons, with ``cell`` (id) and ``area_mm2`` and the
    ``(n,)`` or ``(n, c)`` arrays of ``cell_data`` (a dict) as cell data."""
    meshio = _require_meshio()
    points, blocks, ids = _cell_blocks(tess)
    data = {"cell": np.arange(tess.cell_count, dtype=np.int64), "area_mm2": tess.cell_areas}
    data.update(cell_data or {})
    cell_data = {name: [np.asarray(a)[idx] for idx in ids] for name, a in data.items()}
    return meshio.Mesh(points, blocks, cell_data=cell_data)


def result_to_meshio(result, kinematics=None, what="cells"):
    """See ``Result.to_meshio``."""
    meshio = _require_meshio()
    m = result[0] if kinematics is None else result[kinematics]
    if what == "cells":
        comps = list(m.components)
        dofs = m.dofs
        disp = np.zeros((dofs.shape[0], 3))
        disp[:, 0] = dofs[:, comps.index("u")]
        disp[:, 1] = dofs[:, comps.index("v")]
        data = {"displacement_mm": disp}
        if "theta" in comps:
            data["theta_rad"] = dofs[:, comps.index("theta")]
        if m.damage is not None and len(m.saved_steps):
            omega = np.zeros(dofs.shape[0])
            last = m.damage[-1]
            np.maximum.at(omega, m.cp_cells[:, 0], last)
            np.maximum.at(omega, m.cp_cells[:, 1], last)
            data["omega_max"] = omega
        return tessellation_to_meshio(result.tessellation, data)
    if what == "cps":
        k = len(m.cp_areas)
        points = np.column_stack([m.cp_positions, np.zeros(k)])
        point_data = {
            "normal": np.column_stack([m.cp_normals, np.zeros(k)]),
            "area_mm2": m.cp_areas,
            "strain_ntl": m.cp_strain,
            "stress_ntl_mpa": m.cp_stress_ntl,
            "stress_mpa": m.cp_stress,
        }
        if m.cp_stress_recovered is not None:
            point_data["stress_rec_mpa"] = m.cp_stress_recovered
        if m.damage is not None and len(m.saved_steps):
            point_data["omega"] = m.damage[-1]
            point_data["kappa"] = m.kappa[-1]
        return meshio.Mesh(
            points,
            [("vertex", np.arange(k, dtype=np.int64)[:, None])],
            point_data=point_data,
        )
    raise ValueError(f"what = {what!r}; want 'cells' or 'cps'")
