"""The best certified target reachable from a list of starts: every method's refinement of its starts.

The starts (a screen's, a swarm's personal bests) are refined on the kinematic problem first; kinematic optima
whose motions collide are refined again with the clearance constraints (from the starts that lead to them,
and pushed out of shallow collisions from their clearest self-motion variant), and the candidates are
certified in increasing objective order, a failed certificate repaired with its failing sample imposed
(:func:`certify_or_repair`); a search's result whose clearance constraint is active is refined once more
asking for less margin (:func:`tightened`). The search beyond one set of starts is
:mod:`taccs.planning.basins`.
"""

from __future__ import annotations

import dataclasses
import heapq
import logging
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from taccs.kinematics.self_motion import self_motion_variants
from taccs.planning.certification import MotionCertificate, certify_target
from taccs.planning.clearance_rows import close_rows_at, motion_clearance
from taccs.planning.joint_space import ACCEPT_SAMPLES
from taccs.planning.refine import refine_target
from taccs.planning.sampled_clearance import sampled_clear, sampled_distance
from taccs.planning.screening import Start
from taccs.planning.target_value import Refined, check_target, evaluate_target, objective_value
from taccs.planning.workspace import Workspace
from taccs.settings import ObjectiveSettings, PlannerConfig

__all__ = ["PUSH_DEPTH", "Found", "certified_best", "certify_or_repair", "tightened"]

logger = logging.getLogger(__name__)

Progress = Callable[[str, int, float], None]

#: Refinements of one target after a failed certificate (each imposes the failing sample), with the clearance
#: margin scaled by these factors in turn. Where the clearance decides the optimum every millimetre asked
#: costs: on scene C a target refined to 10.547 (failing by 0.4 mm between samples) was repaired to 10.598
#: with a quarter of the margin and to 10.72-10.77 with twice it.
_REPAIR_MARGINS = (0.25, 0.5, 1.0, 2.0)
#: A kinematic optimum colliding by at most this much beyond the threshold is also pushed out of the
#: collision directly [m] (deeper ones take many trust-region steps, each with the rows of every overlapping
#: pair: one from 0.29 m beyond took 20 s and never got clear). The hops of :mod:`taccs.planning.basins` skip
#: starts deeper than this for the same reason.
PUSH_DEPTH = 0.15
#: Trust-region steps of such a push at most (``SearchSettings.pushes`` says how many pushes).
_PUSH_ROUNDS = 8
#: A blocked kinematic optimum is pushed from the clearest of its self-motion variants whose objective is
#: within this fraction of its own (the objective is flat along most self-motions, the clearance is not).
_TIE_TOLERANCE = 0.01
#: Path samples per segment at which the variants' clearance is compared (envelope DI).
_TIE_SAMPLES = 17


class Found(NamedTuple):
    """What :func:`certified_best` found: the best certified target, its certificate, the lowest objective
    of the kinematic optima it saw (no clearance constraint: what the clearance cost), whether refinements
    with the clearance constraints were needed (then hops may lead lower:
    :func:`taccs.planning.basins.hopped`), and whether the first round of
    :func:`taccs.planning.basins.rescreened` agreed with it (``settled``: no round ended in another basin)."""

    target: Refined
    certificate: MotionCertificate
    kinematic: float
    constrained: bool = False
    settled: bool = False


