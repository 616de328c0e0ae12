"""One arm's path in its 6-D joint space with OMPL, the other arm held: RRT-Connect, then shortening for F.

:class:`ArmSearch` holds one arm's problem (from ``q_from`` to ``q_to``, 12-joint configurations differing in
that arm only) and runs it in steps, so that the method can share its budget over several targets:

1. On creation: if the straight edge is valid (:class:`~taccs.planning.viapoints.checks.ArmChecks`) and
   certified, it is the path, and nothing else runs.
2. Each :meth:`ArmSearch.run` is one OMPL RRT-Connect run (single-threaded; it stops at its first path), in
   the joint box around start and goal widened by ``box_margin`` (every third run: the whole joint ranges).
   Its budget is work, not wall time: ``run_checks`` state and edge checks (a wall-time cap
   ``feasibility_time`` is kept as a safety), so a run does the same on a loaded machine. Each run is
   seeded: OMPL draws every sample from RNG instances seeded from one process-wide generator, which
   :func:`seed_ompl` re-seeds before the run's space, sampler and planner exist, so a seed gives the same
   path. A path is shortened for F (:mod:`~taccs.planning.viapoints.shortcut`), certified in full
   (:func:`taccs.planning.certification.certify_motion`: Coal near the threshold, self distance; a path that
   fails is dropped) and kept if its F is the lowest so far.
3. Optionally (``optimize_time`` > 0) one run of an asymptotically optimal planner (BIT*, RRT*, Informed RRT*)
   with the path-length objective within that wall time, shortened the same way. Off by default: a
   wall-time budget is not reproducible, and OMPL's objective (the Euclidean length) is not F, which counts
   every vertex as a stop (docs/decisions.md, Motions through via-points).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from taccs.planning.certification import MotionCertificate, certify_motion
from taccs.planning.viapoints.checks import ArmChecks
from taccs.planning.viapoints.shortcut import shorten
from taccs.planning.viapoints.timing import path_f, timed_motion
from taccs.planning.workspace import Workspace
from taccs.settings import PlannerConfig, ViaPointSettings

__all__ = ["ArmPath", "ArmSearch", "seed_ompl"]

logger = logging.getLogger(__name__)

#: Every this many-th run samples the whole joint ranges instead of the box around start and goal.
_FULL_RANGE_EVERY = 3


@dataclass(frozen=True)
class ArmPath:
    """One arm's planned path.

    Attributes:
        configs: the 12-joint configurations of the path's vertices, start and goal included, shape (m, 12).
        f: its F = T + Path under the rest-to-rest timing [s + rad].
        planner: ``"straight"``, ``"RRTConnect"`` or the optimal planner's name.
        certificate: the full certificate of the path's edges (self distance included).
    """

    configs: NDArray[np.float64]
    f: float
    planner: str
    certificate: MotionCertificate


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


def _solve(ob, og, vs: ViaPointSettings, checks: ArmChecks, arm: slice, box, q_from, q_to, name: str):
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
    if name == "RRTConnect":
        # A work budget (deterministic), with a wall-time cap as a safety.
        limit = checks.work + vs.run_checks
        stop = time.perf_counter() + vs.feasibility_time
        planner.solve(
            ob.PlannerTerminationCondition(lambda: checks.work >= limit or time.perf_counter() > stop)
        )
    else:
        planner.solve(float(vs.optimize_time))
    if not pdef.hasExactSolution():
        return None
    return np.array([checks.full(s) for s in pdef.getSolutionPath().getStates()])


@dataclass
class ArmSearch:
    """One arm's path search, run step by step (module docstring).

    Attributes:
        best: the lowest-F certified path so far (None: none yet).
        runs: OMPL runs made; ``found``: runs that gave a certified path.
    """

    ws: Workspace
    config: PlannerConfig
    arm: slice
    q_from: NDArray[np.float64]
    q_to: NDArray[np.float64]
    best: ArmPath | None = None
    runs: int = 0
    found: int = 0
    checks: ArmChecks = field(init=False)

    def __post_init__(self) -> None:
        self.q_from = np.asarray(self.q_from, dtype=float)
        self.q_to = np.asarray(self.q_to, dtype=float)
        self.checks = ArmChecks(self.ws, self.config, self.arm, self.q_from)
        if self.checks.edge_ok(self.q_from, self.q_to):
            self._keep(np.stack([self.q_from, self.q_to]), "straight")

    @property
    def straight(self) -> bool:
        """Whether the straight edge is the path (no search needed)."""
        return self.best is not None and self.best.planner == "straight"

    def _keep(self, path: NDArray[np.float64], name: str) -> None:
        p = self.ws.problem
        f = path_f(path, p.v_max, p.a_max)
        if self.best is not None and f >= self.best.f:
            return
        cert = certify_motion(self.ws, timed_motion(self.ws, path), self.config.certification)
        if not cert.ok:
            logger.info("%s: an arm path failed its full certificate: %s", p.name, cert.reason)
            return
        self.found += 1
        self.best = ArmPath(path, f, name, cert)

    def run(self, rng: np.random.Generator, optimal: bool = False) -> bool:
        """One seeded OMPL run (RRT-Connect, or the optimal planner); whether it gave a better path."""
        from ompl import base as ob
        from ompl import geometric as og

        vs, p, arm = self.config.viapoints, self.ws.problem, self.arm
        before = self.best
        self.runs += 1
        seed_ompl(int(rng.integers(1, 2**31 - 2)))
        lo, hi = p.joint_lower[arm], p.joint_upper[arm]
        if self.runs % _FULL_RANGE_EVERY != 0:
            lo = np.maximum(lo, np.minimum(self.q_from[arm], self.q_to[arm]) - vs.box_margin)
            hi = np.minimum(hi, np.maximum(self.q_from[arm], self.q_to[arm]) + vs.box_margin)
        name = vs.planner if optimal else "RRTConnect"
        found = _solve(ob, og, vs, self.checks, arm, (lo, hi), self.q_from, self.q_to, name)
        if found is not None:
            path = shorten(found, self.checks.edge_ok, p.v_max, p.a_max, rng, vs.shortcut_iterations)
            self._keep(path, name)
        return self.best is not before

    @property
    def stats(self) -> dict[str, int]:
        """Work counts: ``runs``, ``found``, ``states``, ``edges``, ``edge_samples``."""
        c = self.checks
        return {
            "runs": self.runs,
            "found": self.found,
            "states": c.states,
            "edges": c.edges,
            "edge_samples": c.edge_samples,
        }
