"""play() in a live Meshcat viewer, export_html() to one offline file.

Both take any trajectory with ``t``, ``q`` (paper coordinates, N x 6), ``phase`` and
``events`` — a :class:`~hopleg_pin.leg.hybrid.simulate.Trajectory`, a ``SimulationResult``
(its ``.trajectory`` and ``.params`` are used) or a periodic orbit's samples. meshcat and
``pinocchio.visualize`` are imported only when called.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import InputError
from ..files import write_atomic
from .scene import LegScene, sample_frames
from .server import MeshcatServer, ViewerError, close_visualizer, connect, wait_for_browser

__all__ = ["play", "export_html", "open_viewer", "Player", "leg_for", "DEFAULT_TITLE",
           "play_scene", "write_scene_html"]

DEFAULT_TITLE = "hopleg: hopping segmented leg"

LEGEND = ('<span style="color:#1f77b4">&#9632;</span> foot in flight &nbsp; '
          '<span style="color:#d62728">&#9632;</span> foot in stance &nbsp; '
          '<span style="color:#d62728">&#9679;</span> impact &nbsp; '
          '<span style="color:#2ca02c">&#9679;</span> lift-off &nbsp; '
          '<span style="color:#ff9900">&#9679;</span> CoM &nbsp; '
          '<span style="color:#111">&#8212;</span> tiptoe path')


def leg_for(trajectory, leg=None, config=None, case: str | None = None):
    """The Leg to draw ``trajectory`` with: ``leg`` if given; else the parameters a
    SimulationResult carries; else ``config`` (TOML path, Params or None = the paper) with
    ``case`` applied."""
    from ..leg.body.leg import Leg, load_leg

    if leg is not None:
        return leg
    params = getattr(trajectory, "params", None)
    if params is not None and config is None:
        return Leg(params.case(case) if case else params)
    base = load_leg(config)
    return Leg(base.params.case(case), base.urdf_path) if case else base


@dataclass
class Player:
    """What :func:`play` returns: the viewer, the scene and (if it started one) the server.
    Keep it to keep a server :func:`play` started alive; :meth:`close` ends it."""

    viewer: object
    scene: LegScene
    server: MeshcatServer | None = None
    url: str | None = None
    frames_shown: int = 0
    frames_dropped: int = 0
    loops: int = 0
    wall_time: float = 0.0
    _owns_viewer: bool = field(default=False, repr=False)

    def replay(self, loop: bool = False, max_loops: int | None = None) -> "Player":
        """Play the same frames again (same speed; call :func:`play` for another)."""
        _run(self, loop=loop, max_loops=max_loops)
        return self

    def close(self) -> None:
        if self._owns_viewer:
            close_visualizer(self.viewer)
        if self.server is not None:
            self.server.stop()
            self.server = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _unwrap_viewer(viewer):
    """A meshcat.Visualizer from a Visualizer or a Pinocchio MeshcatVisualizer."""
    inner = getattr(viewer, "viewer", None)
    if inner is not None and hasattr(inner, "window"):
        return inner
    if hasattr(viewer, "window") and hasattr(viewer, "__getitem__"):
        return viewer
    raise TypeError(f"viewer: got {type(viewer).__name__}; allowed: None, a "
                    f"meshcat.Visualizer or a pinocchio MeshcatVisualizer")


def open_viewer(zmq_url: str | None = None, port: int | None = None,
                zmq_port: int | None = None, timeout: float = 30.0):
    """(visualizer, server or None, web URL): connect to ``zmq_url`` or start our own
    server on 127.0.0.1. Raises :class:`~hopleg_pin.viz.server.ViewerError`."""
    if zmq_url is not None:
        vis = connect(zmq_url)
        return vis, None, vis.window.web_url
    server = MeshcatServer(port=port, zmq_port=zmq_port, timeout=timeout).start()
    try:
        vis = connect(server.zmq_url)
    except BaseException:
        server.stop()
        raise
    return vis, server, server.web_url


def play(trajectory, viewer=None, speed: float = 1.0, *, leg=None, config=None,
         case: str | None = None, fps: float = 30.0, loop: bool = False,
         max_loops: int | None = None, wait: bool | None = None,
         wait_timeout: float | None = None, follow: bool = True, meshes: bool = True,
         skeleton: bool = True, zmq_url: str | None = None, port: int | None = None,
         out=None) -> Player:
    """Play ``trajectory`` in a Meshcat viewer at ``speed`` times the true time scale.

    ``viewer``: a ``meshcat.Visualizer`` (or a Pinocchio ``MeshcatVisualizer``) to draw
    into; None: connect to ``zmq_url`` or start a server on 127.0.0.1 (``port`` for its web
    page) and print its URL to ``out`` (default stdout). ``wait``: block until a browser is
    connected before playing (default: only when the server was started here).
    ``loop``: repeat until Ctrl-C (or ``max_loops`` times). Returns a :class:`Player`.
    """
    leg = leg_for(trajectory, leg, config, case)
    frames = sample_frames(trajectory, fps=fps, speed=speed)
    return play_scene(lambda vis: LegScene(vis, leg, trajectory, frames, meshes=meshes,
                                           skeleton=skeleton, follow=follow),
                      viewer, loop=loop, max_loops=max_loops, wait=wait,
                      wait_timeout=wait_timeout, zmq_url=zmq_url, port=port, out=out)


def play_scene(build, viewer=None, *, loop: bool = False, max_loops: int | None = None,
               wait: bool | None = None, wait_timeout: float | None = None,
               zmq_url: str | None = None, port: int | None = None, out=None) -> Player:
    """Play the scene ``build(vis)`` draws on a Meshcat visualizer (anything with
    ``frames`` (``tau``, ``fps``, ``len``) and ``show(k)``, as :class:`LegScene`) in
    ``viewer`` or a server started here; what :func:`play` does after building its scene."""
    out = sys.stdout if out is None else out
    server, url, owns = None, None, False
    if viewer is None:
        vis, server, url = open_viewer(zmq_url=zmq_url, port=port)
        owns = True
        print(f"Meshcat viewer: {url}", file=out, flush=True)
        if wait is None:
            wait = server is not None
    else:
        vis = _unwrap_viewer(viewer)
        url = getattr(vis.window, "web_url", None)
    player = None
    try:
        scene = build(vis)
        scene.show(0)
        player = Player(vis, scene, server, url, _owns_viewer=owns)
        if wait:
            print("waiting for a browser to open it (Ctrl-C to stop) ...", file=out,
                  flush=True)
            if not wait_for_browser(vis, timeout=wait_timeout):
                raise ViewerError(f"no browser connected to {url} within {wait_timeout:g} s")
            time.sleep(0.5)              # let the page receive the scene
            scene._shown.clear()
            scene.show(0)
        _run(player, loop=loop, max_loops=max_loops)
        return player
    except BaseException:
        if player is not None:
            player.close()
        else:
            if owns:
                close_visualizer(vis)
            if server is not None:
                server.stop()
        raise


def _run(player: Player, loop: bool, max_loops: int | None) -> None:
    import zmq

    scene = player.scene
    fr = scene.frames
    n = len(fr)
    t_all = time.perf_counter()
    try:
        while True:
            t0 = time.perf_counter()
            for k in range(n):
                target = t0 + fr.tau[k]
                now = time.perf_counter()
                if now > target + 1.5 / fr.fps and k < n - 1:
                    player.frames_dropped += 1       # behind: keep the time scale true
                    continue
                if target > now:
                    time.sleep(target - now)
                scene.show(k)
                player.frames_shown += 1
            player.loops += 1
            if not loop or (max_loops is not None and player.loops >= max_loops):
                break
    except zmq.Again:
        raise ViewerError("the Meshcat server stopped answering") from None
    finally:
        player.wall_time += time.perf_counter() - t_all


def _overlay_phases(scene: LegScene) -> list:
    """Change points [playback time, label] of the overlay's phase text."""
    fr = scene.frames
    labels = []
    for k in range(len(fr)):
        lab = str(fr.phase[k])
        t = fr.t[k]
        if any(te <= t < te + scene.flash * max(1.0, fr.speed) for te in scene.touchdowns):
            lab += "   \u25c6 impact"
        labels.append(lab)
    out = []
    for k, lab in enumerate(labels):
        if not out or out[-1][1] != lab:
            out.append([round(float(fr.tau[k]), 6), lab])
    return out


