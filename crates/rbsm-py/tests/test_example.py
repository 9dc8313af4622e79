"""The worked example `examples/python/size_effect.py` runs (two small depths)."""

import os
import subprocess
import sys

from conftest import ROOT


def test_size_effect_example(tmp_path):
    env = dict(os.environ, RBSM_EXAMPLE_QUICK="1", RBSM_EXAMPLE_OUT=str(tmp_path))
    p = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "python" / "size_effect.py")],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
    )
    assert p.returncode == 0, p.stdout + p.stderr
    assert "size-effect law" in p.stdout
    assert (tmp_path / "largest_beam" / "summary.json").exists()
