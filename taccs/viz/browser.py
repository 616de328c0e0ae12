"""Screenshots of a replay HTML file in headless Chromium (for tests and the README picture).

The page's ``#t=<seconds>`` hook (see :meth:`taccs.viz.scene.RecordingWindow.static_html`) pins the animation
at a time, so two screenshots of one file show two instants of the motion. Each call uses a fresh, throwaway
browser profile and no network.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from taccs.errors import ViewerError

#: Where Chromium is looked for, in order (``$CHROMIUM`` first if set).
CHROMIUM_CANDIDATES = ("/usr/bin/chromium", "chromium", "chromium-browser", "google-chrome")
#: Flags: headless, no network side traffic, software WebGL (SwiftShader; CI machines have no GPU).
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-unsafe-swiftshader",
    "--hide-scrollbars",
)
#: Virtual time the page gets before the screenshot [ms]: enough to parse ~2 MB of inlined scene.
VIRTUAL_TIME_BUDGET_MS = 3000
#: Wall-clock limit of one Chromium run [s].
SCREENSHOT_TIMEOUT_S = 60.0


def find_chromium() -> str | None:
    """Path of a Chromium executable (``$CHROMIUM``, then :data:`CHROMIUM_CANDIDATES`), or ``None``."""
    for name in (os.environ.get("CHROMIUM"), *CHROMIUM_CANDIDATES):
        if name and (path := shutil.which(name)):
            return path
    return None


def screenshot(
    html: str | Path,
    png: str | Path,
    t: float | None = None,
    *,
    size: tuple[int, int] = (1000, 750),
    chromium: str | None = None,
) -> Path:
    """Render a replay HTML file at animation time ``t`` [s] (``None``: as loaded) into a PNG.

    Args:
        html: the HTML file (from ``replay(..., html=...)`` or ``show(..., html=...)``).
        png: the PNG to write.
        t: animation time [s] to pin, through the page's ``#t=`` hook.
        size: window (width, height) [px].
        chromium: the browser executable; default :func:`find_chromium`.

    Returns:
        The PNG path.

    Raises:
        ViewerError: no Chromium, or Chromium failed or wrote no screenshot.
    """
    exe = chromium or find_chromium()
    if exe is None:
        raise ViewerError(
            "no Chromium found (looked for $CHROMIUM, "
            + ", ".join(CHROMIUM_CANDIDATES)
            + "); install it, e.g. `apt-get install chromium`"
        )
    html, png = Path(html).resolve(), Path(png).resolve()
    if not html.is_file():
        raise ViewerError(f"HTML file {html} does not exist")
    png.parent.mkdir(parents=True, exist_ok=True)
    png.unlink(missing_ok=True)
    url = html.as_uri() + ("" if t is None else f"#t={float(t):.6f}")
    with tempfile.TemporaryDirectory(prefix="taccs-chromium-") as profile:
        cmd = [
            exe,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={profile}",
            f"--screenshot={png}",
            f"--window-size={size[0]},{size[1]}",
            f"--virtual-time-budget={VIRTUAL_TIME_BUDGET_MS}",
            url,
        ]
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=SCREENSHOT_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            raise ViewerError(f"Chromium took longer than {SCREENSHOT_TIMEOUT_S:g} s on {url}") from None
    if not png.is_file():
        tail = "\n".join(proc.stderr.splitlines()[-5:])
        raise ViewerError(f"Chromium wrote no screenshot of {url} (exit code {proc.returncode}):\n{tail}")
    return png
