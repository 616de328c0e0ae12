"""Single-layer optimisation (Eq. 10, Algorithm A1): the frame-2 pose and both motion times in one PSO.

Variables (8): the six frame-2 variables of Eq. 2 in the problem's bounds, and T_A1, T_A2 in
[``PlannerConfig.single_t_lower``, T_max]. Objective: f_s of Eq. 8. A particle stands for the best of the up
to 64 IK branch pairs of its pose that meets every constraint of Eq. 10 (the cheap ones for all pairs at once,
the clearance along the motion at the screen's samples in increasing objective order:
:func:`taccs.planning.branches.best_clear_combos`):

* both IKs exist and the target is in the joint ranges D (the path is a straight segment, so the ends
suffice);
* peak velocity 15 |d| / (8 T) <= v_max and peak acceleration 10 |d| / (sqrt 3 T^2) <= a_max (Eq. 9);
* T_A1 + T_A2 <= T_max;
* the clearance along both motions >= DI_thred at the screen's samples.

With ``PlannerConfig.seeded_swarm`` (a deviation, on by default) part of the swarm starts at the screen's best
targets at their optimal times: from uniformly random positions the 8-variable swarm often finds no feasible
point at all (random times mostly break the velocity limits). The PSO's result is then certified over the
whole motion. With ``PlannerConfig.polish`` (a deviation from
Algorithm A1, on by default) the swarm's personal bests and the screen's starts
(:func:`taccs.planning.screening.screen_starts`) are refined in joint space, and the best certified result is
returned if it beats the PSO's (:func:`taccs.planning.basins.search_targets`, the default method's search:
where the clearance costs something, wider screens, the pair sweep and hops): a swarm of 10 particles often
ends in the basin of another IK branch pair than the optimum's. That result is tightened where its clearance
constraint is active (:func:`taccs.planning.certified.tightened`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from taccs.description.joints import ARM1, ARM2
from taccs.errors import PlanningError
from taccs.planning.basins import search_targets
from taccs.planning.branches import N_ARM_BRANCHES, best_clear_combos, branch_table
from taccs.planning.certification import certify_target
from taccs.planning.certified import tightened
from taccs.planning.finalize import Solution
from taccs.planning.pso import pso_minimize
from taccs.planning.sampled_clearance import sampled_clear
from taccs.planning.screening import Start, screen_starts
from taccs.planning.target_value import branch_of, evaluate_target
from taccs.planning.workspace import Workspace
from taccs.settings import PlannerConfig
from taccs.trajectory.quintic import ACCELERATION_PEAK_FACTOR, LIMIT_RTOL, VELOCITY_PEAK_FACTOR

__all__ = ["plan_single"]

Progress = Callable[[str, int, float], None]


def _arm_terms(ws: Workspace, config: PlannerConfig, q: NDArray, arm: slice, T: NDArray) -> tuple:
    """Per pose and slot (N, 8): w1 T + w2 w' E of one arm at its given time, and whether its limits hold."""
    p, o = ws.problem, config.objective
    qq = np.where(np.isnan(q), p.q_start[arm], q)
    d = np.abs(qq - p.q_start[arm])
    Tb = np.broadcast_to(T[:, None], d.shape[:-1])
    energy = o.energy_term()(np.broadcast_to(p.q_start[arm], qq.shape), qq, Tb)
    with np.errstate(divide="ignore", invalid="ignore"):
        ok = np.all(
            (d == 0)
            | (
                (VELOCITY_PEAK_FACTOR * d / Tb[..., None] <= p.v_max[arm] * (1 + LIMIT_RTOL))
                & (ACCELERATION_PEAK_FACTOR * d / Tb[..., None] ** 2 <= p.a_max[arm] * (1 + LIMIT_RTOL))
            ),
            axis=-1,
        )
    return o.w1 * Tb + o.w2 * o.w_prime * energy, ok


