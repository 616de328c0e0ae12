"""Replay a Plan in meshcat, or show one pose: in a live viewer or as one self-contained HTML file.

A Plan (``taccs.plan/1`` JSON, a mapping, or an object with ``to_dict()``) is read through the fields
:data:`PLAN_FIELDS` only. Its motion is the paper's (Section 4, Eq. 9): arm 1's joints (the first six)
follow the quintic time scaling of Eq. 9 from their start to their target over [0, T_A1] while arm 2 holds its
start; then arm 2 moves over [T_A1, T_A1 + T_A2]. It is sampled by the one motion object of the project,
:class:`taccs.trajectory.motion.Motion`.

Before drawing, the plan is checked against the robot and the case it is shown with: a plan of another
robot (URDF name or SHA-256) or another case (name or SHA-256 of the case file) raises
:class:`~taccs.errors.ViewerError`.
"""

from __future__ import annotations

import json
import logging
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from taccs.errors import ViewerError
from taccs.trajectory.motion import Motion
from taccs.viz.robot_model import REPO_ROOT, RobotDrawing, file_sha256
from taccs.viz.scene import (
    Viewer,
    build_scene,
    draw_via_points,
    open_viewer,
    recording_viewer,
    sample_scene,
)

logger = logging.getLogger(__name__)

PLAN_FORMAT = "taccs.plan/1"
#: Format of a plan with an explicit motion (via-points; taccs.planning.result.FORMAT_MOTION).
PLAN_FORMAT_MOTION = "taccs.plan/2"
#: The Plan fields the viewer reads.
PLAN_FIELDS = ("format", "robot", "case", "q_start", "q_target", "T_A1", "T_A2")
#: Default animation sample rate [frames per second].
DEFAULT_FPS = 30.0
_N_JOINTS = 12


def _read_json(path: Path) -> dict[str, Any]:
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ViewerError(f"plan file {path} does not exist") from None
    except OSError as exc:
        raise ViewerError(f"cannot read the plan file {path}: {exc.strerror or exc}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ViewerError(f"plan file {path} is not valid JSON: {exc}") from None
    if not isinstance(data, dict):
        raise ViewerError(f"plan file {path}: expected a JSON object, got {type(data).__name__}")
    return data


def read_plan(plan_or_path: Any) -> dict[str, Any]:
    """The plan as a validated dict (only :data:`PLAN_FIELDS` are checked).

    Args:
        plan_or_path: a path to a Plan JSON file, a mapping with the Plan schema, or an object with a
            ``to_dict()`` method (the planner's ``Plan``).

    Returns:
        The plan dict, with ``q_start`` and ``q_target`` as arrays of shape (12,) [rad], ``T_A1``, ``T_A2``
        as floats [s], and ``"_source"`` naming where it came from (for messages).

    Raises:
        ViewerError: a missing or unreadable file, a wrong format, a missing or malformed field.
    """
    if isinstance(plan_or_path, (str, Path)):
        path = Path(plan_or_path)
        data, source = _read_json(path), f"plan file {path}"
    elif isinstance(plan_or_path, Mapping):
        data, source = dict(plan_or_path), "plan"
    elif hasattr(plan_or_path, "to_dict"):
        data, source = dict(plan_or_path.to_dict()), "plan"
    else:
        raise ViewerError(
            f"expected a Plan, a plan dict or a path to a Plan JSON file, got {type(plan_or_path).__name__}"
        )
    missing = [f for f in PLAN_FIELDS if f not in data]
    if missing:
        raise ViewerError(f"{source}: missing field(s) {', '.join(missing)}")
    if data["format"] not in (PLAN_FORMAT, PLAN_FORMAT_MOTION):
        raise ViewerError(
            f"{source}: field format is {data['format']!r}, "
            f"expected {PLAN_FORMAT!r} or {PLAN_FORMAT_MOTION!r}"
        )
    if data["format"] == PLAN_FORMAT_MOTION:
        try:
            data["_motion"] = Motion.from_dict(data.get("motion"))
        except (ValueError, TypeError) as exc:
            raise ViewerError(f"{source}: field motion: {exc}") from None
    for key in ("q_start", "q_target"):
        q = np.asarray(data[key], dtype=float) if _is_numeric_list(data[key]) else np.array([])
        if q.shape != (_N_JOINTS,) or not np.isfinite(q).all():
            raise ViewerError(
                f"{source}: field {key} must be {_N_JOINTS} finite joint angles [rad], got {data[key]!r}"
            )
        data[key] = q
    for key in ("T_A1", "T_A2"):
        value = data[key]
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not math.isfinite(value)
            or value < 0
        ):
            raise ViewerError(f"{source}: field {key} must be a duration >= 0 [s], got {value!r}")
        data[key] = float(value)
    for key in ("robot", "case"):
        if not isinstance(data[key], Mapping) or "name" not in data[key]:
            raise ViewerError(
                f"{source}: field {key} must be an object with at least 'name', got {data[key]!r}"
            )
    data["_source"] = source
    return data


