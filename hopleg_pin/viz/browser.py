"""Headless Chromium screenshots of a page (the exported HTML or a live viewer URL).

Used by ``scripts/screenshot_viewer.py`` and the browser tests. Only the standard library:
Chromium's own ``--screenshot`` mode with ``--virtual-time-budget`` (the page's timers and
animation frames run until the budget of virtual time is spent, then the picture is taken).
Each run gets a fresh ``--user-data-dir`` and its own process group, which is ended after.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import tempfile
from pathlib import Path

__all__ = ["find_browser", "screenshot", "CHROME_FLAGS", "BROWSER_NAMES"]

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
