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
5. **Sweep** (:func:`pair_sweep`): if the clearance still costs something, clear targets of the certified
   target's own branch pairs, spread over the box, are refined too (``SearchSettings.sweep_starts``): the
   pair's other pieces of the feasible set are often reached only from starts well above its lowest ones.
6. **Hops** from the best target found (:func:`hopped`). Steps 4-6 are :func:`search_targets`, the search of
   all three methods' refinements.

This is the bi-layer idea with layer 1 minimising Eq. 8 itself (not Eq. 11) and layer 2 in closed form, which
is why it is named ``"direct"``. Its randomness is the scrambling of the screen's Sobol points, which of them
move to the box faces, the hops' perturbations and the sweep's screen.
"""

from __future__ import annotations

import dataclasses
import heapq
import itertools
import logging
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from taccs.description.joints import ARM1, ARM2
from taccs.errors import PlanningError
from taccs.kinematics.pose import frame2_params
from taccs.kinematics.self_motion import self_motion_variants
from taccs.planning.certification import MotionCertificate, certify_target
from taccs.planning.finalize import Solution
from taccs.planning.joint_space import ACCEPT_SAMPLES
from taccs.planning.refine import (
    Refined,
    branch_of,
    check_target,
    close_rows_at,
    evaluate_target,
    motion_clearance,
    objective_value,
    refine_target,
)
from taccs.planning.sampled_clearance import sampled_clear, sampled_distance
from taccs.planning.screening import (
    Screen,
    Start,
    branch_table,
    pair_starts,
    screen_starts,
)
from taccs.planning.workspace import Workspace
from taccs.settings import ObjectiveSettings, PlannerConfig

__all__ = [
    "Found",
    "certified_best",
    "hopped",
    "near_pairs",
    "pair_sweep",
    "plan_direct",
    "rescreened",
    "search_targets",
]

logger = logging.getLogger(__name__)

Progress = Callable[[str, int, float], None]

#: Refinements of one target after a failed certificate (each imposes the failing sample), with the clearance
#: margin scaled by these factors in turn. Where the clearance decides the optimum every millimetre asked
#: costs: on scene C a target refined to 10.547 (failing by 0.4 mm between samples) was repaired to 10.598
#: with a quarter of the margin and to 10.72-10.77 with twice it.
_REPAIR_MARGINS = (0.25, 0.5, 1.0, 2.0)
#: A kinematic optimum colliding by at most this much beyond the threshold is also pushed out of the
#: collision directly [m] (deeper ones take many trust-region steps, each with the rows of every overlapping
#: pair: one from 0.29 m beyond took 20 s and never got clear).
_PUSH_DEPTH = 0.15
#: Trust-region steps of such a push at most (``SearchSettings.pushes`` says how many pushes).
_PUSH_ROUNDS = 8
#: Perturbation of a hop: this fraction of the box for the frame-2 position, this many rad for its angles.
_HOP_POSITION = 0.05
_HOP_ANGLE = 0.15
#: Hops stop after ``SearchSettings.hops`` in a row that did not improve, or after this many times that.
_HOP_CAP = 4
#: A blocked kinematic optimum is pushed from the clearest of its self-motion variants whose objective is
#: within this fraction of its own (the objective is flat along most self-motions, the clearance is not).
_TIE_TOLERANCE = 0.01
#: Path samples per segment at which the variants' clearance is compared (envelope DI).
_TIE_SAMPLES = 17
#: An IK branch slot whose solution at a target's frame-2 pose is within this of the target's joints (largest
#: joint) counts as the target's own: two slots meet at a singularity (arm 2's elbow at J3 = 0) [rad].
_NEAR_SLOT = 0.1
#: Rounds of the sweep of the certified target's branch pairs at most, and the rounds in a row that gain
#: less than ``SearchSettings.agree`` that end it. On scene C a first round may end on another piece above
#: the optimum's (seed 17 at 11.03), and 8 starts miss the optimum's piece about once in ten (seed 22: the
#: first round gained nothing at 10.98, the second reached 10.5977).
_SWEEP_ROUNDS = 4
_SWEEP_MISSES = 2


class Found(NamedTuple):
    """What :func:`certified_best` found: the best certified target, its certificate, the lowest objective
    of the kinematic optima it saw (no clearance constraint: what the clearance cost), whether refinements
    with the clearance constraints were needed (then hops may lead lower: :func:`hopped`), and whether the
    first round of :func:`rescreened` agreed with it (``settled``: no round ended in another basin)."""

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
) -> Found | None:
    """The best certified target reachable from the starts by refinement (or a start itself).

    Every start is first refined on the kinematic problem alone (cheap). Candidates are then taken in
    increasing objective order: a kinematic optimum whose motion keeps the clearance is certified; one that
    does not is refined again with the clearance constraints and goes back into the queue with its new value;
    a start is certified as it is. The first certified candidate is the best of the queue: nothing left has a
    lower value, and a constrained refinement is never better than the kinematic one it comes from.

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
                if n_pushed < config.search.pushes and least >= ws.problem.clearance_threshold - _PUSH_DEPTH:
                    n_pushed += 1
                    # A shallow collision: the blocked optimum itself, pushed out of it. The constrained
                    # optimum is often just beside the kinematic one (an obstacle across its sweep).
                    push = dataclasses.replace(config.refine, rounds=min(config.refine.rounds, _PUSH_ROUNDS))
                    rc = refine_target(ws, q_push, obj, push, kind=kind, margin=margin)
                    count += 1
                    heapq.heappush(queue, (rc.value, count, "constrained", rc, k))
                # Refined with the clearance from starts that lead to it (their constrained optima differ).
                group = [j for j, f in enumerate(free) if f.ok and np.allclose(f.q, r.q, atol=1e-9)]
                for j in _constrained_starts(group, starts, clear)[: config.search.constrained_per_basin]:
                    if n_constrained >= config.search.max_constrained:
                        break
                    n_constrained += 1
                    q0 = starts[j].q
                    rc = refine_target(ws, q0, obj, config.refine, kind=kind, margin=margin, hint=r.q)
                    count += 1
                    heapq.heappush(queue, (rc.value, count, "constrained", rc, j))
                continue
        if any(np.allclose(r.q, q, atol=1e-9) for q in seen):
            continue
        seen.append(r.q)
        # A start's own motion was screened at a few samples only (a bi-layer swarm's, at its target alone):
        # if it fails, its refinements are in the queue; repairing it would be a costly refinement more.
        cert, r = _certify_or_repair(ws, config, r, kind, repair=what != "start")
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


