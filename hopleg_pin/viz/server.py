"""A Meshcat server of our own, on 127.0.0.1, in a child process we control.

meshcat's ``start_zmq_server_as_subprocess`` binds its web server on all interfaces, prints
the child's traceback when a port is taken and leaves the child running if the parent is
killed. :class:`MeshcatServer` instead runs this file as a script (the child imports only
meshcat, tornado and zmq): the bridge (``meshcat.servers.zmqserver.ZMQWebSocketBridge``)
listens on ``host`` only, a taken port is reported as one line, and the child exits when its
standard input closes, i.e. when the parent ends for whatever reason.

:func:`connect` checks, with a timeout, that a server answers at a ZMQ URL before handing
it to ``meshcat.Visualizer`` (which would otherwise wait forever).
"""

from __future__ import annotations

import os
import select
import subprocess
import sys
import tempfile
import time

__all__ = ["ViewerError", "MeshcatServer", "connect", "close_visualizer", "wait_for_browser"]

HINT = ("hint: use --html FILE to write a self-contained animation that plays in any browser "
        "without a server")


class ViewerError(RuntimeError):
    """The Meshcat viewer cannot be started or reached (a user-facing, one-line reason)."""


class MeshcatServer:
    """A Meshcat server child process bound to ``host`` (default 127.0.0.1).

    ``port``/``zmq_port`` None: the first free ports from 7000 / 6000 (meshcat's default
    search). Use as a context manager, or call :meth:`stop`.
    """

    def __init__(self, port: int | None = None, zmq_port: int | None = None,
                 host: str = "127.0.0.1", timeout: float = 30.0):
        self.host, self.port, self.zmq_port, self.timeout = host, port, zmq_port, timeout
        self.proc: subprocess.Popen | None = None
        self.zmq_url: str | None = None
        self.web_url: str | None = None
        self._err = None

    @property
    def pid(self) -> int | None:
        return None if self.proc is None else self.proc.pid

    def start(self) -> "MeshcatServer":
        args = [sys.executable, "-u", os.path.abspath(__file__), "--host", self.host]
        if self.port is not None:
            args += ["--port", str(int(self.port))]
        if self.zmq_port is not None:
            args += ["--zmq-port", str(int(self.zmq_port))]
        self._err = tempfile.TemporaryFile()
        try:
            self.proc = subprocess.Popen(args, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                         stderr=self._err, close_fds=True)
        except OSError as e:
            raise ViewerError(f"cannot start the Meshcat server ({e})") from None
        urls = {}
        deadline = time.monotonic() + self.timeout
        buf = b""
        while len(urls) < 2:
            left = deadline - time.monotonic()
            if left <= 0:
                self.stop()
                raise ViewerError(f"the Meshcat server did not start within {self.timeout:g} s")
            r, _, _ = select.select([self.proc.stdout], [], [], min(left, 0.2))
            if r:
                chunk = os.read(self.proc.stdout.fileno(), 4096)
                if not chunk:       # child closed stdout: it exited
                    break
                buf += chunk
                *lines, buf = buf.split(b"\n")
                for line in lines:
                    s = line.decode("utf-8", "replace").strip()
                    for key in ("zmq_url", "web_url"):
                        if s.startswith(key + "="):
                            urls[key] = s[len(key) + 1:]
            elif self.proc.poll() is not None:
                break
        if len(urls) < 2:
            msg = self._child_error()
            self.stop()
            raise ViewerError(msg)
        self.zmq_url, self.web_url = urls["zmq_url"], urls["web_url"]
        return self

    def _child_error(self) -> str:
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            pass
        self._err.seek(0)
        text = self._err.read().decode("utf-8", "replace").strip().splitlines()
        for line in reversed(text):
            if line.startswith("error: "):
                return line[len("error: "):]
        tail = text[-1] if text else "no output"
        return (f"the Meshcat server exited (code {self.proc.returncode}) before it was "
                f"ready: {tail}")

    def stop(self) -> None:
        """End the child (closing its stdin first, then terminate, then kill)."""
        p = self.proc
        if p is None:
            return
        if p.poll() is None:
            try:
                p.stdin.close()
            except OSError:
                pass
            try:
                p.wait(timeout=3)
            except subprocess.TimeoutExpired:
                p.terminate()
                try:
                    p.wait(timeout=3)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
        for f in (p.stdin, p.stdout):
            try:
                f.close()
            except (OSError, AttributeError):
                pass
        if self._err is not None:
            self._err.close()
            self._err = None

    def __enter__(self) -> "MeshcatServer":
        return self.start() if self.proc is None else self

    def __exit__(self, *exc) -> None:
        self.stop()

    def __del__(self):  # pragma: no cover - best effort
        try:
            self.stop()
        except Exception:
            pass


