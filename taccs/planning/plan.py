"""The result of a planner run (:class:`Plan`), the planner settings, and the plan JSON ``taccs.plan/1``.

A :class:`Plan` is plain data: it does not hold the case or the robot, so it can be written to JSON and read
back without either (:meth:`Plan.to_json`, :meth:`Plan.from_json`, :func:`load_plan`). Units are SI
(m, rad, s); the JSON says so in its ``"units"`` map, and the frame-2 pose comes with its variable names.

JSON keys (format ``taccs.plan/1``; the viewer depends on the first group)::

    format, robot {name, urdf, sha256}, case {name, path, sha256}, method, seed, q_start, q_target,
    T_A1, T_A2, min_clearance, min_clearance_pair, settings, versions,
    T, objective, objectives, F, path_length, v_max, a_max, min_clearance_exact, min_clearance_exact_pair,
    min_self_distance, frame2_pose, frame2_pose_names, branch, history, iterations, restarts, wall_time, units
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import platform
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from taccs.planning.safety import SafetySettings
from taccs.trajectory.quintic import TwoArmTrajectory

__all__ = [
    "FORMAT",
    "FRAME2_POSE_NAMES",
    "UNITS",
    "Plan",
    "PlannerSettings",
    "case_settings",
    "load_plan",
    "make_plan",
    "software_versions",
]

#: Format tag of the plan JSON.
FORMAT = "taccs.plan/1"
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


@dataclass(frozen=True)
class PlannerSettings:
    """Settings of the planners beyond the case file (the case holds PSO settings, limits and weights).

    Attributes:
        polish: after the PSO, refine the best particle(s) on the continuous variables, the IK branch fixed,
            feasibility kept (issue 4 item 7 "quality"); the paper's PSO result is reported too.
        polish_method: single: ``"lazy"`` (Nelder-Mead on the cheap objective, the clearance screened once
            per round, :func:`taccs.planning.single.lazy_polish`) or ``"nelder-mead"`` (the clearance
            screened at every evaluation; slow).
        polish_rounds: single, ``"lazy"``: Nelder-Mead rounds (each ended by one batched screen).
        polish_starts: single: polish up to this many distinct personal bests of the final swarm (the global
            best first; "distinct": another branch combination or farther than ``exclusion_radius`` in
            scaled pose) and keep the best certified result; 1 polishes the global best only.
        polish_max_evals: function evaluations of one polish (bi-layer: SLSQP iterations cap
            ``layer1_polish_iters`` instead).
        polish_xatol: Nelder-Mead tolerance on the variables, as a fraction of each variable's range.
        polish_fatol: tolerance on the objective (the least improvement a polish round must make).
        layer1_polish_iters: bi-layer: SLSQP iterations of the layer-1 polish.
        prune: skip the expensive clearance for IK branch combinations that could not improve their
            particle's personal best (the PSO's state is unchanged by this).
        max_certifications: single: certifications per PSO iteration (candidates that would become the global
            best); beyond it they count as infeasible for that iteration.
        max_restarts: bi-layer: times layer 1 is re-run (new seed, failed solution excluded) when the global
            judgement of the clearance along the motion fails.
        max_alternatives: bi-layer: personal bests of the swarm certified after a failed judgement before
            layer 1 is re-run.
        alternative_rtol: bi-layer: only personal bests with f_B-1 within this fraction of the PSO's best
            are tried (a much worse one would cost more optimality than a re-run costs time).
        exclusion_radius: bi-layer: a rejected layer-1 solution excludes its branch combination within this
            distance, in variables scaled to [0, 1] by their bounds.
        layer1_gate_samples: bi-layer: path samples per arm of the sampled clearance check that a layer-1
            candidate must pass to become the global best (a deviation from Algorithm A2, which checks the
            motion only in the global judgement after layer 1; see :mod:`taccs.planning.bilayer`); 0 turns
            the check off (the paper's layer 1).
        layer1_gate_fine: bi-layer: samples per arm of a second stage of that check, run when the first
            passes (0: none; re-runs use at least ``safety.loop_samples_fine``).
        parallel_layer2: run the two layer-2 optimisations in a thread pool.
        layer2_interval: bi-layer: the layer-2 search interval of T_Ai: ``"feasible"`` [T_min,Ai, T_Ai,max]
            (T_min from the velocity / acceleration limits, closed form) or ``"wide"``
            [layer2_lower * T_Ai,max, T_Ai,max].
        layer2_lower: bi-layer, ``"wide"`` interval: its lower end as a fraction of T_Ai,max.
        single_t_lower: single: lower bound of T_A1 and T_A2 in the search box [s].
        single_init: single: fraction of the swarm started at Monte-Carlo feasible points
            (:func:`taccs.planning.single.feasible_start`); 0 starts every particle uniformly at random.
        layer1_init: bi-layer: fraction of the layer-1 swarm started at such points (ranked by f_B-1,
            passing DI_E and the gate); 0: all uniformly at random (the re-runs always start half the swarm at
            points whose sampled motion passes).
        init_samples: bi-layer: poses drawn for those starting points (their IK and cheap constraints are one
            batched evaluation).
        single_init_samples: single: the same for the single-layer swarm (more: its polish starts from the
            personal bests, so better starts lower F; 4096 poses cost about 0.1 s of IK).
        init_max_checks: most (pose, branch combination) pairs clearance-checked for them.
        safety: clearance sampling and certification (:class:`taccs.planning.safety.SafetySettings`).
    """

    polish: bool = True
    polish_method: str = "lazy"
    polish_rounds: int = 3
    polish_starts: int = 4
    polish_max_evals: int = 300
    polish_xatol: float = 1e-5
    polish_fatol: float = 1e-6
    layer1_polish_iters: int = 10
    prune: bool = True
    max_certifications: int = 3
    max_restarts: int = 5
    max_alternatives: int = 3
    alternative_rtol: float = 0.02
    exclusion_radius: float = 0.05
    layer1_gate_samples: int = 9
    layer1_gate_fine: int = 33
    parallel_layer2: bool = True
    layer2_interval: str = "feasible"
    layer2_lower: float = 0.01
    single_t_lower: float = 0.05
    single_init: float = 0.5
    layer1_init: float = 0.34
    init_samples: int = 1024
    single_init_samples: int = 4096
    init_max_checks: int = 256
    safety: SafetySettings = field(default_factory=SafetySettings)

    def __post_init__(self) -> None:
        if self.layer2_interval not in ("feasible", "wide"):
            raise ValueError(
                f"PlannerSettings.layer2_interval must be 'feasible' or 'wide', got {self.layer2_interval!r}"
            )
        if self.max_restarts < 0 or self.polish_max_evals < 1:
            raise ValueError("PlannerSettings.max_restarts must be >= 0 and polish_max_evals >= 1")
        if self.polish_method not in ("lazy", "nelder-mead"):
            raise ValueError(
                f"PlannerSettings.polish_method must be 'lazy' or 'nelder-mead', got {self.polish_method!r}"
            )
        for name in ("polish_starts", "polish_rounds", "layer1_polish_iters"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"PlannerSettings.{name} must be >= 1, got {getattr(self, name)}")
        if self.layer1_gate_samples < 0 or self.layer1_gate_samples == 1:
            raise ValueError(
                f"PlannerSettings.layer1_gate_samples must be 0 (off) or >= 2, got {self.layer1_gate_samples}"
            )

    def to_dict(self) -> dict[str, Any]:
        """Nested plain dict (for JSON)."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> PlannerSettings:
        """Inverse of :meth:`to_dict`."""
        d = dict(d)
        safety = SafetySettings(**d.pop("safety", {}))
        return cls(**d, safety=safety)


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


def _arr(value: ArrayLike, shape: tuple[int, ...], name: str) -> NDArray[np.float64]:
    a = np.array(value, dtype=float)
    if a.shape != shape:
        raise ValueError(f"Plan.{name} must have shape {shape}, got {a.shape}")
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Plan:
    """A planned TACCS motion and how it was found.

    Attributes:
        method: ``"bilayer"`` (Algorithm A2) or ``"single"`` (Algorithm A1).
        seed: the seed the planner was run with (None if it drew fresh entropy).
        case_name, case_path, case_sha256: the case (file and its hash; path None if built in code).
        robot_name, robot_urdf, robot_sha256: the robot description.
        q_start, q_target: start and target configurations (arm 1 J1-J6, arm 2 J1-J6), shape (12,) [rad].
        T_A1, T_A2: motion times of arm 1 (first) and arm 2 (second) [s].
        objective: the method's objective at the result: Eq. 8 value w1 T + w2 w' (E_A1 + E_A2) (for the
            bi-layer planner the sum of Eqs. 12 and 13, which equals Eq. 8 at its result).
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

    def __post_init__(self) -> None:
        object.__setattr__(self, "q_start", _arr(self.q_start, (12,), "q_start"))
        object.__setattr__(self, "q_target", _arr(self.q_target, (12,), "q_target"))
        object.__setattr__(self, "frame2_pose", _arr(self.frame2_pose, (6,), "frame2_pose"))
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
    def trajectory(self) -> TwoArmTrajectory:
        """The motion: arm 1 over [0, T_A1], then arm 2 over [T_A1, T] (Eq. 9)."""
        return TwoArmTrajectory(
            self.q_start[:6], self.q_target[:6], self.q_start[6:], self.q_target[6:], self.T_A1, self.T_A2
        )

    def sample(self, t: ArrayLike) -> NDArray[np.float64]:
        """Configuration at time(s) t in [0, T] [s]: shape (12,) for a scalar, (n, 12) for (n,) [rad]."""
        return self.trajectory.sample(t).q

    def sample_full(self, t: ArrayLike):  # noqa: ANN201 - MotionSample
        """Configuration, velocity and acceleration at time(s) t (:class:`MotionSample`)."""
        return self.trajectory.sample(t)

    # ------------------------------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The JSON document as a dict (format :data:`FORMAT`)."""
        return {
            "format": FORMAT,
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
        if not isinstance(d, dict) or d.get("format") != FORMAT:
            got = d.get("format") if isinstance(d, dict) else type(d).__name__
            raise ValueError(f"{source}: not a taccs plan (format {got!r}, expected {FORMAT!r})")
        try:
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


#: FK of the returned target must reproduce the case's frame-3 pose to this (rotation and metres).
IK_CONSISTENCY_TOL = 1e-9


def case_settings(case) -> dict[str, Any]:  # noqa: ANN001
    """The case's planning settings as plain data (SI units)."""
    return {
        "target_T_3_in_1": np.asarray(case.target).tolist(),
        "bounds": np.asarray(case.bounds).tolist(),
        "bounds_names": list(case.variable_names),
        "joint_lower": np.asarray(case.joint_lower).tolist(),
        "joint_upper": np.asarray(case.joint_upper).tolist(),
        "v_max": np.asarray(case.v_max).tolist(),
        "a_max": np.asarray(case.a_max).tolist(),
        "T_max": float(case.T_max),
        "clearance_threshold": float(case.clearance_threshold),
        "epsilon": float(case.epsilon),
        "slice_spacing": float(case.slice_spacing),
        "pso": {k: dict(v) for k, v in case.pso.items()},
        "objective": dict(case.objective),
    }


def make_plan(
    case,  # noqa: ANN001
    *,
    method: str,
    seed: int | None,
    q_target: ArrayLike,
    frame2_pose: ArrayLike,
    branch: tuple[int, int],
    T_A1: float,  # noqa: N803
    T_A2: float,  # noqa: N803
    objective: float,
    objectives: dict[str, dict[str, float]],
    certificate,  # noqa: ANN001 - safety.MotionCertificate
    history: dict[str, list[float]],
    iterations: dict[str, int],
    restarts: int,
    t0: float,
    settings: PlannerSettings,
) -> Plan:
    """Check a planner's result against every constraint and Coal, and package it as a :class:`Plan`.

    Independent of the search: joint ranges at both ends (the joint path is a straight segment, so the ends
    suffice), closed-form velocity / acceleration peaks, T_A1 + T_A2 <= T_max, FK of ``q_target`` against the
    case's target, the certificate, and Coal's exact distances at ``safety.exact_samples`` samples per arm.

    Raises:
        PlanningError: naming the violated constraint (never returns a plan that violates one).
    """
    import time

    from taccs.errors import PlanningError
    from taccs.planning.safety import exact_recheck
    from taccs.trajectory.quintic import LIMIT_RTOL

    qs = np.asarray(case.q_start, dtype=float)
    qt = np.asarray(q_target, dtype=float)
    where = f"case {case.name}, {method}"
    if not (np.all(qt >= case.joint_lower) and np.all(qt <= case.joint_upper)):
        raise PlanningError(
            f"{where}: target configuration outside the joint ranges", constraint="joint_range"
        )
    traj = TwoArmTrajectory(qs[:6], qt[:6], qs[6:], qt[6:], T_A1, T_A2)
    v_peak = traj.peak_velocity()
    a_peak = traj.peak_acceleration()
    if np.any(v_peak > case.v_max * (1 + LIMIT_RTOL)) or np.any(a_peak > case.a_max * (1 + LIMIT_RTOL)):
        raise PlanningError(f"{where}: joint velocity / acceleration limits violated", constraint="limits")
    if traj.duration > case.T_max * (1 + 1e-12):
        raise PlanningError(f"{where}: T = {traj.duration:.4g} s > T_max = {case.T_max:g} s", "T_max")
    _, T3 = case.robot.fk(qt)
    err = float(np.max(np.abs(np.asarray(T3) - np.asarray(case.target))))
    if err > IK_CONSISTENCY_TOL:
        raise PlanningError(f"{where}: FK of the target configuration misses the target by {err:.3g}", "ik")
    if not certificate.ok:
        raise PlanningError(
            f"{where}: {certificate.reason}", constraint=certificate.constraint or "clearance"
        )
    thr = float(case.clearance_threshold)
    exact, exact_pair = exact_recheck(case, qs, qt, settings.safety.exact_samples)
    if exact < thr or exact < certificate.min_clearance - 1e-9:
        raise PlanningError(
            f"{where}: Coal's exact distance {exact * 1e3:.2f} mm ({exact_pair}) contradicts the certified "
            f"clearance {certificate.min_clearance * 1e3:.2f} mm (threshold {thr * 1e3:.1f} mm)",
            constraint="clearance",
        )
    path = float(np.sum(np.abs(qt - qs)))
    robot_urdf = getattr(case, "robot_path", None)
    robot_name = getattr(case.robot, "name", None) or (Path(robot_urdf).stem if robot_urdf else "robot")
    case_path = None if case.path is None else str(case.path)
    return Plan(
        method=method,
        seed=seed,
        case_name=case.name,
        case_path=case_path,
        case_sha256=file_sha256(case.path),
        robot_name=str(robot_name),
        robot_urdf=None if robot_urdf is None else str(robot_urdf),
        robot_sha256=file_sha256(robot_urdf),
        q_start=qs,
        q_target=qt,
        T_A1=float(T_A1),
        T_A2=float(T_A2),
        objective=float(objective),
        objectives={k: {kk: float(vv) for kk, vv in v.items()} for k, v in objectives.items()},
        F=traj.duration + path,
        path_length=path,
        v_max=float(v_peak.max()),
        a_max=float(a_peak.max()),
        min_clearance=float(certificate.min_clearance),
        min_clearance_pair=certificate.min_clearance_pair,
        min_clearance_exact=exact,
        min_clearance_exact_pair=exact_pair,
        min_self_distance=float(certificate.min_self_distance),
        frame2_pose=np.asarray(frame2_pose, dtype=float),
        branch=branch,
        history={k: [float(x) for x in v] for k, v in history.items()},
        iterations={k: int(v) for k, v in iterations.items()},
        restarts=int(restarts),
        wall_time=time.perf_counter() - t0,
        settings={"method": method, "case": case_settings(case), "planner": settings.to_dict()},
        versions=software_versions(),
    )
