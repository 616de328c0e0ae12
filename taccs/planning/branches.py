"""IK branch combinations of a TACCS pose and the choice of the best feasible one (issue 4 item 6).

A frame-2 pose (the six layer-1 variables of Eq. 2) and the task frame give two IK problems: arm 1 to frame 2
and arm 2 to frame 3 seen from frame 2 (Eq. 3). Each has up to 8 analytic solutions (branch slots), so a pose
has up to 8 x 8 = 64 branch combinations; combination ``c = 8 i1 + i2`` joins slot ``i1`` of arm 1 and slot
``i2`` of arm 2, giving a 12-joint target configuration ``q (12,)``.

Which combination a particle stands for is not a search variable: the planners evaluate every combination and
pick the feasible one that minimises the layer's objective. Doing this by brute force (the expensive clearance
for all 64) would cost 64 clearance evaluations per particle. :func:`first_feasible` does the same choice in
increasing objective order instead:

1. the cheap quantities (objective value, IK existence, joint ranges, velocity / acceleration limits, T_max)
   are computed for all (N, 64) combinations at once;
2. combinations are sorted by objective per particle (infeasible-cheap ones last);
3. each round evaluates the expensive check (clearance) for the next cheap-feasible combinations of every
   particle not yet resolved (1 in the first round, then 2, 4, ...), in ONE batched call over the swarm; a
   particle is resolved by its first combination (in objective order) that passes, which is therefore the
   feasible minimiser.
4. Optionally a per-particle ``limit`` (the particle's personal best): a combination whose value is not below
   the limit cannot change the PSO's state (only feasible particles that improve their personal best do), so
   the expensive check is skipped for it and the particle is reported infeasible. The choice among the
   combinations that *could* win is still exact.

Most particles resolve in round 0, so the clearance is evaluated about once per particle.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from taccs.kinematics.pose import frame2_pose

__all__ = [
    "screen_global_best",
    "ARM1_GROUP",
    "N_ARM_BRANCHES",
    "N_COMBOS",
    "BranchSet",
    "SwarmTracker",
    "arm1_known_bad",
    "combo_slots",
    "first_feasible",
    "row_check",
    "solve_branches",
]

#: Branch slots of one arm's analytic IK.
N_ARM_BRANCHES = 8
#: Branch combinations of a TACCS pose (8 x 8).
N_COMBOS = N_ARM_BRANCHES * N_ARM_BRANCHES
#: Candidates per unresolved particle in the first round of :func:`first_feasible`, and the growth per round:
#: fewer, larger batched checks (a check call has a fixed cost) against a few checks of losing candidates.
FIRST_ROUND_WIDTH = 4
ROUND_GROWTH = 4

#: Group of each combination for :func:`first_feasible`'s ``group``: its arm-1 branch slot (a failure due to
#: arm 1 alone rules out the whole group).
ARM1_GROUP = np.arange(N_COMBOS) // N_ARM_BRANCHES

#: expensive_check(particles (k,), combos (k,)) -> passes (k,) bool, or (passes, known_bad (N, C) bool): the
#: second lists further (particle, combination) pairs the check has shown to fail (e.g. every combination that
#: shares a colliding arm-1 solution), which are then never checked.
ExpensiveCheck = Callable[[NDArray[np.intp], NDArray[np.intp]], NDArray[np.bool_]]


def combo_slots(combo: ArrayLike) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Arm-1 and arm-2 branch slots (i1, i2) of combination index ``c = 8 i1 + i2``; any shape."""
    c = np.asarray(combo, dtype=np.intp)
    return c // N_ARM_BRANCHES, c % N_ARM_BRANCHES


