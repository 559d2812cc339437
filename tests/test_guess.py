"""``--guess FILE``: a touchdown state from an orbit JSON, a points.csv row or a list of
numbers; bad files are one-line errors naming the file and what is allowed."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from hopleg_pin.errors import InputError
from hopleg_pin.leg.cache import load_cache
from hopleg_pin.studies.guess import load_guess

X_A = np.array(load_cache()["A"]["touchdown_state"])


def _points_csv(path, states):
    cols = ["value", "direction", *[f"x{i}" for i in range(12)], "kind"]
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, cols)
        w.writeheader()
        for k, x in enumerate(states):
            w.writerow(dict(value=0.1 * k, direction=1, kind="grid",
                            **{f"x{i}": repr(float(v)) for i, v in enumerate(x)}))


def test_every_accepted_form_gives_the_state(tmp_path):
    (tmp_path / "orbit.json").write_text(json.dumps({"touchdown_state": X_A.tolist(),
                                                     "converged": True}))
    (tmp_path / "list.json").write_text(json.dumps(X_A.tolist()))
    (tmp_path / "state.txt").write_text("\n".join(f"{float(v)!r}," for v in X_A))
    other = X_A + 0.01
    _points_csv(tmp_path / "points.csv", [other, X_A])
    for spec in ("orbit.json", "list.json", "state.txt", "points.csv", "points.csv:1"):
        np.testing.assert_array_equal(load_guess(str(tmp_path / spec)), X_A)
    np.testing.assert_array_equal(load_guess(str(tmp_path / "points.csv:0")), other)


@pytest.mark.parametrize("name,content,needle", [
    ("missing.json", None, "no such file"),
    ("bad.json", "{not json", "not JSON"),
    ("keys.json", '{"state": [1, 2]}', "no 'touchdown_state' key"),
    ("short.txt", "1 2 3", "3 numbers; allowed: exactly 12"),
    ("words.txt", "a b c", "not a list of numbers"),
    ("nan.json", json.dumps([float("nan")] * 12).replace("NaN", "NaN"), "not finite"),
])
def test_bad_files_are_named_errors(tmp_path, name, content, needle):
    if content is not None:
        (tmp_path / name).write_text(content)
    with pytest.raises(InputError) as e:
        load_guess(str(tmp_path / name))
    assert needle in str(e.value) and name in str(e.value)


def test_a_csv_row_that_does_not_exist(tmp_path):
    _points_csv(tmp_path / "points.csv", [X_A])
    with pytest.raises(InputError, match=r"row 5 does not exist; allowed: 0..0"):
        load_guess(str(tmp_path / "points.csv:5"))
    (tmp_path / "other.csv").write_text("a,b\n1,2\n")
    with pytest.raises(InputError, match="no rows with columns x0..x11"):
        load_guess(str(tmp_path / "other.csv"))


def _hopleg(*args):
    return subprocess.run([sys.executable, "-m", "hopleg_pin.cli", *args],
                          capture_output=True, text=True, timeout=600)


def test_cli_guess_missing_file_exits_2_before_any_work(tmp_path):
    for cmd in (["orbit", "--case", "A"],
                ["sweep", "--case", "A", "--param", "control.Kv", "--from", "0.3", "--to",
                 "0.5", "--step", "0.1", "--out", str(tmp_path / "sw")],
                ["map", "--case", "A", "--x", "control.E0", "--x-range", "900", "1000", "100",
                 "--y", "control.Kv", "--y-range", "0.3", "0.5", "0.1"]):
        r = _hopleg(*cmd, "--guess", str(tmp_path / "nope.json"))
        assert r.returncode == 2, (cmd, r.stderr)
        assert "Traceback" not in r.stderr and "nope.json" in r.stderr
        assert "no such file" in r.stderr
    assert not (tmp_path / "sw").exists()


def test_cli_orbit_starts_from_the_guess(tmp_path):
    """An orbit JSON written by ``hopleg orbit`` is a guess: Newton starts from it (said on
    stderr) and lands on the same orbit."""
    (tmp_path / "orbit.json").write_text(json.dumps({"touchdown_state": X_A.tolist()}))
    r = _hopleg("orbit", "--case", "A", "--json", "--guess", str(tmp_path / "orbit.json"))
    assert r.returncode == 0, r.stderr
    assert "Newton from the given guess" in r.stderr
    d = json.loads(r.stdout)
    assert d["converged"] is True
    np.testing.assert_allclose(d["touchdown_state"], X_A, atol=1e-6)
