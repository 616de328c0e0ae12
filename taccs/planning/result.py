"""The result of a planner run (:class:`Plan`) and the plan JSON (``taccs.plan/1``; ``/2`` with via-points).

A :class:`Plan` is plain data: it does not hold the case or the robot, so it can be written to JSON and read
back without either (:meth:`Plan.to_json`, :meth:`Plan.from_json`, :func:`load_plan`). Units are SI
(m, rad, s); the JSON says so in its ``"units"`` map, and the frame-2 pose comes with its variable names.

JSON keys (format ``taccs.plan/1``; the viewer depends on the first group)::

    format, robot {name, urdf, sha256}, case {name, path, sha256}, method, seed, q_start, q_target,
    T_A1, T_A2, min_clearance, min_clearance_pair, settings, versions,
    T, objective, objectives, F, path_length, v_max, a_max, min_clearance_exact, min_clearance_exact_pair,
    min_self_distance, frame2_pose, frame2_pose_names, branch, history, iterations, restarts, wall_time, units

A plan whose motion is not Section 4's two quintic segments (a motion through via-points, method
``"viapoints"``) is written as format ``taccs.plan/2``: the same keys plus ``motion``
(``{"segments": [...]}``, :meth:`taccs.trajectory.motion.Motion.to_dict`) and ``via_points`` (the
configurations where segments meet, for readers and viewers). T_A1 / T_A2 are then the durations of the
arm-1 / arm-2 segments and Path the travelled joint path. Straight plans stay ``taccs.plan/1``; both
formats are read. (A /1 reader must not replay a via-point plan as a straight line, hence the new tag.)
"""

from __future__ import annotations

import hashlib
import json
import math
import platform
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from taccs._arrays import frozen_array
from taccs.trajectory.motion import Motion, MotionSample

__all__ = [
    "FORMAT",
    "FORMATS",
    "FORMAT_MOTION",
    "FRAME2_POSE_NAMES",
    "UNITS",
    "Plan",
    "file_sha256",
    "load_plan",
    "software_versions",
]

#: Format tag of the plan JSON (straight two-arm motions).
FORMAT = "taccs.plan/1"
#: Format tag of a plan with an explicit motion (via-points, timed segments).
FORMAT_MOTION = "taccs.plan/2"
#: Formats :meth:`Plan.from_dict` reads.
FORMATS = (FORMAT, FORMAT_MOTION)
#: Names and order of the frame-2 pose variables (Eq. 2).
FRAME2_POSE_NAMES = ("dx", "dy", "dz", "alpha", "beta", "gamma")
#: Units of the JSON's numeric fields.
UNITS = {
    "q_start": "rad",
    "q_target": "rad",
    "T_A1": "s",
    "T_A2": "s",
    "T": "s",
    "F": "s + rad (Table 4: T + Path)",
    "path_length": "rad",
    "v_max": "rad/s",
    "a_max": "rad/s^2",
    "min_clearance": "m",
    "min_clearance_exact": "m",
    "min_self_distance": "m",
    "frame2_pose": "m, m, m, rad, rad, rad",
    "wall_time": "s",
}


def software_versions() -> dict[str, str]:
    """Versions of python, numpy, scipy, pinocchio, coal and taccs."""
    import scipy

    import taccs

    out = {"python": platform.python_version(), "numpy": np.__version__, "scipy": scipy.__version__}
    try:
        import pinocchio

        out["pinocchio"] = pinocchio.__version__
    except ImportError:  # pragma: no cover - a hard dependency
        out["pinocchio"] = "missing"
    try:
        import coal

        out["coal"] = coal.__version__
    except ImportError:  # pragma: no cover
        out["coal"] = "missing"
    out["taccs"] = getattr(taccs, "__version__", "unknown")
    return out


def file_sha256(path: str | Path | None) -> str | None:
    """SHA-256 of a file's bytes, or None if there is no such file."""
    if path is None:
        return None
    p = Path(path)
    if not p.is_file():
        return None
    return hashlib.sha256(p.read_bytes()).hexdigest()