def export_html(trajectory, path, *, leg=None, config=None, case: str | None = None,
                speed: float = 1.0, fps: float = 60.0, loop: bool = True,
                title: str | None = None, follow: bool = True, meshes: bool = True,
                skeleton: bool = True, return_scene: bool = False):
    """Write ONE self-contained HTML file playing ``trajectory`` (meshcat's Animation in
    the page, meshcat's viewer script inlined, no server and no network needed). Returns
    the path (and the :class:`LegScene` drawn, e.g. for its camera, if ``return_scene``).
    ``#t=SECONDS`` appended to the file's URL pauses at that playback time."""
    path = _html_path(path)
    leg = leg_for(trajectory, leg, config, case)
    frames = sample_frames(trajectory, fps=fps, speed=speed)
    scene = write_scene_html(
        lambda vis: LegScene(vis, leg, trajectory, frames, meshes=meshes, skeleton=skeleton,
                             follow=follow),
        path, loop=loop, title=title or DEFAULT_TITLE,
        overlay=lambda sc: {"legend": LEGEND, "phases": _overlay_phases(sc),
                            "colors": {"stance": "#d62728", "flight": "#1f77b4"}})
    return (path, scene) if return_scene else path


def _html_path(path) -> Path:
    path = Path(path)
    if path.exists() and path.is_dir():
        raise InputError(f"--html {path}: is a directory; allowed: a file path")
    return path


def write_scene_html(build, path, *, loop: bool = True, title: str = DEFAULT_TITLE,
                     overlay=None):
    """Record the scene ``build(vis)`` draws (anything with ``frames`` (``tau``, ``t``,
    ``fps``, ``speed``), ``show(k)`` and ``animation()``, as :class:`LegScene`) on an
    in-process :class:`~hopleg_pin.viz.static.RecordingWindow` and write it, its animation
    last, as ONE self-contained HTML file at ``path``; what :func:`export_html` does after
    building its scene. ``overlay(scene)``: the overlay's ``legend``, ``phases`` and
    ``colors`` (see :func:`~hopleg_pin.viz.static.render_html`; title, speed and start time
    are filled in here). Returns the scene."""
    from .static import RecordingWindow, import_meshcat, render_html

    meshcat = import_meshcat()
    path = _html_path(path)
    window = RecordingWindow()
    vis = meshcat.Visualizer(window=window)
    scene = build(vis)
    scene.show(0)
    anim = scene.animation()
    vis.set_animation(anim, play=True, repetitions=math.inf if loop else 1)
    frames = scene.frames
    info = dict(overlay(scene)) if overlay is not None else {}
    info.update(title=title, speed=frames.speed, t0=float(frames.t[0]))
    page = render_html(window.commands(), title=title, overlay=info)
    write_atomic(path, page, encoding="utf-8")
    return scene