def certified_best(
    ws: Workspace,
    config: PlannerConfig,
    starts: list[Start],
    rng: np.random.Generator,
    *,
    kind: str = "eq8",
    progress: Progress | None = None,
    stage: str = "refine",
    bound: float = np.inf,
) -> Found | None:
    """The best certified target reachable from the starts by refinement (or a start itself).

    Every start is first refined on the kinematic problem alone (cheap). Candidates are then taken in
    increasing objective order: a kinematic optimum whose motion keeps the clearance is certified; one that
    does not is refined again with the clearance constraints and goes back into the queue with its new value;
    a start is certified as it is. The first certified candidate is the best of the queue: nothing left has a
    lower value, and a constrained refinement is never better than the kinematic one it comes from.

    ``bound``: an incumbent's value (a later round of a search, :func:`taccs.planning.basins.rescreened`):
    the refinements with the clearance constraints stop once they are above it and gain little
    (``refine_target(bound=...)``); what ends above it is still certified, and returned if it is the best.

    Returns:
        The target, its certificate and the least kinematic optimum, or None when nothing was certified.
    """
    obj, margin = config.objective, config.search.margin
    level = ws.problem.clearance_threshold + ACCEPT_SAMPLES * margin
    queue: list[tuple[float, int, str, Refined, int]] = []  # (value, order, what, target, start index)
    free: list[Refined] = []
    for k, start in enumerate(starts):
        free.append(refine_target(ws, start.q, obj, config.refine, kind=kind, margin=margin, clearance=False))
        heapq.heappush(queue, (free[k].value, 2 * k, "free", free[k], k))
        heapq.heappush(queue, (start.value, 2 * k + 1, "start", evaluate_target(ws, start.q, obj, kind), k))
        if progress is not None:
            progress(stage, k + 1, queue[0][0])
    best_free = min((r.value for r in free if r.ok), default=np.inf)
    clear = sampled_clear(ws, np.array([s.q for s in starts]).reshape(-1, 12), config.search.screen_samples)
    seen: list[np.ndarray] = []
    blocked: list[np.ndarray] = []  # kinematic optima whose motions collide
    count = len(queue)
    n_constrained = n_pushed = 0
    while queue:
        _, _, what, r, k = heapq.heappop(queue)
        if not r.ok:
            continue
        if what == "free":
            if any(np.allclose(r.q, q, atol=1e-9) for q in blocked):
                continue  # its constrained refinements are in the queue
            if (least := motion_clearance(ws, r.q, config.refine, margin)) < level:
                blocked.append(r.q)
                q_push = _clearest_variant(ws, obj, r, kind)
                if q_push is not r.q:
                    least = motion_clearance(ws, q_push, config.refine, margin)
                if n_pushed < config.search.pushes and least >= ws.problem.clearance_threshold - PUSH_DEPTH:
                    n_pushed += 1
                    # A shallow collision: the blocked optimum itself, pushed out of it. The constrained
                    # optimum is often just beside the kinematic one (an obstacle across its sweep).
                    push = dataclasses.replace(config.refine, rounds=min(config.refine.rounds, _PUSH_ROUNDS))
                    rc = refine_target(ws, q_push, obj, push, kind=kind, margin=margin, bound=bound)
                    count += 1
                    heapq.heappush(queue, (rc.value, count, "constrained", rc, k))
                # Refined with the clearance from starts that lead to it (their constrained optima differ).
                group = [j for j, f in enumerate(free) if f.ok and np.allclose(f.q, r.q, atol=1e-9)]
                for j in _constrained_starts(group, starts, clear)[: config.search.constrained_per_basin]:
                    if n_constrained >= config.search.max_constrained:
                        break
                    n_constrained += 1
                    q0 = starts[j].q
                    rc = refine_target(
                        ws, q0, obj, config.refine, kind=kind, margin=margin, hint=r.q, bound=bound
                    )
                    count += 1
                    heapq.heappush(queue, (rc.value, count, "constrained", rc, j))
                continue
        if any(np.allclose(r.q, q, atol=1e-9) for q in seen):
            continue
        seen.append(r.q)
        # A start's own motion was screened at a few samples only (a bi-layer swarm's, at its target alone):
        # if it fails, its refinements are in the queue; repairing it would be a costly refinement more.
        cert, r = certify_or_repair(ws, config, r, kind, repair=what != "start")
        if cert.ok:
            logger.debug(
                "certified %.6f (%s, from a start of branch %s, screen value %.6f)",
                r.value,
                what,
                starts[k].branch,
                starts[k].value,
            )
            return Found(r, cert, min(best_free, r.value), n_constrained > 0)
    return None


def _constrained_starts(group: list[int], starts: list[Start], clear: NDArray[np.bool_]) -> list[int]:
    """The order in which the starts ``group`` of one blocked kinematic optimum are refined with the
    clearance: those whose motion is clear at the screen's samples by value, then the others by value.

    A clear start keeps its refinement clear from the first step. A colliding one (a bi-layer swarm's starts
    are clear at their targets only) must first be restored, which mostly fails and is slow: on scene A's
    bi-layer (seed 1) 13 of 14 colliding starts never got clear, at 0.2-2 s each, while 4 of 12 clear ones
    reached the optimum's basin.
    """
    by_value: list[int] = []
    for j in sorted(group, key=lambda j: starts[j].value):
        # The same start twice (a swarm seeded from the screen keeps screened starts as personal bests).
        if not any(np.allclose(starts[j].q, starts[i].q, atol=1e-9) for i in by_value):
            by_value.append(j)
    return [j for j in by_value if clear[j]] + [j for j in by_value if not clear[j]]


