"""The method ``"viapoints"``: the best two-phase motion through via-points, or straight when that is better.

1. **Targets** (:mod:`~taccs.planning.viapoints.targets`): the best few targets clear at the target and the
   hand-over, in increasing lower bound of F.
2. **Straight competitor** (``ViaPointSettings.straight``): ``"auto"`` (default) runs the default method
   (``"direct"``, one screen round) only when the target screen saw a clear straight motion, so a scene
   where sampling finds none does not pay for a search that would fail; ``"always"`` / ``"never"``. Its
   refined target's straight motion, timed rest-to-rest like the via-point paths, is the incumbent, and its
   own (quintic) F is reported beside as ``straight_F``.
3. **Paths** (:mod:`~taccs.planning.viapoints.arm_path`): for each target whose lower bound is below the
   incumbent, arm 1 then arm 2 (arm 1 at its target), within the time budget ``time_budget`` (no new target
   is started after it). The lowest F is kept: best, not first.
4. Each arm's kept path is certified in full, edge by edge
   (:func:`taccs.planning.certification.certify_motion`; the motion's certificate joins the two), and
   :func:`taccs.planning.finalize.finalize` re-checks the motion with Coal at dense samples.

Failures say which they were: no target reachable and clear (``constraint="target_clearance"``), or targets
clear but no path within the budget (``constraint="no_path"``, with the budget).
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable

import numpy as np

from taccs.description.joints import ARM1, ARM2
from taccs.errors import PlanningError
from taccs.planning.certification import MotionCertificate, certify_motion
from taccs.planning.finalize import Solution
from taccs.planning.refine import branch_of
from taccs.planning.viapoints.arm_path import plan_arm_path
from taccs.planning.viapoints.targets import screen_targets
from taccs.planning.viapoints.timing import objective_f, phase_vertices, timed_motion
from taccs.planning.workspace import Workspace
from taccs.settings import PlannerConfig
from taccs.trajectory.motion import Motion

__all__ = ["plan_viapoints"]

logger = logging.getLogger(__name__)

Progress = Callable[[str, int, float], None]


def _straight(ws: Workspace, config: PlannerConfig, rng: np.random.Generator) -> tuple[Motion, float] | None:
    """The default method's straight motion (one screen round), timed rest-to-rest, and its own F."""
    from taccs.planning.direct import plan_direct

    search = dataclasses.replace(config.search, max_samples=config.search.samples)
    try:
        sol = plan_direct(ws, config.replace(search=search), rng)
    except PlanningError as exc:
        logger.info("%s: no straight motion (%s)", ws.problem.name, exc)
        return None
    motion = timed_motion(ws, phase_vertices(ws.problem.q_start, sol.q_target))
    return motion, float(sol.times.sum() + np.abs(sol.q_target - ws.problem.q_start).sum())


def plan_viapoints(
    ws: Workspace, config: PlannerConfig, rng: np.random.Generator, progress: Progress | None = None
) -> Solution:
    """The best motion through via-points (or straight, when that is better) over the best few targets.

    Raises:
        PlanningError: ``"target_clearance"`` when no target is reachable and clear, ``"no_path"`` when
            targets are clear but no path was found within the time budget.
    """
    p, vs = ws.problem, config.viapoints
    t0 = time.perf_counter()
    screen = screen_targets(ws, config, rng)
    candidates: list[tuple[float, Motion, str, MotionCertificate | None]] = []
    straight_f = float("inf")
    if vs.straight == "always" or (vs.straight == "auto" and screen.any_straight_free):
        found = _straight(ws, config, rng)
        if found is not None:
            candidates.append((objective_f(found[0]), found[0], "straight", None))
            straight_f = found[1]
    if not len(screen.targets) and not candidates:
        raise PlanningError(
            f"{p.name}: no target is reachable and clear: of {screen.reachable} reachable targets of "
            f"{screen.poses} frame-2 poses, none keeps the certified clearance >= "
            f"{p.clearance_threshold * 1e3:.1f} mm (envelope lower bound) at the target and at the hand-over "
            "configuration (arm 1 at its target, arm 2 at its start)",
            constraint="target_clearance",
        )
    deadline = t0 + vs.time_budget
    tried, stats = 0, {"states": 0, "edges": 0, "edge_samples": 0}
    for k, (qt, lower) in enumerate(zip(screen.targets, screen.lower_bounds, strict=True)):
        if candidates and lower >= min(c[0] for c in candidates) - 1e-12:
            break  # sorted by this lower bound: no later target can do better
        if tried and time.perf_counter() > deadline:
            break
        tried += 1
        mid = phase_vertices(p.q_start, qt)[1]
        path1 = plan_arm_path(ws, config, ARM1, p.q_start, mid, rng, deadline)
        path2 = None if path1 is None else plan_arm_path(ws, config, ARM2, mid, qt, rng, deadline)
        for path in (path1, path2):
            for key in stats:
                stats[key] += 0 if path is None else path.stats.get(key, 0)
        if path2 is None:
            continue
        m = timed_motion(ws, np.concatenate([path1.configs, path2.configs[1:]]))
        cert = _joined(path1.certificate, path2.certificate)
        candidates.append((objective_f(m), m, f"{path1.planner}+{path2.planner}", cert))
        if progress is not None:
            progress("viapoints", k + 1, min(c[0] for c in candidates))
    candidates.sort(key=lambda c: c[0])
    for f, motion, how, cert in candidates:
        if cert is None:
            cert = certify_motion(ws, motion, config.certification)
        if not cert.ok:  # pragma: no cover - every edge was certified with the same bounds
            logger.warning("%s: a %s motion failed its certificate: %s", p.name, how, cert.reason)
            continue
        qt = motion.q_end
        n1 = _phase_split(motion)
        values = {"F": f}
        if np.isfinite(straight_f):
            values["straight_F"] = straight_f
        return Solution(
            q_target=qt,
            times=np.array([motion.durations[:n1].sum(), motion.durations[n1:].sum()]),
            objective=f,
            certificate=cert,
            branch=branch_of(ws, qt),
            objectives={"viapoints": values},
            iterations={"targets": tried},
            stats={
                "poses": screen.poses,
                "reachable": screen.reachable,
                "clear": screen.clear,
                "via_points": len(motion.segments) - 2,
                **stats,
            },
            motion=motion,
        )
    raise PlanningError(
        f"{p.name}: {screen.clear} targets are reachable and clear, but no collision-free path to the best "
        f"{tried} of them was found within the time budget ({vs.feasibility_time:g} s of RRT-Connect per arm "
        f"and run, {vs.restarts + 1} runs, {vs.time_budget:g} s in all; "
        f"{time.perf_counter() - t0:.1f} s used)",
        constraint="no_path",
    )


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
