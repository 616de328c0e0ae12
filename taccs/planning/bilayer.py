"""Bi-layer optimisation (Eq. 14, Algorithm A2): the frame-2 pose (Eq. 11), then the times (Eqs. 12, 13).

* **Layer 1** (A2 lines 1-28): a PSO over the six frame-2 variables minimising f_b1 (Eq. 11, the norm of the
  12 target angles). A particle stands for the best of its pose's IK branch pairs that has both IKs in the
  joint ranges, fits T_max at the fastest times, and keeps DI >= DI_thred at the target configuration
  (:func:`taccs.planning.branches.best_clear_combos` with
  :func:`~taccs.planning.sampled_clearance.target_clear`).
* **Global judgement** (A2 lines 29-33): the clearance along both motions is certified
  (:func:`taccs.planning.certification.certify_motion`); if it fails, the solution's branch pair near its pose
  is excluded and layer 1 runs again (at most ``PlannerConfig.max_restarts`` times).
  With ``PlannerConfig.seeded_swarm`` (a deviation, on by default) part of the first run's swarm starts at
  the screen's best poses for Eq. 11.
* **Layer 2** (A2 lines 34-50): one 1-D PSO per arm over its time T_Ai in [T_min,Ai, T_max - T_min,other]
  minimising f_b2 (Eq. 12, arm 1) and f_b3 (Eq. 13, arm 2), feasible when the arm's limits hold.

With ``PlannerConfig.polish`` (a deviation from Algorithm A2, on by default) layer 1's personal bests and the
screen's starts for Eq. 11 are refined in joint space under the full motion constraints (the default method's
search, :func:`taccs.planning.basins.search_targets`, with ``PlannerConfig.layer1_search``: wider screens
while their rounds disagree where the clearance costs something, as it does at case 1's Eq. 11 optimum, then
the pair sweep and the hops), the best certified one is the layer-1
result (so the judgement is part of the refinement), and layer 2's times are replaced by the closed-form
optimum (:func:`taccs.planning.timing.best_times`) when it is lower. With
``PlannerConfig.layer1_from_eq8`` (on by default) the default method's Eq. 8 optimum
(:func:`taccs.planning.direct.eq8_search`) is one more start of that refinement, searched once: where
obstacles cut the feasible set into pieces, the Eq. 11 optimum can lie on the Eq. 8 optimum's piece, which
the Eq. 11 search's own starts rarely reach (scene C; the plan's ``objectives["layer1"]["from_eq8"]`` is
the value refined from it where that is the result). The layer-1 result is then tightened where its clearance
constraint is active (:func:`taccs.planning.certified.tightened`; ``objectives["layer1"]["searched"]`` is its
value before). Eq. 11 is not Eq. 8:
the bi-layer method minimises f_b1, so its F is in general above the default method's.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from taccs.description.joints import ARM1, ARM2, ARMS
from taccs.errors import PlanningError
from taccs.planning.basins import certified_below, search_targets
from taccs.planning.branches import N_ARM_BRANCHES, best_clear_combos, branch_table, combo_values
from taccs.planning.certification import certify_target
from taccs.planning.certified import tightened
from taccs.planning.direct import eq8_search
from taccs.planning.finalize import Solution
from taccs.planning.objectives import f_b2, f_b3
from taccs.planning.pso import pso_minimize
from taccs.planning.sampled_clearance import target_clear
from taccs.planning.screening import Start, screen_starts
from taccs.planning.target_value import branch_of, evaluate_target
from taccs.planning.timing import best_times
from taccs.planning.workspace import Workspace
from taccs.settings import PlannerConfig
from taccs.trajectory.motion import fastest_two_arm_times
from taccs.trajectory.quintic import within_limits

__all__ = ["layer1", "layer2", "plan_bilayer"]

Progress = Callable[[str, int, float], None]

#: An excluded layer-1 solution rules out its branch pair within this distance of its pose, in variables
#: scaled to [0, 1] by the bounds.
EXCLUSION_RADIUS = 0.05


def layer1(
    ws: Workspace,
    config: PlannerConfig,
    rng: np.random.Generator,
    excluded: list[tuple[int, NDArray[np.float64]]],
    progress: Progress | None = None,
    initial: NDArray[np.float64] | None = None,
) -> tuple[Start, list[Start], list[float]]:
    """One run of layer 1 (Eq. 11 with DI at the target); returns (global best, personal bests, history).

    ``initial``: frame-2 poses (k, 6) that start the first k particles (the rest start uniformly at random).
    """
    p = ws.problem
    settings = config.pso["layer1"]
    n = settings.n_particles
    lo, span = p.bounds[:, 0], np.maximum(p.bounds[:, 1] - p.bounds[:, 0], 1e-12)
    personal: list[Start | None] = [None] * n
    personal_value = np.full(n, np.inf)
    iteration = [0]

    def objective(x: NDArray[np.float64]) -> tuple:
        table = branch_table(ws, x)
        values = combo_values(ws, table, config.objective, kind="eq11").reshape(len(x), -1)
        for combo, pose in excluded:
            near = np.max(np.abs((x - lo) / span - pose), axis=1) < EXCLUSION_RADIUS
            values[near, combo] = np.inf
        combo, best = best_clear_combos(ws, table, values, lambda q: target_clear(ws, q))
        c = np.maximum(combo, 0)
        q = table.targets(np.arange(len(x)), c // N_ARM_BRANCHES, c % N_ARM_BRANCHES)
        for i in np.flatnonzero((combo >= 0) & (best < personal_value)):
            personal_value[i] = best[i]
            personal[i] = Start(q[i], float(best[i]), (int(c[i]) // 8, int(c[i]) % 8), x[i].copy())
        iteration[0] += 1
        if progress is not None:
            progress("layer1", iteration[0], float(np.min(personal_value)))
        return best, combo >= 0, {"q": q, "combo": combo}

    res = pso_minimize(objective, p.bounds, settings, rng=rng, initial=initial)
    c = int(res.info["combo"])
    best = Start(np.asarray(res.info["q"], dtype=float), float(res.f), (c // 8, c % 8), res.x.copy())
    others = sorted((s for s in personal if s is not None), key=lambda s: s.value)
    return best, others, res.history.tolist()


def layer2(
    ws: Workspace,
    config: PlannerConfig,
    q_target: NDArray[np.float64],
    rng: np.random.Generator,
    progress: Progress | None = None,
) -> tuple[NDArray[np.float64], list[list[float]]]:
    """Layer 2: T_A1 by Eq. 12 and T_A2 by Eq. 13, one 1-D PSO each; returns the times and the histories."""
    p = ws.problem
    settings = config.pso["layer2"]
    t_min = fastest_two_arm_times(p.q_start, q_target, p.v_max, p.a_max)
    times, histories = np.zeros(2), []
    for k, (arm, f) in enumerate(zip(ARMS, (f_b2, f_b3), strict=True)):
        qs, qt = p.q_start[arm], q_target[arm]
        if t_min[k] == 0.0:
            histories.append([0.0])
            continue
        hi = max(p.T_max - t_min[1 - k], t_min[k])

        stage, calls, best = f"layer2_arm{k + 1}", [0], [np.inf]

        def objective(
            x: NDArray[np.float64], qs=qs, qt=qt, arm=arm, f=f, stage=stage, calls=calls, best=best
        ):  # noqa: ANN001
            T = x[:, 0]
            ok = within_limits(qs, qt, T, p.v_max[arm], p.a_max[arm])
            values = f(qs, qt, T, config.objective)
            calls[0] += 1
            best[0] = min(best[0], float(np.min(np.where(ok, values, np.inf))))
            if progress is not None:
                progress(stage, calls[0], best[0])
            return values, ok

        res = pso_minimize(objective, [[t_min[k], hi]], settings, rng=rng)
        times[k] = res.x[0]
        histories.append(res.history.tolist())
    return times, histories


def plan_bilayer(
    ws: Workspace, config: PlannerConfig, rng: np.random.Generator, progress: Progress | None = None
) -> Solution:
    """Algorithm A2 (module docstring).

    Raises:
        PlanningError: layer 1 found no feasible pose, or no layer-1 solution passed the global judgement
            within the restarts.
    """
    p = ws.problem
    lo, span = p.bounds[:, 0], np.maximum(p.bounds[:, 1] - p.bounds[:, 0], 1e-12)
    excluded: list[tuple[int, NDArray[np.float64]]] = []
    history: list[float] = []
    chosen, reason = None, ""
    f_pso = np.inf
    screened: list[Start] = []
    if config.polish or config.seeded_swarm > 0:
        screen = screen_starts(ws, config.objective, config.search, rng, kind="eq11")
        if not screen.starts:
            raise screen.failure(p.name, p.clearance_threshold)
        screened = screen.starts
    k = min(len(screened), int(np.ceil(config.seeded_swarm * config.pso["layer1"].n_particles)))
    initial = np.array([s.pose for s in screened[:k]]) if k else None
    # The Eq. 8 optimum, searched once (PlannerConfig.layer1_from_eq8), and what it refines to for Eq. 11.
    eq8_searched, eq8_found = False, None
    layer1_values: dict[str, float] = {}
    layer1_config = config.replace(search=config.layer1_search)
    attempt = 0
    for attempt in range(config.max_restarts + 1):  # noqa: B007 - reported as restarts
        try:
            best, others, h = layer1(ws, config, rng, excluded, progress, initial if attempt == 0 else None)
        except PlanningError as exc:
            if exc.constraint != "feasibility":
                raise
            # No particle was ever feasible: say which constraint leaves nothing (the screen's diagnosis).
            screen = screen_starts(ws, config.objective, config.search, rng, kind="eq11")
            if not screen.starts:
                raise screen.failure(p.name, p.clearance_threshold) from None
            raise
        history += h
        f_pso = best.value
        r = evaluate_target(ws, best.q, config.objective, kind="eq11")
        cert = certify_target(ws, r.q, r.times, config.certification)
        if cert.ok:
            chosen = (r, cert)
        if config.polish:
            starts = sorted([best, *others, *screened], key=lambda s: s.value)
            found, _ = search_targets(
                ws,
                layer1_config,
                starts,
                rng,
                kind="eq11",
                progress=progress,
                stage="layer1_refine",
            )
            if found is not None and (chosen is None or found.target.value < chosen[0].value):
                chosen = found.target, found.certificate
            if config.layer1_from_eq8 and not eq8_searched:
                stages = ("layer1_eq8_screen", "layer1_eq8")
                eq8_searched, eq8_found = True, eq8_search(ws, config, rng, progress, stages)[1]
            if eq8_found is not None:
                bound = np.inf if chosen is None else chosen[0].value
                lower = certified_below(ws, layer1_config, eq8_found.target.q, bound, "eq11")
                if lower is not None:
                    chosen = lower
                    layer1_values["from_eq8"] = lower[0].value
        if chosen is not None:
            break
        reason = cert.reason
        excluded.append((best.branch[0] * 8 + best.branch[1], (best.pose - lo) / span))
    if chosen is None:
        raise PlanningError(
            f"{p.name}, bilayer: no layer-1 solution passed the global judgement in "
            f"{config.max_restarts + 1} runs (last: {reason})",
            constraint="clearance",
        )
    r1, cert = chosen
    if config.polish:
        # "searched": before the tightening, the same value where it changed nothing.
        layer1_values["searched"] = r1.value
        r1, cert = tightened(ws, layer1_config, r1, cert, "eq11")
    times, histories = layer2(ws, config, r1.q, rng, progress)
    objective = lambda t: float(  # noqa: E731
        f_b2(p.q_start[ARM1], r1.q[ARM1], t[0], config.objective)
        + f_b3(p.q_start[ARM2], r1.q[ARM2], t[1], config.objective)
    )
    f_layer2 = objective(times)
    if config.polish:
        t_best, _ = best_times(p.q_start, r1.q, p.v_max, p.a_max, p.T_max, config.objective)
        if objective(t_best) < f_layer2:
            times = t_best
    return Solution(
        q_target=r1.q,
        times=times,
        objective=objective(times),
        certificate=cert,
        branch=branch_of(ws, r1.q),
        objectives={
            "layer1": {"pso": f_pso, "refined": r1.value, **layer1_values},
            "layer2": {"pso": f_layer2, "refined": objective(times)},
        },
        history={"layer1": history, "layer2_arm1": histories[0], "layer2_arm2": histories[1]},
        iterations={
            "layer1": len(history),
            "layer2_arm1": len(histories[0]),
            "layer2_arm2": len(histories[1]),
        },
        restarts=attempt,
    )
