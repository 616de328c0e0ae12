"""One arm's path in its 6-D joint space with OMPL, the other arm held: RRT-Connect, then shortening for F.

1. If the straight edge is valid (:class:`~taccs.planning.viapoints.checks.ArmChecks`) it is the path.
2. Otherwise ``restarts`` runs of OMPL's RRT-Connect (single-threaded; it stops at its first path, or at
   ``feasibility_time`` of wall time), each seeded: OMPL draws every sample from RNG instances seeded from one
   process-wide generator, which :func:`seed_ompl` re-seeds before the planner and its sampler exist, so a
   seed gives the same path. Each path is shortened for F (:mod:`~taccs.planning.viapoints.shortcut`) and the
   lowest F is kept.
3. Optionally (``optimize_time`` > 0) an asymptotically optimal planner (BIT*, RRT*, Informed RRT*) with the
   path-length objective within that wall time, shortened the same way. It is off by default: a wall-time
   budget is not reproducible, and OMPL's objective (Euclidean length) is not F, which counts every vertex
   as a stop; on the scenes measured the shortened RRT-Connect paths were as good (docs/decisions.md).
4. The kept path's edges are certified in full (:func:`taccs.planning.certification.certify_motion`: Coal
   near the threshold, self distance); a path that fails is dropped.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from taccs.planning.certification import MotionCertificate, certify_motion
from taccs.planning.viapoints.checks import ArmChecks
from taccs.planning.viapoints.shortcut import shorten
from taccs.planning.viapoints.timing import path_f, timed_motion
from taccs.planning.workspace import Workspace
from taccs.settings import PlannerConfig, ViaPointSettings

__all__ = ["ArmPath", "plan_arm_path", "seed_ompl"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class ArmPath:
    """One arm's planned path.

    Attributes:
        configs: the 12-joint configurations of the path's vertices, start and goal included, shape (m, 12).
        f: its F = T + Path under the rest-to-rest timing [s + rad].
        planner: ``"straight"``, ``"RRTConnect"`` or the optimal planner's name.
        certificate: the full certificate of the path's edges (self distance included).
        stats: counts (``states``, ``edges``, ``edge_samples``, ``attempts``, ``found``).
    """

    configs: NDArray[np.float64]
    f: float
    planner: str
    certificate: MotionCertificate
    stats: dict[str, int]


def seed_ompl(seed: int) -> None:
    """Re-seed OMPL's process-wide seed generator; RNG instances created after this call are reproducible.

    OMPL logs an error when the generator has already produced seeds (it re-seeds all the same: checked by
    ``tests/test_viapoints.py``); logging is silenced for the call and left at warnings (OMPL's planners
    log every run at the info level).
    """
    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    try:
        ou.RNG.setSeed(int(seed) % (2**31 - 2) + 1)
    finally:
        ou.setLogLevel(ou.LogLevel.LOG_WARN)


def _optimal_planner(og, si, vs: ViaPointSettings):
    if vs.planner == "bitstar":
        return og.BITstar(si)
    planner = {"rrtstar": og.RRTstar, "informedrrtstar": og.InformedRRTstar}[vs.planner](si)
    planner.setRange(vs.range)
    return planner


def _solve(ob, og, vs: ViaPointSettings, checks: ArmChecks, arm: slice, box, q_from, q_to, name: str, budget):
    """One OMPL run in the joint box ``box`` = (low (6,), high (6,)): the path's 12-joint vertices or None."""
    space = ob.RealVectorStateSpace(6)
    bounds = ob.RealVectorBounds(6)
    for i in range(6):
        bounds.setLow(i, float(box[0][i]))
        bounds.setHigh(i, float(box[1][i]))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(lambda s: checks.state_ok(checks.full(s)))

    class EdgeValidator(ob.MotionValidator):
        def checkMotion(self, s1, s2) -> bool:  # noqa: N802 - OMPL's name
            return checks.edge_ok(checks.full(s1), checks.full(s2))

    validator = EdgeValidator(si)
    si.setMotionValidator(validator)
    si.setup()

    def state(q: NDArray) -> object:
        s = si.allocState()
        for i, v in enumerate(q[arm]):
            s[i] = float(v)
        return s

    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(state(q_from), state(q_to))
    pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    if name == "RRTConnect":
        planner = og.RRTConnect(si)
        planner.setRange(vs.range)
    else:
        planner = _optimal_planner(og, si, vs)
    planner.setProblemDefinition(pdef)
    planner.setup()
    planner.solve(float(budget))
    if not pdef.hasExactSolution():
        return None
    return np.array([checks.full(s) for s in pdef.getSolutionPath().getStates()])


