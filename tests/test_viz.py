"""Viewer layer without a browser or server: geometry, frames, the offline HTML, the CLI."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest

from hopleg_pin.viz import export_html, sample_frames
from hopleg_pin.viz.model import MESH_POINTS, human_mesh_dir, leg_geometry
from hopleg_pin.viz.static import external_references

from test_viz_helpers import decode_commands, synthetic_trajectory


@pytest.fixture(scope="module")
def traj(leg):
    return synthetic_trajectory(leg)


def test_package_imports_without_meshcat_or_a_display():
    code = ("import sys, hopleg_pin.viz, hopleg_pin.cli.view, hopleg_pin.viz.browser\n"
            "bad = [m for m in ('meshcat', 'pinocchio.visualize', 'zmq', 'tornado') "
            "if m in sys.modules]\n"
            "print(bad); sys.exit(1 if bad else 0)")
    env = {"PATH": "/usr/bin:/bin", "HOME": "/nonexistent"}       # no DISPLAY
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr


# ---------------------------------------------------------------------- geometry
def _world(gdata, gm, name, raw):
    g = gm.geometryObjects[gm.getGeometryId(name)]
    M = gdata.oMg[gm.getGeometryId(name)]
    return M.act(np.asarray(g.meshScale) * np.asarray(raw, dtype=float))


@pytest.mark.skipif(human_mesh_dir() is None, reason="example-robot-data meshes not installed")
def test_human_meshes_land_on_the_model_points(leg):
    geo = leg_geometry(leg)
    assert geo.uses_meshes
    gm = geo.visual_model
    gdata = pin.GeometryData(gm)
    rng = np.random.default_rng(0)
    for q in (leg.standing_configuration(),
              leg.standing_configuration() + rng.uniform(-0.4, 0.4, 6)):
        pin.forwardKinematics(leg.model, leg.data, leg.to_pin(q))
        pin.updateGeometryPlacements(leg.model, leg.data, gm, gdata)
        P = {k: np.array([v[0], 0.0, v[1]]) for k, v in leg.points(q).items()}
        mp = MESH_POINTS
        checks = [("foot_stance", mp["foot"]["ankle"], "B"), ("foot_stance", mp["foot"]["toe"], "A"),
                  ("foot_flight", mp["foot"]["toe"], "A"),
                  ("shank", mp["lowerleg"]["knee"], "C"), ("shank", mp["lowerleg"]["ankle"], "B"),
                  ("thigh", mp["upperleg"]["hip"], "D"), ("thigh", mp["upperleg"]["knee"], "C")]
        for name, raw, point in checks:
            np.testing.assert_allclose(_world(gdata, gm, name, raw), P[point], atol=1e-8,
                                       err_msg=f"{name} -> {point}")
    # standing: the meshes face forward (+x) and the heel is behind the ankle
    q = leg.standing_configuration()
    pin.forwardKinematics(leg.model, leg.data, leg.to_pin(q))
    pin.updateGeometryPlacements(leg.model, leg.data, gm, gdata)
    for name in ("foot_stance", "shank", "thigh"):
        R = gdata.oMg[gm.getGeometryId(name)].rotation
        assert R[0, 0] > 0.3, name               # mesh x (forward) -> world +x
        assert abs(R[1, 2]) > 0.99, name         # mesh z (lateral) -> world +-y
    heel = _world(gdata, gm, "foot_stance", (-9.5, -11.4, 0.0))
    assert heel[0] < leg.points(q)["B"][0]


def test_primitives_and_names(leg):
    geo = leg_geometry(leg, meshes=False)
    names = [g.name for g in geo.visual_model.geometryObjects]
    assert not geo.uses_meshes
    for n in ("foot_flight", "foot_stance", "shank", "thigh", "wheel_disc", "wheel_mark",
              "point_A", "point_D"):
        assert n in names
    assert all(g.meshPath in ("", "BOX", "SPHERE", "CYLINDER") or not g.meshPath.endswith(".STL")
               for g in geo.visual_model.geometryObjects)
    np.testing.assert_allclose(geo.lengths, [leg.params.body.segment_length(i) for i in (1, 2, 3)])


def test_wheel_mark_turns_with_the_absolute_wheel_angle(leg):
    geo = leg_geometry(leg, meshes=False)
    gm = geo.visual_model
    gdata = pin.GeometryData(gm)
    q = leg.standing_configuration()
    dirs = []
    for thr in (0.0, 0.7):
        q[5] = thr
        pin.forwardKinematics(leg.model, leg.data, leg.to_pin(q))
        pin.updateGeometryPlacements(leg.model, leg.data, gm, gdata)
        d = gdata.oMg[gm.getGeometryId("wheel_mark")].translation - leg.data.oMi[6].translation
        dirs.append(math.atan2(d[2], d[0]))
    assert dirs[1] - dirs[0] == pytest.approx(0.7, abs=1e-9)   # psi grows with thr


# ---------------------------------------------------------------------- frames
def test_sample_frames_true_time_scale(traj):
    T = traj.t[-1] - traj.t[0]
    fr = sample_frames(traj, fps=50, speed=1.0)
    assert fr.tau[-1] == pytest.approx(T)
    assert fr.t[-1] == pytest.approx(traj.t[-1])
    assert len(fr) == pytest.approx(T * 50 + 1, abs=1)
    np.testing.assert_allclose(fr.t, fr.tau)          # speed 1: playback time = sim time
    slow = sample_frames(traj, fps=50, speed=0.5)
    assert slow.tau[-1] == pytest.approx(2 * T)
    assert list(fr.phase[fr.t < 0.199]) == ["stance"] * int(np.sum(fr.t < 0.199))
    assert set(fr.phase[fr.t > 0.201]) == {"flight"}
    # q interpolated: the apex of the flight
    i = np.argmin(abs(fr.t - 0.4))
    assert fr.q[i, 1] == pytest.approx(0.5 * 9.81 * 0.2 * 0.2, rel=1e-6)


def test_sample_frames_rejects_bad_input(traj):
    with pytest.raises(ValueError, match="speed"):
        sample_frames(traj, speed=0)
    with pytest.raises(ValueError, match="fps"):
        sample_frames(traj, fps=-1)


# ---------------------------------------------------------------------- offline HTML
def test_export_html_is_one_self_contained_file(tmp_path, leg, traj):
    path = export_html(traj, tmp_path / "leg.html", leg=leg, fps=30, title="synthetic")
    page = path.read_text()
    assert external_references(page) == []
    assert "<script src" not in page.lower() and "<link" not in page.lower()
    assert "MeshCat.Viewer" in page and len(page) > 500_000       # viewer script inlined
    cmds = decode_commands(page)
    kinds = [c["type"] for c in cmds]
    assert kinds.count("set_animation") == 1
    meshes = [c for c in cmds if c["type"] == "set_object"
              and c["object"].get("geometries")
              and c["object"]["geometries"][0].get("type") == "_meshfile"]
    if human_mesh_dir() is not None:
        assert len(meshes) >= 4                        # foot x2, shank, knee, thigh
    anim = next(c for c in cmds if c["type"] == "set_animation")
    assert anim["options"]["repetitions"] == math.inf  # loops
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    fr = sample_frames(traj, fps=30)
    stance = next(p for p in clips if p.endswith("/visuals/foot_stance"))
    vis_track = next(t for t in clips[stance]["tracks"] if t["name"] == ".visible")
    for key in vis_track["keys"]:
        k = int(round(key["time"]))
        assert key["value"] == (fr.phase[k] == "stance")
    # every leg part moves with a keyframe per frame; the root follows the camera target
    thigh = next(p for p in clips if p.endswith("/visuals/thigh"))
    pos = next(t for t in clips[thigh]["tracks"] if t["name"] == ".position")
    assert len(pos["keys"]) == len(fr)
    assert "/meshcat/hopleg" in clips
    # the impact markers appear at the touchdowns
    impacts = [p for p in clips if "/events/impact" in p]
    assert len(impacts) == 2


def test_export_html_accepts_a_simulation_result(tmp_path):
    from hopleg_pin.leg.hybrid.simulate import simulate

    res = simulate(case="A", hops=1)
    path = export_html(res, tmp_path / "a.html")
    assert path.stat().st_size > 500_000


# ---------------------------------------------------------------------- CLI
def test_cli_html(tmp_path, capsys):
    from hopleg_pin.cli import view as cli_view

    out = tmp_path / "view.html"
    rc = cli_view.main(["--case", "A", "--hops", "1", "--html", str(out)])
    captured = capsys.readouterr()
    assert rc == 0, captured.err
    assert out.is_file() and "wrote" in captured.out
    assert external_references(out.read_text()) == []


def test_cli_parser_wiring():
    import argparse

    from hopleg_pin.cli import view as cli_view

    top = argparse.ArgumentParser(prog="hopleg")
    sub = top.add_subparsers(dest="command")
    cli_view.add_parser(sub)
    a = top.parse_args(["view", "--case", "B", "--speed", "0.5", "--loop", "--port", "7010"])
    assert a.func is cli_view.main and a.case == "B" and a.speed == 0.5 and a.loop
    assert a.port == 7010 and a.html is None


@pytest.mark.parametrize("argv, msg", [
    (["--set", "control.nonexistent=1"], "nonexistent"),
    (["--set", "Kv"], "--set"),
    (["--speed", "0"], "--speed"),
    (["--hops", "0"], "--hops"),
    (["--case", "Z", "--html", "x.html"], "case"),
    (["--config", "/nonexistent.toml", "--html", "x.html"], "--config"),
    (["--trajectory", "/nonexistent.npz", "--html", "x.html"], "--trajectory"),
])
def test_cli_errors_are_one_line(argv, msg, capsys, tmp_path, monkeypatch):
    from hopleg_pin.cli import view as cli_view

    monkeypatch.chdir(tmp_path)
    argv = [a if a != "x.html" else str(tmp_path / "x.html") for a in argv]
    if "--html" not in argv:
        argv += ["--html", str(tmp_path / "x.html")]
    rc = cli_view.main(argv)
    err = capsys.readouterr().err
    assert rc == 2
    assert msg in err and "Traceback" not in err


def test_cli_orbit_uses_a_provider(tmp_path, leg, capsys):
    from hopleg_pin.cli import view as cli_view

    seen = []

    def provider(leg_):
        seen.append(leg_)
        return synthetic_trajectory(leg_)

    rc = cli_view.main(["--orbit", "--case", "B", "--html", str(tmp_path / "o.html")],
                       orbit_trajectory=provider)
    assert rc == 0, capsys.readouterr().err
    assert seen and seen[0].params.control.Kv == leg.params.case("B").control.Kv


def test_load_trajectory_roundtrip(tmp_path):
    from hopleg_pin.leg.hybrid.simulate import simulate
    from hopleg_pin.leg.hybrid.trajectory_io import load_trajectory

    tr = simulate(case="A", hops=1, sample_dt=5e-3).trajectory
    for suffix in (".npz", ".csv"):
        p = tr.save(tmp_path / f"tr{suffix}")
        back = load_trajectory(p)
        np.testing.assert_allclose(back.q, tr.q, atol=1e-9)
        assert list(back.phase) == list(tr.phase)
        names = [n for _, n in back.events]
        assert names[0] == "touchdown" and "liftoff" in names
