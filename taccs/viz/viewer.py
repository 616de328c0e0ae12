"""Where a scene is drawn: a live meshcat server, or an in-memory recording written as one HTML file.

Two back ends share this code: a live meshcat server (:func:`open_viewer`), and :class:`RecordingWindow`,
which keeps the scene in memory and writes a self-contained HTML file with no server at all
(:meth:`RecordingWindow.static_html`). meshcat is imported lazily.
"""

from __future__ import annotations

import base64
import contextlib
import io
import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from taccs.errors import ViewerError

logger = logging.getLogger(__name__)

#: Seconds to wait for a meshcat server at a given zmq_url before giving up.
ZMQ_PROBE_TIMEOUT_S = 2.0


def _meshcat():
    """meshcat, imported on first use (``import taccs`` stays light), with an install hint if missing."""
    try:
        import meshcat
        import meshcat.geometry
        import meshcat.transformations
    except ImportError as exc:  # pragma: no cover - meshcat is a declared dependency
        raise ViewerError(
            f"the viewer needs meshcat ({exc}); install it with `pip install meshcat`"
        ) from None
    return meshcat


class RecordingWindow:
    """A stand-in for meshcat's ``ViewerWindow`` that keeps the scene in memory (no server, no process).

    It keeps the same scene tree as meshcat's zmq server (one object, transform, property list and
    animation per path; a later ``set_object`` replaces the earlier one), and :meth:`static_html` inlines
    meshcat's JavaScript and the scene into one HTML file, as the server's ``get_scene`` does.
    """

    def __init__(self) -> None:
        self._tree: dict[tuple[str, ...], dict[str, Any]] = {}
        self.web_url = None

    def _node(self, path: str) -> dict[str, Any]:
        key = tuple(p for p in path.split("/") if p)
        return self._tree.setdefault(
            key, {"object": None, "transform": None, "properties": [], "animation": None}
        )

    def send(self, command: Any) -> None:
        """Record one meshcat command (set_object, set_transform, set_property, set_animation, delete)."""
        import umsgpack

        data = command.lower()
        kind = data["type"]
        if kind == "delete":
            key = tuple(p for p in data["path"].split("/") if p)
            for k in [k for k in self._tree if k[: len(key)] == key]:
                del self._tree[k]
            return
        node = self._node(data["path"])
        blob = umsgpack.packb(data)
        if kind == "set_object":
            node["object"], node["properties"] = blob, []
        elif kind == "set_transform":
            node["transform"] = blob
        elif kind == "set_property":
            node["properties"].append(blob)
        elif kind == "set_animation":
            node["animation"] = blob
        else:
            raise ViewerError(f"RecordingWindow cannot record the meshcat command {kind!r}")

    def commands(self) -> list[bytes]:
        """The scene as msgpack blobs, parents before children (the order meshcat's server replays it)."""
        out: list[bytes] = []
        for key in sorted(self._tree, key=lambda k: (len(k), k)):
            node = self._tree[key]
            if node["object"] is not None:
                out.append(node["object"])
            out.extend(node["properties"])
            if node["transform"] is not None:
                out.append(node["transform"])
        out.extend(n["animation"] for n in self._tree.values() if n["animation"] is not None)
        return out

    def static_html(self, title: str = "TACCS replay") -> str:
        """One self-contained HTML page: meshcat's viewer JS inlined, the scene embedded as base64 msgpack.

        The page needs no server and no network. ``#t=<seconds>`` in its URL (or ``taccsSeek(t)`` from the
        console) pauses the animation at that time; without it the animation plays once from t = 0.
        """
        js = (Path(_meshcat().__file__).parent / "viewer" / "dist" / "main.min.js").read_text()
        # Synchronous decoding (not meshcat's fetch() of data: URLs) keeps the commands in order.
        cmds = "\n".join(
            f'viewer.handle_command_bytearray(_taccsB64("{base64.b64encode(c).decode()}"));'
            for c in self.commands()
        )
        return _HTML.format(title=title, mainjs=js.replace("</script", "<\\/script"), commands=cmds)


_HTML = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>body {{ margin: 0; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>
{mainjs}
</script>
<script>
function _taccsB64(s) {{
  const b = atob(s); const a = new Uint8Array(b.length);
  for (let i = 0; i < b.length; i++) a[i] = b.charCodeAt(i);
  return a;
}}
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
{commands}
window.taccsSeek = function (t) {{
  viewer.animator.pause(); viewer.animator.seek(t); viewer.animator.display_progress(t);
}};
(function () {{
  var m = /[#&?]t=([0-9.eE+-]+)/.exec(location.hash + "&" + location.search);
  if (m) window.taccsSeek(parseFloat(m[1]));
}})();
</script>
</body>
</html>
"""


@dataclass
class Viewer:
    """A meshcat visualizer and, if this process started it, its server.

    Attributes:
        vis: the ``meshcat.Visualizer``.
        url: the web address to open (``None`` for a :class:`RecordingWindow`).
    """

    vis: Any
    url: str | None
    _proc: Any = None

    def close(self) -> None:
        """Stop the meshcat server this viewer started (no-op for a recording or a foreign server)."""
        if self._proc is not None:
            self._proc.kill()
            self._proc.wait()
            self._proc = None

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def recording_viewer() -> Viewer:
    """A viewer that records the scene in memory for :meth:`RecordingWindow.static_html` (no server)."""
    mc = _meshcat()
    return Viewer(vis=mc.Visualizer(window=RecordingWindow()), url=None)


def _probe(zmq_url: str) -> None:
    import zmq

    ctx = zmq.Context.instance()
    sock = ctx.socket(zmq.REQ)
    sock.setsockopt(zmq.LINGER, 0)
    sock.setsockopt(zmq.RCVTIMEO, int(ZMQ_PROBE_TIMEOUT_S * 1000))
    try:
        sock.connect(zmq_url)
        sock.send(b"url")
        sock.recv()
    except zmq.Again:
        raise ViewerError(
            f"no meshcat server answers at zmq_url {zmq_url!r} (waited {ZMQ_PROBE_TIMEOUT_S:g} s). Start one "
            f"with `meshcat-server` and pass the zmq_url it prints, or leave zmq_url out to let taccs start "
            f"its own server"
        ) from None
    except zmq.ZMQError as exc:
        raise ViewerError(f"cannot reach a meshcat server at zmq_url {zmq_url!r}: {exc}") from None
    finally:
        sock.close()


def open_viewer(zmq_url: str | None = None) -> Viewer:
    """Connect to the meshcat server at ``zmq_url``, or start a local one (127.0.0.1) if it is ``None``.

    A server this call starts lives until :meth:`Viewer.close` or the end of the Python process.

    Raises:
        ViewerError: nothing answers at ``zmq_url``, or the server could not be started.
    """
    mc = _meshcat()
    if zmq_url is not None:
        _probe(zmq_url)
    out = io.StringIO()
    try:
        with contextlib.redirect_stdout(out):  # meshcat prints the URL; the caller decides what to print
            vis = mc.Visualizer(zmq_url=zmq_url)
    except Exception as exc:
        raise ViewerError(f"could not start or reach a meshcat server: {exc}") from exc
    logger.info(out.getvalue().strip())
    return Viewer(vis=vis, url=vis.url(), _proc=getattr(vis.window, "server_proc", None))
