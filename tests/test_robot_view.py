"""``hopleg view --config ROBOT.toml``: a walker of the robot layer drawn from its URDF
(hopleg_pin/viz/robot.py), as one offline HTML file or live; bad input in one line."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from hopleg_pin.robot.description import load_robot
from hopleg_pin.viz.robot import (export_robot_html, play_robot, robot_frames,
                                  robot_geometry, simulate_for_view)
from hopleg_pin.viz.static import external_references

from test_viz_helpers import decode_commands

ROOT = Path(__file__).resolve().parents[1]
COMPASS = ROOT / "hopleg_pin" / "data" / "compass_gait.toml"
WHEEL = ROOT / "examples" / "rimless_wheel.toml"
STEPS = 4
FPS = 30.0
LINKS = {"compass": ["leg_1_0", "leg_2_0"],
         "wheel": ["hub_0"] + [f"spoke_{k}_segment" for k in range(10)]}


@pytest.fixture(scope="module")
def runs():
    """STEPS steps of each walker from its periodic gait (found as `hopleg orbit` does)."""
    return {name: simulate_for_view(load_robot(f), STEPS)
            for name, f in (("compass", COMPASS), ("wheel", WHEEL))}


def _n_frames(duration: float, fps: float) -> int:
    n = int(math.floor(duration * fps + 1e-9)) + 1
    return n + (1 if (n - 1) / fps < duration - 1e-12 else 0)   # ends on the last strike


@pytest.mark.parametrize("name", ["compass", "wheel"])
def test_html_is_one_file_with_a_track_per_link(name, runs, tmp_path):
    run = runs[name]
    assert run.source == "gait" and len(run.sim.steps) == STEPS
    path, scene = export_robot_html(run.system, run.sim, tmp_path / "walker.html", fps=FPS,
                                    return_scene=True)
    assert sorted(tmp_path.iterdir()) == [path]                 # one file, no leftovers
    page = path.read_text()
    assert len(page) > 500_000 and external_references(page) == []
    cmds = decode_commands(page)
    assert [c["type"] for c in cmds].count("set_animation") == 1
    anim = next(c for c in cmds if c["type"] == "set_animation")
    assert anim["options"]["repetitions"] == math.inf
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    # the run ends on its last strike: one frame per 1/FPS of the steps' total time
    t_end = run.sim.steps[-1]["t_strike"]
    assert t_end == pytest.approx(sum(s["period"] for s in run.sim.steps), rel=1e-12)
    n = _n_frames(t_end, FPS)
    assert len(scene.frames) == n and scene.frames.t[-1] == pytest.approx(t_end, abs=1e-12)
    # every link of the URDF (and each spoke) moves with a keyframe per frame
    drawn = [p.rsplit("/", 1)[1] for p in scene.link_paths]
    assert drawn == LINKS[name]
    objects = {c["path"] for c in cmds if c["type"] == "set_object"}
    for link in LINKS[name]:
        p = f"/meshcat/hopleg/robot/visuals/{link}"
        assert p in objects, f"{link} not drawn"
        tracks = {t["name"]: t for t in clips[p]["tracks"]}
        assert len(tracks[".position"]["keys"]) == n
        assert len(tracks[".quaternion"]["keys"]) == n
    assert len(clips["/meshcat/hopleg"]["tracks"][0]["keys"]) == n      # the camera follows
    strikes = [p for p in clips if "/events/strike" in p]
    assert len(strikes) == STEPS
    # the overlay names each step
    for j in range(1, STEPS + 1):
        assert f'"step {j}/{STEPS}"' in page


def test_the_relabelling_is_undone_legs_keep_their_identity(runs):
    """The state is relabelled at every strike (the legs swap); drawn, each leg moves
    continuously, and the stance contact alternates between foot_1 and foot_2."""
    run = runs["compass"]
    fr = robot_frames(run.system, run.sim, fps=60)
    assert np.max(np.abs(np.diff(fr.q, axis=0))) < 0.06          # no jump at the strikes
    raw = np.abs(np.diff(run.sim.x[:, :4], axis=0)).max()
    assert raw > 0.3                                             # the raw state jumps
    b = run.system.body
    feet = [b.model.getFrameId("foot_1"), b.model.getFrameId("foot_2")]
    on = []
    for k in range(0, len(fr), 5):
        pin.framesForwardKinematics(b.model, b.data, fr.q[k])
        d = [np.linalg.norm(b.data.oMf[f].translation[[0, 2]] - fr.stance_xz[k]) for f in feet]
        assert min(d) < 1e-4
        on.append((int(fr.step[k]), int(np.argmin(d))))
    assert {s % 2 == foot for s, foot in on} == {True}            # foot_1 on even steps
    # the stance contact is on the (sloped) ground
    slope = run.system.params.ground.slope
    assert np.allclose(fr.stance_xz[:, 1], fr.stance_xz[:, 0] * math.tan(slope), atol=1e-12)
    assert fr.stance_xz[-1, 0] > fr.stance_xz[0, 0] + 1.0         # it walked forward


def test_wheel_angle_is_unwrapped_and_spokes_reach_their_frames(runs):
    run = runs["wheel"]
    b = run.system.body
    fr = robot_frames(run.system, run.sim, fps=60)
    theta = fr.q[:, b.index["hub_theta"]]
    assert np.all(np.diff(theta) > 0)                             # rolls on, no steps back
    gm, segments = robot_geometry(b)
    assert segments == [f"spoke_{k}_segment" for k in range(10)]
    gd = gm.createData()
    q = fr.q[len(fr) // 2]
    pin.framesForwardKinematics(b.model, b.data, q)
    pin.updateGeometryPlacements(b.model, b.data, gm, gd)
    hub = b.data.oMi[b.model.getJointId("hub_theta")].translation
    for k in range(10):
        g = gm.getGeometryId(f"spoke_{k}_segment")
        half = gm.geometryObjects[g].geometry.halfLength
        assert 2 * half == pytest.approx(0.5, abs=1e-12)
        tip = gd.oMg[g].act(np.array([0.0, 0.0, half]))
        base = gd.oMg[g].act(np.array([0.0, 0.0, -half]))
        spoke = b.data.oMf[b.model.getFrameId(f"spoke_{k}")].translation
        assert np.allclose(tip, spoke, atol=1e-12) and np.allclose(base, hub, atol=1e-12)


def test_compass_gait_feet_lie_on_the_legs_no_extra_segment(runs):
    gm, segments = robot_geometry(runs["compass"].system.body)
    assert segments == [] and [g.name for g in gm.geometryObjects] == LINKS["compass"]
    colours = {tuple(g.meshColor) for g in gm.geometryObjects}
    assert len(colours) == 2 and (0.9, 0.9, 0.9, 1.0) not in colours   # one per leg


def test_ground_stripes_lie_on_the_slope(runs, tmp_path):
    run = runs["wheel"]
    slope = run.system.params.ground.slope
    assert slope == pytest.approx(math.radians(-5.0))
    path = export_robot_html(run.system, run.sim, tmp_path / "w.html", fps=10)
    cmds = decode_commands(path.read_text())
    stripes = [c for c in cmds if c["type"] == "set_transform" and "/ground/s" in c["path"]]
    assert len(stripes) > 10
    normal = np.array([-math.sin(slope), 0.0, math.cos(slope)])
    for c in stripes:
        T = np.array(c["matrix"], dtype=float).reshape(4, 4).T     # column-major
        top = T[:3, 3] + T[:3, :3] @ np.array([0.0, 0.0, 0.02])   # half the 0.04 m thickness
        assert abs(top @ normal) < 1e-3                             # on z = x tan(slope)
        assert np.allclose(T[:3, 2], normal, atol=1e-12)


def test_live_path_plays_every_frame(runs):
    """play_robot on an in-process recording viewer: the leg's live player runs the walker
    scene (a live server is tested for the leg in test_viz_live.py)."""
    import meshcat

    from hopleg_pin.viz.static import RecordingWindow

    run = runs["wheel"]
    vis = meshcat.Visualizer(window=RecordingWindow())
    player = play_robot(run.system, run.sim, viewer=vis, speed=8.0, fps=30, wait=False)
    n = len(player.scene.frames)
    assert player.frames_shown + player.frames_dropped == n and player.frames_shown >= 2
    visuals = vis.window.tree["meshcat"]["hopleg"]["robot"]["visuals"]
    assert sorted(visuals) == sorted(LINKS["wheel"])
    assert all(visuals[n].object is not None and visuals[n].transform is not None
               for n in LINKS["wheel"])


# ---------------------------------------------------------------------- CLI
def test_cli_compass_gait_html(tmp_path, capsys):
    from hopleg_pin.cli import view as cli_view

    out = tmp_path / "walker.html"
    rc = cli_view.main(["--config", str(COMPASS), "--hops", "3", "--html", str(out)])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert "simulated the compass gait from the periodic gait: 3 of 3 step(s)" in cap.out
    assert f"wrote {out}" in cap.out and sorted(tmp_path.iterdir()) == [out]
    page = out.read_text()
    assert external_references(page) == [] and "hopleg: compass gait" in page


def test_cli_live_path(monkeypatch, capsys):
    """Without --html the walker plays live (here into a recording viewer in place of the
    server open_viewer would start)."""
    import meshcat

    from hopleg_pin.cli import view as cli_view
    from hopleg_pin.viz import player as viz_player
    from hopleg_pin.viz.static import RecordingWindow

    vis = meshcat.Visualizer(window=RecordingWindow())
    monkeypatch.setattr(viz_player, "open_viewer",
                        lambda **kw: (vis, None, "http://127.0.0.1:0/static/"))
    rc = cli_view.main(["--config", str(WHEEL), "--hops", "2", "--speed", "10", "--no-wait"])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert "Meshcat viewer: http://127.0.0.1:0/static/" in cap.out and "played" in cap.out


def _one_line_error(err: str) -> str:
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.startswith("hopleg view: error:")]
    assert len(lines) == 1, err
    return lines[0]


def test_cli_orbit_without_a_gait_is_one_line_and_writes_nothing(tmp_path, capsys):
    """Uphill (+3 deg) the compass gait has no gait: it falls in its first step."""
    from hopleg_pin.cli import view as cli_view

    out = tmp_path / "walker.html"
    rc = cli_view.main(["--config", str(COMPASS), "--set", "ground.slope_deg=3", "--orbit",
                        "--html", str(out)])
    line = _one_line_error(capsys.readouterr().err)
    assert rc == 2
    assert "--orbit: no periodic gait of the compass gait found" in line and "fell" in line
    assert list(tmp_path.iterdir()) == []


def test_cli_no_gait_without_orbit_warns_and_plays_the_fall(tmp_path, capsys):
    from hopleg_pin.cli import view as cli_view

    out = tmp_path / "fall.html"
    rc = cli_view.main(["--config", str(COMPASS), "--set", "ground.slope_deg=3", "--hops",
                        "3", "--html", str(out)])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert "hopleg view: warning: no periodic gait of the compass gait found" in cap.err
    assert "from the description's start state" in cap.out and "status fell" in cap.out
    page = out.read_text()
    assert '"step 1/2"' in page and '"step 2/2: fell"' in page      # the step it fell in


@pytest.mark.parametrize("extra, msg", [
    (["--set", "ground.nonexistent=1"], "nonexistent"),
    (["--set", "ground.slope_deg=80"], "slope"),
    (["--case", "nope"], "case"),
    (["--urdf", str(ROOT / "hopleg_pin" / "data" / "robots" / "compass_gait.urdf")], "--urdf"),
    (["--trajectory", "x.npz"], "--trajectory"),
    (["--hops", "0"], "--hops"),
])
def test_cli_bad_input_is_one_line(extra, msg, tmp_path, capsys):
    from hopleg_pin.cli import view as cli_view

    out = tmp_path / "walker.html"
    rc = cli_view.main(["--config", str(COMPASS), *extra, "--html", str(out)])
    line = _one_line_error(capsys.readouterr().err)
    assert rc == 2 and msg in line
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------- human meshes
BIPED = ROOT / "hopleg_pin" / "data" / "biped_deleva1996_male.toml"


def _visuals(urdf_text: str, link: str):
    import xml.etree.ElementTree as ET

    el = next(e for e in ET.fromstring(urdf_text).findall("link") if e.get("name") == link)
    out = []
    for v in el.findall("visual"):
        o, m = v.find("origin"), v.find("geometry/mesh")
        xyz = np.array([float(x) for x in o.get("xyz").split()])
        R = pin.rpy.rpyToMatrix(*[float(x) for x in o.get("rpy").split()])
        out.append((Path(m.get("filename")).name, xyz, R,
                    np.array([float(x) for x in m.get("scale").split()])))
    return out


def test_biped_human_meshes_land_on_its_joints_and_toes():
    """Each limb's mesh, placed and scaled by model.meshes, has its part's proximal anchor
    on the link's joint and its distal anchor on the next joint (the toe for a foot): the
    points of human.urdf's model mapped through the written URDF's visual origins."""
    from hopleg_pin.robot.orbit import system_for
    from hopleg_pin.viz.human import PARTS
    from hopleg_pin.viz.model import human_mesh_dir
    from hopleg_pin.viz.robot import visual_urdf

    if human_mesh_dir() is None:
        pytest.skip("example-robot-data's human meshes are not installed")
    body = system_for(load_robot(BIPED)).body
    text, mapping = visual_urdf(body)
    assert set(mapping) == {"torso", *(f"{s}_{k}" for s in ("thigh", "shank", "foot")
                                       for k in "lr")}
    m = body.model
    d = m.createData()
    pin.framesForwardKinematics(m, d, pin.neutral(m))

    def in_link(link, frame):
        return np.array(d.oMf[m.getFrameId(link)].actInv(
            d.oMf[m.getFrameId(frame)].translation))

    factors = []
    for s in "lr":
        for link, part, distal in ((f"thigh_{s}", "thigh", f"shank_{s}"),
                                   (f"shank_{s}", "shank", f"foot_{s}"),
                                   (f"foot_{s}", "foot", f"toe_{s}")):
            spec = PARTS[part]
            name, xyz, R, scale = _visuals(text, link)[0]
            piece = spec.pieces[0]
            assert name == piece.file
            f = scale[0] / piece.scale[0]
            assert scale == pytest.approx(f * np.array(piece.scale), rel=1e-9)
            o = np.array(piece.origin)
            proximal = xyz + f * R @ (np.zeros(3) - o)
            far = xyz + f * R @ (np.array(spec.distal) - o)
            assert proximal == pytest.approx(np.zeros(3), abs=1e-9), link
            assert far[[0, 2]] == pytest.approx(in_link(link, distal)[[0, 2]], abs=1e-9), link
            if spec.sets_scale:
                factors.append(f)
    # the torso has no distal joint: the subject's scale, the mean of the limbs' factors
    name, xyz, R, scale = _visuals(text, "torso")[0]
    piece = PARTS["upper_body"].pieces[0]
    assert scale[0] / piece.scale[0] == pytest.approx(np.mean(factors), rel=1e-9)
    assert len(_visuals(text, "torso")) == len(PARTS["upper_body"].pieces)
    # without meshes: the generated URDF's own boxes
    assert visual_urdf(body, meshes=False) == (body.urdf_text, {})


def test_biped_meshes_bad_part_is_one_clear_error():
    import dataclasses

    from hopleg_pin.errors import InputError
    from hopleg_pin.robot.orbit import system_for
    from hopleg_pin.viz.model import human_mesh_dir
    from hopleg_pin.viz.robot import visual_urdf

    if human_mesh_dir() is None:
        pytest.skip("example-robot-data's human meshes are not installed")
    p = load_robot(BIPED)
    bad = dataclasses.replace(p, model=dataclasses.replace(
        p.model, meshes={**p.model.meshes, "thigh_l": "wing"}))
    with pytest.raises(InputError, match=r"model\.meshes\.thigh_l: got .*'wing'.*allowed"):
        visual_urdf(system_for(bad).body)
    gone = dataclasses.replace(p, model=dataclasses.replace(
        p.model, meshes={"thigh_x": "thigh"}))
    with pytest.raises(InputError, match=r"model\.meshes\.thigh_x: no link 'thigh_x'"):
        visual_urdf(system_for(gone).body)