def plan_arm_path(
    ws: Workspace,
    config: PlannerConfig,
    arm: slice,
    q_from: NDArray[np.float64],
    q_to: NDArray[np.float64],
    rng: np.random.Generator,
    deadline: float = np.inf,
) -> ArmPath | None:
    """Plan ``arm``'s motion from ``q_from`` to ``q_to`` (12-joint configurations differing in that arm only).

    Args:
        rng: seeds OMPL (one draw per run) and the shortening.
        deadline: ``time.perf_counter()`` value after which no new run starts.

    Returns:
        the path with the lowest F (module docstring), or None when no run found a certified path.
    """
    from ompl import base as ob
    from ompl import geometric as og

    vs, p = config.viapoints, ws.problem
    checks = ArmChecks(ws, config, arm, q_from)
    q_from, q_to = np.asarray(q_from, dtype=float), np.asarray(q_to, dtype=float)
    stats = {"attempts": 0, "found": 0}

    def finish(best: ArmPath | None) -> ArmPath | None:
        if best is not None:
            best.stats.update(states=checks.states, edges=checks.edges, edge_samples=checks.edge_samples)
        return best

    if checks.edge_ok(q_from, q_to):
        qs = np.stack([q_from, q_to])
        cert = certify_motion(ws, timed_motion(ws, qs), config.certification)
        if cert.ok:
            return finish(ArmPath(qs, path_f(qs, p.v_max, p.a_max), "straight", cert, stats))
    seeds = iter(rng.integers(1, 2**31 - 2, size=vs.restarts + 3))
    lo, hi = p.joint_lower[arm], p.joint_upper[arm]
    near = (
        np.maximum(lo, np.minimum(q_from[arm], q_to[arm]) - vs.box_margin),
        np.minimum(hi, np.maximum(q_from[arm], q_to[arm]) + vs.box_margin),
    )
    runs = [("RRTConnect", near)] * (vs.restarts + 1) + [("RRTConnect", (lo, hi))]
    if vs.optimize_time > 0:
        runs.append((vs.planner, near))
    best: ArmPath | None = None
    for k, (name, box) in enumerate(runs):
        if k and time.perf_counter() > deadline:
            break
        if k == vs.restarts + 1 and best is not None:
            continue  # the whole joint range only when the box around start and goal gave nothing
        stats["attempts"] += 1
        seed_ompl(int(next(seeds)))
        budget = vs.optimize_time if name != "RRTConnect" else vs.feasibility_time
        found = _solve(ob, og, vs, checks, arm, box, q_from, q_to, name, budget)
        if found is None:
            continue
        path = shorten(found, checks.edge_ok, p.v_max, p.a_max, rng, vs.shortcut_iterations)
        f = path_f(path, p.v_max, p.a_max)
        if best is not None and f >= best.f:
            continue
        cert = certify_motion(ws, timed_motion(ws, path), config.certification)
        if not cert.ok:
            logger.info("%s: an arm path failed its full certificate: %s", p.name, cert.reason)
            continue
        stats["found"] += 1
        best = ArmPath(path, f, name, cert, stats)
    logger.debug(
        "arm path: %s, %d states, %d edges checked", best and best.planner, checks.states, checks.edges
    )
    return finish(best)
