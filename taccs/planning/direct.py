"""The default planner: the minimum of Eq. 8 by a branch-aware screen and joint-space refinements.

The problem's structure makes a swarm unnecessary. With the times in closed form
(:func:`taccs.planning.timing.best_times`) Eq. 8 is a function of the target configuration alone, i.e. of the
six frame-2 variables and one of the 64 IK branch pairs. So:

1. **Screen** (:func:`taccs.planning.screening.screen_starts`): a few thousand frame-2 poses spread over the
   bounds box and its faces, all their branch pairs at once (IK, ranges, objective, T_max), the clearance
   along the two straight motions at a few samples, checked candidate by candidate in increasing objective
   order. The best clear targets of the first branch pairs to have one are the starts.
2. **Refine** (:func:`taccs.planning.refine.refine_target`): from each start, SLSQP in joint space with the FK
   equality, the frame-2 box, the limits and exact clearance constraints; smooth where pose-space search
   stalls (the box faces and arm-1 J5 = 0).
3. **Certify** (:func:`taccs.planning.certification.certify_motion`) in increasing objective order; the first
   certified one is the best. A refinement whose motion fails the certificate between samples is refined
   again with the failing sample imposed.
4. **Rescreen**: where the clearance costs something, steps 1-3 run once more from a fresh, wider screen
   (``SearchSettings.rescreen_samples`` poses) and the better target is kept. Obstacles leave the
   optimum in a thin part of the feasible set, and which basin the refinements end in depends on the starts.
5. **Sweep** (:func:`taccs.planning.basins.pair_sweep`): if the clearance still costs something, clear
   targets of the certified target's own branch pairs, spread over the box, are refined too
   (``SearchSettings.sweep_starts``): the pair's other pieces of the feasible set are often reached only from
   starts well above its lowest ones.
6. **Hops** from the best target found (:func:`taccs.planning.basins.hopped`). Steps 4-6 are
   :func:`taccs.planning.basins.search_targets`, the search of all three methods' refinements; steps 2-3 are
   :func:`taccs.planning.certified.certified_best`.
7. **Tighten**: where the clearance constraint is active at the result, it is refined once more asking for a
   tenth of the search's clearance margin (:func:`taccs.planning.certified.tightened`,
   ``SearchSettings.tighten``) and certified again.

This is the bi-layer idea with layer 1 minimising Eq. 8 itself (not Eq. 11) and layer 2 in closed form, which
is why it is named ``"direct"``. Its randomness is the scrambling of the screen's Sobol points, which of them
move to the box faces, the hops' perturbations and the sweep's screen.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from taccs.errors import PlanningError
from taccs.planning.basins import search_targets
from taccs.planning.certified import Found, tightened
from taccs.planning.finalize import Solution
from taccs.planning.screening import Screen, screen_starts
from taccs.planning.target_value import branch_of
from taccs.planning.workspace import Workspace
from taccs.settings import PlannerConfig

__all__ = ["eq8_search", "plan_direct"]

Progress = Callable[[str, int, float], None]


def eq8_search(
    ws: Workspace,
    config: PlannerConfig,
    rng: np.random.Generator,
    progress: Progress | None = None,
    stages: tuple[str, str] = ("screen", "refine"),
) -> tuple[Screen, Found | None, list[Screen]]:
    """Steps 1-6 (module docstring) with ``config.search``: the screen, the best certified target of Eq. 8
    (None if the screen found no start or nothing was certified) and the further screens searched.
    ``stages``: the progress names of the screen and of the search."""
    screen = screen_starts(ws, config.objective, config.search, rng)
    if progress is not None:
        progress(stages[0], 1, min((s.value for s in screen.starts), default=float("inf")))
    if not screen.starts:
        return screen, None, []
    best, screens = search_targets(ws, config, screen.starts, rng, progress=progress, stage=stages[1])
    return screen, best, screens


def plan_direct(
    ws: Workspace, config: PlannerConfig, rng: np.random.Generator, progress: Progress | None = None
) -> Solution:
    """Minimise Eq. 8 over every constraint (module docstring).

    Raises:
        PlanningError: no target passed the screen (``"clearance"``: every straight motion of the sampled
            targets collides) or none of the refined targets could be certified.
    """
    screen, best, screens = eq8_search(ws, config, rng, progress)
    starts = screen.starts
    if not starts:
        raise screen.failure(ws.problem.name, ws.problem.clearance_threshold)
    if best is None:
        raise PlanningError(
            f"{ws.problem.name}: none of the {len(starts)} screened targets could be certified "
            "collision-free along its straight motions (motions through via-points may exist: "
            "method 'viapoints')",
            constraint="clearance",
        )
    n_poses, n_starts = screen.n_poses, len(starts)
    for again in screens:
        n_poses, n_starts = n_poses + again.n_poses, n_starts + len(again.starts)
    r, cert = tightened(ws, config, best.target, best.certificate, "eq8")
    return Solution(
        q_target=r.q,
        times=r.times,
        objective=r.value,
        certificate=cert,
        branch=branch_of(ws, r.q),
        objectives={
            "screen": {"best": starts[0].value},
            # "searched": before the tightening (step 7), the same value where it changed nothing.
            "refined": {"value": r.value, "searched": best.target.value},
            # Without the clearance constraints: how much the obstacles cost (the via-point method's cue).
            "kinematic": {"value": best.kinematic},
        },
        iterations={"refinements": n_starts, "screens": 1 + len(screens)},
        stats={"poses": n_poses, "starts": n_starts},
    )
