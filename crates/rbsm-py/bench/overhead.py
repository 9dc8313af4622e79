"""The overhead of the Python layer on a 10^5-cell linear solve against the `rbsm` command
(docs/src/python.md, "Overhead").

    python crates/rbsm-py/bench/overhead.py path/to/release/rbsm [repeats]

The case: the FE-RBSM in uniaxial tension on a 316.2 mm square at s = 1 mm (about 10^5 cells),
every default output (cells.csv, contact_points.csv, reactions.csv, triangles.csv). Alternating
runs of `rbsm run --quiet` (the process) and, in this process, `rbsm.run(case)` alone and
followed by `result.write(folder)`; the least wall-clock and the least CPU time (user + system,
all threads: the steadier figure on a loaded machine) of each are reported.
"""

import os
import resource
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

    def children_cpu():
        r = resource.getrusage(resource.RUSAGE_CHILDREN)
        return r.ru_utime + r.ru_stime

    def own_cpu():
        r = resource.getrusage(resource.RUSAGE_SELF)
        return r.ru_utime + r.ru_stime

    for k in range(repeats):
        t, u = time.perf_counter(), children_cpu()
        subprocess.run(
            [str(binary), "run", str(case_file), "--out", str(tmp / "cli"), "--quiet"],
            check=True,
            stdout=subprocess.DEVNULL,
        )
        cli.append((time.perf_counter() - t, children_cpu() - u))
        t, u = time.perf_counter(), own_cpu()
        result = rbsm.run(case)
        py_run.append((time.perf_counter() - t, own_cpu() - u))
        result.write(tmp / "py")
        py_write.append((time.perf_counter() - t, own_cpu() - u))
        cells = result.tessellation.cell_count
        del result
    print(f"{cells} cells, best of {repeats} (wall s, CPU s), load average {os.getloadavg()[0]:.1f}:")
    c = [min(x[i] for x in cli) for i in (0, 1)]
    for name, runs in (("rbsm run (the command)", cli), ("rbsm.run(case)", py_run), ("rbsm.run(case) + write", py_write)):
        b = [min(x[i] for x in runs) for i in (0, 1)]
        print(
            f"  {name:24s} wall {b[0]:7.3f} ({100 * (b[0] - c[0]) / c[0]:+6.1f} %)"
            f"  CPU {b[1]:7.3f} ({100 * (b[1] - c[1]) / c[1]:+6.1f} %)"
        )
    same = all(
        (tmp / "cli" / n).read_bytes() == (tmp / "py" / n).read_bytes()
        for n in ("cells.csv", "contact_points.csv", "reactions.csv", "triangles.csv")
    )
    print(f"  the files equal the command's: {same}")


if __name__ == "__main__":
    main()