@dataclass(frozen=True)
class BranchSet:
    """All branch combinations of a batch of frame-2 poses.

    Attributes:
        pose: the layer-1 variables (dx, dy, dz, alpha, beta, gamma), shape (N, 6) [m, m, m, rad, rad, rad].
        q: target configurations (arm 1 J1-J6, arm 2 J1-J6), shape (N, 64, 12) [rad]; NaN where invalid.
        valid: a solution exists for both arms and lies within the case's joint ranges, shape (N, 64).
    """

    pose: NDArray[np.float64]
    q: NDArray[np.float64]
    valid: NDArray[np.bool_]


def solve_branches(case, pose: ArrayLike) -> BranchSet:  # noqa: ANN001 - Case (avoid an import cycle)
    """All 64 branch combinations of each pose (Eqs. 2, 3 and the analytic IK of Section 2).

    Args:
        case: the :class:`taccs.case.Case` (its robot, target frame 3 and joint ranges).
        pose: layer-1 variables, shape (N, 6) or (6,) [m, m, m, rad, rad, rad].

    Returns:
        :class:`BranchSet` with ``q`` (N, 64, 12) and ``valid`` (N, 64). ``valid`` also requires every joint
        within ``case.joint_lower`` / ``case.joint_upper`` (the IK returns angles wrapped to (-pi, pi], so for
        joint ranges wider than 2 pi the other representatives q +- 2 pi are not considered).
    """
    x = np.atleast_2d(np.asarray(pose, dtype=float))
    T_2_in_1 = frame2_pose(x)
    q, valid = case.robot.ik_batch(T_2_in_1, case.target)
    q = np.asarray(q, dtype=float).reshape(x.shape[0], N_COMBOS, 12)
    valid = np.asarray(valid, dtype=bool).reshape(x.shape[0], N_COMBOS).copy()
    with np.errstate(invalid="ignore"):
        valid &= np.all((q >= case.joint_lower) & (q <= case.joint_upper), axis=-1)
    valid &= np.all(np.isfinite(q), axis=-1)
    return BranchSet(pose=x, q=q, valid=valid)


def arm1_known_bad(
    shape: tuple[int, int], rows: NDArray[np.intp], combos: NDArray[np.intp], fails: NDArray[np.bool_]
) -> NDArray[np.bool_]:
    """(N, 64) mask of every combination sharing the arm-1 slot of the checked pairs whose failure is arm 1's.

    Args:
        shape: (N, 64) of the swarm's combinations.
        rows, combos: the checked (particle, combination) pairs, shape (k,).
        fails: (k,) the failure is due to arm 1 alone (``motion_clear_detail`` / ``target_clearance_detail``).
    """
    known = np.zeros(shape, dtype=bool)
    r, c = rows[fails], combos[fails] // N_ARM_BRANCHES
    known[r[:, None], c[:, None] * N_ARM_BRANCHES + np.arange(N_ARM_BRANCHES)] = True
    return known


