"""The cheap screen of candidate targets: frame-2 poses, their IK branch pairs, objective and sampled
clearance.

A frame-2 pose (Eq. 2) and the task pose give two IK problems (Eq. 3): arm 1 to frame 2 and arm 2 to frame 3
seen from frame 2, each with up to 8 analytic solutions (branch slots). A pose therefore stands for up to
8 x 8 target configurations, branch pair ``(i, j)``. Everything but the clearance along the motion is cheap
for all of them at once (IK, joint ranges, the objective with its closed-form times, T_max); the clearance is
screened lazily, in increasing objective order, at a few path samples (not a certificate:
:mod:`taccs.planning.sampled_clearance`).

:func:`screen_starts` returns the best screened target of each of the most promising branch pairs: the starts
of the local refinement (:mod:`taccs.planning.refine`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.stats import qmc

from taccs.description.joints import ARM1, ARM2, N_JOINTS
from taccs.errors import PlanningError
from taccs.kinematics.pose import frame2_pose
from taccs.planning.joint_space import full_angle_range
from taccs.planning.refine import objective_value
from taccs.planning.sampled_clearance import exact_clear, sampled_clear, target_clear
from taccs.planning.workspace import Workspace
from taccs.settings import ObjectiveSettings, SearchSettings
from taccs.trajectory.quintic import LIMIT_RTOL, min_duration

__all__ = [
    "BranchTable",
    "Screen",
    "Start",
    "best_clear_combos",
    "branch_table",
    "pair_starts",
    "combo_values",
    "sample_poses",
    "screen_starts",
]

#: Branch slots of one arm's analytic IK.
N_ARM_BRANCHES = 8
#: Reachable targets sampled to tell an enclosed task pose from blocked motions when no start was found.
_DIAGNOSIS_SAMPLES = 20_000
#: Fraction of the screen's poses on faces of the bounds box (:func:`sample_poses`).
_FACE_SAMPLES = 0.25
#: Further starts of a branch pair lie more than this fraction of the box from its others (largest variable).
_SPREAD = 0.1
#: The scan's batches grow to this many candidates (more would check far past the last start needed).
_SCAN_BATCH = 1024
#: A branch pair that has one start is screened this much deeper (poses in objective order) for more.
_SECOND_START_DEPTH = 64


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


@dataclass(frozen=True)
class Start:
    """A screened target: the start of a refinement.

    Attributes:
        q: target configuration, shape (12,) [rad].
        value: its objective value.
        branch: (arm-1 slot, arm-2 slot).
        pose: its frame-2 variables, shape (6,).
    """

    q: NDArray[np.float64]
    value: float
    branch: tuple[int, int]
    pose: NDArray[np.float64]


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


@dataclass(frozen=True)
class Screen:
    """What the screen found.

    Attributes:
        starts: the starts, best first (possibly none).
        n_poses: frame-2 poses screened.
        n_ik: (pose, branch pair) targets with both IKs in the joint ranges.
        n_fit: those that also fit T_max at their fastest times.
        target_clear: when no start was found, (how many, of how many sampled) reachable targets keep the
            clearance at the target configuration itself (envelope DI): it tells an enclosed task pose from
            blocked motions.
    """

    starts: list[Start]
    n_poses: int
    n_ik: int
    n_fit: int
    target_clear: tuple[int, int] | None = None

    def failure(self, problem_name: str, threshold: float) -> PlanningError:
        """The PlanningError saying why no start was found (``"ik"``, ``"limits"`` or ``"clearance"``)."""
        if self.n_ik == 0:
            return PlanningError(
                f"{problem_name}: none of {self.n_poses} frame-2 poses in the bounds box has an IK solution "
                "of both arms within the joint ranges",
                constraint="ik",
            )
        if self.n_fit == 0:
            return PlanningError(
                f"{problem_name}: all {self.n_ik} reachable targets of {self.n_poses} frame-2 poses need "
                "T_A1 + T_A2 above T_max at the joint limits",
                constraint="limits",
            )
        head = (
            f"{problem_name}: among {self.n_fit} reachable targets of {self.n_poses} frame-2 poses, none has "
            f"straight motions that keep the clearance >= {threshold * 1e3:.1f} mm at the screen's samples"
        )
        if self.target_clear is not None and self.target_clear[0] == 0:
            return PlanningError(
                f"{head}; none of {self.target_clear[1]} of them sampled keeps it even at the target "
                "configuration itself: the obstacles near the task pose seem to leave the arms no room "
                "there (a motion through via-points would need such a target too)",
                constraint="clearance",
            )
        clear = (
            ""
            if self.target_clear is None
            else (f"; {self.target_clear[0]} of {self.target_clear[1]} sampled keep it at the target")
        )
        return PlanningError(
            f"{head}{clear} (motions through via-points may exist: method 'viapoints')",
            constraint="clearance",
        )


def screen_starts(
    ws: Workspace,
    objective: ObjectiveSettings,
    search: SearchSettings,
    rng: np.random.Generator,
    *,
    kind: str = "eq8",
) -> Screen:
    """The best sampled-clear target of each of the most promising IK branch pairs, best first.

    Poses are drawn over the bounds box (``search.samples``, doubled up to ``search.max_samples`` while no
    target passes); for each branch pair, its targets are checked in increasing objective order until
    ``search.starts_per_branch`` distinct clear ones are found, for the ``search.starts`` best branch pairs.
    """
    poses = sample_poses(ws.problem.bounds, search.samples, rng, faces=_FACE_SAMPLES)
    n_poses = n_ik = n_fit = 0
    while True:
        table = branch_table(ws, poses)
        values = combo_values(ws, table, objective, kind).reshape(len(poses), -1)
        starts = _starts_of(ws, table, values, search)
        n_poses += len(poses)
        n_ik += int((table.ok1[:, :, None] & table.ok2[:, None, :]).sum())
        n_fit += int(np.isfinite(values).sum())
        if starts:
            return Screen(starts, n_poses, n_ik, n_fit)
        if n_poses >= search.max_samples:
            diagnosis = _target_clear_share(ws, table, values, rng) if search.diagnose else None
            return Screen(starts, n_poses, n_ik, n_fit, diagnosis)
        # Not one candidate so far was clear: only the new poses need the scan.
        poses = sample_poses(
            ws.problem.bounds, min(n_poses, search.max_samples - n_poses), rng, faces=_FACE_SAMPLES
        )


def _target_clear_share(
    ws: Workspace, table: BranchTable, values: NDArray[np.float64], rng: np.random.Generator
) -> tuple[int, int]:
    """(clear, sampled): how many of up to ``_DIAGNOSIS_SAMPLES`` random reachable targets of the table keep
    the clearance at the target configuration itself (for the failure's message)."""
    finite = np.flatnonzero(np.isfinite(values.ravel()))
    if finite.size == 0:
        return 0, 0
    pick = rng.choice(finite, size=min(finite.size, _DIAGNOSIS_SAMPLES), replace=False)
    rows, cols = pick // values.shape[1], pick % values.shape[1]
    q = table.targets(rows, cols // N_ARM_BRANCHES, cols % N_ARM_BRANCHES)
    return int(target_clear(ws, q).sum()), int(pick.size)


def _starts_of(
    ws: Workspace, table: BranchTable, values: NDArray[np.float64], search: SearchSettings
) -> list[Start]:
    """The starts: the best sampled-clear target of each of the ``search.starts`` branch pairs whose best
    clear targets are lowest, and up to ``search.starts_per_branch - 1`` more of each from elsewhere in the
    box, best first.

    Every (pose, branch pair) candidate is checked in increasing objective order (in batches of growing
    size), so the first clear target of a pair is its best, and the scan stops once ``search.starts`` pairs
    have one: nothing checked is above the last of them, and a pair whose targets all collide costs nothing
    more than its candidates below that value.
    """
    n_pairs = values.shape[1]
    flat = values.ravel()
    finite = np.flatnonzero(np.isfinite(flat))
    order = finite[np.argsort(flat[finite], kind="stable")]  # (pose, pair) candidates by value
    span = np.maximum(ws.problem.bounds[:, 1] - ws.problem.bounds[:, 0], 1e-12)
    found: dict[int, list[int]] = {}  # pair -> its starts' pose rows, in value order
    checked: dict[int, int] = {}  # pair -> candidates checked since its first start

    def check(rows: NDArray[np.intp], cols: NDArray[np.intp], *, new_pairs: bool) -> None:
        clear = sampled_clear(
            ws, table.targets(rows, cols // N_ARM_BRANCHES, cols % N_ARM_BRANCHES), search.screen_samples
        )
        for r, c, ok in zip(rows.tolist(), cols.tolist(), clear.tolist(), strict=True):
            kept = found.get(c)
            if kept is None and not (new_pairs and len(found) < search.starts):
                continue
            if kept is not None:
                checked[c] += 1
            if not ok or (kept is not None and len(kept) >= search.starts_per_branch):
                continue
            # A further start of the same branch pair must come from elsewhere in the box.
            if kept and not _away(table.poses[r][None], table.poses[kept], span)[0]:
                continue
            # The envelope's DI may exceed the true distance by h/2: a start must be clear for Coal too, so
            # that the refinements start inside the feasible set.
            if (
                search.exact_samples
                and not exact_clear(
                    ws,
                    table.targets(
                        np.array([r]), np.array([c // N_ARM_BRANCHES]), np.array([c % N_ARM_BRANCHES])
                    ),
                    search.exact_samples,
                )[0]
            ):
                continue
            found.setdefault(c, []).append(r)
            checked.setdefault(c, 0)

    position, width = 0, 256
    while position < order.size and len(found) < search.starts:
        take = order[position : position + width]
        position += take.size
        width = min(2 * width, _SCAN_BATCH)
        check(take // n_pairs, take % n_pairs, new_pairs=True)
    # Further starts of the chosen pairs: their next candidates above the scanned ones, up to a depth.
    rest_rows, rest_cols = [], []
    for c, kept in found.items():
        depth = _SECOND_START_DEPTH - checked[c]
        if len(kept) >= search.starts_per_branch or depth <= 0:
            continue
        col = values[:, c]
        rows = np.flatnonzero(np.isfinite(col) & (col > flat[order[position - 1]]))
        # Only candidates away from the pair's starts count (a region that is not the first start's may be
        # the one that leads to the optimum where obstacles decide it).
        rows = rows[_away(table.poses[rows], table.poses[kept], span)]
        rows = rows[np.argsort(col[rows], kind="stable")][:depth]
        rest_rows.append(rows)
        rest_cols.append(np.full(rows.size, c))
    if rest_rows:
        check(np.concatenate(rest_rows), np.concatenate(rest_cols).astype(np.intp), new_pairs=False)
    starts = [
        Start(
            q=table.targets(np.array([r]), np.array([c // N_ARM_BRANCHES]), np.array([c % N_ARM_BRANCHES]))[
                0
            ],
            value=float(values[r, c]),
            branch=(c // N_ARM_BRANCHES, c % N_ARM_BRANCHES),
            pose=table.poses[r].copy(),
        )
        for c, kept in found.items()
        for r in kept
    ]
    starts.sort(key=lambda s: s.value)
    return starts


def pair_starts(
    ws: Workspace,
    objective: ObjectiveSettings,
    search: SearchSettings,
    rng: np.random.Generator,
    pairs: list[tuple[int, int]],
    avoid: NDArray[np.float64],
    count: int,
    *,
    kind: str = "eq8",
) -> list[Start]:
    """Up to ``count`` sampled-clear targets of the branch pairs ``pairs`` from a fresh screen of
    ``search.rescreen_samples`` poses (``search.samples`` if that is 0), best first, each more than a tenth
    of the box from the poses ``avoid`` (k, 6) and from one another.

    Unlike :func:`screen_starts`, which keeps the lowest few clear targets of each pair, this spreads the
    starts of a few pairs over the whole box: where obstacles decide the optimum its basin is often reached
    only from clear targets well above the lowest ones (scene C: 8.4-8.7 against 6.1 for the lowest).
    """
    n = search.rescreen_samples or search.samples
    table = branch_table(ws, sample_poses(ws.problem.bounds, n, rng, faces=_FACE_SAMPLES))
    values = combo_values(ws, table, objective, kind)
    cols = np.array([i * N_ARM_BRANCHES + j for i, j in pairs], dtype=np.intp)
    sub = values.reshape(n, -1)[:, cols]
    rows, k = np.nonzero(np.isfinite(sub))
    order = np.argsort(sub[rows, k], kind="stable")
    rows, k = rows[order], k[order]
    i, j = cols[k] // N_ARM_BRANCHES, cols[k] % N_ARM_BRANCHES
    span = np.maximum(ws.problem.bounds[:, 1] - ws.problem.bounds[:, 0], 1e-12)
    taken = np.asarray(avoid, dtype=float).reshape(-1, 6)
    picks: list[int] = []
    # The candidates' motions are checked in value order, in batches of growing size, until ``count`` are
    # picked: checking all of them (tens of thousands) took most of a sweep round's screen.
    position, width = 0, 256
    while position < rows.size and len(picks) < count:
        batch = np.arange(position, min(position + width, rows.size))
        position, width = batch[-1] + 1, min(2 * width, _SCAN_BATCH)
        clear = sampled_clear(ws, table.targets(rows[batch], i[batch], j[batch]), search.screen_samples)
        for m in batch[clear].tolist():
            if len(picks) >= count:
                break
            pose = table.poses[rows[m]][None]
            if _away(pose, taken, span)[0]:
                picks.append(m)
                taken = np.vstack([taken, pose])
    return [
        Start(
            q=table.targets(rows[m : m + 1], i[m : m + 1], j[m : m + 1])[0],
            value=float(sub[rows[m], k[m]]),
            branch=(int(i[m]), int(j[m])),
            pose=table.poses[rows[m]].copy(),
        )
        for m in picks
    ]


def _away(poses: NDArray[np.float64], others: NDArray[np.float64], span: NDArray[np.float64]) -> NDArray:
    """Whether each pose (n, 6) is more than a tenth of the box (per variable, ``span``) from all ``others``
    (k, 6), in the largest variable: shape (n,)."""
    gap = np.abs(poses[:, None, :] - others[None, :, :]) / span
    return np.all(gap.max(axis=2) > _SPREAD, axis=1)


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
