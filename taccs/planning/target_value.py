"""A target configuration's value and feasibility: what every search compares (Eq. 8 or Eq. 11).

:class:`Refined` is a target with its objective and optimal times (:func:`evaluate_target`); the objective is
Eq. 8 at the closed-form optimal times (:func:`taccs.planning.timing.best_times`) or Eq. 11's f_b1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from taccs.description.joints import ARM1, ARM2
from taccs.kinematics.pose import frame2_params, full_angle_range
from taccs.planning.objectives import f_b1, f_s
from taccs.planning.timing import best_times
from taccs.planning.workspace import Workspace
from taccs.settings import ObjectiveSettings

__all__ = ["OBJECTIVES", "Refined", "branch_of", "check_target", "evaluate_target", "objective_value"]

#: What a refinement minimises: Eq. 8 with its optimal times, or Eq. 11 (layer 1 of the bi-layer method).
OBJECTIVES = ("eq8", "eq11")
#: Largest FK error accepted after the final IK projection [m or rad].
_FK_TOL = 1e-9


@dataclass(frozen=True)
class Refined:
    """A refined target configuration.

    Attributes:
        q: target configuration, shape (12,) [rad].
        times: its optimal (T_A1, T_A2) [s].
        value: the refined objective (Eq. 8 value, or Eq. 11's f_b1) at ``q`` with ``times``.
        ok: the result meets the kinematic constraints (FK, box, ranges, T_max) and the sampled clearance.
        message: why not, when ``ok`` is False.
    """

    q: NDArray[np.float64]
    times: NDArray[np.float64]
    value: float
    ok: bool
    message: str = ""


def objective_value(
    ws: Workspace, q: NDArray[np.float64], objective: ObjectiveSettings, kind: str = "eq8"
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """Objective value, optimal times and feasibility of targets q (..., 12).

    ``kind`` ``"eq8"``: f_s (Eq. 8) at the optimal times; ``"eq11"``: f_b1 (Eq. 11).
    Returns values (...), times (..., 2) [s], feasible (...) (T_min,A1 + T_min,A2 <= T_max).
    """
    p = ws.problem
    times, feasible = best_times(p.q_start, q, p.v_max, p.a_max, p.T_max, objective)
    if kind == "eq11":
        value = f_b1(q[..., ARM1], q[..., ARM2])
    else:
        qs = p.q_start
        value = f_s(qs[ARM1], q[..., ARM1], qs[ARM2], q[..., ARM2], times[..., 0], times[..., 1], objective)
    return np.where(feasible, value, np.inf), times, feasible


def check_target(ws: Workspace, q: NDArray[np.float64]) -> str:
    """Why target q (12,) violates a kinematic constraint (FK, frame-2 box, joint ranges), or ""."""
    p = ws.problem
    if np.any(q < p.joint_lower - 1e-12) or np.any(q > p.joint_upper + 1e-12):
        return "a target joint is outside its range"
    T2, T3 = ws.robot.fk(q)
    if np.abs(T3 - p.target).max() > _FK_TOL:
        return f"FK of the target misses the task pose by {np.abs(T3 - p.target).max():.2e}"
    if np.any(T2[:3, 3] < p.bounds[:3, 0] - 1e-12) or np.any(T2[:3, 3] > p.bounds[:3, 1] + 1e-12):
        return "frame 2 is outside the bounds box"
    x = frame2_params(T2)
    lo, hi = p.bounds[3:, 0], p.bounds[3:, 1]
    full = full_angle_range(p.bounds[3:])
    if np.any(~full & ((x[3:] < lo - 1e-12) | (x[3:] > hi + 1e-12))):
        return "the frame-2 orientation is outside the bounds"
    return ""


def evaluate_target(
    ws: Workspace, q: NDArray[np.float64], objective: ObjectiveSettings, kind: str = "eq8"
) -> Refined:
    """A target q (12,) as a :class:`Refined`: its objective, optimal times and kinematic feasibility."""
    value, times, feasible = objective_value(ws, q, objective, kind)
    message = check_target(ws, q)
    if not message and not feasible:
        message = "T_min,A1 + T_min,A2 exceeds T_max"
    return Refined(q=q, times=times, value=float(value), ok=not message, message=message)


def branch_of(ws: Workspace, q: NDArray[np.float64]) -> tuple[int, int]:
    """The IK branch slots (arm 1, arm 2) that reproduce target q (12,) (the nearest solution of each arm)."""
    robot = ws.robot
    T2 = robot.arm1.fk(q[ARM1])
    slots = []
    for arm, T in ((robot.arm1, T2), (robot.arm2, robot.arm2_target(T2, ws.problem.target))):
        sol, valid = arm.ik_batch(T[None])
        err = np.where(
            valid[0], np.nansum(np.abs(sol[0] - q[ARM1 if arm is robot.arm1 else ARM2]), axis=1), np.inf
        )
        slots.append(int(np.argmin(err)))
    return slots[0], slots[1]
