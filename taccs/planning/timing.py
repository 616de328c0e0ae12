"""The best motion times for given start and target configurations (the T part of Eqs. 8, 12, 13).

For a fixed geometry (start and target of both arms) the objective w1 (T_A1 + T_A2) + w2 w' (E_A1 + E_A2)
depends on the times alone, subject to T_Ai >= T_min,Ai (the velocity and acceleration limits of Eq. 9, closed
form) and T_A1 + T_A2 <= T_max:

* energy ``"path"``: E does not depend on T, so T_Ai = T_min,Ai (the limit is active);
* energy ``"effort"`` (E = (10/7) sum d^2 / T): T_Ai = max(T_min,Ai, sqrt(w2 w' c_i / w1)) with
  c_i = (10/7) sum d_i^2; if the sum exceeds T_max the constraint is active and
  T_A1 = T_max sqrt(c_1) / (sqrt(c_1) + sqrt(c_2)), clipped to the limits;
* any other registered energy: a bounded scalar minimisation per arm (and along T_A1 + T_A2 = T_max).

So every planner searches over the geometry only and takes the times from here.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize_scalar

from taccs.description.joints import ARMS
from taccs.settings import ObjectiveSettings
from taccs.trajectory.motion import fastest_two_arm_times
from taccs.trajectory.quintic import EFFORT_FACTOR, LIMIT_RTOL

__all__ = ["best_times"]


def best_times(
    q_start: ArrayLike,
    q_target: ArrayLike,
    v_max: ArrayLike,
    a_max: ArrayLike,
    T_max: float,
    objective: ObjectiveSettings,
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Optimal (T_A1, T_A2) of Eq. 8 for each target, subject to the limits and T_A1 + T_A2 <= T_max.

    Args:
        q_start: shape (12,) [rad].
        q_target: shape (..., 12) [rad].
        v_max, a_max: shape (12,) [rad/s, rad/s^2].
        T_max: [s].
        objective: weights and energy term.

    Returns:
        ``(times, feasible)``: shape (..., 2) [s] and (...) bool (False where T_min,A1 + T_min,A2 > T_max;
        the times are then the minimum times).
    """
    qs = np.asarray(q_start, dtype=float)
    qt = np.asarray(q_target, dtype=float)
    t_min = fastest_two_arm_times(qs, qt, v_max, a_max)
    feasible = t_min.sum(axis=-1) <= T_max * (1.0 + LIMIT_RTOL)
    scale = objective.w2 * objective.w_prime
    if objective.energy == "path" or scale == 0.0:
        return t_min, feasible
    d = qt - qs
    if objective.energy == "effort":
        c = np.stack([EFFORT_FACTOR * np.sum(d[..., arm] ** 2, axis=-1) for arm in ARMS], axis=-1)
        with np.errstate(divide="ignore", invalid="ignore"):
            free = np.sqrt(scale * c / objective.w1) if objective.w1 > 0 else np.full_like(c, np.inf)
        t = np.maximum(t_min, np.where(c > 0, free, t_min))
        over = t.sum(axis=-1) > T_max
        root = np.sqrt(c)
        with np.errstate(divide="ignore", invalid="ignore"):
            share = np.where(root.sum(axis=-1) > 0, root[..., 0] / root.sum(axis=-1), 0.5)
        t1 = np.clip(T_max * share, t_min[..., 0], np.maximum(T_max - t_min[..., 1], t_min[..., 0]))
        t = np.where(over[..., None], np.stack([t1, T_max - t1], axis=-1), t)
        return np.where(feasible[..., None], t, t_min), feasible
    flat_q = qt.reshape(-1, qt.shape[-1])
    flat_t = t_min.reshape(-1, 2).copy()
    for k, (row, ok) in enumerate(zip(flat_q, feasible.reshape(-1), strict=True)):
        if ok:
            flat_t[k] = _scalar_times(qs, row, flat_t[k], T_max, objective)
    return flat_t.reshape(t_min.shape), feasible


def _scalar_times(
    qs: NDArray[np.float64],
    qt: NDArray[np.float64],
    t_min: NDArray[np.float64],
    T_max: float,
    obj: ObjectiveSettings,
) -> NDArray[np.float64]:
    """Bounded scalar minimisation of one arm's w1 T + w2 w' E(T), then along T_A1 + T_A2 = T_max if
    needed."""
    term = obj.energy_term()

    def arm_f(k: int, T: float) -> float:
        arm = ARMS[k]
        return float(obj.w1 * T + obj.w2 * obj.w_prime * term(qs[arm], qt[arm], np.asarray(T)))

    t = []
    for k in (0, 1):
        if t_min[k] == 0.0:
            t.append(0.0)
            continue
        res = minimize_scalar(lambda T, k=k: arm_f(k, T), bounds=(t_min[k], T_max), method="bounded")
        t.append(float(res.x) if arm_f(k, res.x) < arm_f(k, t_min[k]) else float(t_min[k]))
    if t[0] + t[1] > T_max:
        res = minimize_scalar(
            lambda T1: arm_f(0, T1) + arm_f(1, T_max - T1),
            bounds=(t_min[0], T_max - t_min[1]),
            method="bounded",
        )
        t = [float(res.x), T_max - float(res.x)]
    return np.array(t)