def _clearest_variant(ws: Workspace, objective: ObjectiveSettings, r: Refined, kind: str) -> np.ndarray:
    """Of target ``r``'s self-motion variants (:func:`taccs.kinematics.self_motion.self_motion_variants`)
    that meet the kinematic constraints and whose objective is within ``_TIE_TOLERANCE`` of ``r``'s, the one
    whose straight motions stay farthest from the obstacles; ``r.q`` itself (the same object) if that is it.

    The kinematic refinement ends anywhere on a flat self-motion; the clearance decides which point of it
    leads to the best constrained optimum (on scene A, the clearest point of the first blocked optimum is
    pushed to the optimum in one refinement, the point the refinement happened to end at to +10 %).
    """
    p = ws.problem
    variants = self_motion_variants(r.q)
    inside = np.all((variants >= p.joint_lower) & (variants <= p.joint_upper), axis=1)
    inside[0] = True
    variants = variants[inside]
    values = objective_value(ws, variants, objective, kind)[0]
    keep = values <= r.value + _TIE_TOLERANCE * abs(r.value)
    keep[0] = True
    variants = variants[keep]
    if len(variants) == 1:
        return r.q
    cap = p.clearance_threshold + 0.5
    d = sampled_distance(ws, variants, _TIE_SAMPLES, cap)
    for i in np.argsort(-d, kind="stable"):
        if i == 0 or d[i] <= d[0]:
            return r.q
        if not check_target(ws, variants[i]):
            return variants[i]
    return r.q


def certify_or_repair(
    ws: Workspace, config: PlannerConfig, r: Refined, kind: str, repair: bool = True
) -> tuple[MotionCertificate, Refined]:
    """The certificate of target ``r`` and the target it is of: ``r`` itself, or with ``repair``, where the
    certificate fails on the clearance between samples, ``r`` refined again with the failing sample (and its
    neighbours) imposed, the margin scaled by ``_REPAIR_MARGINS`` in turn, until one is certified, fails
    otherwise or its refinement fails (then the last certificate and its target).

    The sample where a certificate failed is where the refinement's samples missed a close pair; a smaller
    margin first keeps the repaired target close to ``r`` where every millimetre of clearance costs.
    """
    cert = certify_target(ws, r.q, r.times, config.certification)
    rows: set[tuple[int, float, int]] = set()
    for factor in _REPAIR_MARGINS if repair else ():
        if cert.ok or cert.constraint != "clearance":
            break
        logger.debug("%.6f not certified (%s): repaired", r.value, cert.reason)
        # Impose the sample where the certificate failed (and its neighbours), for the pairs near it.
        rows |= close_rows_at(ws, r.q, cert.failed_segment, float(cert.failed_sigma), config.refine)
        r2 = refine_target(
            ws,
            r.q,
            config.objective,
            config.refine,
            kind=kind,
            margin=factor * config.search.margin,
            extra_rows=rows,
        )
        if not r2.ok:
            break
        r = r2
        cert = certify_target(ws, r.q, r.times, config.certification)
    return cert, r


def tightened(
    ws: Workspace, config: PlannerConfig, r: Refined, cert: MotionCertificate, kind: str
) -> tuple[Refined, MotionCertificate]:
    """Certified target ``r`` refined once more asking for ``SearchSettings.tighten`` of the margin, with its
    certificate, if that is certified (repaired if need be: :func:`certify_or_repair`) and lower; else ``r``
    and ``cert``. Only where the clearance constraint is active at ``r`` (its motion within twice the margin
    of the threshold at the fine samples): elsewhere the margin costs nothing.

    The searches ask for DI_thred + margin so that a step's motion keeps room for the dips between its
    samples. At the end that room is no longer needed, and where the clearance decides the optimum it costs
    F about 0.3 % per millimetre (scene C). On scene A the tightened target failed its certificate at an
    obstacle's edge, between samples, and its repair was certified.
    """
    st, p = config.search, ws.problem
    if not st.tighten or motion_clearance(ws, r.q, config.refine, 2.0 * st.margin) >= (
        p.clearance_threshold + 2.0 * st.margin
    ):
        return r, cert
    tight = config.replace(search=dataclasses.replace(st, margin=st.tighten * st.margin))
    r2 = refine_target(ws, r.q, config.objective, config.refine, kind=kind, margin=tight.search.margin)
    if not (r2.ok and r2.value < r.value):
        return r, cert
    c2, r2 = certify_or_repair(ws, tight, r2, kind)
    logger.debug("tightened %.6f -> %.6f (certified: %s)", r.value, r2.value, c2.ok)
    return (r2, c2) if c2.ok and r2.value < r.value else (r, cert)
