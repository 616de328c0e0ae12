"""Verification of a plan file when it is loaded (:func:`taccs.load_plan`).

A plan file is data from outside: it may be truncated, hand-edited or made for another case. Before a
:class:`~taccs.planning.result.Plan` is built from it, :func:`load_verified_plan` checks, in this order (the
name of each check is the ``.check`` of the :class:`~taccs.errors.PlanFileError` it raises):

``file``         readable UTF-8 JSON of at most ``taccs.case.MAX_FILE_BYTES``, no key given twice
``format``       the format tag and the type of every field (lists of the right length, finite numbers, ...)
``finite``       every angle, time and pose finite (NaN / inf refused)
``limits``       both ends within the recorded joint ranges, T_A1 + T_A2 <= T_max, the quintic's peak
                 velocity and acceleration (closed forms, Eq. 9) within the recorded limits, and the recorded
                 T, Path, F, V_max and A_max equal to those recomputed from the angles
``target``       FK of ``q_target`` reaches the recorded target pose of frame 3 (needs the robot: the
                 recorded URDF, else the shipped one when its SHA-256 matches)
``case``         when the case is available: the plan's start, target, limits and threshold are the case's
``clearance``    when the case is available: Coal's exact robot-obstacle distances at
                 :data:`RECHECK_SAMPLES` samples per arm are at least the threshold and at least the claimed
                 certified clearance (a sampled re-check, not a new certificate)

When the case file is not available (moved, or changed since planning), the clearance cannot be re-checked:
the plan is loaded but marked unverified (``plan.verification.verified`` is False, with the reason).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from taccs.errors import PlanFileError
from taccs.settings import METHOD_NAMES

__all__ = ["RECHECK_SAMPLES", "Verification", "load_verified_plan", "verify_document", "verify_plan"]

#: Samples per arm of the clearance re-check (Coal, about 0.3 ms each).
RECHECK_SAMPLES = 33
#: FK of q_target must reproduce the recorded target to this (rotation entries and metres).
TARGET_TOL = 1e-7
#: Recorded derived numbers (T, Path, F, V_max, A_max) must equal the recomputed ones to this (relative).
DERIVED_RTOL = 1e-6
#: Longest PSO history per layer accepted (a typing slip, not a real run, beyond this).
MAX_HISTORY = 1_000_000
#: A plan longer than this [s] is refused (replays sample T x frame rate frames; docs/decisions.md, Input
#: bounds).
MAX_DURATION = 3600.0
_HEX = set("0123456789abcdef")
_METHODS = METHOD_NAMES


@dataclass(frozen=True)
class Verification:
    """What :func:`verify_plan` checked.

    Attributes:
        verified: every check passed, including the clearance re-check against the case.
        checks: the names of the checks that passed.
        reason: why the plan is not fully verified (empty when it is).
        min_exact: least exact distance at the re-check samples [m] (nan if not re-checked).
    """

    verified: bool
    checks: tuple[str, ...]
    reason: str = ""
    min_exact: float = float("nan")
    notes: tuple[str, ...] = field(default_factory=tuple)


def _fail(source: str, check: str, message: str) -> None:
    raise PlanFileError(f"{source}: {message}", path=source, check=check)


# ---------------------------------------------------------------------------------------------- the file
def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise ValueError(f"key {k!r} is given twice in one object")
        out[k] = v
    return out


def read_document(path: str | Path) -> dict[str, Any]:
    """The plan file's JSON object, read strictly.

    Raises:
        PlanFileError: ``check="file"``: unreadable, too large, not UTF-8, not JSON, a duplicate key, too
            deep.
    """
    from taccs.case import MAX_FILE_BYTES

    p = Path(path)
    src = str(p)
    try:
        size = p.stat().st_size
        if size > MAX_FILE_BYTES:
            _fail(
                src,
                "file",
                f"the plan file is {size / 2**20:.0f} MiB; at most {MAX_FILE_BYTES / 2**20:.0f} MiB",
            )
        data = p.read_bytes()
    except OSError as exc:
        _fail(src, "file", f"cannot read the plan file: {exc.strerror or exc}")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        _fail(src, "file", f"not a text file: byte {exc.start} is not UTF-8 (is this a binary file?)")
    try:
        doc = json.loads(text, object_pairs_hook=_no_duplicates)
    except RecursionError:
        _fail(src, "file", "not valid JSON: nested too deeply")
    except json.JSONDecodeError as exc:
        _fail(src, "file", f"not valid JSON (line {exc.lineno}, column {exc.colno}): {exc.msg}")
    except ValueError as exc:  # duplicate key, or an integer too long to convert
        _fail(src, "file", f"not a valid plan: {exc}")
    if not isinstance(doc, dict):
        _fail(src, "format", f"expected a JSON object, got {type(doc).__name__}")
    return doc


# ------------------------------------------------------------------------------------------------ format
class _Doc:
    """Typed access to the document; every accessor fails with the field's path."""

    def __init__(self, doc: dict[str, Any], source: str) -> None:
        self.doc, self.source = doc, source

    def fail(self, field_path: str, message: str, check: str = "format") -> None:
        _fail(self.source, check, f"field {field_path}: {message}")

    def get(self, path: str, required: bool = True) -> Any:
        node: Any = self.doc
        for part in path.split("."):
            if not isinstance(node, dict):
                self.fail(path, f"expected an object above {part!r}, got {type(node).__name__}")
            if part not in node:
                if not required:
                    return None
                self.fail(path, "missing")
            node = node[part]
        return node

    def text(self, path: str, optional: bool = False) -> str | None:
        v = self.get(path)
        if v is None and optional:
            return None
        if not isinstance(v, str) or len(v) > 4096:
            self.fail(path, f"must be a string{' or null' if optional else ''}, got {_short(v)}")
        return v

    def number(self, path: str, finite: bool = True, allow_inf: bool = False) -> float:
        v = self.get(path)
        if isinstance(v, str) and v in ("inf", "-inf", "nan"):  # Plan.to_json writes non-finite as text
            v = float(v)
        if isinstance(v, bool) or not isinstance(v, int | float):
            self.fail(path, f"must be a number, got {_short(v)}")
        if isinstance(v, int) and abs(v) > 2**63:
            self.fail(path, f"must be a number of sensible size, got {v.bit_length()} bits")
        v = float(v)
        if finite and not (math.isfinite(v) or (allow_inf and v == math.inf)):
            self.fail(path, f"must be finite, got {v}", check="finite")
        return v

    def integer(self, path: str, optional: bool = False) -> int | None:
        v = self.get(path)
        if v is None and optional:
            return None
        if isinstance(v, bool) or not isinstance(v, int) or abs(v) > 2**63:
            self.fail(path, f"must be an integer, got {_short(v)}")
        return int(v)

    def array(self, path: str, shape: tuple[int, ...]) -> np.ndarray:
        v = self.get(path)
        try:
            ok = _nested_numbers(v, shape)
        except RecursionError:
            ok = False
        if not ok:
            self.fail(path, f"must be numbers of shape {shape}, got {_short(v)}")
        a = np.array(v, dtype=float)
        if not np.isfinite(a).all():
            self.fail(path, "must be finite (NaN or inf found)", check="finite")
        return a


