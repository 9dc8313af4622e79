"""The overhead of the Python layer on a 10^5-cell linear solve against the `rbsm` command
(docs/src/python.md, "Overhead").

    python crates/rbsm-py/bench/overhead.py path/to/release/rbsm [repeats]

The case: the FE-RBSM in uniaxial tension on a 316.2 mm square at s = 1 mm (about 10^5 cells),
every default output (cells.csv, contact_points.csv, reactions.csv, triangles.csv). Alternating
runs of `rbsm run --quiet` (the process, wall clock) and, in this process, `rbsm.run(case)`
alone and followed by `result.write(folder)`; the least of each is reported.
"""

import subprocess
import sys
import tempfile
import time
from pathlib import Path

import rbsm

CASE = """
title = "10^5 FE-RBSM cells, uniaxial tension (overhead of the Python layer)"
[material]
E = 30000.0
nu = 0.2
hypothesis = "plane-stress"
[domain]
kind = "rectangle"
min = [-158.11388300841898, -158.11388300841898]
max = [158.11388300841898, 158.11388300841898]
[tessellation]
kind = "random"
s = 1.0
[kinematics]
ids = ["fe-rbsm"]
[[conditions]]
kind = "affine"
on = "bottom"
B = [[0.0, 0.0], [0.0, 1e-4]]
components = ["v"]
[[conditions]]
kind = "affine"
on = "top"
B = [[0.0, 0.0], [0.0, 1e-4]]
components = ["v"]
[[conditions]]
kind = "displacement"
on = "bottom"
at = [0.0, -158.11388300841898]
u = 0.0
"""


def main():
    binary = Path(sys.argv[1])
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    tmp = Path(tempfile.mkdtemp())
    case_file = tmp / "case.toml"
    case_file.write_text(CASE)
    case = rbsm.Case.from_toml(case_file)
    cli, py_run, py_write = [], [], []
    cells = None
    for k in range(repeats):
        t = time.perf_counter()
        subprocess.run([str(binary), "run", str(case_file), "--out", str(tmp / "cli"), "--quiet"], check=True)
        cli.append(time.perf_counter() - t)
        t = time.perf_counter()
        result = rbsm.run(case)
        py_run.append(time.perf_counter() - t)
        result.write(tmp / "py")
        py_write.append(time.perf_counter() - t)
        cells = result.tessellation.cell_count
        del result
    c, r, w = min(cli), min(py_run), min(py_write)
    print(f"{cells} cells, best of {repeats}:")
    print(f"  rbsm run (process)            {c:7.3f} s")
    print(f"  rbsm.run(case)                {r:7.3f} s  ({100 * (r - c) / c:+.1f} % of the command)")
    print(f"  rbsm.run(case) + write        {w:7.3f} s  ({100 * (w - c) / c:+.1f} % of the command)")
    same = all(
        (tmp / "cli" / n).read_bytes() == (tmp / "py" / n).read_bytes()
        for n in ("cells.csv", "contact_points.csv", "reactions.csv", "triangles.csv")
    )
    print(f"  the files equal the command's: {same}")


if __name__ == "__main__":
    main()