def plan_single(
    ws: Workspace, config: PlannerConfig, rng: np.random.Generator, progress: Progress | None = None
) -> Solution:
    """Algorithm A1 (module docstring).

    Raises:
        PlanningError: no particle was ever feasible (``"feasibility"``), or nothing could be certified.
    """
    p = ws.problem
    pso_st = config.pso["single"]
    t_lo = config.single_t_lower
    bounds = np.vstack([p.bounds, [[t_lo, p.T_max], [t_lo, p.T_max]]])
    n = pso_st.n_particles
    personal_value = np.full(n, np.inf)
    personal: list[Start | None] = [None] * n
    iteration = [0]

    def clear(q: NDArray[np.float64]) -> NDArray[np.bool_]:
        return sampled_clear(ws, q, config.search.screen_samples)

    def objective(x: NDArray[np.float64]) -> tuple:
        table = branch_table(ws, x[:, :6])
        c1, ok1 = _arm_terms(ws, config, table.q1, ARM1, x[:, 6])
        c2, ok2 = _arm_terms(ws, config, table.q2, ARM2, x[:, 7])
        fits = (x[:, 6] + x[:, 7] <= p.T_max * (1 + 1e-12))[:, None, None]
        cheap = (table.ok1 & ok1)[:, :, None] & (table.ok2 & ok2)[:, None, :] & fits
        values = np.where(cheap, c1[:, :, None] + c2[:, None, :], np.inf).reshape(len(x), -1)
        combo, best = best_clear_combos(ws, table, values, clear)
        rows = np.arange(len(x))
        c = np.maximum(combo, 0)
        q = table.targets(rows, c // N_ARM_BRANCHES, c % N_ARM_BRANCHES)
        for i in np.flatnonzero((combo >= 0) & (best < personal_value)):
            personal_value[i] = best[i]
            personal[i] = Start(q[i], float(best[i]), (int(c[i]) // 8, int(c[i]) % 8), x[i, :6].copy())
        iteration[0] += 1
        if progress is not None:
            progress("single", iteration[0], float(np.min(personal_value)))
        return best, combo >= 0, {"q": q}

    screen = screen_starts(ws, config.objective, config.search, rng)
    if not screen.starts:
        raise screen.failure(p.name, p.clearance_threshold)
    screened = screen.starts
    initial = None
    if config.seeded_swarm > 0 and screened:
        k = min(len(screened), int(np.ceil(config.seeded_swarm * n)))
        times = [evaluate_target(ws, s.q, config.objective).times for s in screened[:k]]
        initial = np.array(
            [
                np.concatenate([s.pose, np.clip(t, t_lo, p.T_max)])
                for s, t in zip(screened, times, strict=False)
            ]
        )
    res = pso_minimize(objective, bounds, pso_st, rng=rng, initial=initial)
    q_pso = np.asarray(res.info["q"], dtype=float)
    times_pso = res.x[6:8].copy()
    cert_pso = certify_target(ws, q_pso, times_pso, config.certification)
    best = (q_pso, times_pso, float(res.f), cert_pso) if cert_pso.ok else None
    searched: dict[str, float] = {}  # the refined value before the tightening, where the refinement won
    if config.polish:
        starts = sorted([*(s for s in personal if s is not None), *screened], key=lambda s: s.value)
        polish = config.replace(search=config.polish_search)
        found = search_targets(ws, polish, starts, rng, progress=progress, stage="single_refine")[0]
        if found is not None and (best is None or found.target.value < best[2]):
            r, cert = tightened(ws, polish, found.target, found.certificate, "eq8")
            best, searched = (r.q, r.times, r.value, cert), {"searched": found.target.value}
    if best is None:
        # The PSO's own result failed the certificate between samples: its other personal bests, in order.
        for s in sorted((s for s in personal if s is not None), key=lambda s: s.value):
            r = evaluate_target(ws, s.q, config.objective)
            cert = certify_target(ws, r.q, r.times, config.certification)
            if r.ok and cert.ok:
                best = (r.q, r.times, r.value, cert)
                break
    if best is None:
        raise PlanningError(
            f"{p.name}, single: the PSO's targets passed the sampled clearance but none could be certified "
            f"({cert_pso.reason})",
            constraint=cert_pso.constraint or "clearance",
        )
    q, times, value, cert = best
    return Solution(
        q_target=q,
        times=np.asarray(times, dtype=float),
        objective=value,
        certificate=cert,
        branch=branch_of(ws, q),
        objectives={"single": {"pso": float(res.f), "refined": value, **searched}},
        history={"single": res.history.tolist()},
        iterations={"single": int(res.n_iterations)},
    )