def _nested_numbers(v: Any, shape: tuple[int, ...]) -> bool:
    if not shape:
        return (
            isinstance(v, int | float)
            and not isinstance(v, bool)
            and (not isinstance(v, int) or abs(v) < 2**63)
        )
    return isinstance(v, list) and len(v) == shape[0] and all(_nested_numbers(x, shape[1:]) for x in v)


def _short(value: Any, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def verify_document(doc: dict[str, Any], source: str = "<plan>") -> dict[str, Any]:
    """Check the format and the type of every field of a plan document; return it normalised.

    The normalised document has the shape :meth:`Plan.from_dict` reads (non-finite clearances as floats).

    Raises:
        PlanFileError: ``check="format"`` or ``"finite"``, naming the field.
    """
    from taccs.planning.result import FORMAT_MOTION, FORMATS, FRAME2_POSE_NAMES
    from taccs.trajectory.motion import Motion

    d = _Doc(doc, source)
    fmt = doc.get("format")
    if fmt not in FORMATS:
        _fail(
            source, "format", f"not a taccs plan (format {_short(fmt)}, expected one of {', '.join(FORMATS)})"
        )
    out: dict[str, Any] = {"format": fmt}
    if fmt == FORMAT_MOTION:
        try:
            motion = Motion.from_dict(d.get("motion"))
        except (ValueError, TypeError) as exc:
            d.fail("motion", str(exc))
        if not all(np.all(np.isfinite(s.q_from)) and np.isfinite(s.duration) for s in motion.segments):
            d.fail("motion", "every segment must be finite", check="finite")
        out["motion"] = doc["motion"]
    out["robot"] = {
        "name": d.text("robot.name"),
        "urdf": d.text("robot.urdf", optional=True),
        "sha256": d.text("robot.sha256", optional=True),
    }
    out["case"] = {
        "name": d.text("case.name"),
        "path": d.text("case.path", optional=True),
        "sha256": d.text("case.sha256", optional=True),
    }
    for key in ("robot.sha256", "case.sha256"):
        sha = d.get(key)
        if sha is not None and (len(sha) != 64 or not set(sha) <= _HEX):
            d.fail(key, f"must be 64 hexadecimal digits, got {_short(sha)}")
    method = d.text("method")
    if method not in _METHODS:
        d.fail("method", f"must be one of {', '.join(_METHODS)}, got {_short(method)}")
    out["method"] = method
    seed = d.integer("seed", optional=True)
    if seed is not None and seed < 0:
        d.fail("seed", f"must be >= 0 or null, got {seed}")
    out["seed"] = seed
    out["q_start"] = d.array("q_start", (12,)).tolist()
    out["q_target"] = d.array("q_target", (12,)).tolist()
    for key in ("T_A1", "T_A2"):
        out[key] = d.number(key)
        if out[key] < 0:
            d.fail(key, f"must be >= 0 s, got {out[key]:g}")
    for key in ("objective", "F", "path_length", "v_max", "a_max", "wall_time"):
        out[key] = d.number(key)
    out["min_clearance"] = d.number("min_clearance")
    out["min_clearance_exact"] = d.number("min_clearance_exact")
    out["min_self_distance"] = d.number("min_self_distance", allow_inf=True)
    for key in ("min_clearance_pair", "min_clearance_exact_pair"):
        v = d.get(key)
        if v is not None and not (isinstance(v, list) and len(v) == 2 and all(isinstance(s, str) for s in v)):
            d.fail(key, f"must be null or two names [part, obstacle], got {_short(v)}")
        out[key] = v
    out["frame2_pose"] = d.array("frame2_pose", (6,)).tolist()
    names = d.get("frame2_pose_names")
    if names != list(FRAME2_POSE_NAMES):
        d.fail("frame2_pose_names", f"must be {list(FRAME2_POSE_NAMES)}, got {_short(names)}")
    out["frame2_pose_names"] = names
    branch = d.get("branch")
    if not (
        isinstance(branch, list) and len(branch) == 2 and all(_is_int(b) and 0 <= b < 64 for b in branch)
    ):
        d.fail("branch", f"must be two IK branch slots, got {_short(branch)}")
    out["branch"] = branch
    for key in ("objectives", "history", "iterations", "settings", "versions"):
        if not isinstance(d.get(key), dict):
            d.fail(key, f"must be an object, got {_short(d.get(key))}")
    objectives = {}
    for layer, terms in doc["objectives"].items():
        if not isinstance(terms, dict):
            d.fail(f"objectives.{layer}", f"must be an object, got {_short(terms)}")
        objectives[layer] = {k: d.number(f"objectives.{layer}.{k}", finite=False) for k in terms}
    out["objectives"] = objectives
    history = {}
    for layer, values in doc["history"].items():
        if not isinstance(values, list) or len(values) > MAX_HISTORY:
            d.fail(f"history.{layer}", f"must be a list of at most {MAX_HISTORY} values")
        vals = []
        for i, x in enumerate(values):
            if isinstance(x, str) and x in ("inf", "-inf", "nan"):
                x = float(x)
            if (
                isinstance(x, bool)
                or not isinstance(x, int | float)
                or (isinstance(x, int) and abs(x) > 2**63)
            ):
                d.fail(f"history.{layer}[{i}]", f"must be a number, got {_short(x)}")
            vals.append(float(x))
        history[layer] = vals
    out["history"] = history
    iterations = {}
    for layer in doc["iterations"]:
        iterations[layer] = d.integer(f"iterations.{layer}")
    out["iterations"] = iterations
    out["restarts"] = d.integer("restarts")
    out["versions"] = doc["versions"]
    # The recorded case settings the physical checks need (make_plan always writes them).
    s = {
        "target_T_3_in_1": d.array("settings.case.target_T_3_in_1", (4, 4)),
        "joint_lower": d.array("settings.case.joint_lower", (12,)),
        "joint_upper": d.array("settings.case.joint_upper", (12,)),
        "v_max": d.array("settings.case.v_max", (12,)),
        "a_max": d.array("settings.case.a_max", (12,)),
        "T_max": d.number("settings.case.T_max"),
        "clearance_threshold": d.number("settings.case.clearance_threshold"),
    }
    out["settings"] = doc["settings"]
    out["_checked_settings"] = s
    return out


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


# ---------------------------------------------------------------------------------------------- physics
def _check_limits(plan: Any, s: dict[str, Any], source: str) -> None:
    from taccs.trajectory.quintic import LIMIT_RTOL

    lower, upper = s["joint_lower"], s["joint_upper"]
    for label, q in (("q_start", plan.q_start), ("q_target", plan.q_target)):
        bad = np.flatnonzero((q < lower - 1e-12) | (q > upper + 1e-12))
        if bad.size:
            j = int(bad[0])
            _fail(
                source,
                "limits",
                f"{label}: joint {j + 1} at {math.degrees(q[j]):.4f} deg is outside its recorded range "
                f"[{math.degrees(lower[j]):.4f}, {math.degrees(upper[j]):.4f}] deg",
            )
    T = plan.T_A1 + plan.T_A2
    if T > min(s["T_max"], MAX_DURATION) * (1 + 1e-12):
        _fail(
            source, "limits", f"T_A1 + T_A2 = {T:.6g} s exceeds T_max = {min(s['T_max'], MAX_DURATION):g} s"
        )
    traj = plan.motion
    v_peak, a_peak = traj.peak_velocity(), traj.peak_acceleration()
    for label, peak, limit in (("velocity", v_peak, s["v_max"]), ("acceleration", a_peak, s["a_max"])):
        bad = np.flatnonzero(peak > limit * (1 + LIMIT_RTOL) + 1e-12)
        if bad.size:
            j = int(bad[0])
            sq = "^2" if label == "acceleration" else ""
            _fail(
                source,
                "limits",
                f"joint {j + 1}'s peak {label} {math.degrees(peak[j]):.4f} deg/s{sq} exceeds the "
                f"recorded limit {math.degrees(limit[j]):.4f} deg/s{sq}",
            )
    if not (
        np.allclose(traj.q_start, plan.q_start, rtol=0.0, atol=1e-12)
        and np.allclose(traj.q_end, plan.q_target, rtol=0.0, atol=1e-12)
    ):
        _fail(source, "limits", "the motion does not run from q_start to q_target")
    if abs(traj.duration - T) > DERIVED_RTOL * max(1.0, T):
        _fail(
            source, "limits", f"T_A1 + T_A2 = {T:.9g} s but the motion's segments last {traj.duration:.9g} s"
        )
    path = traj.path_length
    derived = {
        "path_length": path,
        "F": T + path,
        "v_max": float(v_peak.max()),
        "a_max": float(a_peak.max()),
    }
    for key, value in derived.items():
        got = float(getattr(plan, key))
        if abs(got - value) > DERIVED_RTOL * max(1.0, abs(value)):
            _fail(
                source, "limits", f"{key} is recorded as {got:.9g} but the angles and times give {value:.9g}"
            )


def _robot_for(plan: Any, robot: Any) -> tuple[Any, str]:
    """The robot to check FK with, or None and why not."""
    if robot is not None:
        return robot, ""
    from taccs.data import urdf_path
    from taccs.kinematics.robot import load_robot
    from taccs.planning.result import file_sha256

    candidates = []
    if plan.robot_urdf:
        candidates.append(Path(plan.robot_urdf))
    candidates.append(urdf_path("taccs.urdf"))
    for p in candidates:
        try:
            if p.is_file() and (plan.robot_sha256 is None or file_sha256(p) == plan.robot_sha256):
                return load_robot(p), ""
        except (OSError, ValueError):
            continue
    return None, "no URDF with the recorded SHA-256 is available"


def _case_for(plan: Any, case: Any) -> tuple[Any, str]:
    """The case to re-check the clearance against, or None and why not."""
    if case is not None and not isinstance(case, str | Path):
        return case, ""
    from taccs.case import load_case
    from taccs.planning.result import file_sha256

    path = case if case is not None else plan.case_path
    if path is None:
        return None, "the plan records no case file"
    p = Path(path)
    if not p.is_file():
        if case is not None:
            return load_case(p), ""  # names the missing file (CaseFileError)
        return None, f"the case file {p} is not available"
    if case is None and plan.case_sha256 is not None and file_sha256(p) != plan.case_sha256:
        return None, f"the case file {p} has changed since the plan was made"
    return load_case(p), ""


def _check_case(plan: Any, case: Any, s: dict[str, Any], source: str) -> None:
    checks = (
        ("q_start", plan.q_start, case.q_start),
        ("target", s["target_T_3_in_1"], case.target),
        ("joint_lower", s["joint_lower"], case.joint_lower),
        ("joint_upper", s["joint_upper"], case.joint_upper),
        ("v_max", s["v_max"], case.v_max),
        ("a_max", s["a_max"], case.a_max),
        ("T_max", s["T_max"], case.T_max),
        ("clearance_threshold", s["clearance_threshold"], case.clearance_threshold),
    )
    for label, got, want in checks:
        if not np.allclose(np.asarray(got, float), np.asarray(want, float), rtol=1e-9, atol=1e-12):
            _fail(source, "case", f"the plan's {label} is not that of case {case.name} ({case.path})")
    if plan.case_name != case.name:
        _fail(source, "case", f"the plan is for case {plan.case_name!r}, not {case.name!r}")


def _check_clearance(plan: Any, case: Any, threshold: float, source: str) -> float:
    from taccs.collision.reference import exact_distance_batch

    q, _ = plan.motion.path_samples(RECHECK_SAMPLES)  # arm 1's segment, then arm 2's
    res = exact_distance_batch(case, q)
    d = np.asarray(res.distance, dtype=float)
    k = int(np.argmin(d))
    pair = res.pair(k) if hasattr(res, "pair") else None
    pair_txt = f" ({pair[0]}-{pair[1]})" if pair else ""
    where = "at the target" if k == q.shape[0] - 1 else f"at re-check sample {k} of {q.shape[0]}"
    if d[k] < threshold - 1e-9:
        _fail(
            source,
            "clearance",
            f"Coal's exact distance {where} is {d[k] * 1e3:.2f} mm{pair_txt}, below the threshold "
            f"{threshold * 1e3:.1f} mm (the plan claims {plan.min_clearance * 1e3:.2f} mm)",
        )
    if plan.min_clearance > d[k] + 1e-6:
        _fail(
            source,
            "clearance",
            f"the plan claims a certified clearance of {plan.min_clearance * 1e3:.2f} mm, but Coal's exact "
            f"distance {where} is only {d[k] * 1e3:.2f} mm{pair_txt}",
        )
    return float(d[k])


def verify_plan(
    plan: Any, settings: dict[str, Any], source: str, *, case: Any = None, robot: Any = None
) -> Verification:
    """The physical checks of a plan built from a verified document (see the module docstring).

    Args:
        plan: the :class:`Plan`.
        settings: the recorded case settings, as :func:`verify_document` returns them.
        source: where the plan came from, for messages.
        case: a Case (or case file) to check against; default the recorded case file if it is unchanged.
        robot: the robot for the FK check; default the recorded URDF (or the shipped one if it matches).

    Raises:
        PlanFileError: ``.check`` ``limits``, ``target``, ``case`` or ``clearance``.
    """
    passed = ["file", "format", "finite"]
    notes = []
    thr = settings["clearance_threshold"]
    if plan.min_clearance < thr - 1e-12:
        _fail(
            source,
            "clearance",
            f"min_clearance {plan.min_clearance * 1e3:.2f} mm is below the recorded "
            f"threshold {thr * 1e3:.1f} mm",
        )
    _check_limits(plan, settings, source)
    passed.append("limits")
    c, why_case = _case_for(plan, case)
    rob = robot if robot is not None else getattr(c, "robot", None)
    rob, why_robot = _robot_for(plan, rob)
    if rob is not None:
        _, T3 = rob.fk(plan.q_target)
        err = float(np.max(np.abs(np.asarray(T3) - settings["target_T_3_in_1"])))
        if err > TARGET_TOL:
            _fail(
                source,
                "target",
                f"FK of q_target misses the recorded target pose by {err:.3g} (m / rotation)",
            )
        passed.append("target")
    else:
        notes.append(f"target not checked: {why_robot}")
    min_exact = float("nan")
    if c is not None:
        _check_case(plan, c, settings, source)
        passed.append("case")
        min_exact = _check_clearance(plan, c, thr, source)
        passed.append("clearance")
    else:
        notes.append(f"clearance not re-checked: {why_case}")
    verified = rob is not None and c is not None
    return Verification(verified, tuple(passed), "; ".join(notes), min_exact, tuple(notes))


def load_verified_plan(path: str | Path, *, case: Any = None, robot: Any = None, verify: bool = True) -> Any:
    """Read a plan file, check it (module docstring) and return the :class:`Plan`.

    The result carries ``plan.verification`` (:class:`Verification`); ``verify=False`` skips the physical
    checks (format and finiteness are always checked) and marks the plan unverified.

    Raises:
        PlanFileError: the first failed check, named by ``.check``.
        CaseFileError: an explicitly given case file that cannot be loaded.
    """
    from taccs.planning.result import Plan

    src = str(path)
    doc = verify_document(read_document(path), src)
    settings = doc.pop("_checked_settings")
    try:
        plan = Plan.from_dict(doc, source=src)
    except (ValueError, TypeError, KeyError) as exc:  # a defect verify_document did not foresee
        _fail(src, "format", str(exc))
    if verify:
        result = verify_plan(plan, settings, src, case=case, robot=robot)
    else:
        result = Verification(False, ("file", "format", "finite"), "not verified (verify=False)")
    object.__setattr__(plan, "verification", result)  # Plan is frozen; this is read-only metadata
    return plan
