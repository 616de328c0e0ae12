"""A real browser plays the offline replay: headless Chromium renders the HTML at two animation times.

Checks that the robot is drawn (many pixels differ from the same page with the robot and obstacles removed,
and the docking box's orange and arm 2's blue appear) and that the two instants differ. Needs Chromium;
skipped without it only outside CI (``CI != "true"``).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

#: Per-pixel colour change (sum over RGB in [0, 3]) that counts as "different".
PIXEL_DIFF = 0.1
#: Fraction of the window the drawn scene must cover against the empty page.
MIN_DRAWN_FRACTION = 0.02
#: Fraction of the window that must change between the two animation times.
MIN_MOTION_FRACTION = 0.005
#: Pixels of the robot's colours that must show (1000 x 750 window).
MIN_COLOUR_PIXELS = 100
#: Colour tolerance (max over RGB channels) for the robot's URDF colours after shading.
COLOUR_TOL = 0.15
SIZE = (1000, 750)
#: URDF colours that stand out from the background: the docking box R12 (orange) and arm 2 (blue).
ROBOT_COLOURS = ((0.90, 0.60, 0.15), (0.25, 0.45, 0.80))
REPO = Path(__file__).resolve().parents[1]
CASE1 = REPO / "configs" / "case1.yaml"
URDF = REPO / "urdf" / "taccs.urdf"


@pytest.fixture(scope="module")
def chromium():
    from taccs.viz.browser import find_chromium

    exe = find_chromium()
    if exe is None:
        if os.environ.get("CI") == "true":
            pytest.fail("Chromium is required in CI (CI=true) but was not found")
        pytest.skip("Chromium not installed (set $CHROMIUM or install chromium); not in CI, so skipped")
    return exe


def _read(png: Path) -> np.ndarray:
    import matplotlib.image as mpimg

    return mpimg.imread(png)[..., :3]


def _near(img: np.ndarray, rgb: tuple[float, float, float]) -> int:
    return int(np.all(np.abs(img - np.asarray(rgb)) < COLOUR_TOL, axis=-1).sum())


def _plan(tmp_path: Path) -> Path:
    from taccs.viz.robot_model import file_sha256

    plan = {
        "format": "taccs.plan/1",
        "robot": {"name": "taccs", "urdf": str(URDF), "sha256": file_sha256(URDF)},
        "case": {"name": "case1", "path": str(CASE1), "sha256": file_sha256(CASE1)},
        "method": "fixture",
        "q_start": [0.0] * 12,
        "q_target": np.deg2rad([20, 40, 60, 0, 60, 0, 30, 20, 30, 0, 30, 0]).tolist(),
        "T_A1": 1.5,
        "T_A2": 1.0,
    }
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(plan))
    return path


def _empty_page(tmp_path: Path) -> Path:
    """The replay page with the TACCS scene deleted: same background, camera and lights."""
    from taccs.case import load_case
    from taccs.viz.robot_model import RobotDrawing
    from taccs.viz.scene import ROOT, build_scene, recording_viewer, sample_scene

    case = load_case(CASE1, load_robot=False)
    robot = RobotDrawing(URDF)
    viewer = recording_viewer()
    build_scene(viewer.vis, robot, case, sample_scene(robot, case, np.zeros(1), np.zeros((1, 12))))
    viewer.vis[ROOT].delete()
    out = tmp_path / "empty.html"
    out.write_text(viewer.vis.window.static_html())
    return out


def test_replay_html_renders_the_motion(tmp_path, chromium):
    from taccs.viz.browser import screenshot
    from taccs.viz.playback import replay

    html = Path(replay(_plan(tmp_path), html=tmp_path / "replay.html", fps=10.0))
    shots = {
        "empty": screenshot(_empty_page(tmp_path), tmp_path / "empty.png", size=SIZE, chromium=chromium),
        "early": screenshot(html, tmp_path / "early.png", t=0.4, size=SIZE, chromium=chromium),
        "late": screenshot(html, tmp_path / "late.png", t=2.4, size=SIZE, chromium=chromium),
    }
    imgs = {k: _read(v) for k, v in shots.items()}
    for name in ("early", "late"):
        img = imgs[name]
        assert img.shape[:2] == (SIZE[1], SIZE[0])
        drawn = np.abs(img - imgs["empty"]).sum(axis=-1) > PIXEL_DIFF
        assert drawn.mean() > MIN_DRAWN_FRACTION, f"{name}: only {drawn.mean():.2%} of the window drawn"
        robot_px = sum(_near(img, rgb) for rgb in ROBOT_COLOURS)
        assert robot_px > MIN_COLOUR_PIXELS, f"{name}: only {robot_px} pixels of the docking box and arm 2"
    assert sum(_near(imgs["empty"], rgb) for rgb in ROBOT_COLOURS) == 0  # the colour test means something
    moved = np.abs(imgs["early"] - imgs["late"]).sum(axis=-1) > PIXEL_DIFF
    assert moved.mean() > MIN_MOTION_FRACTION, f"the two instants differ in only {moved.mean():.2%} of pixels"
