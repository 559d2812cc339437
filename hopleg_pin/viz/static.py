"""An in-process stand-in for the Meshcat server: record a scene, write one offline HTML file.

``meshcat.Visualizer(window=RecordingWindow())`` accepts every drawing command Pinocchio's
``MeshcatVisualizer`` and our scene send, keeps them in a scene tree exactly as the Meshcat
server (``meshcat.servers.zmqserver``, version 0.3.2) does, and :meth:`RecordingWindow.get_scene`
returns the same kind of self-contained HTML as the server's ``get_scene``
(``Visualizer.static_html``): meshcat's ``main.min.js`` inlined, every command embedded as
base64 and replayed in order when the page loads (the animation last). No
socket, no process, no network: this is what ``hopleg view --html`` uses, so it works where a
server cannot start.

On top of meshcat's page, :func:`render_html` adds a title, an overlay showing the time and
the phase (``flight`` / ``stance``) while the animation plays, and URL fragments:
``#t=0.25`` pauses the animation at 0.25 s of *playback* time (used by the screenshot
script and the browser test; handy for linking a moment), ``#t=0.25&nogui`` also hides
meshcat's control panel.
"""

from __future__ import annotations

import base64
import html
import json
import os

__all__ = ["RecordingWindow", "render_html", "external_references", "import_meshcat"]


def import_meshcat():
    """Import meshcat (and its geometry, animation, server-tree modules) once, without the
    DeprecationWarning meshcat 0.3.2 triggers on import with pyzmq >= 17."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        import meshcat
        import meshcat.animation  # noqa: F401
        import meshcat.geometry  # noqa: F401
        import meshcat.servers.tree  # noqa: F401
    return meshcat


def _viewer_js_path() -> str:
    meshcat = import_meshcat()

    return os.path.join(os.path.dirname(meshcat.__file__), "viewer", "dist", "main.min.js")


_COMMANDS = ("set_transform", "set_object", "delete", "set_property", "set_animation")


class RecordingWindow:
    """Duck-types ``meshcat.visualizer.ViewerWindow`` without a server."""

    def __init__(self) -> None:
        import_meshcat()
        from meshcat.servers.tree import SceneTree

        self.tree = SceneTree()
        self.web_url = None
        self.zmq_url = None
        self.server_proc = None

    # ViewerWindow API ----------------------------------------------------------------
    def send(self, command) -> None:
        import umsgpack
        from meshcat.servers.tree import SceneTree, find_node

        data = command.lower()
        cmd = data["type"]
        if cmd not in _COMMANDS:
            raise ValueError(f"RecordingWindow: unsupported meshcat command {cmd!r}")
        path = [p for p in data["path"].split("/") if p]
        packed = umsgpack.packb(data)
        if cmd == "set_transform":
            find_node(self.tree, path).transform = packed
        elif cmd == "set_object":
            node = find_node(self.tree, path)
            node.object = packed
            node.properties = []
        elif cmd == "set_property":
            find_node(self.tree, path).properties.append(packed)
        elif cmd == "set_animation":
            find_node(self.tree, path).animation = packed
        elif cmd == "delete":
            if path:
                parent = find_node(self.tree, path[:-1])
                parent.pop(path[-1], None)
            else:
                self.tree = SceneTree()

    def commands(self) -> list[bytes]:
        """The recorded commands in the order the server replays them."""
        from meshcat.servers.tree import walk

        out, animations = [], []
        for node in walk(self.tree):
            if node.object is not None:
                out.append(node.object)
            out.extend(node.properties)
            if node.transform is not None:
                out.append(node.transform)
            if node.animation is not None:
                animations.append(node.animation)
        # the animation last: it then starts on the finished scene (the server sends the
        # root's animation first, and static transforms arriving after it would override
        # the animated values until the next mixer update)
        return out + animations

    def get_scene(self) -> str:
        """meshcat's own static HTML (as ``Visualizer.static_html()`` with a server)."""
        return render_html(self.commands(), title="MeshCat", overlay=None)

    def connect_zmq(self) -> None:  # pragma: no cover - nothing to connect
        pass

    def wait(self) -> str:
        return "ok"

    def open(self):
        raise RuntimeError("RecordingWindow: no server to open; write the HTML instead")

    def get_image(self):
        raise RuntimeError("RecordingWindow: cannot capture an image without a browser")


_REPLAY_JS = """
(function () {
  // replay the recorded commands in order, synchronously (meshcat's own static page uses
  // one fetch() per command, whose completion order is not guaranteed)
  var commands = [
%s
  ];
  var prefix = "data:application/octet-binary;base64,";
  for (var i = 0; i < commands.length; i++) {
    var s = atob(commands[i].slice(prefix.length));
    var bytes = new Uint8Array(s.length);
    for (var j = 0; j < s.length; j++) bytes[j] = s.charCodeAt(j);
    viewer.handle_command_bytearray(bytes);
  }
  window.hoplegReady = true;
})();
"""


def _commands_js(commands: list[bytes]) -> str:
    items = ",\n".join('    "data:application/octet-binary;base64,%s"'
                        % base64.b64encode(c).decode("ascii") for c in commands)
    return _REPLAY_JS % items


