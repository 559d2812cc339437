"""The exported HTML (and the live viewer) rendered by headless Chromium.

Where the leg should be is computed from the scene's known camera (``LegScene.project``):
the pixels there must be the leg's colours, not the background's. Skipped only where no
Chromium-like browser is found (Debian: ``apt-get install chromium``), and not even then
where ``HOPLEG_REQUIRE_BROWSER=1`` is set (``.ci/run`` sets it): there a missing browser
fails every test here, so CI cannot pass without testing the viewer.
"""

from __future__ import annotations

import os
import re

import numpy as np
import pytest

from hopleg_pin.viz import export_html
from hopleg_pin.viz.browser import dump_dom, find_browser, screenshot
from hopleg_pin.viz.static import external_references

from test_viz_helpers import synthetic_trajectory

BROWSER = find_browser()
#: CI sets it: a missing browser is then a failure, not a skip
REQUIRED = os.environ.get("HOPLEG_REQUIRE_BROWSER", "") not in ("", "0")
NO_BROWSER = ("no Chromium/Chrome browser found (Debian: apt-get install chromium; or set "
              "HOPLEG_CHROMIUM to one)")
pytestmark = pytest.mark.skipif(BROWSER is None and not REQUIRED, reason=NO_BROWSER)


@pytest.fixture(autouse=True, scope="module")
def _browser_required():      # module scope: before the module's other fixtures
    if BROWSER is None:      # only reached with HOPLEG_REQUIRE_BROWSER set
        pytest.fail(f"HOPLEG_REQUIRE_BROWSER is set and {NO_BROWSER}")


W, H = 960, 540
T_STANCE, T_FLIGHT = 0.1, 0.4          # the synthetic run: stance until 0.2 s, apex at 0.4 s


def _img(path):
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB")).astype(int)


def _window(img, uv, r=6):
    u, v = int(round(uv[0])), int(round(uv[1]))
    assert 0 <= u < img.shape[1] and 0 <= v < img.shape[0], f"({u}, {v}) off screen"
    return img[max(0, v - r):v + r + 1, max(0, u - r):u + r + 1].reshape(-1, 3)


def _any(px, cond) -> bool:
    r, g, b = px[:, 0], px[:, 1], px[:, 2]
    return bool(np.any(cond(r, g, b)))


SKIN = lambda r, g, b: (r - b > 35) & (r > 120)            # noqa: E731
RED = lambda r, g, b: (r > 150) & (g < 100) & (b < 100)    # noqa: E731
BLUE = lambda r, g, b: (b - r > 50) & (b > 100)            # noqa: E731
ORANGE = lambda r, g, b: (r > 200) & (g > 90) & (g < 200) & (b < 80)   # noqa: E731
NEUTRAL = lambda r, g, b: (abs(r - b) < 25) & (abs(r - g) < 25)      # noqa: E731
DARK = lambda r, g, b: (r < 80) & (g < 80) & (b < 80)                  # noqa: E731
Y_JOINTS, Y_COM = -0.085, -0.12       # depth of the joint spheres and the CoM marker


def _check_pose(img, scene, k):
    """Joint spheres on the projected A, B, C, D; the CoM marker centred on its projection."""
    for n in "ABCD":
        uv = _pixel(scene, k, scene.points[n][k], y=Y_JOINTS)
        assert _any(_window(img, uv, 3), DARK), f"no joint marker at {n} {uv}"
    uv = _pixel(scene, k, scene.com[k], y=Y_COM)
    r, g, b = (img[100:, :, i] for i in range(3))              # below the legend
    v, u = np.nonzero(ORANGE(r, g, b))
    assert len(u) > 50, "no CoM marker"
    centre = np.array([u.mean(), v.mean() + 100])
    assert np.linalg.norm(centre - uv) < 6, f"CoM marker at {centre}, expected {uv}"


@pytest.fixture(scope="module")
def exported(tmp_path_factory, leg):
    d = tmp_path_factory.mktemp("browser")
    traj = synthetic_trajectory(leg)
    path, scene = export_html(traj, d / "leg.html", leg=leg, follow=False, return_scene=True)
    shots = {}
    for t in (T_STANCE, T_FLIGHT):
        shots[t] = _img(screenshot(f"{path}#t={t}&nogui", d / f"t{t}.png", width=W, height=H))
    return path, scene, shots


