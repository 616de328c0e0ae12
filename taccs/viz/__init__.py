"""Viewers of taccs: meshcat replays (live or one offline HTML file), static poses, and PNG pose series.

meshcat, Pinocchio and matplotlib are imported when a viewer is used, not when ``taccs`` is imported.

- :func:`replay`: a Plan as a real-time meshcat animation (a live viewer's URL, or one offline HTML file).
- :func:`show`: one static pose of the robot in a case.
- :func:`plan_poses_png` / :func:`plot_poses`: a row (or overlay) of 3-D poses as PNG (paper's Fig. 15).
- :func:`screenshot`: a PNG of a replay HTML file at a given animation time, through headless Chromium.
"""

from __future__ import annotations

from typing import Any

__all__ = ["open_viewer", "plan_poses_png", "plot_poses", "read_plan", "replay", "screenshot", "show"]

_WHERE = {
    "replay": "taccs.viz.playback",
    "show": "taccs.viz.playback",
    "read_plan": "taccs.viz.playback",
    "open_viewer": "taccs.viz.scene",
    "plot_poses": "taccs.viz.poses_png",
    "plan_poses_png": "taccs.viz.poses_png",
    "screenshot": "taccs.viz.browser",
}


def __getattr__(name: str) -> Any:
    # Lazy: importing taccs.viz must not import meshcat or Pinocchio.
    if name in _WHERE:
        import importlib

        return getattr(importlib.import_module(_WHERE[name]), name)
    raise AttributeError(f"module 'taccs.viz' has no attribute {name!r}")