_OVERLAY_JS = r"""
(function () {
  var info = %(info)s;
  var box = document.getElementById("hopleg-overlay");
  var clock = document.getElementById("hopleg-clock");
  function phaseAt(t) {
    var p = info.phases, lo = 0, hi = p.length - 1;
    if (!p.length) return "";
    while (lo < hi) { var mid = (lo + hi + 1) >> 1; if (p[mid][0] <= t) lo = mid; else hi = mid - 1; }
    return p[lo][1];
  }
  function seekFromHash() {
    var m = /(?:^|[#&])t=([0-9.eE+-]+)/.exec(window.location.hash);
    if (!m || !window.hoplegReady || !viewer.animator || !viewer.animator.actions.length) return false;
    var t = parseFloat(m[1]);
    viewer.animator.pause();
    for (var a of viewer.animator.actions) { a.paused = false; a.play(); }
    viewer.animator.seek(t);
    viewer.animator.display_progress(t);
    viewer.set_dirty();
    return true;
  }
  var seeked = false, tries = 0;
  function tick() {
    if (!seeked && window.location.hash && tries < 600) { tries++; seeked = seekFromHash(); }
    var a = viewer.animator, t = a ? a.time : 0;
    var ts = t * info.speed + info.t0;
    var ph = phaseAt(t);
    clock.textContent = "t = " + ts.toFixed(3) + " s   " + ph;
    box.className = ph;
    requestAnimationFrame(tick);
  }
  window.hopleg = {info: info, seek: function (t) { window.location.hash = "t=" + t; seeked = seekFromHash(); }};
  window.addEventListener("hashchange", function () { seeked = false; tries = 0; });
  if (info.collapse_controls && viewer.gui) { viewer.gui.close(); }
  if (/(?:^|[#&])nogui(?:&|$)/.test(window.location.hash)) {
    var st = document.createElement("style");
    st.textContent = ".dg { display: none !important; }";
    document.head.appendChild(st);
  }
  requestAnimationFrame(tick);
})();
"""

_OVERLAY_CSS = """
#hopleg-overlay { position: absolute; left: 12px; top: 10px; padding: 6px 10px;
  font: 14px/1.35 sans-serif; color: #222; background: rgba(255,255,255,0.78);
  border-radius: 6px; border-left: 8px solid #888; pointer-events: none; }
#hopleg-overlay.stance { border-left-color: %(stance)s; }
#hopleg-overlay.flight { border-left-color: %(flight)s; }
#hopleg-overlay .title { font-weight: bold; }
#hopleg-clock { font-family: monospace; white-space: pre; }
"""


def render_html(commands: list[bytes], *, title: str = "hopleg", overlay: dict | None = None
                ) -> str:
    """One self-contained HTML page: meshcat's viewer script inline and ``commands``
    (msgpack-packed meshcat commands) embedded as ``data:`` URLs.

    ``overlay`` (optional): ``{"title": str, "legend": str, "phases": [[t, name], ...]
    (playback time), "speed": float, "t0": float, "colors": {"stance": css, "flight": css},
    "collapse_controls": bool}``.
    """
    with open(_viewer_js_path(), encoding="utf-8") as f:
        viewer_js = f.read()
    if "</script" in viewer_js.lower():  # pragma: no cover - guards the inlining
        raise RuntimeError("meshcat main.min.js contains '</script'; cannot inline it")
    cmds = _commands_js(commands)
    extra_head, extra_body, extra_js = "", "", ""
    if overlay is not None:
        colors = overlay.get("colors", {"stance": "#d62728", "flight": "#1f77b4"})
        extra_head = "<style>" + _OVERLAY_CSS % colors + "</style>"
        extra_body = ('<div id="hopleg-overlay"><div class="title">{}</div><div>{}</div>'
                      '<div id="hopleg-clock"></div></div>').format(
            html.escape(overlay.get("title", "")), overlay.get("legend", ""))
        info = {"phases": overlay.get("phases", []), "speed": overlay.get("speed", 1.0),
                "t0": overlay.get("t0", 0.0),
                "collapse_controls": bool(overlay.get("collapse_controls", True))}
        extra_js = "<script>" + _OVERLAY_JS % {"info": json.dumps(info)} + "</script>"
    return f"""<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{html.escape(title)}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style>
{extra_head}
</head>
<body>
<div id="meshcat-pane"></div>
{extra_body}
<script>
{viewer_js}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
{cmds}
</script>
{extra_js}
</body>
</html>
"""


def external_references(page: str) -> list[str]:
    """What a page would fetch from the network: ``src``/``href`` attributes of its tags that
    are not ``data:``/``blob:``/fragments, and absolute ``http(s)://`` or protocol-relative
    URL literals anywhere in it (scripts included). XML namespace identifiers
    (``http://www.w3.org/...``, used by ``createElementNS``) are not fetched and not listed.
    An empty list means the page is self-contained."""
    import re
    from html.parser import HTMLParser

    refs: list[str] = []

    class _Tags(HTMLParser):
        def handle_starttag(self, tag, attrs):
            for k, v in attrs:
                if k in ("src", "href", "data", "poster") and v and \
                        not v.startswith(("data:", "blob:", "#")):
                    refs.append(f"<{tag} {k}={v}>")

    _Tags().feed(page)
    for m in re.finditer(r"""(?:https?:)?//[A-Za-z0-9-]+(?:\.[A-Za-z0-9-]+)+[^\s"'<>)]*""", page):
        url = m.group(0)
        if not url.startswith(("http", "//")):
            continue
        if re.match(r"(?:https?:)?//www\.w3\.org/", url):
            continue
        # protocol-relative matches inside minified code (e.g. 'a//b.c') need a host-like start
        if url.startswith("//") and page[max(0, m.start() - 1)] not in "\"'(= ":
            continue
        refs.append(url)
    return refs