def _frame(scene, t):
    return int(np.argmin(abs(scene.frames.t - t)))


def _pixel(scene, k, xz, y=0.0):
    return scene.project(np.array([[xz[0], y, xz[1]]]), W, H, k)[0]


def test_html_plays_offline_with_no_external_reference(exported):
    path, _, _ = exported
    assert external_references(path.read_text()) == []


def test_html_requests_nothing_from_the_network(exported):
    """Loaded in a browser that records every request, the page asks only for itself (and
    data:/blob: URLs it builds), and its animation runs."""
    from hopleg_pin.viz.browser import DevTools

    path, _, _ = exported
    with DevTools(W, H) as b:
        b.call("Network.enable")
        b.open(str(path))
        assert b.wait_for("window.hoplegReady && viewer.animator.actions.length > 0 && "
                          "viewer.animator.time > 0.05", timeout=30)
        b.evaluate("1")                      # flush pending events
        urls = b.requests()
    assert urls and urls[0].startswith("file://")
    bad = [u for u in urls if not u.startswith(("file://", "data:", "blob:", "about:"))]
    assert bad == []


def test_screenshot_not_blank_and_leg_where_the_camera_puts_it(exported):
    _, scene, shots = exported
    img = shots[T_STANCE]
    assert img.std() > 10 and len(np.unique(img.reshape(-1, 3), axis=0)) > 200
    k = _frame(scene, T_STANCE)
    P = {n: scene.points[n][k] for n in "ABCD"}
    # background where nothing is drawn: upper right, above the wheel and away from the path
    assert _any(_window(img, (W - 40, 40), 3), NEUTRAL)
    assert not _any(_window(img, (W - 40, 40), 3), SKIN)
    # shank and thigh: the human meshes' skin colour at the segment midpoints
    for a, b in ("BC", "CD"):
        uv = _pixel(scene, k, 0.5 * (P[a] + P[b]), y=-0.05)
        assert _any(_window(img, uv), SKIN), f"no leg pixels at the {a}{b} midpoint {uv}"
    # stance: the foot is red
    assert _any(_window(img, _pixel(scene, k, 0.5 * (P["A"] + P["B"]), y=-0.05)), RED)
    _check_pose(img, scene, k)


def test_later_frame_differs_and_shows_the_flight(exported):
    _, scene, shots = exported
    a, b = shots[T_STANCE], shots[T_FLIGHT]
    assert np.mean(np.abs(a - b)) > 1.0
    changed = np.any(np.abs(a - b) > 40, axis=2)
    assert changed.mean() > 0.005                        # the leg moved on screen
    k = _frame(scene, T_FLIGHT)
    P = {n: scene.points[n][k] for n in "ABCD"}
    assert P["A"][1] > 0.15                              # really up in the air
    assert _any(_window(b, _pixel(scene, k, 0.5 * (P["A"] + P["B"]), y=-0.05)), BLUE)
    for a_, b_ in ("BC", "CD"):
        assert _any(_window(b, _pixel(scene, k, 0.5 * (P[a_] + P[b_]), y=-0.05)), SKIN)
    _check_pose(b, scene, k)
    k0 = _frame(scene, T_STANCE)
    hip_then = _pixel(scene, k0, scene.points["D"][k0], y=-0.09)
    hip_now = _pixel(scene, k, P["D"], y=-0.09)
    assert np.linalg.norm(hip_now - hip_then) > 10      # the hip moved on screen


def test_animation_plays_by_itself(exported):
    path, _, _ = exported
    dom = dump_dom(path, budget_ms=2500)
    m = re.search(r'id="hopleg-clock">t = ([0-9.]+) s\s+(\w+)', dom)
    assert m, "overlay clock missing"
    assert float(m.group(1)) > 0.0
    assert m.group(2) in ("flight", "stance")


