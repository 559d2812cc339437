"""Headless Chromium screenshots of a page (the exported HTML or a live viewer URL).

Used by ``scripts/screenshot_viewer.py`` and the browser tests.

* :func:`screenshot` / :func:`dump_dom`: Chromium's own ``--screenshot`` / ``--dump-dom``
  modes with ``--virtual-time-budget`` (the page's timers and animation frames run until the
  budget of virtual time is spent). Right for the offline HTML, whose content is all in the
  page; standard library only.
* :class:`DevTools`: Chromium driven through the DevTools protocol (over tornado's websocket
  client, which meshcat already depends on): wait in real time for a condition in the page,
  then take the picture. Needed for a live viewer, whose scene arrives over a websocket.

Each run gets a fresh ``--user-data-dir`` and its own process group, which is ended after.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import tempfile
from pathlib import Path

__all__ = ["find_browser", "screenshot", "dump_dom", "DevTools", "CHROME_FLAGS", "BROWSER_NAMES"]

#: flags for a quiet, offline, sandbox-free headless run (root in a container)
CHROME_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu",
                "--disable-background-networking", "--disable-component-update",
                "--no-first-run", "--disable-quic", "--disable-sync",
                "--disable-default-apps", "--disable-extensions", "--mute-audio",
                "--hide-scrollbars", "--no-default-browser-check"]
BROWSER_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable",
                 "chrome", "headless_shell")


def find_browser() -> str | None:
    """A Chromium-like executable: ``$HOPLEG_CHROMIUM``, ``$CHROME_BIN``, or the first of
    :data:`BROWSER_NAMES` on PATH. None if there is none."""
    for var in ("HOPLEG_CHROMIUM", "CHROME_BIN"):
        v = os.environ.get(var)
        if v and shutil.which(v):
            return shutil.which(v)
    for name in BROWSER_NAMES:
        p = shutil.which(name)
        if p:
            return p
    return None


def _url(target) -> str:
    s = str(target)
    if "://" in s:
        return s
    path, _, frag = s.partition("#")
    url = Path(path).resolve().as_uri()
    return url + ("#" + frag if frag else "")


def screenshot(target, out, *, width: int = 960, height: int = 540,
               budget_ms: int = 4000, timeout: float = 120.0, browser: str | None = None,
               extra_flags: list[str] | None = None) -> Path:
    """Take a ``width`` x ``height`` PNG of ``target`` (a URL, or a file path with an
    optional ``#fragment``) into ``out``. Raises RuntimeError (no browser, failure)."""
    exe = browser or find_browser()
    if exe is None:
        raise RuntimeError("no Chromium found (install the Debian package chromium, or set "
                           "HOPLEG_CHROMIUM)")
    out = Path(out).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.exists():
        out.unlink()
    with tempfile.TemporaryDirectory(prefix="hopleg-chrome-") as profile:
        args = [exe, *CHROME_FLAGS, f"--user-data-dir={profile}",
                f"--window-size={int(width)},{int(height)}",
                f"--virtual-time-budget={int(budget_ms)}", f"--screenshot={out}",
                *(extra_flags or []), _url(target)]
        proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                stdin=subprocess.DEVNULL, start_new_session=True)
        try:
            _, err = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            err = b""
            _kill_group(proc)
            raise RuntimeError(f"{exe}: no screenshot within {timeout:g} s") from None
        finally:
            _kill_group(proc)
    if not out.is_file() or out.stat().st_size == 0:
        tail = "\n".join(err.decode("utf-8", "replace").strip().splitlines()[-5:])
        raise RuntimeError(f"{exe}: no screenshot written (exit {proc.returncode}): {tail}")
    return out


def dump_dom(target, *, budget_ms: int = 3000, timeout: float = 120.0,
             browser: str | None = None) -> str:
    """The page's DOM (serialized HTML) after ``budget_ms`` of virtual time."""
    exe = browser or find_browser()
    if exe is None:
        raise RuntimeError("no Chromium found (install the Debian package chromium, or set "
                           "HOPLEG_CHROMIUM)")
    with tempfile.TemporaryDirectory(prefix="hopleg-chrome-") as profile:
        args = [exe, *CHROME_FLAGS, f"--user-data-dir={profile}",
                f"--virtual-time-budget={int(budget_ms)}", "--dump-dom", _url(target)]
        proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                stdin=subprocess.DEVNULL, start_new_session=True)
        try:
            out, err = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            _kill_group(proc)
            raise RuntimeError(f"{exe}: no DOM within {timeout:g} s") from None
        finally:
            _kill_group(proc)
    if proc.returncode != 0 or not out:
        tail = "\n".join(err.decode("utf-8", "replace").strip().splitlines()[-5:])
        raise RuntimeError(f"{exe}: --dump-dom failed (exit {proc.returncode}): {tail}")
    return out.decode("utf-8", "replace")