@dataclass(frozen=True, eq=False)
class Plan:
    """A planned TACCS motion and how it was found.

    Attributes:
        method: the method that planned it (a name of ``taccs.settings.METHOD_NAMES``).
        seed: the seed the planner was run with (None if it drew fresh entropy).
        case_name, case_path, case_sha256: the case (file and its hash; path None if built in code).
        robot_name, robot_urdf, robot_sha256: the robot description.
        q_start, q_target: start and target configurations (arm 1 J1-J6, arm 2 J1-J6), shape (12,) [rad].
        T_A1, T_A2: motion times of arm 1 (first) and arm 2 (second) [s].
        objective: the method's objective at the result: Eq. 8 value w1 T + w2 w' (E_A1 + E_A2) (for the
            bi-layer planner the sum of Eqs. 12 and 13, which equals Eq. 8 at its result; for a motion
            through via-points E is summed over its edges, so with the default weights it is F / 2 too).
        objectives: per layer, the PSO's value and the polished value, e.g.
            ``{"layer1": {"pso": 2.1, "polished": 2.05}, ...}``.
        F: Table 4's F = T + Path [s + rad].
        path_length: Path = sum over the 12 joints of |q_target - q_start| [rad].
        v_max, a_max: largest joint velocity / acceleration over all joints and the motion [rad/s, rad/s^2].
        min_clearance: certified lower bound of the robot-obstacle distance over the whole motion [m].
        min_clearance_pair: (robot part, obstacle) where the least sampled lower bound occurs.
        min_clearance_exact: Coal's least exact distance at the dense re-check samples [m].
        min_clearance_exact_pair: its (part, obstacle).
        min_self_distance: certified lower bound of the distance between non-adjacent robot links [m]
            (inf if not checked).
        frame2_pose: layer-1 variables of the result (dx, dy, dz, alpha, beta, gamma), shape (6,)
            [m, m, m, rad, rad, rad]; names in ``frame2_pose_names``.
        branch: IK branch slots (arm 1, arm 2) of ``q_target``.
        history: per layer, the PSO's global best value after each iteration.
        iterations: per layer, the PSO's iteration count.
        restarts: bi-layer: layer-1 re-runs caused by the global judgement (0 for single).
        wall_time: planning time [s].
        settings: every setting used (case limits, PSO, objective, planner), plain data.
        versions: software versions (:func:`software_versions`).
        timed_motion: the motion when it is not Section 4's two quintic segments (via-points), else None.
    """

    method: str
    seed: int | None
    case_name: str
    case_path: str | None
    case_sha256: str | None
    robot_name: str
    robot_urdf: str | None
    robot_sha256: str | None
    q_start: NDArray[np.float64]
    q_target: NDArray[np.float64]
    T_A1: float
    T_A2: float
    objective: float
    objectives: dict[str, dict[str, float]]
    F: float
    path_length: float
    v_max: float
    a_max: float
    min_clearance: float
    min_clearance_pair: tuple[str, str] | None
    min_clearance_exact: float
    min_clearance_exact_pair: tuple[str, str] | None
    min_self_distance: float
    frame2_pose: NDArray[np.float64]
    branch: tuple[int, int]
    history: dict[str, list[float]]
    iterations: dict[str, int]
    restarts: int
    wall_time: float
    settings: dict[str, Any]
    versions: dict[str, str]
    frame2_pose_names: tuple[str, ...] = FRAME2_POSE_NAMES
    timed_motion: Motion | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "q_start", frozen_array(self.q_start, (12,), "Plan.q_start", finite=False))
        object.__setattr__(
            self, "q_target", frozen_array(self.q_target, (12,), "Plan.q_target", finite=False)
        )
        object.__setattr__(
            self, "frame2_pose", frozen_array(self.frame2_pose, (6,), "Plan.frame2_pose", finite=False)
        )
        for name in ("T_A1", "T_A2"):
            value = float(getattr(self, name))
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(f"Plan.{name} must be finite and >= 0 s, got {value}")
            object.__setattr__(self, name, value)
        for name in ("min_clearance_pair", "min_clearance_exact_pair"):
            value = getattr(self, name)
            object.__setattr__(self, name, None if value is None else tuple(str(v) for v in value))
        object.__setattr__(self, "branch", tuple(int(b) for b in self.branch))
        object.__setattr__(self, "frame2_pose_names", tuple(self.frame2_pose_names))

    @property
    def T(self) -> float:  # noqa: N802 - the paper's symbol
        """Total motion time T = T_A1 + T_A2 [s]."""
        return self.T_A1 + self.T_A2

    @property
    def motion(self) -> Motion:
        """The motion: arm 1 over [0, T_A1], then arm 2 over [T_A1, T] (Eq. 9, or through via-points)."""
        if self.timed_motion is not None:
            return self.timed_motion
        return Motion.two_arm(self.q_start, self.q_target, self.T_A1, self.T_A2)

    @property
    def via_points(self) -> NDArray[np.float64]:
        """Configurations where the motion's segments meet, shape (k, 12) [rad] (k = 1 for a straight plan:
        the hand-over from arm 1 to arm 2)."""
        return self.motion.via_points

    def sample(self, t: ArrayLike) -> NDArray[np.float64]:
        """Configuration at time(s) t in [0, T] [s]: shape (12,) for a scalar, (n, 12) for (n,) [rad]."""
        return self.motion.sample(t).q

    def sample_full(self, t: ArrayLike) -> MotionSample:
        """Configuration, velocity and acceleration at time(s) t (:class:`MotionSample`)."""
        return self.motion.sample(t)

    # ------------------------------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The JSON document as a dict (format :data:`FORMAT`)."""
        extra: dict[str, Any] = {}
        if self.timed_motion is not None:
            extra = {"motion": self.timed_motion.to_dict(), "via_points": self.via_points.tolist()}
        return {
            "format": FORMAT if self.timed_motion is None else FORMAT_MOTION,
            "robot": {"name": self.robot_name, "urdf": self.robot_urdf, "sha256": self.robot_sha256},
            "case": {"name": self.case_name, "path": self.case_path, "sha256": self.case_sha256},
            "method": self.method,
            "seed": self.seed,
            "q_start": self.q_start.tolist(),
            "q_target": self.q_target.tolist(),
            "T_A1": self.T_A1,
            "T_A2": self.T_A2,
            "T": self.T,
            "min_clearance": _num(self.min_clearance),
            "min_clearance_pair": None if self.min_clearance_pair is None else list(self.min_clearance_pair),
            "min_clearance_exact": _num(self.min_clearance_exact),
            "min_clearance_exact_pair": (
                None if self.min_clearance_exact_pair is None else list(self.min_clearance_exact_pair)
            ),
            "min_self_distance": _num(self.min_self_distance),
            "objective": self.objective,
            "objectives": self.objectives,
            "F": self.F,
            "path_length": self.path_length,
            "v_max": self.v_max,
            "a_max": self.a_max,
            "frame2_pose": self.frame2_pose.tolist(),
            "frame2_pose_names": list(self.frame2_pose_names),
            "branch": list(self.branch),
            "history": {k: [_num(v) for v in vals] for k, vals in self.history.items()},
            "iterations": dict(self.iterations),
            "restarts": self.restarts,
            "wall_time": self.wall_time,
            "settings": self.settings,
            "versions": self.versions,
            "units": UNITS,
            **extra,
        }

    def to_json(self, path: str | Path) -> Path:
        """Write the plan as JSON (format :data:`FORMAT`); returns the path. Parent folders are created."""
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(json.dumps(self.to_dict(), indent=2, allow_nan=False) + "\n")
        return p

    @classmethod
    def from_dict(cls, d: dict[str, Any], source: str = "<dict>") -> Plan:
        """Rebuild a plan from :meth:`to_dict`'s document.

        Raises:
            ValueError: wrong ``format`` or a missing key (the message names it and ``source``).
        """
        if not isinstance(d, dict) or d.get("format") not in FORMATS:
            got = d.get("format") if isinstance(d, dict) else type(d).__name__
            raise ValueError(f"{source}: not a taccs plan (format {got!r}, expected one of {FORMATS})")
        try:
            motion = Motion.from_dict(d["motion"]) if d["format"] == FORMAT_MOTION else None
            return cls(
                method=d["method"],
                seed=d["seed"],
                case_name=d["case"]["name"],
                case_path=d["case"]["path"],
                case_sha256=d["case"]["sha256"],
                robot_name=d["robot"]["name"],
                robot_urdf=d["robot"]["urdf"],
                robot_sha256=d["robot"]["sha256"],
                q_start=d["q_start"],
                q_target=d["q_target"],
                T_A1=d["T_A1"],
                T_A2=d["T_A2"],
                objective=float(d["objective"]),
                objectives=d["objectives"],
                F=float(d["F"]),
                path_length=float(d["path_length"]),
                v_max=float(d["v_max"]),
                a_max=float(d["a_max"]),
                min_clearance=_unnum(d["min_clearance"]),
                min_clearance_pair=d["min_clearance_pair"],
                min_clearance_exact=_unnum(d["min_clearance_exact"]),
                min_clearance_exact_pair=d["min_clearance_exact_pair"],
                min_self_distance=_unnum(d["min_self_distance"]),
                frame2_pose=d["frame2_pose"],
                frame2_pose_names=tuple(d["frame2_pose_names"]),
                branch=tuple(d["branch"]),
                history={k: [_unnum(v) for v in vals] for k, vals in d["history"].items()},
                iterations={k: int(v) for k, v in d["iterations"].items()},
                restarts=int(d["restarts"]),
                wall_time=float(d["wall_time"]),
                settings=d["settings"],
                versions=d["versions"],
                timed_motion=motion,
            )
        except KeyError as exc:
            raise ValueError(f"{source}: plan JSON lacks the key {exc.args[0]!r}") from None

    @classmethod
    def from_json(cls, path: str | Path) -> Plan:
        """Read a plan written by :meth:`to_json`.

        Raises:
            ValueError: the file is not valid JSON, not format :data:`FORMAT`, or lacks a key.
            OSError: the file cannot be read.
        """
        p = Path(path)
        try:
            d = json.loads(p.read_text())
        except json.JSONDecodeError as exc:
            raise ValueError(f"{p}: not valid JSON: {exc}") from None
        return cls.from_dict(d, source=str(p))


def load_plan(path: str | Path, *, case: Any = None, robot: Any = None, verify: bool = True) -> Plan:
    """Read a plan JSON file and verify it (:func:`taccs.planning.verify.load_verified_plan`).

    Raises:
        PlanFileError: naming the failed check (format, finiteness, limits, target, case, clearance).
    """
    from taccs.planning.verify import load_verified_plan

    return load_verified_plan(path, case=case, robot=robot, verify=verify)


def _num(x: float) -> float | str:
    """JSON has no inf / nan: write them as strings."""
    x = float(x)
    return x if math.isfinite(x) else ("inf" if x > 0 else "-inf" if x < 0 else "nan")


def _unnum(x: float | str) -> float:
    return float(x)
