"""Public planning API: ``taccs.plan(case, method=..., seed=...)``.

``method`` names one of :data:`METHODS`:

* ``"direct"`` (the default): the minimum of Eq. 8 (Table 4's F with the default weights) by a branch-aware
  screen, joint-space refinements and certification (:mod:`taccs.planning.direct`);
* ``"bilayer"``: Algorithm A2, Eq. 14 (layer 1 minimises Eq. 11, layer 2 the times;
:mod:`~taccs.planning.bilayer`);
* ``"single"``: Algorithm A1, Eq. 10 (one PSO over the pose and both times; :mod:`~taccs.planning.single`);
* ``"viapoints"``: each arm's motion through via-points (OMPL in joint space, Ruckig timing) when no straight
  motion is free or one through via-points is better (:mod:`~taccs.planning.viapoints`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from taccs.planning.bilayer import plan_bilayer
from taccs.planning.direct import plan_direct
from taccs.planning.finalize import finalize
from taccs.planning.prechecks import run_prechecks
from taccs.planning.result import Plan, load_plan
from taccs.planning.single import plan_single
from taccs.planning.viapoints import plan_viapoints
from taccs.planning.workspace import Workspace
from taccs.settings import DEFAULT_METHOD, METHOD_NAMES, PlannerConfig

__all__ = ["DEFAULT_METHOD", "METHODS", "Plan", "PlannerConfig", "load_plan", "plan", "plan_problem"]

#: Planner methods by name (:data:`taccs.settings.METHOD_NAMES`).
METHODS = dict(zip(METHOD_NAMES, (plan_direct, plan_bilayer, plan_single, plan_viapoints), strict=True))

Progress = Callable[[str, int, float], None]


def _check_seed(seed: Any) -> None:
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0):
        raise ValueError(f"seed must be a non-negative integer or None, got {seed!r}")


def plan_problem(
    workspace: Workspace,
    config: PlannerConfig,
    method: str = DEFAULT_METHOD,
    seed: int | None = None,
    progress: Progress | None = None,
    case_path: str | Path | None = None,
) -> Plan:
    """Plan on an explicit workspace (problem, robot, collision models) with an explicit configuration.

    Args:
        workspace: :meth:`Workspace.build(problem, robot) <taccs.planning.workspace.Workspace.build>`.
        config: the planner configuration.
        method: a name of :data:`METHODS`.
        seed: seed of every random choice (None: fresh entropy).
        progress: optional ``progress(stage, iteration, best_value)`` callback.
        case_path: the case file, recorded in the plan.

    Returns:
        A :class:`Plan` meeting every constraint, certified collision-free over the whole motion.

    Raises:
        ValueError: an unknown method or a bad seed.
        PlanningError: no motion meets the constraints (``.constraint`` names the one that failed).
    """
    if method not in METHODS:
        raise ValueError(f"unknown planning method {method!r}; known: {', '.join(METHODS)}")
    _check_seed(seed)
    t0 = time.perf_counter()
    # Impossible tasks fail here, in milliseconds, with the reason (taccs.planning.prechecks).
    run_prechecks(workspace.problem, workspace.robot, workspace.reference)
    rng = np.random.default_rng(seed)
    # BLAS threads spin on the small matrix products of the searches and cost more than they give.
    with threadpool_limits(limits=1, user_api="blas"):
        solution = METHODS[method](workspace, config, rng, progress)
        return finalize(
            workspace, solution, method=method, seed=seed, config=config, t0=t0, case_path=case_path
        )


def plan(
    case: Any,
    method: str = DEFAULT_METHOD,
    seed: int | None = None,
    progress: Progress | None = None,
    config: PlannerConfig | None = None,
) -> Plan:
    """Plan a collision-free, time- and energy-minimal TACCS motion from the case's start to its target.

    Args:
        case: a :class:`taccs.case.Case` (from :func:`taccs.load_case`) or the path of a case file.
        method: ``"direct"`` (default: the minimum of Eq. 8), ``"bilayer"`` (Algorithm A2) or ``"single"``
            (Algorithm A1).
        seed: seed of every random choice (None: fresh entropy, not reproducible).
        progress: optional callback ``progress(stage, iteration, best_value)``.
        config: planner configuration; the case's (its PSO layers and objective, defaults for the rest) if
        None.

    Returns:
        A :class:`Plan` meeting every constraint, with a clearance certified over the whole motion and
        re-checked with Coal's exact distances.

    Raises:
        ValueError: an unknown method; CaseFileError for a bad case file.
        PlanningError: no motion meets the constraints (``.constraint`` names the one that failed), or a
            pre-check refused the task before the search (:mod:`taccs.planning.prechecks`).
    """
    if method not in METHODS:
        raise ValueError(f"unknown planning method {method!r}; known: {', '.join(METHODS)}")
    _check_seed(seed)
    if isinstance(case, str | Path):
        from taccs.case import load_case

        case = load_case(case)
    if getattr(case, "robot", None) is None:
        raise ValueError(f"case {getattr(case, 'name', case)!r} has no robot loaded (load_robot=False?)")
    ws = Workspace.build(
        case.problem, case.robot, clearance=case.clearance_model, reference=case.reference_model
    )
    return plan_problem(
        ws, config or case.planner_config, method, seed, progress, case_path=getattr(case, "path", None)
    )