def _kill_group(proc: subprocess.Popen) -> None:
    """End what is left of the browser's own process group (helpers it forked)."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:  # pragma: no cover
        pass


class DevTools:
    """A headless Chromium controlled over the DevTools protocol (loopback only).

    ::

        with DevTools(width=960, height=540) as b:
            b.open("http://127.0.0.1:7000/static/")
            b.wait_for("window.viewer !== undefined", timeout=20)
            b.screenshot("out.png")
    """

    def __init__(self, width: int = 960, height: int = 540, browser: str | None = None,
                 timeout: float = 60.0):
        self.width, self.height, self.timeout = int(width), int(height), timeout
        self.exe = browser or find_browser()
        if self.exe is None:
            raise RuntimeError("no Chromium found (install the Debian package chromium, or "
                               "set HOPLEG_CHROMIUM)")
        self.proc = None
        self._profile = None
        self._loop = None
        self._ws = None
        self._id = 0
        self.events: list[dict] = []      # DevTools events received (method, params)

    # process ------------------------------------------------------------------------
    def start(self) -> "DevTools":
        import asyncio
        import json
        import time
        import urllib.request

        self._profile = tempfile.TemporaryDirectory(prefix="hopleg-chrome-")
        args = [self.exe, *CHROME_FLAGS, f"--user-data-dir={self._profile.name}",
                "--remote-debugging-address=127.0.0.1", "--remote-debugging-port=0",
                f"--window-size={self.width},{self.height}", "about:blank"]
        self.proc = subprocess.Popen(args, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL,
                                     start_new_session=True)
        port_file = Path(self._profile.name) / "DevToolsActivePort"
        deadline = time.monotonic() + self.timeout
        while True:
            if port_file.is_file() and port_file.read_text().count("\n") >= 1:
                port = int(port_file.read_text().split()[0])
                break
            if self.proc.poll() is not None or time.monotonic() > deadline:
                self.close()
                raise RuntimeError(f"{self.exe}: DevTools did not start")
            time.sleep(0.05)
        ws_url = None
        while ws_url is None:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list",
                                            timeout=5) as r:
                    pages = [t for t in json.load(r) if t.get("type") == "page"]
                if pages:
                    ws_url = pages[0]["webSocketDebuggerUrl"]
            except OSError:
                pass
            if ws_url is None:
                if time.monotonic() > deadline:
                    self.close()
                    raise RuntimeError(f"{self.exe}: no page target in DevTools")
                time.sleep(0.05)
        self._loop = asyncio.new_event_loop()
        self._ws = self._run(self._connect(ws_url))
        self.call("Emulation.setDeviceMetricsOverride", width=self.width, height=self.height,
                  deviceScaleFactor=1, mobile=False)
        return self

    async def _connect(self, url):
        from tornado.websocket import websocket_connect

        return await websocket_connect(url, max_message_size=1 << 28)

    def _run(self, coro):
        return self._loop.run_until_complete(coro)

    def close(self) -> None:
        if self._ws is not None:
            try:
                self._ws.close()
            except Exception:
                pass
            self._ws = None
        if self._loop is not None:
            self._loop.close()
            self._loop = None
        if self.proc is not None:
            _kill_group(self.proc)
            self.proc = None
        if self._profile is not None:
            self._profile.cleanup()
            self._profile = None

    def __enter__(self) -> "DevTools":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()

    # protocol -----------------------------------------------------------------------
    def call(self, method: str, **params):
        """Send one DevTools command and return its result (events are skipped)."""
        import asyncio
        import json

        self._id += 1
        mid = self._id

        async def go():
            await self._ws.write_message(json.dumps({"id": mid, "method": method,
                                                     "params": params}))
            while True:
                msg = await asyncio.wait_for(self._ws.read_message(), self.timeout)
                if msg is None:
                    raise RuntimeError("DevTools connection closed")
                d = json.loads(msg)
                if "method" in d and "id" not in d:
                    self.events.append(d)
                    continue
                if d.get("id") == mid:
                    if "error" in d:
                        raise RuntimeError(f"DevTools {method}: {d['error']}")
                    return d.get("result", {})

        return self._run(go())

    def requests(self) -> list[str]:
        """URLs the page requested (after ``call("Network.enable")``)."""
        return [e["params"]["request"]["url"] for e in self.events
                if e.get("method") == "Network.requestWillBeSent"]

    def open(self, url: str) -> None:
        self.call("Page.enable")
        self.call("Page.navigate", url=_url(url))

    def evaluate(self, expression: str):
        r = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        if "exceptionDetails" in r:
            return None
        return r.get("result", {}).get("value")

    def wait_for(self, expression: str, timeout: float = 30.0, poll: float = 0.1) -> bool:
        """Poll ``expression`` (JavaScript) until it is truthy; False after ``timeout``."""
        import time

        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                if self.evaluate(f"(function(){{try{{return !!({expression});}}"
                                 f"catch(e){{return false;}}}})()"):
                    return True
            except RuntimeError:
                pass
            time.sleep(poll)
        return False

    def screenshot(self, out) -> Path:
        import base64

        # two animation frames, so that what changed is rendered
        self.evaluate("new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
        data = self.call("Page.captureScreenshot", format="png")["data"]
        out = Path(out)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_bytes(base64.b64decode(data))
        return out