@pytest.mark.slow
def test_live_viewer_in_the_browser(leg, tmp_path):
    """A browser opens the live server's page; the scene arrives over its websocket (waited
    for in real time through the DevTools protocol), the leg is where the camera puts it."""
    from hopleg_pin.viz import MeshcatServer
    from hopleg_pin.viz.browser import DevTools
    from hopleg_pin.viz.scene import LegScene, sample_frames
    from hopleg_pin.viz.server import close_visualizer, connect

    from test_viz_helpers import child_pids

    before = child_pids()
    traj = synthetic_trajectory(leg)
    with MeshcatServer() as server:
        vis = connect(server.zmq_url)
        try:
            scene = LegScene(vis, leg, traj, sample_frames(traj, fps=30), follow=False)
            k = _frame(scene, T_STANCE)
            scene.show(k)
            z_com, z_cam = scene.com[k][1], scene.camera.z
            com_z = 'viewer.scene_tree.find(["meshcat", "hopleg", "com"]).object.position.z'
            root_z = 'viewer.scene_tree.find(["meshcat", "hopleg"]).object.position.z'
            ready = f"Math.abs({com_z} - {z_com}) < 1e-6 && Math.abs({root_z} + {z_cam}) < 1e-6"
            with DevTools(W, H) as b:
                b.open(server.web_url)
                assert b.wait_for(ready, timeout=30), "the scene did not reach the browser"
                img = _img(b.screenshot(tmp_path / "live.png"))
        finally:
            close_visualizer(vis)
    assert child_pids() - before == set()        # browser and server gone
    P = {n: scene.points[n][k] for n in "ABCD"}
    for a, b_ in ("BC", "CD"):
        assert _any(_window(img, _pixel(scene, k, 0.5 * (P[a] + P[b_]), y=-0.05)), SKIN)
    assert _any(_window(img, _pixel(scene, k, 0.5 * (P["A"] + P["B"]), y=-0.05)), RED)
    _check_pose(img, scene, k)


# ---------------------------------------------------------------------- a robot description
GREEN = lambda r, g, b: (g - r > 50) & (g - b > 30) & (g > 100)   # noqa: E731
T_WALKER = 0.15          # just after a strike: the compass gait's legs well apart


@pytest.fixture(scope="module")
def walkers(tmp_path_factory):
    """`hopleg view --config ...`'s HTML of the compass gait and the rimless wheel (two
    steps of each from its periodic gait), and a screenshot of each at T_WALKER."""
    from pathlib import Path

    from hopleg_pin.robot.description import load_robot
    from hopleg_pin.viz.robot import export_robot_html, simulate_for_view

    root = Path(__file__).resolve().parents[1]
    d = tmp_path_factory.mktemp("walkers")
    out = {}
    for name, f in (("compass", root / "hopleg_pin" / "data" / "compass_gait.toml"),
                    ("wheel", root / "examples" / "rimless_wheel.toml")):
        run = simulate_for_view(load_robot(f), 2)
        path, scene = export_robot_html(run.system, run.sim, d / f"{name}.html",
                                        return_scene=True)
        img = _img(screenshot(f"{path}#t={T_WALKER}&nogui", d / f"{name}.png", width=W,
                              height=H))
        out[name] = (path, scene, img)
    return out


def _frame_points(scene, k, names):
    import pinocchio as pin

    b = scene.body
    pin.framesForwardKinematics(b.model, b.data, scene.frames.q[k])
    return {n: b.data.oMf[b.model.getFrameId(n)].translation[[0, 2]].copy() for n in names}


def test_walker_html_shows_both_legs_and_the_stance_foot(walkers):
    path, scene, img = walkers["compass"]
    assert external_references(path.read_text()) == []
    assert img.std() > 10
    assert _any(_window(img, (W - 40, 40), 3), NEUTRAL)
    k = _frame(scene, T_WALKER)
    P = _frame_points(scene, k, ("hip", "foot_1", "foot_2"))
    assert abs(P["foot_1"][0] - P["foot_2"][0]) > 0.2               # the legs apart
    # leg_1 in the palette's first colour (blue), leg_2 in its second (green)
    for foot, colour in (("foot_1", BLUE), ("foot_2", GREEN)):
        for s in (0.3, 0.6):
            uv = _pixel(scene, k, P["hip"] + s * (P[foot] - P["hip"]))
            assert _any(_window(img, uv, 4), colour), f"no {foot} leg at {uv}"
    # the stance contact (a red sphere on the ground) is on foot_1 in the first step
    assert scene.frames.step[k] == 0
    assert np.allclose(scene.frames.stance_xz[k], P["foot_1"], atol=1e-4)
    assert _any(_window(img, _pixel(scene, k, P["foot_1"], y=-0.06), 4), RED)
    assert not _any(_window(img, _pixel(scene, k, P["foot_2"], y=-0.06), 4), RED)