def first_feasible(
    values: ArrayLike,
    cheap_ok: ArrayLike,
    expensive: ExpensiveCheck | None = None,
    limit: ArrayLike | None = None,
    excluded: ArrayLike | None = None,
    group: ArrayLike | None = None,
) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
    """Per row, the column of least value among those that pass every check (see the module docstring).

    Args:
        values: objective of each (particle, combination), shape (N, C); NaN / inf count as infeasible.
        cheap_ok: the cheap constraints, shape (N, C) bool.
        expensive: batched check of (particle, combination) pairs, called once per round with the next
            candidates of every unresolved particle; None means no expensive constraint. It may return
            ``(passes, known_bad)``, ``known_bad`` (N, C): pairs shown to fail without a check of their own.
        limit: optional per-row bound, shape (N,): columns with ``value >= limit`` are never checked and
            never chosen (they could not improve a personal best).
        excluded: optional (N, C) bool of pairs to treat as infeasible (e.g. rejected by certification).
        group: optional (C,) or (N, C) int: columns of one group often fail together (e.g. the 8
            combinations sharing an arm-1 IK solution, which ``known_bad`` then rules out), so a round
            checks at most one column per group and row (its least-valued untried one). The choice is the
            same; fewer checks are wasted.

    Returns:
        ``choice``: chosen column per row, shape (N,), -1 where none qualifies; ``best``: its value (inf
        where none).
    """
    v = np.asarray(values, dtype=float)
    ok = np.asarray(cheap_ok, dtype=bool) & np.isfinite(v)
    if excluded is not None:
        ok &= ~np.asarray(excluded, dtype=bool)
    if limit is not None:
        ok &= v < np.asarray(limit, dtype=float)[:, None]
    n, n_col = v.shape
    choice = np.full(n, -1, dtype=np.intp)
    rows = np.arange(n)
    if expensive is None:
        key = np.where(ok, v, np.inf)
        has = ok.any(axis=1)
        choice[has] = np.argmin(key[has], axis=1)
    else:
        grp = None if group is None else np.broadcast_to(np.asarray(group, dtype=np.intp), v.shape)
        avail = ok.copy()
        passed = np.zeros_like(ok)
        pending = avail.any(axis=1)
        width = FIRST_ROUND_WIDTH
        while True:
            # Resolve the rows whose least-valued passing column is below every untried one (or that have
            # nothing left to try): that column is the feasible minimiser.
            best_pass = np.where(passed, v, np.inf).min(axis=1)
            low_avail = np.where(avail, v, np.inf).min(axis=1)
            done = pending & (best_pass <= low_avail)
            if np.any(done):
                d = rows[done]
                has = np.isfinite(best_pass[d])
                choice[d[has]] = np.argmin(np.where(passed[d[has]], v[d[has]], np.inf), axis=1)
                pending &= ~done
            if not np.any(pending):
                break
            r = rows[pending]
            # Round: the `width` least-valued untried candidates (below the row's best passing value) of
            # every unresolved particle in one batched call. The width doubles per round, so a particle
            # whose best combinations fail costs few calls; most (resolved by their first) cost one.
            sub = np.where(avail[r] & (v[r] < best_pass[r, None]), v[r], np.inf)
            if grp is not None:
                # Only the least-valued untried column of each group.
                # Columns by value, then stably by group: the first of each group run is its least-valued.
                order = np.argsort(sub, axis=1, kind="stable")
                by_group = np.argsort(np.take_along_axis(grp[r], order, axis=1), axis=1, kind="stable")
                cols = np.take_along_axis(order, by_group, axis=1)
                g_run = np.take_along_axis(grp[r], cols, axis=1)
                head = np.ones_like(g_run, dtype=bool)
                head[:, 1:] = g_run[:, 1:] != g_run[:, :-1]
                first_of_group = np.zeros_like(head)
                np.put_along_axis(first_of_group, cols, head, axis=1)
                sub = np.where(first_of_group, sub, np.inf)
            w = min(width, n_col)
            part = (
                np.argpartition(sub, w - 1, axis=1)[:, :w]
                if w < n_col
                else np.tile(np.arange(n_col), (r.size, 1))
            )
            vals = np.take_along_axis(sub, part, axis=1)
            take = np.isfinite(vals)
            rr = np.repeat(r, part.shape[1])[take.ravel()]
            cc = part.ravel()[take.ravel()]
            out = expensive(rr, cc)
            known_bad = None
            if isinstance(out, tuple):
                out, known_bad = out
            ok_rc = np.asarray(out, dtype=bool)
            if ok_rc.shape != rr.shape:
                raise ValueError(
                    f"first_feasible: expensive check returned shape {ok_rc.shape}, not {rr.shape}"
                )
            avail[rr, cc] = False
            passed[rr[ok_rc], cc[ok_rc]] = True
            if known_bad is not None:
                avail &= ~np.asarray(known_bad, dtype=bool)
            width *= ROUND_GROWTH
    best = np.where(choice >= 0, v[rows, np.maximum(choice, 0)], np.inf)
    return choice, best