def _hop(
    ws: Workspace,
    config: PlannerConfig,
    best: Refined,
    cert: MotionCertificate,
    kind: str,
    rng: np.random.Generator,
) -> tuple[Refined, MotionCertificate]:
    """Perturbation restarts (basin hopping) from a certified target whose clearance constraints are active.

    Where obstacles decide the optimum, the feasible set has many local minima along its boundary and the
    refinement ends in the one its start leads to. Each hop perturbs the incumbent's frame-2 pose (a few % of
    the box, 0.15 rad), takes the IK branch pair nearest the incumbent, refines with the clearance
    constraints and keeps the result if it is lower and certified. Hopping goes on while it finds better
    targets: it stops after ``SearchSettings.hops`` hops in a row without one.
    """
    p = ws.problem
    span = p.bounds[:, 1] - p.bounds[:, 0]
    scale = np.concatenate([_HOP_POSITION * span[:3], np.full(3, _HOP_ANGLE)])
    misses = 0
    for hop in range(_HOP_CAP * config.search.hops):
        if misses >= config.search.hops:
            break
        misses += 1
        pose = frame2_params(ws.robot.fk(best.q)[0]) + rng.normal(0.0, 1.0, 6) * scale
        table = branch_table(ws, np.clip(pose, p.bounds[:, 0], p.bounds[:, 1])[None])
        i, j = np.nonzero(table.ok1[0][:, None] & table.ok2[0][None, :])
        if i.size == 0:
            continue
        q = table.targets(np.zeros(i.size, dtype=np.intp), i, j)
        q0 = q[np.argmin(np.abs(q - best.q).sum(axis=1))]
        # Restoring from deep in a collision is slow (one hop took 66 s) and rarely leads lower.
        if (
            motion_clearance(ws, q0, config.refine, config.search.margin)
            < p.clearance_threshold - _PUSH_DEPTH
        ):
            continue
        lower = _certified_below(ws, config, q0, best.value, kind)
        if lower is not None:
            logger.debug("hop %d: %.6f -> %.6f", hop, best.value, lower[0].value)
            best, cert = lower
            misses = 0
    return best, cert


def _certified_below(
    ws: Workspace, config: PlannerConfig, q0: NDArray[np.float64], value: float, kind: str
) -> tuple[Refined, MotionCertificate] | None:
    """The refinement from target q0 (kinematic first, its optimum the hint of the constrained one) and its
    certificate, if it is certified below ``value``; else None (a hop's or a sweep start's step)."""
    free = refine_target(ws, q0, config.objective, config.refine, kind=kind, clearance=False)
    r = refine_target(
        ws, q0, config.objective, config.refine, kind=kind, margin=config.search.margin, hint=free.q
    )
    if not (r.ok and r.value < value - 1e-12):
        return None
    c, r = _certify_or_repair(ws, config, r, kind)
    return (r, c) if c.ok and r.value < value else None


