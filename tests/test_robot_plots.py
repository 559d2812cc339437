"""hopleg plot stride / robot_map: a robot's stride drawn as Fig. 4 draws the leg (two steps
of its periodic gait, left leg in stance in the first, right in the second, the CoM two step
lengths further) and its stored map drawn as Fig. 8 (from a small store written here in the
real format of hopleg map --out)."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hopleg_pin.files import write_atomic

ROOT = Path(__file__).resolve().parent.parent
BIPED = ROOT / "hopleg_pin" / "data" / "biped_deleva1996_male.toml"
COMPASS = ROOT / "hopleg_pin" / "data" / "compass_gait.toml"


def _rows(path: Path) -> tuple[list[str], list[dict]]:
    with path.open(newline="") as fh:
        r = csv.DictReader(fh)
        rows = list(r)
        return list(r.fieldnames), rows


def _hopleg(*args, timeout=240):
    return subprocess.run([sys.executable, "-m", "hopleg_pin.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, cwd=ROOT)


# ------------------------------------------------------------------ stride
@pytest.fixture(scope="module")
def stride(tmp_path_factory):
    from hopleg_pin.plots.robot_stride import stride_figure
    from hopleg_pin.robot.api import robot_params
    out = tmp_path_factory.mktemp("stride")
    files = stride_figure(out, robot_params(str(BIPED), "run"))
    header, rows = _rows(files.csv)
    return files, json.loads(files.json.read_text()), header, rows


@pytest.mark.slow
def test_stride_writes_its_files_and_holds_two_steps(stride):
    from test_plots import _png_ok
    files, meta, header, rows = stride
    assert [p.suffix for p in files.paths()] == [".png", ".svg", ".csv", ".json"]
    _png_ok(files.png)
    assert meta["figure"] == "stride" and meta["source"] and meta["csv_columns"] == header
    assert [s["stance_leg"] for s in meta["steps"]] == ["left", "right"]
    assert [s["stance_contact"] for s in meta["steps"]] == ["toe_l", "toe_r"]
    assert {r["step"] for r in rows} == {"0", "1"}
    for ax in meta["axes"]:
        assert "[" in ax["x"] and "[" in ax["y"], ax     # every axis with its unit
    # the kinematic chain from the model: the biped's named frames, one colour per leg
    sk = meta["skeleton"]
    assert ["hip", "knee_point_l"] in sk["edges"] and ["ankle_point_r", "toe_r"] in sk["edges"]
    assert ["hip", "torso_com"] in sk["edges"]
    legs = dict(zip(map(tuple, sk["edges"]), sk["legs"]))
    assert legs[("ankle_point_l", "toe_l")] == "stance"
    assert legs[("ankle_point_r", "toe_r")] == "strike"
    assert legs[("hip", "torso_com")] == "body"
    assert meta["orbit"]["stable"] is True


@pytest.mark.slow
def test_stride_left_toe_stands_in_the_first_step_the_right_in_the_second(stride):
    _, meta, _, rows = stride
    for step, down, up in (("0", "toe_l", "toe_r"), ("1", "toe_r", "toe_l")):
        stance = [r for r in rows if r["step"] == step and r["phase"] == "stance"]
        assert len(stance) > 20
        assert {r["stance_contact"] for r in stance} == {down}
        z = np.array([float(r[f"{down}_z_m"]) for r in stance])
        x = np.array([float(r[f"{down}_x_m"]) for r in stance])
        assert np.abs(z).max() < 1e-6 and np.ptp(x) < 1e-6      # pinned on the ground
        assert min(float(r[f"{up}_z_m"]) for r in stance) > 0.02   # the other swings
        fz = [float(r["force_z_bw"]) for r in stance]
        assert 2.0 < max(fz) < 6.0                               # a runner's peak, in BW
    flight = [r for r in rows if r["phase"] == "flight"]
    assert flight and all(float(r["force_z_bw"]) == 0.0 for r in flight)


@pytest.mark.slow
def test_stride_com_advances_two_step_lengths(stride):
    _, meta, _, rows = stride
    L = meta["orbit"]["step_length"]
    assert 1.0 < L < 3.0
    assert [s["step_length"] for s in meta["steps"]] == pytest.approx([L, L], rel=1e-6)
    first = {}
    for r in rows:
        first.setdefault(r["step"], float(r["com_x_m"]))
    assert first["1"] - first["0"] == pytest.approx(L, rel=1e-6)   # periodic: one step on
    v = meta["orbit"]["speed"]
    # the last sample is at most one sample (2 ms) before the stride's end
    assert meta["com_advance"] == pytest.approx(2 * L, abs=v * 2.5e-3)
    td = [e for e in meta["events"] if e["kind"] == "touchdown"]
    assert [e["contact"] for e in td] == ["toe_l", "toe_r", "toe_l"]
    assert [e["x"] for e in td] == pytest.approx([0.0, L, 2 * L], abs=1e-6)
    lo = [e for e in meta["events"] if e["kind"] == "lift-off"]
    assert [e["t"] for e in lo] == pytest.approx(
        [s["t_start"] + s["stance_time"] for s in meta["steps"]], abs=1e-9)


def test_stride_skeleton_of_a_robot_without_the_bipeds_frames():
    """The compass gait's tree: the hip and two feet, each leg its contact's colour."""
    from hopleg_pin.plots.robot_stride import skeleton
    from hopleg_pin.robot.api import robot_params
    from hopleg_pin.robot.model import RigidModel
    import pinocchio as pin
    b = RigidModel(robot_params(str(COMPASS)))
    q = pin.neutral(b.model)
    Q = np.array([q, q + 0.3])
    sk = skeleton(b, Q)
    assert sorted(sk.names) == ["foot_1", "foot_2", "hip"]
    got = {(sk.names[a], sk.names[c]): leg for (a, c), leg in zip(sk.edges, sk.leg)}
    assert got == {("hip", "foot_1"): "stance", ("hip", "foot_2"): "strike"}


def test_stride_needs_a_robot_description(tmp_path):
    r = _hopleg("plot", "stride", "--out", tmp_path / "f",
                "--config", ROOT / "hopleg_pin" / "data" / "zelei2019.toml")
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert "not a robot description" in r.stderr
    r = _hopleg("plot", "stride", "--out", tmp_path / "f")
    assert r.returncode == 2 and "needs --config" in r.stderr


@pytest.mark.slow
def test_stride_of_a_gait_that_cannot_be_found_is_a_one_line_error(tmp_path):
    # the passive compass gait uphill: its start falls, Newton has nothing to polish
    r = _hopleg("plot", "stride", "--config", COMPASS, "--set", "ground.slope_deg=3",
                "--out", tmp_path / "f")
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert "Traceback" not in r.stderr and lines[-1].startswith("hopleg plot: error: stride: "
                                                                "no periodic gait")
    assert not list((tmp_path / "f").glob("stride.*"))


# ------------------------------------------------------------------ robot map
X_RANGE, Y_RANGE = [1180.0, 1260.0, 40.0], [0.2, 0.4, 0.1]


def _point(value, radius, v, kind="grid"):
    return dict(value=value, stable=radius < 1.0, spectral_radius=radius,
                multipliers=[[radius, 0.0]], state=[0.0] * 18, kind=kind, period=0.5,
                step_length=0.5 * v, speed=v, mean_velocity=v)


def _sweep(parameter, start, points, bifurcations=()):
    return dict(parameter=parameter, start_value=start, points=points,
                ends=dict(down="reached", up="reached"), bifurcations=list(bifurcations),
                stable_values=[q["value"] for q in points if q["stable"]])


def write_map_store(d: Path, *, config=BIPED, case="run") -> Path:
    """A 3 x 3 map store in the format hopleg map --out writes (spine.json, col_NNN.json
    with the map's identity): E0 1180 ... 1260 by K_v 0.2 ... 0.4; at E0 = 1260 the column
    is unstable from K_v = 0.3 on (a period doubling at 0.27) and no orbit at 0.4."""
    d.mkdir(parents=True, exist_ok=True)
    ident = dict(kind="gait_map", config=str(Path(config).resolve()), case=case, overrides={},
                 x_path="controller.E0", x_range=X_RANGE, y_path="controller.Kv",
                 y_range=Y_RANGE)
    spine = _sweep("controller.E0", 1220.0, [_point(1180.0, 0.73, 3.47),
                                              _point(1220.0, 0.72, 3.60, "start"),
                                              _point(1260.0, 0.74, 3.69)])
    cols = [[_point(0.2, 0.70, 3.52), _point(0.3, 0.73, 3.47, "start"),
             _point(0.4, 0.80, 3.40)],
            [_point(0.2, 0.69, 3.66), _point(0.3, 0.72, 3.60, "start"),
             _point(0.4, 0.90, 3.52)],
            [_point(0.2, 0.95, 3.75), _point(0.3, 1.20, 3.69, "start")]]
    bifs = [[], [], [dict(value=0.27, type="period_doubling", located=True,
                          direction="down", multipliers=[[-1.0, 0.0]])]]
    write_atomic(d / "spine.json", json.dumps(dict(map=ident, result=spine)))
    for i, (pts, b) in enumerate(zip(cols, bifs)):
        write_atomic(d / f"col_{i:03d}.json", json.dumps(dict(
            map=ident, result=_sweep("controller.Kv", 0.3, pts, b))))
    return d


def test_robot_map_from_a_map_store(tmp_path):
    from hopleg_pin.plots.robot_map import load_robot_map, robot_map_figure
    from test_plots import _png_ok
    store = write_map_store(tmp_path / "map")
    m = load_robot_map(store, config=BIPED)
    assert m.x.tolist() == [1180.0, 1220.0, 1260.0] and m.y.tolist() == [0.2, 0.3, 0.4]
    assert m.units == ("J", "m") and m.robot.startswith("running biped")
    files = robot_map_figure(tmp_path / "fig", m)
    _png_ok(files.png)
    header, rows = _rows(files.csv)
    kinds = [r["kind"] for r in rows]
    assert kinds.count("orbit") == 8 and kinds.count("no_orbit") == 1
    assert kinds.count("bifurcation") == 1
    cell = {(float(r["x"]), float(r["y"])): r for r in rows if r["kind"] == "orbit"}
    assert cell[(1260.0, 0.3)]["stable"] == "0" and cell[(1180.0, 0.2)]["stable"] == "1"
    assert float(cell[(1220.0, 0.3)]["mean_velocity_m_per_s"]) == pytest.approx(3.60)
    meta = json.loads(files.json.read_text())
    assert meta["stable"] == 7 and meta["orbits"] == 8 and meta["no_orbit"] == 1
    assert meta["speed_key"] == "mean_velocity"
    assert meta["axes"][0]["x"] == "controller.E0 [J]"
    assert meta["axes"][0]["y"] == "controller.Kv [m]"


def test_robot_map_of_an_interrupted_store_marks_the_missing_column(tmp_path):
    from hopleg_pin.plots.robot_map import load_robot_map
    store = write_map_store(tmp_path / "map")
    (store / "col_001.json").unlink()
    m = load_robot_map(store)
    assert sorted(set(m.missing.values())) == ["no orbit", "not computed"]
    assert sum(w == "not computed" for w in m.missing.values()) == 3


def test_cli_plot_robot_map_and_its_errors(tmp_path):
    store = write_map_store(tmp_path / "map")
    r = _hopleg("plot", "robot_map", "--config", BIPED, "--from", store, "--out",
                tmp_path / "fig", "--no-svg", "--json")
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout)
    assert got[0]["figure"] == "robot_map"
    assert (tmp_path / "fig" / "robot_map.png").is_file()
    for args, words in ((("--from", store, "--config", COMPASS), "not the map's description"),
                        (("--from", tmp_path), "no spine.json"),
                        ((), "needs --from")):
        r = _hopleg("plot", "robot_map", "--out", tmp_path / "g", *args)
        assert r.returncode == 2, r.stderr
        assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
        assert words in r.stderr, r.stderr
