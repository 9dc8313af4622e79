"""Shared fixtures: the repository's root, the `rbsm` command to compare with, and the small
cases the tests run."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
CASES = ROOT / "data" / "cases"


def _rbsm_binary():
    """The `rbsm` command: $RBSM_BIN, else target/{release,debug}/rbsm of $CARGO_TARGET_DIR or
    the repository, else `rbsm` on PATH."""
    env = os.environ.get("RBSM_BIN")
    if env:
        return Path(env)
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    for profile in ("release", "debug"):
        p = target / profile / "rbsm"
        if p.exists():
            return p
    found = shutil.which("rbsm")
    return Path(found) if found else None


@pytest.fixture(scope="session")
def rbsm_bin():
    b = _rbsm_binary()
    if b is None or not b.exists():
        pytest.skip("no `rbsm` command: build it (cargo build --release -p rbsm-cli) or set RBSM_BIN")
    return b


def run_cli(rbsm_bin, *args, check=True):
    """Runs the command; returns the CompletedProcess (text)."""
    p = subprocess.run([str(rbsm_bin), *map(str, args)], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"rbsm {' '.join(map(str, args))} failed:\n{p.stderr}")
    return p


# The paper's sample 1 (a 100 mm square in uniaxial tension, s = 5 mm, 400 cells) with every
# kinematics: `data/cases/sample1_ensemble.toml` (its `[ensemble]` is ignored by `rbsm run`).
SAMPLE1 = CASES / "sample1_ensemble.toml"

# A small cracking case: the double-edge-notched strip of data/cases/notched_strip.toml at
# s = 10 mm under load-factor control (a few seconds).
STRIP = """
title = "Notched strip, coarse (tests)"

[material]
E = 30000.0
nu = 0.2
hypothesis = "plane-stress"

[material.damage]
law = "lattice-damage"
f_t = 3.0
G_F = 0.1

[domain]
kind = "polygon"
vertices = [
    [0.0, 0.0], [100.0, 0.0], [100.0, 45.0], [85.0, 45.0], [85.0, 55.0], [100.0, 55.0],
    [100.0, 100.0], [0.0, 100.0], [0.0, 55.0], [15.0, 55.0], [15.0, 45.0], [0.0, 45.0],
]

[tessellation]
kind = "random"
s = 10.0
seed = 3

[kinematics]
ids = ["spring-network"]

[[conditions]]
kind = "displacement"
on = "edge0"
v = 0.0

[[conditions]]
kind = "displacement"
on = "edge0"
at = [50.0, 0.0]
u = 0.0

[[conditions]]
kind = "displacement"
on = "edge6"
v = 1.0

[analysis]
kind = "incremental"
control = "sequential"
stop_load_fraction = 0.05
max_steps = 3000
load = "edge6"
load_component = "v"
save_every = 50
"""