def _certify_or_repair(
    ws: Workspace, config: PlannerConfig, r: Refined, kind: str, repair: bool = True
) -> tuple:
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


def rescreened(
    ws: Workspace,
    config: PlannerConfig,
    found: Found,
    rng: np.random.Generator,
    *,
    kind: str = "eq8",
    progress: Progress | None = None,
) -> tuple[Found, list[Screen]]:
    """``found``, or the best of it and what :func:`certified_best` finds from fresh, wider screens
    (``config.search.rescreen_samples`` poses each) when the clearance costs something at ``found`` (it is
    above the least kinematic optimum seen); returns that and the screens searched (none when the clearance
    costs nothing).

    Obstacles leave the optimum in a thin part of the feasible set, which one screen's starts often miss:
    scene C's plans fell into basins 4-42 % above it. A round whose target differs from the best so far by
    more than ``config.search.agree`` is followed by another (at most ``config.search.rescreens``): the
    rounds ended in different basins, so which basin a round ends in is a matter of its starts. A round that
    agrees ends the rescreens; the result is ``settled`` if the first one agreed (no round ended elsewhere).
    """
    st = config.search
    if not st.rescreen_samples or not _clearance_costs(found):
        return found, []
    search = dataclasses.replace(
        st, samples=st.rescreen_samples, max_samples=max(st.rescreen_samples, st.max_samples)
    )
    screens = []
    for round_ in range(st.rescreens):
        again = screen_starts(ws, config.objective, search, rng, kind=kind)
        screens.append(again)
        other = certified_best(ws, config, again.starts, rng, kind=kind, progress=progress, stage="rescreen")
        if other is None:
            continue
        before = found.target.value
        if other.target.value < before:
            found = other._replace(kinematic=min(found.kinematic, other.kinematic))
        if abs(other.target.value - before) <= st.agree * abs(before):
            return found._replace(settled=round_ == 0), screens
    return found, screens


def hopped(
    ws: Workspace, config: PlannerConfig, found: Found, rng: np.random.Generator, *, kind: str = "eq8"
) -> Found:
    """``found`` after perturbation restarts (:func:`_hop`, ``config.search.hops``) where its clearance
    constraints are active: hops explore the boundary of the feasible set, and when the clearance costs
    nothing (the certified value is the lowest kinematic optimum seen) they cannot lead lower."""
    if not (found.constrained and config.search.hops and _clearance_costs(found)) or _settled(config, found):
        return found
    r, cert = _hop(ws, config, found.target, found.certificate, kind, rng)
    return found._replace(target=r, certificate=cert)


def _clearance_costs(found: Found) -> bool:
    return found.target.value > found.kinematic + 1e-9 * abs(found.kinematic)


def _settled(config: PlannerConfig, found: Found) -> bool:
    """Whether the sweep and the hops are skipped: the first rescreen round agreed with ``found``'s first
    round and the search asks for them only where not (``SearchSettings.settled_sweep`` False)."""
    return found.settled and not config.search.settled_sweep


def search_targets(
    ws: Workspace,
    config: PlannerConfig,
    starts: list[Start],
    rng: np.random.Generator,
    *,
    kind: str = "eq8",
    progress: Progress | None = None,
    stage: str = "refine",
) -> tuple[Found | None, list[Screen]]:
    """The search of every method's refinement: :func:`certified_best` from the starts, then
    :func:`rescreened`, :func:`pair_sweep` and :func:`hopped` from the best so far; returns the target
    found (None if nothing was certified) and the further screens searched.

    The hops come once, at the end: from the first round's target they cost as much and were often
    overtaken by the second round (case 1's bi-layer spent 0.8-2 s on them).
    """
    found = certified_best(ws, config, starts, rng, kind=kind, progress=progress, stage=stage)
    if found is None:
        return None, []
    found, screens = rescreened(ws, config, found, rng, kind=kind, progress=progress)
    found = pair_sweep(ws, config, found, rng, kind=kind)
    return hopped(ws, config, found, rng, kind=kind), screens


def near_pairs(ws: Workspace, q: NDArray[np.float64]) -> list[tuple[int, int]]:
    """The IK branch pairs (arm-1 slot, arm-2 slot) whose solutions at target q's frame-2 pose are within
    ``_NEAR_SLOT`` of q, per arm (q's own pair first): more than one where q is near a singularity of an arm,
    where its branches meet (scene C's optimum has arm 2's elbow at J3 = 0, slots 2 and 6)."""
    own = branch_of(ws, q)
    table = branch_table(ws, frame2_params(ws.robot.fk(q)[0])[None])
    slots = []
    for k, (sol, ok, arm) in enumerate(((table.q1, table.ok1, ARM1), (table.q2, table.ok2, ARM2))):
        gap = np.where(ok[0], np.abs(np.where(ok[0][:, None], sol[0], np.inf) - q[arm]).max(axis=1), np.inf)
        near = [int(i) for i in np.flatnonzero(gap <= _NEAR_SLOT) if i != own[k]]
        slots.append([own[k], *near])
    return list(itertools.product(*slots))