def test_rimless_wheel_html_shows_every_spoke(walkers):
    _, scene, img = walkers["wheel"]
    k = _frame(scene, T_WALKER)
    spokes = [f"spoke_{i}" for i in range(10)]
    P = _frame_points(scene, k, ["hub", *spokes])
    for n in spokes:
        uv = _pixel(scene, k, 0.5 * (P["hub"] + P[n]))
        assert _any(_window(img, uv, 3), BLUE), f"{n} not drawn at {uv}"
    # nothing between the spokes' tips: the background shows beyond the rim
    beyond = _pixel(scene, k, P["hub"] + np.array([0.0, 0.75]))
    assert not _any(_window(img, beyond, 3), BLUE)


# ---------------------------------------------------------------------- the running biped
SKIN_TORSO = lambda r, g, b: (r > 150) & (r - b > 35) & (g > 0.72 * r)           # noqa: E731
LEFT_LEG = BLUE                                   # the generated URDF's colours
RIGHT_LEG = lambda r, g, b: (r > 120) & (r - b > 60) & (g < 0.68 * r)          # noqa: E731


@pytest.fixture(scope="module")
def runner(tmp_path_factory):
    """`hopleg view --config biped_deleva1996_male.toml --case run --html`'s page (one step
    from the periodic gait) and a screenshot at the frame where the knees are farthest
    apart (the swing leg ahead)."""
    from pathlib import Path

    from hopleg_pin.robot.description import load_robot
    from hopleg_pin.viz.model import human_mesh_dir
    from hopleg_pin.viz.robot import export_robot_html, simulate_for_view

    if human_mesh_dir() is None:
        pytest.skip("example-robot-data's human meshes are not installed")
    root = Path(__file__).resolve().parents[1]
    d = tmp_path_factory.mktemp("runner")
    run = simulate_for_view(load_robot(root / "hopleg_pin" / "data" /
                                       "biped_deleva1996_male.toml").case("run"), 1)
    path, scene = export_robot_html(run.system, run.sim, d / "runner.html", follow=False,
                                    return_scene=True)
    apart = [abs(float(np.diff([P["knee_point_l"][0], P["knee_point_r"][0]])[0]))
             for P in (_frame_points(scene, k, ("knee_point_l", "knee_point_r"))
                       for k in range(len(scene.frames)))]
    k = int(np.argmax(apart))
    t = float(scene.frames.t[k])
    img = _img(screenshot(f"{path}#t={t}&nogui", d / "runner.png", width=W, height=H))
    return path, scene, k, img


def test_runner_html_draws_human_meshes_on_both_legs_and_the_torso(runner):
    path, scene, k, img = runner
    assert external_references(path.read_text()) == []
    assert img.std() > 10
    names = [f"{p}_{s}" for p in ("knee_point", "ankle_point") for s in "lr"]
    P = _frame_points(scene, k, ["hip", "torso_com", *names])
    assert abs(P["knee_point_l"][0] - P["knee_point_r"][0]) > 0.25     # the legs apart
    # each leg's thigh and shank in its colour (left blue, right orange): the meshes lie
    # on the segments the dynamics moves, the legs keep their colours through the relabel
    for s, colour in (("l", LEFT_LEG), ("r", RIGHT_LEG)):
        for a, b_ in (("hip", f"knee_point_{s}"), (f"knee_point_{s}", f"ankle_point_{s}")):
            uv = _pixel(scene, k, P[a] + 0.6 * (P[b_] - P[a]))
            assert _any(_window(img, uv, 4), colour), f"no {s} leg between {a} and {b_}"
    # the torso's skin-coloured mesh over its CoM and half way on to the head
    up = P["torso_com"] - P["hip"]
    for s in (1.0, 1.6):
        uv = _pixel(scene, k, P["hip"] + s * up)
        assert _any(_window(img, uv, 4), SKIN_TORSO), f"no torso at {s} x the CoM height"
    # and nothing skin-coloured a torso's height ahead of it: the background shows there
    ahead = _pixel(scene, k, P["torso_com"] + np.array([0.6, 0.0]))
    assert not _any(_window(img, ahead, 4), SKIN_TORSO)
