"""The cheap screen of candidate targets: the best sampled-clear targets of the most promising IK branch
pairs.

Every (pose, branch pair) target of the screen's frame-2 poses has its IK, joint ranges, objective and
T_max evaluated at once (:mod:`taccs.planning.branches`); the clearance along the motion is screened lazily,
in increasing objective order, at a few path samples (not a certificate:
:mod:`taccs.planning.sampled_clearance`).

:func:`screen_starts` returns the best screened target of each of the most promising branch pairs: the starts
of the local refinement (:mod:`taccs.planning.refine`). :func:`pair_starts` spreads further starts of a few
given pairs over the whole box.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from taccs.errors import PlanningError
from taccs.planning.branches import N_ARM_BRANCHES, BranchTable, branch_table, combo_values, sample_poses
from taccs.planning.sampled_clearance import exact_clear, sampled_clear, target_clear
from taccs.planning.workspace import Workspace
from taccs.settings import ObjectiveSettings, SearchSettings

__all__ = ["Screen", "Start", "pair_starts", "screen_starts"]

#: Reachable targets sampled to tell an enclosed task pose from blocked motions when no start was found.
_DIAGNOSIS_SAMPLES = 20_000
#: Fraction of the screen's poses on faces of the bounds box (:func:`taccs.planning.branches.sample_poses`).
_FACE_SAMPLES = 0.25
#: Further starts of a branch pair lie more than this fraction of the box from its others (largest variable).
_SPREAD = 0.1
#: The scan's batches grow to this many candidates (more would check far past the last start needed).
_SCAN_BATCH = 1024
#: A branch pair that has one start is screened this much deeper (poses in objective order) for more.
_SECOND_START_DEPTH = 64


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