def pair_sweep(
    ws: Workspace, config: PlannerConfig, found: Found, rng: np.random.Generator, *, kind: str = "eq8"
) -> Found:
    """``found``, or a better certified target refined from clear targets of its own IK branch pairs
    (:func:`near_pairs`) spread over the box (:func:`taccs.planning.screening.pair_starts`,
    ``SearchSettings.sweep_starts`` of them per round). Rounds (each from a fresh screen, about the best
    target's pairs, away from every pose started from) go on until two in a row gain less than
    ``SearchSettings.agree``, ``_SWEEP_ROUNDS`` at most. Skipped where the clearance costs nothing, and
    where the search is settled and asks for no sweep there (:func:`_settled`).

    Where obstacles decide the optimum, the constrained optima of one branch pair lie on separate pieces of
    the feasible set (scene C: 10.97 and the optimum 10.59 are separated by poses colliding 0.14 m deep), and
    the refinement ends on the piece its start lies on. The screens' starts are the lowest clear targets of
    each pair, which can all lie on the wrong pieces; the pair the certified target has found is worth
    starts from everywhere in the box.
    """
    search = config.search
    if not search.sweep_starts or not _clearance_costs(found) or _settled(config, found):
        return found
    best, cert = found.target, found.certificate
    # Poses already started from, which a later round's starts keep away from (the certified ones too).
    tried = frame2_params(ws.robot.fk(best.q)[0])[None]
    misses = 0
    for _ in range(_SWEEP_ROUNDS):
        pairs = near_pairs(ws, best.q)
        starts = pair_starts(ws, config.objective, search, rng, pairs, tried, search.sweep_starts, kind=kind)
        tried = np.vstack([tried, *(s.pose[None] for s in starts)])
        round_best, round_cert = _sweep_round(ws, config, starts, best, cert, kind)
        gained = best.value - round_best.value > search.agree * abs(best.value)
        misses = 0 if gained else misses + 1
        if round_best is not best:
            best, cert = round_best, round_cert
            tried = np.vstack([tried, frame2_params(ws.robot.fk(best.q)[0])[None]])
        if misses >= _SWEEP_MISSES:
            break
    return found._replace(
        target=best, certificate=cert, constrained=found.constrained or best is not found.target
    )


def _sweep_round(
    ws: Workspace,
    config: PlannerConfig,
    starts: list[Start],
    best: Refined,
    cert: MotionCertificate,
    kind: str,
) -> tuple[Refined, MotionCertificate]:
    """The best certified target refined with the clearance from ``starts`` if it is below ``best``, else
    ``best`` itself (the same object) and ``cert``."""
    for start in starts:
        lower = _certified_below(ws, config, start.q, best.value, kind)
        if lower is not None:
            logger.debug("sweep (branch %s): %.6f -> %.6f", start.branch, best.value, lower[0].value)
            best, cert = lower
    return best, cert


def plan_direct(
    ws: Workspace, config: PlannerConfig, rng: np.random.Generator, progress: Progress | None = None
) -> Solution:
    """Minimise Eq. 8 over every constraint (module docstring).

    Raises:
        PlanningError: no target passed the screen (``"clearance"``: every straight motion of the sampled
            targets collides) or none of the refined targets could be certified.
    """
    screen = screen_starts(ws, config.objective, config.search, rng)
    starts = screen.starts
    if progress is not None:
        progress("screen", 1, min((s.value for s in starts), default=float("inf")))
    if not starts:
        raise screen.failure(ws.problem.name, ws.problem.clearance_threshold)
    best, screens = search_targets(ws, config, starts, rng, progress=progress)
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
    r, cert = best.target, best.certificate
    return Solution(
        q_target=r.q,
        times=r.times,
        objective=r.value,
        certificate=cert,
        branch=branch_of(ws, r.q),
        objectives={
            "screen": {"best": starts[0].value},
            "refined": {"value": r.value},
            # Without the clearance constraints: how much the obstacles cost (the via-point method's cue).
            "kinematic": {"value": best.kinematic},
        },
        iterations={"refinements": n_starts, "screens": 1 + len(screens)},
        stats={"poses": n_poses, "starts": n_starts},
    )
