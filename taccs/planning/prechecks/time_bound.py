"""Pre-check ``T_max``: a lower bound of the time any motion to the target needs."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from taccs.planning.prechecks.reach import RobotReach, robot_reach
from taccs.planning.prechecks.refusal import _fail, _name


def _rotation_angle(R: NDArray[np.float64]) -> float:
    return float(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))


def min_time_bound(problem: Any, robot: Any, reach: RobotReach | None = None) -> float:
    """A lower bound [s] of T_A1 + T_A2 for ANY configuration reaching the target.

    Over a quintic of duration T a joint moves at most ``min(8 v T / 15, sqrt(3) a T^2 / 10)`` (Eq. 9's
    peaks). Frame 3's origin then moves at most ``sum_j lever_j |dq_j|`` and turns at most ``sum_j |dq_j|``,
    which must cover the distance and the angle between its start and target poses. The bound is the least
    T_A1 + T_A2 (bisection, each arm's share scanned on an interval grid with the bound's monotonicity, so
    it never exceeds the true least time).
    """
    reach = reach or robot_reach(robot)
    _, T3_start = robot.fk(np.asarray(problem.q_start, dtype=float))
    target = np.asarray(problem.target, dtype=float)
    dist = float(np.linalg.norm(target[:3, 3] - np.asarray(T3_start)[:3, 3]))
    angle = _rotation_angle(np.asarray(T3_start)[:3, :3].T @ target[:3, :3])
    v = np.asarray(problem.v_max, dtype=float)
    a = np.asarray(problem.a_max, dtype=float)
    lever = reach.lever

    def stroke(T: NDArray[np.float64], j: slice) -> NDArray[np.float64]:
        """(len(T), 6) largest |dq| of arm j's joints in time T."""
        T = T[:, None]
        # 1 + 1e-6: the planners accept peaks up to the limits' relative tolerance
        return (1.0 + 1e-6) * np.minimum(8.0 * v[j] * T / 15.0, math.sqrt(3.0) * a[j] * T**2 / 10.0)

    arms = (slice(0, 6), slice(6, 12))

    def feasible(total: float, n: int = 256) -> bool:
        edges = np.linspace(0.0, total, n + 1)
        a1_hi, a2_hi = edges[1:], total - edges[:-1]  # on [e_k, e_k+1]: T_A1 <= e_k+1, T_A2 <= total - e_k
        s1, s2 = stroke(a1_hi, arms[0]), stroke(a2_hi, arms[1])
        move = s1 @ lever[:6] + s2 @ lever[6:]
        turn = s1.sum(axis=1) + s2.sum(axis=1)
        return bool(np.any((move >= dist) & (turn >= angle)))

    if dist == 0.0 and angle == 0.0:
        return 0.0
    lo, hi = 0.0, 1.0
    while not feasible(hi):
        lo, hi = hi, 2.0 * hi
        if hi > 1e7:
            return float("inf")
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if feasible(mid) else (mid, hi)
    return lo


def check_t_max(problem: Any, robot: Any, reach: RobotReach | None = None) -> None:
    """Refuse a T_max below :func:`min_time_bound`.

    Raises:
        PlanningError: ``constraint="T_max"``, with T_max and the bound in s.
    """
    bound = min_time_bound(problem, robot, reach)
    t_max = float(problem.T_max)
    if t_max < bound:
        _fail(
            f"{_name(problem)}: T_max = {t_max:g} s, but any motion to the target needs at least "
            f"{bound:.3f} s at these joint speed and acceleration limits (frame 3 must travel from its start "
            "pose to the target)",
            "T_max",
        )
