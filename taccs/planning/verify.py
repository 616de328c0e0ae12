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

The first three checks read the JSON document (:mod:`taccs.planning.plan_document`); the others, here,
read the :class:`~taccs.planning.result.Plan` built from it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from taccs.planning.plan_document import _fail, read_document, verify_document

#: SHA-256 of earlier versions of the shipped ``taccs.urdf`` whose joints and collision geometry are the
#: current file's: before 01c6928 the generator wrote the inertial values to the last bit, which differed
#: between CPUs (they are now rounded to 1e-12). A plan that records one is checked against the shipped URDF.
_SHIPPED_URDF_EARLIER = frozenset({"eeb796a9603940202d7ce24cb7d12f12e17de09915693b9036e29e04a81f0526"})
#: Samples per arm of the clearance re-check (Coal, about 0.3 ms each).
RECHECK_SAMPLES = 33
#: FK of q_target must reproduce the recorded target to this (rotation entries and metres).
TARGET_TOL = 1e-7
#: Recorded derived numbers (T, Path, F, V_max, A_max) must equal the recomputed ones to this (relative).
DERIVED_RTOL = 1e-6
#: A plan longer than this [s] is refused (replays sample T x frame rate frames; docs/decisions.md, Input
#: bounds).
MAX_DURATION = 3600.0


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

    shipped = urdf_path("taccs.urdf")
    candidates = []
    if plan.robot_urdf:
        candidates.append(Path(plan.robot_urdf))
    candidates.append(shipped)
    for p in candidates:
        try:
            if not p.is_file():
                continue
            if plan.robot_sha256 is None or file_sha256(p) == plan.robot_sha256:
                return load_robot(p), ""
            if p == shipped and plan.robot_sha256 in _SHIPPED_URDF_EARLIER:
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