def row_check(expensive: ExpensiveCheck, i: int) -> ExpensiveCheck:
    """The expensive check of particle ``i`` alone, for :func:`first_feasible` on the single row ``i``.

    Rows passed in (all 0) are mapped to ``i``; a ``known_bad`` (N, C) answer is cut down to row ``i``.
    """

    def check(r: NDArray[np.intp], c: NDArray[np.intp]):  # noqa: ANN202
        out = expensive(np.full_like(r, i), c)
        if isinstance(out, tuple):
            passed, known_bad = out
            return passed, np.asarray(known_bad)[i : i + 1]
        return out

    return check


class SwarmTracker:
    """Mirror of the PSO's personal and global bests, for pruning and progress reports.

    :func:`taccs.planning.pso.pso_minimize` calls the objective with the whole swarm, row i being particle i,
    and updates particle i's personal best exactly when it is feasible and better than it. Applying the same
    rule here (:meth:`update`) keeps ``personal_best`` equal to the PSO's, so the objective can skip work that
    cannot change the PSO's state (:func:`first_feasible`'s ``limit``) and report progress per iteration.

    Attributes:
        layer: name of the PSO loop (for progress).
        personal_best: shape (N_p,).
        global_best: least personal best so far.
        iteration: completed swarm evaluations (progress reports add ``iteration_offset``, e.g. the iterations
            of earlier runs of the same layer).
    """

    def __init__(
        self,
        n_particles: int,
        layer: str,
        progress: Callable[[str, int, float], None] | None = None,
        iteration_offset: int = 0,
    ) -> None:
        self.layer = layer
        self.personal_best = np.full(int(n_particles), np.inf)
        self.global_best = np.inf
        self.iteration = 0
        self._offset = int(iteration_offset)
        self._progress = progress

    def update(self, values: NDArray[np.float64], feasible: NDArray[np.bool_]) -> None:
        """Apply the PSO's personal-best rule to one swarm evaluation, then report progress."""
        better = feasible & (values < self.personal_best)
        self.personal_best[better] = values[better]
        self.global_best = min(self.global_best, float(self.personal_best.min()))
        self.iteration += 1
        if self._progress is not None:
            self._progress(self.layer, self._offset + self.iteration, self.global_best)


def screen_global_best(
    choice: NDArray[np.intp],
    best: NDArray[np.float64],
    global_best: float,
    budget: int,
    check: Callable[[int, int], tuple[bool, NDArray[np.intp]]],
    values: NDArray[np.float64],
    cheap: NDArray[np.bool_],
    expensive: ExpensiveCheck,
    limit: NDArray[np.float64] | None,
) -> int:
    """Check, least value first, the particles whose chosen combination would become the new global best.

    Shared by both planners (single: the motion certification; bi-layer: the gate along the motion): for the
    best candidate ``i``, ``check(i, choice[i])`` returns whether it passes and which combination columns it
    rules out; a failed particle falls back to its next feasible combination (:func:`first_feasible` with the
    ruled-out columns excluded). After ``budget`` checks the remaining would-be global bests count as
    infeasible this iteration (they keep flying; nothing unchecked becomes the global best). ``choice`` and
    ``best`` (each (N_p,)) are updated in place.

    Returns:
        The number of checks that passed (0 or 1).
    """
    excluded = np.zeros_like(cheap)
    n_checks = 0
    while True:
        cand = np.flatnonzero((choice >= 0) & (best < global_best))
        if cand.size == 0:
            return 0
        i = int(cand[np.argmin(best[cand])])
        if n_checks >= budget:
            choice[cand], best[cand] = -1, np.inf
            return 0
        n_checks += 1
        ok, ruled_out = check(i, int(choice[i]))
        if ok:
            return 1
        excluded[i, ruled_out] = True
        ci, bi = first_feasible(
            values[i : i + 1],
            cheap[i : i + 1],
            row_check(expensive, i),
            limit=None if limit is None else limit[i : i + 1],
            excluded=excluded[i : i + 1],
            group=ARM1_GROUP,
        )
        choice[i], best[i] = ci[0], bi[0]
