"""What every planner returns (:class:`Solution`) and how it becomes a :class:`~taccs.planning.result.Plan`.

:func:`finalize` checks a solution against every constraint independently of the search that found it (joint
ranges, velocity and acceleration peaks, T_max, FK of the target against the task pose, the certificate,
Coal's
exact distances at dense samples) and packages it with its provenance. It never returns a plan that violates a
constraint: it raises :class:`~taccs.errors.PlanningError` naming the constraint.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from taccs.errors import PlanningError
from taccs.kinematics.pose import frame2_params
from taccs.planning.certification import MotionCertificate, exact_recheck
from taccs.planning.result import Plan, file_sha256, software_versions
from taccs.planning.workspace import Workspace
from taccs.settings import PlannerConfig
from taccs.trajectory.motion import Motion

__all__ = ["IK_CONSISTENCY_TOL", "Solution", "finalize"]

#: FK of the returned target must reproduce the task pose to this (rotation entries and metres).
IK_CONSISTENCY_TOL = 1e-9


@dataclass(frozen=True)
class Solution:
    """A planner's certified result, before the independent checks.

    Attributes:
        q_target: target configuration, shape (12,) [rad].
        times: (T_A1, T_A2) [s].
        objective: the method's objective value at the result (Eq. 8's f_s).
        certificate: the motion's certificate.
        branch: IK branch slots (arm 1, arm 2) of ``q_target``.
        objectives: per stage, named values (e.g. ``{"layer1": {"pso": 3.1, "refined": 2.79}}``).
        history: per PSO layer, the global best after each iteration.
        iterations: per stage, its iteration (or evaluation) count.
        restarts: bi-layer: layer-1 re-runs caused by the global judgement.
        stats: counts worth reporting (poses screened, refinements, ...).
        motion: the motion when it is not Section 4's two quintic segments (via-points, timed segments);
            None for the straight two-arm motion with ``times``.
    """

    q_target: NDArray[np.float64]
    times: NDArray[np.float64]
    objective: float
    certificate: MotionCertificate
    branch: tuple[int, int]
    objectives: dict[str, dict[str, float]] = field(default_factory=dict)
    history: dict[str, list[float]] = field(default_factory=dict)
    iterations: dict[str, int] = field(default_factory=dict)
    restarts: int = 0
    stats: dict[str, int] = field(default_factory=dict)
    motion: Motion | None = None


def finalize(
    ws: Workspace,
    solution: Solution,
    *,
    method: str,
    seed: int | None,
    config: PlannerConfig,
    t0: float,
    case_path: str | Path | None = None,
) -> Plan:
    """Check ``solution`` against every constraint and Coal; package it as a :class:`Plan`.

    Raises:
        PlanningError: naming the violated constraint.
    """
    p = ws.problem
    qs, qt = p.q_start, np.asarray(solution.q_target, dtype=float)
    where = f"{p.name}, {method}"
    if not (np.all(qt >= p.joint_lower) and np.all(qt <= p.joint_upper)):
        raise PlanningError(
            f"{where}: target configuration outside the joint ranges", constraint="joint_range"
        )
    motion = solution.motion if solution.motion is not None else Motion.two_arm(qs, qt, *solution.times)
    if solution.motion is not None and not (
        np.array_equal(motion.q_start, qs) and np.allclose(motion.q_end, qt, rtol=0.0, atol=1e-12)
    ):
        raise PlanningError(f"{where}: the motion does not run from the start to the target", "feasibility")
    if not motion.within_limits(p.v_max, p.a_max):
        raise PlanningError(f"{where}: joint velocity / acceleration limits violated", constraint="limits")
    if motion.duration > p.T_max * (1 + 1e-12):
        raise PlanningError(f"{where}: T = {motion.duration:.4g} s > T_max = {p.T_max:g} s", "T_max")
    T2, T3 = ws.robot.fk(qt)
    err = float(np.max(np.abs(T3 - p.target)))
    if err > IK_CONSISTENCY_TOL:
        raise PlanningError(
            f"{where}: FK of the target configuration misses the task pose by {err:.3g}", "ik"
        )
    cert = solution.certificate
    if not cert.ok:
        raise PlanningError(f"{where}: {cert.reason}", constraint=cert.constraint or "clearance")
    thr = p.clearance_threshold
    exact, exact_pair = exact_recheck(ws, motion, config.certification.exact_samples)
    if exact < thr or exact < cert.min_clearance - 1e-9:
        raise PlanningError(
            f"{where}: Coal's exact distance {exact * 1e3:.2f} mm ({exact_pair}) contradicts the certified "
            f"clearance {cert.min_clearance * 1e3:.2f} mm (threshold {thr * 1e3:.1f} mm)",
            constraint="clearance",
        )
    urdf = ws.robot.urdf_path
    return Plan(
        method=method,
        seed=seed,
        case_name=p.name,
        case_path=None if case_path is None else str(case_path),
        case_sha256=file_sha256(case_path),
        robot_name=Path(urdf).stem,
        robot_urdf=str(urdf),
        robot_sha256=file_sha256(urdf),
        q_start=qs,
        q_target=qt,
        T_A1=float(solution.times[0]),
        T_A2=float(solution.times[1]),
        objective=float(solution.objective),
        objectives={k: {kk: float(vv) for kk, vv in v.items()} for k, v in solution.objectives.items()},
        F=motion.duration + motion.path_length,
        path_length=motion.path_length,
        v_max=float(motion.peak_velocity().max()),
        a_max=float(motion.peak_acceleration().max()),
        min_clearance=float(cert.min_clearance),
        min_clearance_pair=cert.min_clearance_pair,
        min_clearance_exact=exact,
        min_clearance_exact_pair=exact_pair,
        min_self_distance=float(cert.min_self_distance),
        frame2_pose=frame2_params(T2),
        branch=solution.branch,
        history={k: [float(x) for x in v] for k, v in solution.history.items()},
        iterations={k: int(v) for k, v in solution.iterations.items()},
        restarts=int(solution.restarts),
        wall_time=time.perf_counter() - t0,
        settings={"method": method, "case": p.to_dict(), "planner": config.to_dict()},
        versions=software_versions(),
        timed_motion=solution.motion,
    )
