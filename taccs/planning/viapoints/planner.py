"""The method ``"viapoints"``: the best two-phase motion through via-points, or straight when that is better.

1. **Straight motion first** (``ViaPointSettings.straight``, :func:`_straight`): the default method
   (``"direct"``, on a bounded budget: one screen round, ``straight_hops`` perturbation restarts) plans the
   best straight motion and tells what its clearance cost: its
   Eq. 8 value against the lowest kinematic optimum it saw without clearance constraints
   (``Solution.objectives["kinematic"]``). With ``"auto"`` (default) a straight motion whose clearance costs
   at most ``via_above`` (5 %) is returned at once: a motion through via-points is never better than the
   straight motion to its own target, and no target's straight motion is much better than the kinematic
   optimum, so the search could gain at most about that fraction (cases 1 and 2: the clearance costs
   nothing). Otherwise (no straight motion, or a costly one) the via-points are searched as well and the
   better motion is returned. ``"always"`` searches them in every case, ``"never"`` skips the straight
   motion. The straight motion is timed rest-to-rest like the via-point paths (so they compare under one
   time law); its own (quintic) F is reported beside as ``straight_F``.
2. **Targets** (:mod:`~taccs.planning.viapoints.targets`): the best few targets clear at the target and the
   hand-over, in increasing lower bound of F.
3. **Paths** (:mod:`~taccs.planning.viapoints.arm_path`): for the targets whose lower bound is below the
   incumbent, arm 1 then arm 2 (arm 1 at its target), in rounds of one OMPL run per target and arm
   (:func:`_search_targets`); no run starts after the wall-time cap ``time_budget``. The lowest F is kept:
   best, not first.
4. Each arm's kept path is certified in full, edge by edge
   (:func:`taccs.planning.certification.certify_motion`; the motion's certificate joins the two), and
   :func:`taccs.planning.finalize.finalize` re-checks the motion with Coal at dense samples.

The plan's ``objectives["viapoints"]`` holds ``F`` (the returned motion's), ``straight_F`` (the default
method's quintic F), ``straight_timed_F`` (the same straight motion timed rest-to-rest, the competitor),
``clearance_cost`` (the fraction above), ``via_F`` (the best via-point motion's, when one was found) and
``searched`` (1 when the via-points were searched, else 0).

Failures say which they were: no target reachable and clear (``constraint="target_clearance"``), or targets
clear but no path within the budget (``constraint="no_path"``, with the budget).
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from taccs.description.joints import ARM1, ARM2
from taccs.errors import PlanningError
from taccs.planning.certification import MotionCertificate, certify_motion
from taccs.planning.certified import tightened
from taccs.planning.finalize import Solution
from taccs.planning.target_value import Refined, branch_of
from taccs.planning.viapoints.arm_path import ArmSearch
from taccs.planning.viapoints.targets import screen_targets
from taccs.planning.viapoints.timing import eq8_value, objective_f, phase_vertices, timed_motion
from taccs.planning.workspace import Workspace
from taccs.settings import PlannerConfig
from taccs.trajectory.motion import Motion

__all__ = ["Straight", "plan_viapoints"]

logger = logging.getLogger(__name__)

Progress = Callable[[str, int, float], None]

#: After the via-point search the straight motion is tightened (:func:`_tightened`) if it is the best
#: candidate or within this fraction of the best: the tightening lowers F by a few tenths of a per cent at
#: most (scene C's default: 0.27 %).
_TIGHTEN_WITHIN = 0.01


class Straight(NamedTuple):
    """The default method's straight motion as the via-point method uses it.

    Attributes:
        motion: its two straight segments, timed rest-to-rest (Ruckig) like the via-point paths.
        certificate: the default method's certificate (geometric: it holds for any timing of the same path).
        quintic_f: its own F under Eq. 9's quintic timing [s + rad].
        clearance_cost: (its Eq. 8 value - the least kinematic optimum seen) / that optimum (>= 0).
        target: the default method's target as its search left it (not yet tightened), with ``kinematic``
            (that least kinematic optimum) for :func:`_tightened`; None: nothing to tighten.
    """

    motion: Motion
    certificate: MotionCertificate
    quintic_f: float
    clearance_cost: float
    target: Refined | None = None
    kinematic: float = 0.0


def _straight(ws: Workspace, config: PlannerConfig, rng: np.random.Generator) -> Straight | None:
    """The default method's best straight motion, or None when it finds none.

    Its budget is bounded (``ViaPointSettings``): one screen round (a scene whose first round finds no clear
    straight motion is the via-points' case; the doublings up to 65,536 poses took minutes on the blocked
    scenes), no rescreen or pair sweep, ``straight_hops`` perturbation restarts, and no diagnosis of a failed
    screen (its message is discarded here). Nor is its result tightened
    (:func:`taccs.planning.certified.tightened`, a refinement and a repair: about 2 s on the deck scenes)
    before it is known to be returned: :func:`_tightened` then does it.
    """
    from taccs.planning.direct import plan_direct

    # No rescreen (another 16,384 poses where the clearance costs something), no pair sweep and no
    # doubling: a straight motion whose clearance is costly is where the via-points are searched as well.
    search = dataclasses.replace(
        config.search,
        max_samples=config.search.samples,
        rescreen_samples=0,
        sweep_starts=0,
        hops=config.viapoints.straight_hops,
        tighten=0.0,
        diagnose=False,
    )
    try:
        sol = plan_direct(ws, config.replace(search=search), rng)
    except PlanningError as exc:
        logger.info("%s: no straight motion (%s)", ws.problem.name, exc)
        return None
    # Both values are Eq. 8 under the quintic timing; the kinematic one is a lower bound of the straight
    # motions to the targets the default method saw, so the difference is what the obstacles cost.
    kinematic = sol.objectives.get("kinematic", {}).get("value", sol.objective)
    # The default method's target as its search left it (Eq. 8 at its closed-form times).
    target = Refined(q=sol.q_target, times=sol.times, value=sol.objective, ok=True)
    return _as_straight(ws, config, target, sol.certificate, kinematic)


def _as_straight(
    ws: Workspace, config: PlannerConfig, target: Refined, cert: MotionCertificate, kinematic: float
) -> Straight:
    """The straight motion to a certified target (the default method's ``cert``), timed rest-to-rest."""
    motion = timed_motion(ws, phase_vertices(ws.problem.q_start, target.q))
    if len(cert.segments) != len(motion.segments):  # an arm that does not move: segments differ
        cert = certify_motion(ws, motion, config.certification)
    cost = max(0.0, (target.value - kinematic) / abs(kinematic)) if kinematic else 0.0
    quintic_f = float(target.times.sum() + np.abs(target.q - ws.problem.q_start).sum())
    return Straight(motion, cert, quintic_f, float(cost), target, kinematic)


def _tightened(ws: Workspace, config: PlannerConfig, straight: Straight) -> Straight:
    """``straight`` with its target tightened where its clearance constraint is active
    (:func:`taccs.planning.certified.tightened`, as the default method does), once it is to be returned."""
    if straight.target is None:
        return straight
    r, cert = tightened(ws, config, straight.target, straight.certificate, "eq8")
    if r is straight.target:
        return straight
    return _as_straight(ws, config, r, cert, straight.kinematic)


def _straight_values(straight: Straight) -> dict[str, float]:
    return {
        "straight_F": straight.quintic_f,
        "straight_timed_F": objective_f(straight.motion),
        "clearance_cost": straight.clearance_cost,
    }


def plan_viapoints(
    ws: Workspace, config: PlannerConfig, rng: np.random.Generator, progress: Progress | None = None
) -> Solution:
    """The best motion through via-points (or straight, when that is better) over the best few targets.

    With ``ViaPointSettings.straight="auto"`` a straight motion whose clearance costs at most ``via_above``
    is returned without a via-point search (module docstring).

    Raises:
        PlanningError: ``"target_clearance"`` when no target is reachable and clear, ``"no_path"`` when
            targets are clear but no path was found within the time budget.
    """
    p, vs = ws.problem, config.viapoints
    # Two streams drawn up front: the via-point search then draws the same numbers whatever the straight
    # planning consumed (or whether it ran), so for a seed "auto", "always" and "never" search the same
    # targets with the same runs. (Not ``rng.spawn``: SciPy's Sobol spawns from the same seed sequence, so
    # a spawn would still shift the screen's poses.)
    straight_rng, rng = (np.random.default_rng(int(s)) for s in rng.integers(0, 2**63, size=2))
    straight = _straight(ws, config, straight_rng) if vs.straight != "never" else None
    values: dict[str, float] = {}
    if straight is not None:
        values = _straight_values(straight)
        if progress is not None:
            progress("straight", 1, values["straight_timed_F"])
        if vs.straight == "auto" and straight.clearance_cost <= vs.via_above:
            logger.info(
                "%s: the clearance costs %.2f %% <= via_above %.2f %%: straight, no via-point search",
                p.name,
                100 * straight.clearance_cost,
                100 * vs.via_above,
            )
            straight = _tightened(ws, config, straight)
            values = _straight_values(straight)
            return _solution(
                ws, config, straight.motion, straight.certificate, {**values, "searched": 0.0}, {"targets": 0}
            )
    t0 = time.perf_counter()  # the via-point search's own budget: the straight motion may take long
    screen = screen_targets(ws, config, rng)
    candidates: list[tuple[float, Motion, str, MotionCertificate | None]] = []
    if straight is not None:
        candidates.append((values["straight_timed_F"], straight.motion, "straight", straight.certificate))
    if not len(screen.targets) and not candidates:
        raise PlanningError(
            f"{p.name}: no target is reachable and clear: of {screen.reachable} reachable targets of "
            f"{screen.poses} frame-2 poses, none keeps the certified clearance >= "
            f"{p.clearance_threshold * 1e3:.1f} mm (envelope lower bound) at the target and at the hand-over "
            "configuration (arm 1 at its target, arm 2 at its start)",
            constraint="target_clearance",
        )
    deadline = t0 + vs.time_budget
    searches = _search_targets(ws, config, screen, rng, deadline, candidates, progress)
    for s1, s2 in searches:
        if s1 is not None and s2 is not None and s1.best is not None and s2.best is not None:
            m = timed_motion(ws, np.concatenate([s1.best.configs, s2.best.configs[1:]]))
            how = f"{s1.best.planner}+{s2.best.planner}"
            candidates.append((objective_f(m), m, how, _joined(s1.best.certificate, s2.best.certificate)))
    stats = {"runs": 0, "states": 0, "edges": 0, "edge_samples": 0}
    for search in (s for pair in searches for s in pair if s is not None):
        for key in stats:
            stats[key] += search.stats[key]
    tried = sum(1 for s1, _ in searches if s1 is not None)
    via = [c[0] for c in candidates if c[2] != "straight"]
    if via:
        values["via_F"] = min(via)
    values["searched"] = 1.0
    candidates.sort(key=lambda c: c[0])
    if straight is not None and values["straight_timed_F"] <= candidates[0][0] * (1.0 + _TIGHTEN_WITHIN):
        # The straight motion is (or may become) the best: tightened now, then compared again.
        straight = _tightened(ws, config, straight)
        values.update(_straight_values(straight))
        k = next(i for i, c in enumerate(candidates) if c[2] == "straight")
        candidates[k] = (values["straight_timed_F"], straight.motion, "straight", straight.certificate)
        candidates.sort(key=lambda c: c[0])
    for _, motion, how, cert in candidates:
        if cert is None:
            cert = certify_motion(ws, motion, config.certification)
        if not cert.ok:  # pragma: no cover - every edge was certified with the same bounds
            logger.warning("%s: a %s motion failed its certificate: %s", p.name, how, cert.reason)
            continue
        return _solution(
            ws,
            config,
            motion,
            cert,
            values,
            {"targets": tried},
            {"poses": screen.poses, "reachable": screen.reachable, "clear": screen.clear, **stats},
        )
    raise PlanningError(
        f"{p.name}: {screen.clear} targets are reachable and clear, but no collision-free path to the best "
        f"{tried} of them was found within the time budget (up to {vs.runs} RRT-Connect runs per arm and "
        f"target of {vs.run_checks} state / edge checks or {vs.feasibility_time:g} s each, "
        f"{vs.time_budget:g} s in all; {stats['runs']} runs, {time.perf_counter() - t0:.1f} s used)",
        constraint="no_path",
    )


def _solution(
    ws: Workspace,
    config: PlannerConfig,
    motion: Motion,
    cert: MotionCertificate,
    values: dict[str, float],
    iterations: dict[str, int],
    stats: dict[str, int] | None = None,
) -> Solution:
    """The method's :class:`Solution` for a certified ``motion`` (straight or through via-points)."""
    qt = motion.q_end
    n1 = _phase_split(motion)
    return Solution(
        q_target=qt,
        times=np.array([motion.durations[:n1].sum(), motion.durations[n1:].sum()]),
        # Eq. 8, as every method reports it (F is in ``objectives`` and is the plan's F).
        objective=eq8_value(motion, config.objective),
        certificate=cert,
        branch=branch_of(ws, qt),
        objectives={"viapoints": {"F": objective_f(motion), **values}},
        iterations=iterations,
        stats={**(stats or {}), "via_points": len(motion.segments) - 2},
        motion=motion,
    )


def _search_targets(
    ws: Workspace,
    config: PlannerConfig,
    screen,
    rng: np.random.Generator,
    deadline: float,
    candidates: list,
    progress: Progress | None,
) -> list[list[ArmSearch | None]]:
    """Arm searches over the screened targets, in rounds of one OMPL run per target and arm.

    A round gives each target whose lower bound is below the incumbent one run of arm 1 (until it has a path,
    at most ``runs`` runs), then of arm 2, then ``restarts`` runs more per arm to lower F; the next round
    comes back to the targets still open. Short runs over several targets beat long runs on one: on the
    scenes measured, a target's run either succeeds early or rarely at all. At most ``targets`` targets are
    open at a time; when one fails (``runs`` runs without a path for an arm) the next spare takes its place.
    Once one target has a whole motion, at most ``extra_runs`` more runs are made in all (to lower F).
    """
    p, vs = ws.problem, config.viapoints
    searches: list[list[ArmSearch | None]] = [[None, None] for _ in screen.targets]
    first: dict[int, int] = {}  # id(search) -> its runs when it first had a path

    def incumbent() -> float:
        done = [s1.best.f + s2.best.f for s1, s2 in searches if s1 and s2 and s1.best and s2.best]
        return min(done + [c[0] for c in candidates], default=np.inf)

    runs = [0, np.inf]  # OMPL runs so far, and the most allowed (set by the first complete motion)

    def step(search: ArmSearch) -> bool:
        if runs[0] >= runs[1]:
            return False
        runs[0] += 1
        if search.best is None and search.runs < vs.runs:
            search.run(rng)
        elif search.best is not None and not search.straight:
            first.setdefault(id(search), search.runs)
            if search.runs >= first[id(search)] + vs.restarts:
                return False
            search.run(rng)
        else:
            runs[0] -= 1
            return False
        if search.best is not None:
            first.setdefault(id(search), search.runs)
        return True

    def dead(pair: list[ArmSearch | None]) -> bool:
        return any(s is not None and s.best is None and s.runs >= vs.runs for s in pair)

    for _ in range(vs.runs + vs.restarts + vs.spare_targets * vs.runs):
        worked = False
        active = 0
        for k, (qt, lower) in enumerate(zip(screen.targets, screen.lower_bounds, strict=True)):
            if lower >= incumbent() - 1e-12:
                continue  # the lower bound of any motion to it: it cannot do better
            if dead(searches[k]):
                continue
            active += 1
            if active > vs.targets:
                break  # a spare target enters only when an active one has failed
            if time.perf_counter() > deadline:
                return searches
            pair = searches[k]
            if pair[0] is None:
                pair[0] = ArmSearch(ws, config, ARM1, p.q_start, phase_vertices(p.q_start, qt)[1])
                worked = True
            worked |= step(pair[0])
            if pair[0].best is None:
                continue
            if pair[1] is None:
                pair[1] = ArmSearch(ws, config, ARM2, pair[0].q_to, qt)
                worked = True
            worked |= step(pair[1])
            if pair[1].best is not None:
                runs[1] = min(runs[1], runs[0] + vs.extra_runs)
                if progress is not None:
                    progress("viapoints", k + 1, incumbent())
        if not worked:
            break
    return searches


def _joined(first: MotionCertificate, second: MotionCertificate) -> MotionCertificate:
    """The certificate of arm 1's path followed by arm 2's (each certified segment by segment in full)."""
    low = min((first, second), key=lambda c: c.min_clearance)
    return MotionCertificate(
        ok=first.ok and second.ok,
        min_clearance=low.min_clearance,
        min_clearance_pair=low.min_clearance_pair,
        min_self_distance=min(first.min_self_distance, second.min_self_distance),
        segments=first.segments + second.segments,
    )


def _phase_split(motion: Motion) -> int:
    """Number of leading segments in which only arm 1 moves."""
    for k, seg in enumerate(motion.segments):
        if np.any(seg.stroke[ARM2] != 0.0):
            return k
    return len(motion.segments)