def _is_numeric_list(value: Any) -> bool:
    try:
        np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return False
    return True


def plan_motion(plan: Mapping[str, Any], fps: float = DEFAULT_FPS) -> tuple[np.ndarray, np.ndarray]:
    """Sample the plan's two-phase motion (Section 4, Eq. 9) at ``fps``, including both phase ends.

    Args:
        plan: from :func:`read_plan`.
        fps: samples per second [1/s].

    Returns:
        ``(t, q)``: times shape (n,) [s] from 0 to T_A1 + T_A2, joint angles shape (n, 12) [rad].
    """
    if not (fps > 0 and math.isfinite(fps)):
        raise ValueError(f"fps must be > 0, got {fps!r}")
    t1, t2 = plan["T_A1"], plan["T_A2"]
    total = t1 + t2
    motion = plan.get("_motion")
    if motion is None:
        motion = Motion.two_arm(
            np.asarray(plan["q_start"], float), np.asarray(plan["q_target"], float), t1, t2
        )
    # Every segment's end (the via-points) is a frame, so the replay passes through them.
    ends = np.cumsum(motion.durations)
    t = np.unique(np.concatenate([np.arange(0.0, total, 1.0 / fps), [t1, total], ends[ends <= total]]))
    return t, motion.sample(np.clip(t, 0.0, motion.duration)).q


def via_point_samples(plan: Mapping[str, Any], t: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Indices into the times ``t`` of :func:`plan_motion` at the plan's via-points (segment ends but the
    last), and whether each lies in arm 1's phase (before T_A1); None for a plan with no explicit motion."""
    motion = plan.get("_motion")
    if motion is None or len(motion.segments) < 2:
        return None
    ends = np.cumsum(motion.durations)[:-1]
    idx = np.clip(np.searchsorted(t, ends - 1e-9), 0, len(t) - 1)
    return idx, ends < float(plan["T_A1"]) - 1e-9


def _resolve(path_text: str, relative_to: Path | None) -> Path:
    p = Path(path_text)
    if p.is_absolute():
        return p
    for base in (Path.cwd(), relative_to, REPO_ROOT):
        if base is not None and (base / p).exists():
            return base / p
    return REPO_ROOT / p


def _load_case(case: Any) -> Any:
    if isinstance(case, (str, Path)):
        path = Path(case)
        if not path.is_file():
            raise ViewerError(f"case file {path} does not exist")
        from taccs.case import load_case

        return load_case(path, load_robot=False)
    return case


def check_plan_matches(plan: Mapping[str, Any], robot: RobotDrawing, case: Any) -> None:
    """Refuse a plan made for another robot or case.

    Compares the plan's ``robot.name`` with the URDF's robot name, ``robot.sha256`` (if recorded) with the
    URDF file's SHA-256, ``case.name`` with the case's name and ``case.sha256`` (if recorded, and the case
    was loaded from a file) with the case file's SHA-256.

    Raises:
        ViewerError: naming the field, the plan's value and the value found.
    """
    src = plan.get("_source", "plan")
    rec_robot, rec_case = plan["robot"], plan["case"]
    if rec_robot["name"] != robot.name:
        raise ViewerError(
            f"{src} is for robot {rec_robot['name']!r}, but the URDF {robot.urdf} describes "
            f"robot {robot.name!r}"
        )
    if rec_robot.get("sha256") and rec_robot["sha256"] != robot.sha256:
        raise ViewerError(
            f"{src} was planned with another URDF: robot.sha256 {rec_robot['sha256'][:12]}... "
            f"differs from {robot.urdf} ({robot.sha256[:12]}...); re-plan or pass the URDF "
            f"the plan was made with"
        )
    if rec_case["name"] != case.name:
        raise ViewerError(
            f"{src} is for case {rec_case['name']!r}, not for case {case.name!r}"
            + (f" ({case.path})" if getattr(case, "path", None) else "")
        )
    case_path = getattr(case, "path", None)
    if rec_case.get("sha256") and case_path is not None and Path(case_path).is_file():
        sha = file_sha256(case_path)
        if sha != rec_case["sha256"]:
            raise ViewerError(
                f"{src} was planned with another version of case {case.name!r}: case.sha256 "
                f"{rec_case['sha256'][:12]}... differs from {case_path} ({sha[:12]}...); "
                f"re-plan with this case file"
            )


