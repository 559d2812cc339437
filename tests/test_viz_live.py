"""The live viewer path against a Meshcat server on loopback, and its error paths."""

from __future__ import annotations

import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from hopleg_pin.viz import MeshcatServer, ViewerError, play
from hopleg_pin.viz.scene import LegScene, sample_frames
from hopleg_pin.viz.server import close_visualizer, connect

from test_viz_helpers import alive, child_pids, decode_commands, synthetic_trajectory


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _listening(host: str, port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(1.0)
        return s.connect_ex((host, port)) == 0


def _wait_gone(pid: int, timeout: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not alive(pid):
            return True
        time.sleep(0.05)
    return not alive(pid)


def test_server_scene_frames_and_clean_shutdown(leg):
    before = child_pids()
    traj = synthetic_trajectory(leg)
    port = _free_port()
    server = MeshcatServer(port=port).start()
    pid = server.pid
    try:
        assert server.web_url == f"http://127.0.0.1:{port}/static/"
        assert server.zmq_url.startswith("tcp://127.0.0.1:")
        assert _listening("127.0.0.1", port)
        vis = connect(server.zmq_url, timeout=5)
        try:
            frames = sample_frames(traj, fps=30)
            scene = LegScene(vis, leg, traj, frames)
            for k in (0, len(frames) // 3, len(frames) - 1):     # stance, stance, flight
                scene.show(k)
            # the server now holds the scene: the leg's visuals, and the last frame's state
            cmds = decode_commands(vis.static_html())
            paths = {c.get("path") for c in cmds}
            for n in ("foot_stance", "foot_flight", "shank", "thigh", "wheel_mark"):
                assert f"/meshcat/hopleg/leg/visuals/{n}" in paths
            assert "/meshcat/hopleg/com" in paths
            foot = [c for c in cmds if c["type"] == "set_property"
                    and c["path"] == "/meshcat/hopleg/leg/visuals/foot_stance"
                    and c["property"] == "visible"]
            assert foot and foot[-1]["value"] is False           # last frame: flight
            com = [c for c in cmds if c["type"] == "set_transform"
                   and c["path"] == "/meshcat/hopleg/com"][-1]
            M = np.array(com["matrix"]).reshape(4, 4).T
            np.testing.assert_allclose(M[[0, 2], 3], scene.com[-1], atol=1e-6)
        finally:
            close_visualizer(vis)
    finally:
        server.stop()
    assert _wait_gone(pid)
    assert not _listening("127.0.0.1", port)
    assert child_pids() - before == set()


def test_play_starts_and_ends_its_own_server(leg, capsys):
    before = child_pids()
    traj = synthetic_trajectory(leg, t_flight=0.2)
    player = play(traj, leg=leg, speed=2.0, fps=30, wait=False)
    try:
        out = capsys.readouterr().out
        assert "http://127.0.0.1:" in out
        pid = player.server.pid
        assert alive(pid)
        # true time scale: 0.4 s simulated at speed 2 -> 0.2 s of wall time
        assert player.frames_shown + player.frames_dropped == len(player.scene.frames)
        assert 0.15 < player.wall_time < 2.0
    finally:
        player.close()
    assert _wait_gone(pid)
    assert child_pids() - before == set()


def test_play_into_a_viewer_passed_in(leg):
    traj = synthetic_trajectory(leg, t_flight=0.2)
    with MeshcatServer() as server:
        vis = connect(server.zmq_url)
        try:
            player = play(traj, viewer=vis, leg=leg, speed=4.0, fps=20, loop=True, max_loops=2)
            assert player.loops == 2 and player.server is None
            player.close()                      # does not close a viewer it did not open
            vis["probe"].set_property("visible", True)   # the passed-in viewer still works
        finally:
            close_visualizer(vis)
        pid = server.pid
    assert _wait_gone(pid)


def test_server_child_exits_when_parent_dies():
    code = ("import sys, time\n"
            "from hopleg_pin.viz import MeshcatServer\n"
            "s = MeshcatServer().start()\n"
            "print(s.pid, flush=True)\n"
            "import os; os._exit(0)\n")              # no cleanup at all
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=60)
    pid = int(r.stdout.split()[0])
    assert _wait_gone(pid, timeout=10), "meshcat server outlived its parent"


def test_port_taken_is_a_clear_error(capsys):
    from hopleg_pin.cli import view as cli_view

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        before = child_pids()
        rc = cli_view.main(["--case", "A", "--hops", "1", "--port", str(port), "--no-wait"])
        err = capsys.readouterr().err
        assert child_pids() - before == set()
    assert rc != 0
    assert f"port {port}" in err and "taken" in err
    assert "--html" in err
    assert "Traceback" not in err


def test_port_taken_cli_subprocess_has_no_traceback():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        r = subprocess.run([sys.executable, "-m", "hopleg_pin.cli", "view", "--hops", "1",
                            "--port", str(port), "--no-wait"],
                           capture_output=True, text=True, timeout=120)
    assert r.returncode == 3
    assert "Traceback" not in r.stderr + r.stdout
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert lines[0].startswith("hopleg view: error: port") and lines[1].startswith("hint:")


def test_zmq_port_taken_and_no_server_answering():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        zport = s.getsockname()[1]
        with pytest.raises(ViewerError, match=f"ZMQ port {zport}"):
            MeshcatServer(zmq_port=zport).start()
    t0 = time.monotonic()
    with pytest.raises(ViewerError, match="no Meshcat server answered"):
        connect(f"tcp://127.0.0.1:{_free_port()}", timeout=0.5)
    assert time.monotonic() - t0 < 5


def test_ctrl_c_while_looping_ends_cleanly():
    import select
    import signal

    # a test run started in the background of a shell inherits SIGINT ignored, and a
    # Python started so never raises KeyboardInterrupt: give the child the default
    p = subprocess.Popen([sys.executable, "-m", "hopleg_pin.cli", "view", "--hops", "1",
                          "--no-wait", "--loop", "--speed", "2"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        lines, deadline = [], time.monotonic() + 60
        while not any(ln.startswith("simulated") for ln in lines):
            assert time.monotonic() < deadline, lines
            r, _, _ = select.select([p.stdout], [], [], 1.0)
            if r:
                lines.append(p.stdout.readline())
            assert p.poll() is None, p.stderr.read()
        server_pids = child_pids(p.pid)
        assert server_pids, "no server child"
        time.sleep(1.0)                       # looping now
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert p.returncode == 130
    assert "interrupted" in err and "Traceback" not in err
    for pid in server_pids:
        assert _wait_gone(pid)
