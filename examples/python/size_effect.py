# %% [markdown]
# # The size effect of a notched beam, from Python
#
# Notched three-point bending (the geometry of `rbsm-fracture-benchmarks`' beam): depth D,
# span 4D, an overhang of one cell size s beyond each support, a central notch D/3 deep and
# 2 mm wide. It is drawn upside down (the notch from the top face, the supports on the top
# face, the load pushing the bottom face up), so that the load and its reaction are positive.
# Each depth is one `rbsm.run` of a case built as a dict: a sequentially linear analysis
# (`control = "sequential"`) of the spring network. The nominal strength
# sigma_N = 1.5 P_max (4D) / (t D^2) falls with the size, as Bazant's law
# sigma_N = B f_t / sqrt(1 + D/D_0) says; the fit gives B and D_0.
#
# Run it as a script (`python examples/python/size_effect.py`) or cell by cell (`# %%`) in
# VS Code or Jupyter. `RBSM_EXAMPLE_QUICK=1` runs two small depths (what the tests do);
# `RBSM_EXAMPLE_OUT` is the output folder (default `scratch/size_effect`).

# %%
import os
import time
from pathlib import Path

import numpy as np

import rbsm

QUICK = os.environ.get("RBSM_EXAMPLE_QUICK") == "1"
OUT = Path(os.environ.get("RBSM_EXAMPLE_OUT", "scratch/size_effect"))
OUT.mkdir(parents=True, exist_ok=True)
S = 4.0  # mean cell size (mm)
DEPTHS = [30.0, 45.0] if QUICK else [30.0, 60.0, 120.0]  # mm
F_T, G_F, E = 3.0, 0.1, 30000.0  # MPa, N/mm, MPa


def beam(depth, s=S, seed=1):
    """The case of the beam of depth `depth` (mm) as a dict with the case file's keys."""
    span = 4.0 * depth
    length = span + 2.0 * s
    a0, h = depth / 3.0, 1.0
    mid = 0.5 * length
    return {
        "title": f"Notched beam, D = {depth} mm",
        "material": {
            "E": E,
            "nu": 0.2,
            "hypothesis": "plane-stress",
            "damage": {"law": "lattice-damage", "f_t": F_T, "G_F": G_F},
        },
        "domain": {
            "kind": "polygon",  # edge6 and edge2: the top face left and right of the notch
            "vertices": [
                [0.0, 0.0], [length, 0.0], [length, depth], [mid + h, depth],
                [mid + h, depth - a0], [mid - h, depth - a0], [mid - h, depth], [0.0, depth],
            ],
        },
        "tessellation": {"kind": "random", "s": s, "seed": seed},
        "kinematics": {"ids": ["spring-network"]},
        # The load: the bottom nuclei within s of mid-span, pushed up by 1 mm at λ = 1.
        "parts": {"load": {"kind": "segment", "a": [mid - s, 0.0], "b": [mid + s, 0.0]}},
        "conditions": [
            {"kind": "displacement", "on": "edge6", "at": [s, depth], "u": 0.0, "v": 0.0},
            {"kind": "displacement", "on": "edge2", "at": [s + span, depth], "v": 0.0},
            {"kind": "displacement", "on": "load", "v": 1.0},
        ],
        "output": {"contact_points": False},
        "analysis": {
            "kind": "incremental",
            "control": "sequential",
            "stop_load_fraction": 0.05,
            "max_steps": 20000,
            "load": "load",
            "load_component": "v",
            "save_every": 100000,  # per-step files at the peak and the last event only
        },
    }


# %% The loop over depths: one run each, the curve and the peak from the steps table.
rows = []
results = {}
for depth in DEPTHS:
    t0 = time.perf_counter()
    result = rbsm.run(rbsm.Case.from_dict(beam(depth)))
    m = result["spring-network"]
    p = m.steps["reaction_n"]
    sigma_n = 1.5 * p.max() * 4.0 * depth / depth**2  # t = 1 mm
    rows.append((depth, result.tessellation.cell_count, len(p), p.max(), sigma_n, time.perf_counter() - t0))
    results[depth] = result
    print(
        f"D = {depth:6.1f} mm: {rows[-1][1]:5d} cells, {rows[-1][2]:5d} events, "
        f"P_max = {p.max():8.2f} N, sigma_N = {sigma_n:.3f} MPa ({rows[-1][5]:.1f} s)"
    )

# %% Bazant's size-effect law: 1 / sigma_N^2 is linear in D.
d = np.array([r[0] for r in rows])
sn = np.array([r[4] for r in rows])
slope, intercept = np.polyfit(d, 1.0 / sn**2, 1)
d0 = intercept / slope
b = 1.0 / (F_T * np.sqrt(intercept))
print(f"size-effect law: B = {b:.3f}, D0 = {d0:.1f} mm")
assert np.all(np.diff(sn) < 0), "the nominal strength falls with the size"

# %% The curves and the fit (matplotlib, when installed).
try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    plt = None
    print("matplotlib is not installed: no figure (pip install matplotlib)")
if plt is not None:
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    for depth, result in results.items():
        s = result[0].steps
        ax1.plot(s["displacement_mm"], s["reaction_n"], label=f"D = {depth:g} mm")
    ax1.set_xlabel("load-point displacement (mm)")
    ax1.set_ylabel("P (N)")
    ax1.legend()
    dd = np.geomspace(d.min() / 2, d.max() * 2, 50)
    ax2.loglog(d, sn, "o", label="rbsm")
    ax2.loglog(dd, b * F_T / np.sqrt(1 + dd / d0), "-", label=f"B = {b:.2f}, D0 = {d0:.0f} mm")
    ax2.set_xlabel("D (mm)")
    ax2.set_ylabel("sigma_N (MPa)")
    ax2.legend()
    fig.tight_layout()
    fig.savefig(OUT / "size_effect.png", dpi=120)
    print(f"wrote {OUT / 'size_effect.png'}")

# %% The largest beam's cracks for ParaView (meshio, when installed), and rbsm's own files.
largest = results[DEPTHS[-1]]
try:
    mesh = largest.to_meshio()
    mesh.write(OUT / "largest_beam.vtu")
    print(f"wrote {OUT / 'largest_beam.vtu'} (cell data omega_max: the cracks)")
except ImportError:
    print("meshio is not installed: no VTU from Python (pip install meshio)")
print(f"wrote {largest.write(OUT / 'largest_beam')}")
