"""Newton steps of one arm's configuration onto a pose: a near solution polished, not a search.

The analytic IK (:mod:`taccs.kinematics.ik`) gives every branch, but at a wrist singularity (J5 = 0, where
J4's and J6's axes coincide) it picks one split of the rotation between J4 and J6, and near one (J5 within
round-off of 0) the split it computes is arbitrary. A configuration already close to the pose (a joint-space
solve's) is better kept on its own split: these steps move it onto the pose along the least-norm correction
of the space Jacobian (Eq. 4's screws), dropping the directions of the singular values below ``rcond`` of the
largest, so the tied joints stay where they are.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from taccs.kinematics.screws import poe_fk, poe_tables, space_jacobian

__all__ = ["newton_to_pose"]


def newton_to_pose(
    screws: ArrayLike,
    home: ArrayLike,
    T_goal: ArrayLike,
    q0: ArrayLike,
    *,
    steps: int = 6,
    rcond: float = 1e-8,
) -> tuple[NDArray[np.float64], float]:
    """Gauss-Newton steps from ``q0`` (n,) [rad] towards the end pose ``T_goal`` (4, 4) of the arm with space
    screws ``[w; v]`` (n, 6) and home pose (4, 4); returns the configuration and its largest pose-matrix
    error.

    Each step solves ``J_s(q) dq = log(T_goal T(q)^-1)`` (the space twist that carries the pose onto the goal)
    in the least-squares sense with ``rcond`` (numpy's ``lstsq``). Stops when the twist is below 1e-15.
    """
    screws, home = np.asarray(screws, dtype=float), np.asarray(home, dtype=float)
    T_goal = np.asarray(T_goal, dtype=float)
    q = np.array(q0, dtype=float)
    tables = poe_tables(screws)
    for _ in range(steps):
        twist = pin.log6(pin.SE3(T_goal @ np.linalg.inv(poe_fk(screws, home, q, tables))))
        error = np.concatenate([twist.angular, twist.linear])  # [w; v], the screws' order
        if np.abs(error).max() < 1e-15:
            break
        q = q + np.linalg.lstsq(space_jacobian(screws, q, tables), error, rcond=rcond)[0]
    return q, float(np.abs(poe_fk(screws, home, q, tables) - T_goal).max())
