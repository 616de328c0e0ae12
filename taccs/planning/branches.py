"""The IK branch table of frame-2 poses: both arms' IK solutions of a batch of poses and the objective of
every branch pair.

A frame-2 pose (Eq. 2) and the task pose give two IK problems (Eq. 3): arm 1 to frame 2 and arm 2 to frame 3
seen from frame 2, each with up to 8 analytic solutions (branch slots). A pose therefore stands for up to
8 x 8 target configurations, branch pair ``(i, j)``. :func:`branch_table` solves both arms' IK for a batch
of poses (:func:`sample_poses` spreads them over the bounds box), :func:`combo_values` gives the objective of
all 64 pairs of each pose at once (+inf where IK, the joint ranges or T_max fail), and
:func:`best_clear_combos` the least pair of each pose that passes an expensive check. Every planner evaluates
its poses this way: the screen (:mod:`taccs.planning.screening`), the PSO particles of the single-layer and
bi-layer methods, the via-point targets.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.stats import qmc

from taccs.description.joints import ARM1, ARM2, N_JOINTS
from taccs.kinematics.pose import frame2_pose, full_angle_range
from taccs.planning.target_value import objective_value
from taccs.planning.workspace import Workspace
from taccs.settings import ObjectiveSettings
from taccs.trajectory.quintic import LIMIT_RTOL, min_duration

__all__ = [
    "N_ARM_BRANCHES",
    "BranchTable",
    "best_clear_combos",
    "branch_table",
    "combo_values",
    "sample_poses",
]

#: Branch slots of one arm's analytic IK.
N_ARM_BRANCHES = 8


@dataclass(frozen=True)
class BranchTable:
    """IK solutions of a batch of frame-2 poses, per arm, in fixed branch slots.

    Attributes:
        poses: frame-2 variables (dx, dy, dz, alpha, beta, gamma), shape (N, 6) [m, rad].
        q1, q2: arm-1 / arm-2 solutions, shape (N, 8, 6) [rad] (NaN in invalid slots).
        ok1, ok2: valid slots within the joint ranges, shape (N, 8).
    """

    poses: NDArray[np.float64]
    q1: NDArray[np.float64]
    q2: NDArray[np.float64]
    ok1: NDArray[np.bool_]
    ok2: NDArray[np.bool_]

    def targets(self, n: NDArray[np.intp], i: NDArray[np.intp], j: NDArray[np.intp]) -> NDArray[np.float64]:
        """Target configurations of poses n with branch pairs (i, j), shape (K, 12) [rad]."""
        return np.concatenate([self.q1[n, i], self.q2[n, j]], axis=-1)


def sample_poses(
    bounds: NDArray[np.float64], n: int, rng: np.random.Generator, faces: float = 0.0
) -> NDArray[np.float64]:
    """``n`` frame-2 poses spread over the bounds box (a scrambled Sobol sequence), shape (n, 6).

    ``faces``: this fraction of them is moved onto faces of the box, each coordinate independently to its
    lower bound, its upper bound or left as it is (one third each; angles whose bounds span the whole circle
    are left). Optima sit on the box's faces and corners, which uniform samples in six dimensions rarely
    come near.
    """
    sobol = qmc.Sobol(d=bounds.shape[0], scramble=True, seed=rng)
    u = sobol.random(n)
    k = int(round(faces * n))
    if k:
        snap = rng.integers(0, 3, size=(k, bounds.shape[0]))
        snap[:, 3:][:, full_angle_range(bounds[3:])] = 0
        u[n - k :] = np.where(snap == 1, 0.0, np.where(snap == 2, 1.0, u[n - k :]))
    return bounds[:, 0] + u * (bounds[:, 1] - bounds[:, 0])


def branch_table(ws: Workspace, poses: NDArray[np.float64]) -> BranchTable:
    """Both arms' IK for every pose (batched), restricted to the problem's joint ranges."""
    p = ws.problem
    T2 = frame2_pose(poses)
    q1, ok1 = ws.robot.arm1.ik_batch(T2)
    q2, ok2 = ws.robot.arm2.ik_batch(ws.robot.arm2_target(T2, p.target))
    with np.errstate(invalid="ignore"):
        ok1 = ok1 & np.all((q1 >= p.joint_lower[ARM1]) & (q1 <= p.joint_upper[ARM1]), axis=-1)
        ok2 = ok2 & np.all((q2 >= p.joint_lower[ARM2]) & (q2 <= p.joint_upper[ARM2]), axis=-1)
    return BranchTable(np.asarray(poses, dtype=float), q1, q2, ok1, ok2)


def combo_values(
    ws: Workspace, table: BranchTable, objective: ObjectiveSettings, kind: str = "eq8"
) -> NDArray[np.float64]:
    """Objective of every (pose, i, j), shape (N, 8, 8); +inf where IK, ranges or T_max fail.

    Eq. 8 with the path energy and Eq. 11 are sums of one term per arm, so they are computed per arm slot
    (N, 8) and added; other energies couple the arms through T_max and are evaluated per combination.
    """
    p = ws.problem
    valid = table.ok1[:, :, None] & table.ok2[:, None, :]
    per_arm = kind == "eq11" or objective.energy == "path" or objective.w2 * objective.w_prime == 0.0
    if per_arm:
        parts, t_min = [], []
        for q, arm in ((table.q1, ARM1), (table.q2, ARM2)):
            qq = np.where(np.isnan(q), 0.0, q)
            t = min_duration(p.q_start[arm], qq, p.v_max[arm], p.a_max[arm])
            t_min.append(t)
            if kind == "eq11":
                parts.append(np.sum(qq**2, axis=-1))
            else:
                path = np.sum(np.abs(qq - p.q_start[arm]), axis=-1)
                parts.append(objective.w1 * t + objective.w2 * objective.w_prime * path)
        total = parts[0][:, :, None] + parts[1][:, None, :]
        values = np.sqrt(total) if kind == "eq11" else total
        fits = t_min[0][:, :, None] + t_min[1][:, None, :] <= p.T_max * (1.0 + LIMIT_RTOL)
        return np.where(valid & fits, values, np.inf)
    n = table.poses.shape[0]
    q = np.empty((n, N_ARM_BRANCHES, N_ARM_BRANCHES, N_JOINTS))
    q[..., ARM1] = table.q1[:, :, None, :]
    q[..., ARM2] = table.q2[:, None, :, :]
    q[~valid] = p.q_start  # any finite filler; masked below
    values, _, _ = objective_value(ws, q, objective, kind)
    return np.where(valid, values, np.inf)


def best_clear_combos(
    ws: Workspace,
    table: BranchTable,
    values: NDArray[np.float64],
    clear: Callable[[NDArray[np.float64]], NDArray[np.bool_]],
) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
    """Per pose, the branch pair of least value among those that pass ``clear`` (the PSO's particle value).

    The combinations of every pose are taken in increasing value; the expensive check runs in rounds over
    the whole batch (1, then 2, 4, ... unresolved candidates per pose), so a pose is resolved by its first
    passing combination, which is therefore its feasible minimiser.

    Args:
        ws: the workspace.
        table: the poses' IK solutions.
        values: shape (N, 64), +inf where a cheap constraint fails.
        clear: clear(q_targets (K, 12)) -> (K,) bool, the expensive check.

    Returns:
        ``(combo, value)``: shape (N,) (combo -1 and value +inf where no combination passes).
    """
    n = values.shape[0]
    order = np.argsort(values, axis=1, kind="stable")
    count = np.isfinite(values).sum(axis=1)
    combo = np.full(n, -1, dtype=np.intp)
    best = np.full(n, np.inf)
    position = np.zeros(n, dtype=np.intp)
    width = 1
    while True:
        open_rows = np.flatnonzero((combo < 0) & (position < count))
        if open_rows.size == 0:
            return combo, best
        take = np.minimum(position[open_rows] + width, count[open_rows]) - position[open_rows]
        rows = np.repeat(open_rows, take)
        offsets = np.arange(rows.size) - np.repeat(np.cumsum(take) - take, take)
        cols = order[rows, position[rows] + offsets]
        ok = clear(table.targets(rows, cols // N_ARM_BRANCHES, cols % N_ARM_BRANCHES))
        position[open_rows] += take
        # The first passing candidate of each row, in value order (cols are ordered within a row).
        for r, c in zip(rows[ok][::-1], cols[ok][::-1], strict=True):
            combo[r], best[r] = c, values[r, c]
        width *= 2