def connect(zmq_url: str, timeout: float = 5.0):
    """A ``meshcat.Visualizer`` on the server at ``zmq_url``, after checking within
    ``timeout`` seconds that it answers. Raises :class:`ViewerError` otherwise."""
    import contextlib
    import io

    import zmq

    from .static import import_meshcat

    meshcat = import_meshcat()
    ctx = zmq.Context.instance()
    probe = ctx.socket(zmq.REQ)
    probe.setsockopt(zmq.LINGER, 0)
    try:
        try:
            probe.connect(zmq_url)
        except zmq.ZMQError as e:
            raise ViewerError(f"--zmq-url {zmq_url!r}: {e}; allowed: an URL such as "
                              f"tcp://127.0.0.1:6000") from None
        probe.send(b"url")
        if not probe.poll(int(timeout * 1000)):
            raise ViewerError(f"no Meshcat server answered at {zmq_url} within {timeout:g} s "
                              f"(start one with `meshcat-server`, or leave out --zmq-url to "
                              f"let hopleg start its own)")
        probe.recv()
    finally:
        probe.close(linger=0)
    with contextlib.redirect_stdout(io.StringIO()):   # meshcat prints the URL itself
        vis = meshcat.Visualizer(zmq_url=zmq_url)
    sock = vis.window.zmq_socket
    sock.setsockopt(zmq.LINGER, 0)
    sock.setsockopt(zmq.RCVTIMEO, int(max(timeout, 10.0) * 1000))
    return vis


def close_visualizer(vis) -> None:
    """Close the ZMQ socket of a ``meshcat.Visualizer`` (meshcat 0.3.2 has no close)."""
    sock = getattr(getattr(vis, "window", None), "zmq_socket", None)
    if sock is not None:
        try:
            sock.close(linger=0)
        except Exception:  # pragma: no cover
            pass


def wait_for_browser(vis, timeout: float | None = None, poll: float = 0.25) -> bool:
    """Block until a browser is connected to the viewer's server (True), or ``timeout``
    seconds pass (False). Interruptible with Ctrl-C."""
    import zmq

    sock = vis.window.zmq_socket
    sock.send(b"wait")
    deadline = None if timeout is None else time.monotonic() + timeout
    while True:
        if sock.poll(int(poll * 1000)):
            sock.recv()
            return True
        if deadline is not None and time.monotonic() > deadline:
            # the REQ socket is now stuck waiting for the reply: reconnect it
            sock.close(linger=0)
            vis.window.connect_zmq()
            vis.window.zmq_socket.setsockopt(zmq.LINGER, 0)
            return False


# ---------------------------------------------------------------------- child process
def _serve(argv: list[str]) -> int:
    import argparse
    import threading

    ap = argparse.ArgumentParser(prog="hopleg-meshcat-server")
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port", type=int, default=None)
    ap.add_argument("--zmq-port", type=int, default=None)
    a = ap.parse_args(argv)
    try:
        import zmq
        from meshcat.servers.zmqserver import ZMQWebSocketBridge
    except Exception as e:  # meshcat missing or broken
        print(f"error: cannot import the Meshcat server ({type(e).__name__}: {e})",
              file=sys.stderr)
        return 4

    class Bridge(ZMQWebSocketBridge):
        def make_app(self):
            app = super().make_app()
            listen = app.listen

            def listen_on_host(port, **kw):
                kw.setdefault("address", self.host)
                return listen(port, **kw)

            app.listen = listen_on_host
            return app

    zmq_url = None if a.zmq_port is None else f"tcp://{a.host}:{a.zmq_port}"
    try:
        bridge = Bridge(zmq_url=zmq_url, host=a.host, port=a.port)
    except zmq.ZMQError as e:
        print(f"error: ZMQ port {a.zmq_port} on {a.host} is taken or unusable ({e})",
              file=sys.stderr)
        return 3
    except OSError as e:
        what = f"port {a.port}" if a.port is not None else "no free port from 7000"
        print(f"error: {what} on {a.host} is taken or unusable ({e.strerror or e})",
              file=sys.stderr)
        return 3
    except Exception as e:
        print(f"error: the Meshcat server cannot start ({type(e).__name__}: {e})",
              file=sys.stderr)
        return 3
    print(f"zmq_url={bridge.zmq_url}")
    print(f"web_url={bridge.web_url}")
    sys.stdout.flush()
    sys.stdout = sys.stderr            # anything later goes to the log, not the URL pipe

    def watch_stdin():
        try:
            while sys.stdin.buffer.read(4096):
                pass
        except Exception:
            pass
        os._exit(0)                    # parent gone or asked us to stop

    threading.Thread(target=watch_stdin, daemon=True).start()
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    # run as a script: keep this folder's modules from shadowing anything meshcat imports
    _here = os.path.dirname(os.path.abspath(__file__))
    sys.path[:] = [p for p in sys.path if os.path.abspath(p or ".") != _here]
    sys.exit(_serve(sys.argv[1:]))
