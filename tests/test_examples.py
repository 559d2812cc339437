"""The README's Python example and the scripts in examples/ run as written (headless)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def run_python(args, cwd):
    env = dict(os.environ, MPLBACKEND="Agg",
               PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    r = subprocess.run([sys.executable, *args], capture_output=True, text=True, cwd=cwd,
                       env=env, timeout=900)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "Traceback" not in r.stderr
    return r.stdout


def readme_python_block() -> str:
    """The first ```python block under the README's "## Python API" heading."""
    text = (ROOT / "README.md").read_text()
    section = text[text.index("\n## Python API\n"):]
    m = re.search(r"```python\n(.*?)```", section, re.S)
    assert m, "no python block under ## Python API"
    return m.group(1)


@pytest.mark.slow
def test_readme_python_example_runs_as_written(tmp_path):
    code = readme_python_block()
    assert "hl.orbit(" in code and "hl.sweep(" in code and "hl.simulate(" in code
    out = run_python(["-c", code], cwd=tmp_path).splitlines()
    assert out[0] == "completed ['0.688 m', '0.688 m', '0.688 m']"   # on the orbit
    converged, stable, radius, v, _ = out[1].split()
    assert (converged, stable) == ("True", "True") and 0.5 < float(radius) < 1.0
    assert 0.0 < float(v) < 1.367           # slower than A (K_v 0.4) at K_v 0.3 (Fig. 7)
    assert out[3].startswith("0.4 True 1.367") and out[4].startswith("0.45 True")
    assert out[-1] == "490.44"


def test_example_simulate_and_look(tmp_path):
    out = run_python([str(ROOT / "examples/simulate_and_look.py"), str(tmp_path / "a.html"),
                      "--hops", "2"], cwd=tmp_path)
    rows = [line.split() for line in out.splitlines() if re.match(r"\s+\d+\s", line)]
    assert out.startswith("status: completed, 2 hops") and len(rows) == 2
    # started on the orbit: both hops alike, apex well below the 2 m of the standing start
    assert rows[0][1:] == rows[1][1:] and float(rows[0][2]) < 1.0
    assert (tmp_path / "a.html").stat().st_size > 100_000


def test_example_orbit_multipliers(tmp_path):
    out = run_python([str(ROOT / "examples/orbit_multipliers.py")], cwd=tmp_path)
    mus = [float(m) for m in re.findall(r"\|mu\| = ([0-9.]+)", out)]
    radius = float(re.search(r"spectral radius ([0-9.]+): stable", out).group(1))
    assert len(mus) == 7 and max(mus) == pytest.approx(radius, abs=1e-5)
    assert radius == pytest.approx(0.747, abs=2e-3)       # case A (README, cache)


@pytest.mark.slow
def test_example_sweep_and_plot(tmp_path):
    png = tmp_path / "kv.png"
    out = run_python([str(ROOT / "examples/sweep_and_plot.py"), str(png), "--to", "0.45"],
                     cwd=tmp_path)
    rows = [line.split() for line in out.splitlines() if re.match(r"\s+0\.\d+\s+(yes|no)", line)]
    assert [float(r[0]) for r in rows] == [0.4, 0.45]
    v = [float(r[3]) for r in rows]
    assert v[1] > v[0] > 0                   # v grows with K_v (the paper's Fig. 7)
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        assert "matplotlib is not installed" in out
        return
    from PIL import Image
    img = Image.open(png).convert("L")
    lo, hi = img.getextrema()
    assert hi - lo > 100                     # not a blank figure
