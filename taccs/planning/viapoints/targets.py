"""Targets of the via-point search: reachable, clear at the target and the hand-over, best lower bound first.

A target (frame-2 pose and IK branch pair, i.e. 12 joint angles) is usable when the target configuration and
the hand-over configuration (arm 1 at its target, arm 2 still at its start) are clear for the planning model
(:mod:`taccs.planning.viapoints.checks`: the envelope's certified lower bound and the self distance). Only
those two configurations are asked, not a straight motion between them. Targets are ordered by the F of
their straight two-phase path under the rest-to-rest timing, a lower bound of the F of any motion through
via-points to the same target (a path through via-points is never shorter in any joint, and a longer stroke
is never faster).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from taccs.description.joints import ARM2
from taccs.planning.branches import N_ARM_BRANCHES, branch_table, combo_values, sample_poses
from taccs.planning.viapoints.timing import path_f, phase_vertices
from taccs.planning.workspace import Workspace
from taccs.settings import PlannerConfig

__all__ = ["TargetScreen", "screen_targets"]


@dataclass(frozen=True)
class TargetScreen:
    """What the target screen found.

    Attributes:
        targets: the chosen targets, shape (k, 12) [rad], in increasing ``lower_bounds``.
        lower_bounds: their straight-path F under the rest-to-rest timing, shape (k,) [s + rad].
        poses, reachable, clear: frame-2 poses sampled, targets (pose x branch pair) reachable within the
            limits, and those clear at the target and hand-over (the self distance checked only for the
            candidates considered, so an upper bound).
    """

    targets: NDArray[np.float64]
    lower_bounds: NDArray[np.float64]
    poses: int
    reachable: int
    clear: int


def screen_targets(ws: Workspace, config: PlannerConfig, rng: np.random.Generator) -> TargetScreen:
    """Screen ``config.viapoints.target_samples`` frame-2 poses and choose the best ``targets`` targets.

    One target per branch pair first (their paths differ most), then the next best; at most
    ``targets + spare_targets`` of them (the spares replace targets whose searches fail).
    """
    from taccs.planning.viapoints.checks import clear_configs

    p, vs = ws.problem, config.viapoints
    poses = sample_poses(p.bounds, vs.target_samples, rng)
    table = branch_table(ws, poses)
    values = combo_values(ws, table, config.objective).reshape(len(poses), -1)
    rows, cols = np.nonzero(np.isfinite(values))
    n_reach = int(rows.size)
    empty = TargetScreen(np.zeros((0, 12)), np.zeros(0), len(poses), n_reach, 0)
    if rows.size == 0:
        return empty
    q = table.targets(rows, cols // N_ARM_BRANCHES, cols % N_ARM_BRANCHES)
    # The envelope first (batched, cheap), for the target and the hand-over; Coal's self distance only for
    # the candidates about to be chosen.
    keep = clear_configs(ws, config, q, self_distance=False)
    rows, cols, q = rows[keep], cols[keep], q[keep]
    if len(q):
        mid = q.copy()
        mid[:, ARM2] = p.q_start[ARM2]
        keep = clear_configs(ws, config, mid, self_distance=False)
        rows, cols, q = rows[keep], cols[keep], q[keep]
    if not len(q):
        return empty
    lb = np.array([path_f(phase_vertices(p.q_start, qt), p.v_max, p.a_max) for qt in q])
    order = np.argsort(lb, kind="stable")
    n_max = vs.targets + vs.spare_targets
    self_ok: dict[int, bool] = {}

    def usable(k: int) -> bool:
        if k not in self_ok:
            mid = phase_vertices(p.q_start, q[k])[1]
            self_ok[k] = bool(clear_configs(ws, config, np.stack([q[k], mid]))[:].all())
        return self_ok[k]

    chosen: list[int] = []
    used: set[int] = set()
    for k in order:  # one per branch pair first: their paths differ most
        if len(chosen) >= n_max:
            break
        if int(cols[k]) not in used and usable(int(k)):
            used.add(int(cols[k]))
            chosen.append(int(k))
    for k in order:
        if len(chosen) >= n_max:
            break
        if int(k) not in chosen and usable(int(k)):
            chosen.append(int(k))
    chosen.sort(key=lambda k: lb[k])
    idx = np.array(chosen, dtype=int)
    n_clear = int(len(q)) - sum(not v for v in self_ok.values())
    return TargetScreen(q[idx], lb[idx], len(poses), n_reach, n_clear)