def _plan_context(plan: dict[str, Any], case: Any, urdf: str | Path | None) -> tuple[RobotDrawing, Any]:
    plan_dir = Path(plan["_source"].removeprefix("plan file ")).parent if plan["_source"] != "plan" else None
    if case is None:
        rec = plan["case"].get("path")
        if not rec:
            raise ViewerError(f"{plan['_source']} records no case.path; pass the case file explicitly")
        case = _resolve(rec, plan_dir)
    case = _load_case(case)
    if urdf is None:
        rec = plan["robot"].get("urdf")
        urdf = _resolve(rec, plan_dir) if rec else case.robot_path
    if not Path(urdf).is_file():
        raise ViewerError(f"{plan['_source']}: robot URDF {urdf} does not exist")
    robot = RobotDrawing(urdf)
    check_plan_matches(plan, robot, case)
    return robot, case


def _emit(viewer: Viewer, html: str | Path | None, title: str) -> str:
    if html is None:
        return str(viewer.url)
    out = Path(html)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(viewer.vis.window.static_html(title=title))
    logger.info("wrote %s", out)
    return str(out)


def _viewer(html: str | Path | None, open_server: bool, zmq_url: str | None, viewer: Viewer | None) -> Viewer:
    if html is not None:
        return recording_viewer()
    if viewer is not None:
        return viewer
    if zmq_url is None and not open_server:
        raise ViewerError(
            "nothing to show on: give html=<file>, zmq_url=<running meshcat server> or open_server=True"
        )
    return open_viewer(zmq_url)


def replay(
    plan_or_path: Any,
    html: str | Path | None = None,
    open_server: bool = True,
    *,
    case: Any = None,
    urdf: str | Path | None = None,
    zmq_url: str | None = None,
    fps: float = DEFAULT_FPS,
    viewer: Viewer | None = None,
) -> str:
    """Replay a plan's whole motion (arm 1, then arm 2) as a meshcat animation at real time.

    Args:
        plan_or_path: a Plan, a plan dict, or a Plan JSON file.
        html: if given, write one self-contained HTML file here (no server, plays offline); return its path.
        open_server: with ``html=None``, start a local meshcat server (unless ``zmq_url`` / ``viewer``).
            The server lives until the Python process ends: a CLI must keep running while it is watched.
        case: the case (``Case`` or case file) to show it in; default the plan's ``case.path``.
        urdf: the robot URDF; default the plan's ``robot.urdf``, else the case's robot.
        zmq_url: an already running meshcat server to draw into.
        fps: animation sample rate [1/s].
        viewer: an open :class:`~taccs.viz.scene.Viewer` to draw into (tests, notebooks).

    Returns:
        The viewer's URL, or the path of the written HTML file.

    Raises:
        ViewerError: missing or malformed plan, plan of another robot or case, no meshcat server at zmq_url.
    """
    plan = read_plan(plan_or_path)
    robot, case = _plan_context(plan, case, urdf)
    t, q = plan_motion(plan, fps)
    samples = sample_scene(robot, case, t, q)
    vw = _viewer(html, open_server, zmq_url, viewer)
    build_scene(vw.vis, robot, case, samples, fps=fps)
    via = via_point_samples(plan, t)
    if via is not None:
        draw_via_points(vw.vis, samples, *via)
    c = samples.closest
    k = int(np.argmin(c.distance))
    logger.info(
        "replay %s: %d frames over %.2f s; least true clearance %.1f mm (%s-%s at t = %.2f s)",
        plan["_source"],
        t.size,
        t[-1],
        1e3 * c.distance[k],
        c.part[k],
        c.obstacle[k],
        t[k],
    )
    return _emit(vw, html, f"TACCS replay: {plan['case']['name']} ({plan.get('method', 'plan')})")


def show(
    case: Any,
    q: np.ndarray | None = None,
    *,
    html: str | Path | None = None,
    open_server: bool = True,
    urdf: str | Path | None = None,
    zmq_url: str | None = None,
    viewer: Viewer | None = None,
) -> str:
    """Show one static pose of the robot in a case's scene.

    Args:
        case: a ``Case`` or a case file.
        q: joint angles, shape (12,) [rad]; default the case's start configuration.
        html, open_server, zmq_url, viewer: as for :func:`replay`.
        urdf: the robot URDF; default the case's ``robot``.

    Returns:
        The viewer's URL, or the path of the written HTML file.

    Raises:
        ViewerError: missing case file, malformed q, no meshcat server at zmq_url.
    """
    case = _load_case(case)
    q = np.asarray(case.q_start if q is None else q, dtype=float)
    if q.shape != (_N_JOINTS,) or not np.isfinite(q).all():
        raise ViewerError(f"q must be {_N_JOINTS} finite joint angles [rad], got shape {q.shape}")
    urdf = case.robot_path if urdf is None else urdf
    if not Path(urdf).is_file():
        raise ViewerError(f"robot URDF {urdf} does not exist")
    robot = RobotDrawing(urdf)
    samples = sample_scene(robot, case, np.zeros(1), q[None])
    vw = _viewer(html, open_server, zmq_url, viewer)
    build_scene(vw.vis, robot, case, samples)
    return _emit(vw, html, f"TACCS: {case.name}")
