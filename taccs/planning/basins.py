"""Widening the search to other basins where the clearance costs something: every method's search.

Where obstacles decide the optimum, which basin the refinements of
:func:`taccs.planning.certified.certified_best` end in depends on their starts. From its target the search
goes on with fresh, wider screens while their rounds disagree (:func:`rescreened`), clear targets of the
target's own IK branch pairs spread over the box (:func:`pair_sweep`) and perturbation restarts
(:func:`hopped`); :func:`search_targets` is the whole search, as the default method and the paper methods'
refinements run it.
"""

from __future__ import annotations

import dataclasses
import itertools
import logging
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from taccs.description.joints import ARM1, ARM2
from taccs.kinematics.pose import frame2_params
from taccs.planning.branches import branch_table
from taccs.planning.certification import MotionCertificate
from taccs.planning.certified import PUSH_DEPTH, Found, certified_best, certify_or_repair
from taccs.planning.clearance_rows import motion_clearance
from taccs.planning.refine import refine_target
from taccs.planning.screening import Screen, Start, pair_starts, screen_starts
from taccs.planning.target_value import Refined, branch_of
from taccs.planning.workspace import Workspace
from taccs.settings import PlannerConfig

__all__ = ["certified_below", "hopped", "near_pairs", "pair_sweep", "rescreened", "search_targets"]

logger = logging.getLogger(__name__)

Progress = Callable[[str, int, float], None]

#: Perturbation of a hop: this fraction of the box for the frame-2 position, this many rad for its angles.
_HOP_POSITION = 0.05
_HOP_ANGLE = 0.15
#: Hops stop after ``SearchSettings.hops`` in a row that did not improve, or after this many times that.
_HOP_CAP = 4
#: An IK branch slot whose solution at a target's frame-2 pose is within this of the target's joints (largest
#: joint) counts as the target's own: two slots meet at a singularity (arm 2's elbow at J3 = 0) [rad].
_NEAR_SLOT = 0.1
#: Rounds of the sweep of the certified target's branch pairs at most, and the rounds in a row that gain
#: less than ``SearchSettings.agree`` that end it. On scene C a first round may end on another piece above
#: the optimum's (seed 17 at 11.03), and 8 starts miss the optimum's piece about once in ten (seed 22: the
#: first round gained nothing at 10.98, the second reached 10.5977).
_SWEEP_ROUNDS = 4
_SWEEP_MISSES = 2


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
        if motion_clearance(ws, q0, config.refine, config.search.margin) < p.clearance_threshold - PUSH_DEPTH:
            continue
        lower = certified_below(ws, config, q0, best.value, kind)
        if lower is not None:
            logger.debug("hop %d: %.6f -> %.6f", hop, best.value, lower[0].value)
            best, cert = lower
            misses = 0
    return best, cert


def certified_below(
    ws: Workspace, config: PlannerConfig, q0: NDArray[np.float64], value: float, kind: str
) -> tuple[Refined, MotionCertificate] | None:
    """The refinement from target q0 (kinematic first, its optimum the hint of the constrained one) and its
    certificate, if it is certified below ``value``; else None (a hop's or a sweep start's step, and the
    bi-layer's start at the Eq. 8 optimum)."""
    free = refine_target(ws, q0, config.objective, config.refine, kind=kind, clearance=False)
    r = refine_target(
        ws,
        q0,
        config.objective,
        config.refine,
        kind=kind,
        margin=config.search.margin,
        hint=free.q,
        bound=value,
    )
    if not (r.ok and r.value < value - 1e-12):
        return None
    c, r = certify_or_repair(ws, config, r, kind)
    return (r, c) if c.ok and r.value < value else None


def rescreened(
    ws: Workspace,
    config: PlannerConfig,
    found: Found,
    rng: np.random.Generator,
    *,
    kind: str = "eq8",
    progress: Progress | None = None,
) -> tuple[Found, list[Screen]]:
    """``found``, or the best of it and what :func:`taccs.planning.certified.certified_best` finds from
    fresh, wider screens (``config.search.rescreen_samples`` poses each) when the clearance costs something
    at ``found`` (it is above the least kinematic optimum seen); returns that and the screens searched (none
    when the clearance costs nothing).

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
        # Bounded by the best so far: a refinement heading above it stops once its steps gain little (on
        # case 1's bi-layer the rescreen's refinements, which end where the first round's did, took 2-3 s).
        other = certified_best(
            ws,
            config,
            again.starts,
            rng,
            kind=kind,
            progress=progress,
            stage="rescreen",
            bound=found.target.value,
        )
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
    """The search of every method's refinement: :func:`taccs.planning.certified.certified_best` from the
    starts, then :func:`rescreened`, :func:`pair_sweep` and :func:`hopped` from the best so far; returns the
    target found (None if nothing was certified) and the further screens searched.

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
        lower = certified_below(ws, config, start.q, best.value, kind)
        if lower is not None:
            logger.debug("sweep (branch %s): %.6f -> %.6f", start.branch, best.value, lower[0].value)
            best, cert = lower
    return best, cert
