"""Motions through via-points: each arm's motion planned in its own joint space with OMPL, timed by Ruckig.

When every straight joint-space motion to the reachable targets collides (a canopy over the work site, a truss
bay), the two-phase structure is kept (arm 1 moves with arm 2 at its start, then arm 2 with arm 1 at its
target) but each arm moves along a path of straight edges through via-points:

1. **Targets.** Frame-2 poses over the bounds box, all IK branch pairs (:mod:`taccs.planning.screening`'s
   batched IK and Eq. 8 values), kept when the target and the hand-over configuration (arm 1 at its target,
   arm 2 at its start) are clear for the envelope's lower bound and for Coal. Only the clearance at those
   two configurations is asked, not along a straight motion.
2. **Paths.** For the best few targets (in increasing value of the straight-line objective, a lower bound of
   any via-point motion's F to that target), each arm is planned in 6-D with OMPL: RRT-Connect for a first
   path, then an asymptotically optimal planner (BIT* by default) with the path-length objective within a
   time budget, then OMPL's shortcutting. The state validity checker is the certified lower bound of the
   clearance at the state (the envelope's, or Coal's exact distance near the threshold) and the self
   distance; the motion validator accepts an edge only if
   :func:`taccs.planning.certification.certify_motion` certifies it (the Lipschitz bound of
   ``ws.clearance.swept_radii`` between samples), so every returned edge is certified for the true shapes.
3. **Timing.** Every edge is timed by Ruckig's phase-synchronised, time-optimal rest-to-rest profile under
   the joint v / a limits (:class:`taccs.trajectory.motion.TimedSegment`): the edges meet at corners, where
   a path-following profile must stop anyway, and phase synchronisation keeps the joints on the certified
   edge. F = T + Path (Table 4) with Path = sum over joints of the travelled |dq|.
4. **Best, not first.** Every tried target's motion is scored by F; the straight motions of the default
   method (``"direct"``), timed the same way, compete when they exist. The best is certified once more as a
   whole and returned.

Failures say which they were: no target reachable and clear (``constraint="target_clearance"``), or targets
clear but no path within the time budget (``constraint="no_path"``, with the budget).
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from taccs.description.joints import ARM1, ARM2
from taccs.errors import PlanningError
from taccs.planning.certification import MotionCertificate, certify_motion
from taccs.planning.finalize import Solution
from taccs.planning.refine import branch_of
from taccs.planning.screening import N_ARM_BRANCHES, branch_table, combo_values, sample_poses, target_clear
from taccs.planning.workspace import Workspace
from taccs.settings import PlannerConfig, ViaPointSettings
from taccs.trajectory.motion import Motion, TimedSegment

__all__ = ["ArmPath", "plan_arm_path", "plan_viapoints", "timed_motion", "viapoint_targets"]

logger = logging.getLogger(__name__)

Progress = Callable[[str, int, float], None]

#: Bisection of an edge's certificate stops (rejecting the edge) at intervals shorter than this (of the edge).
_EDGE_MIN_WIDTH = 1e-3
#: ... or after this many samples.
_EDGE_MAX_SAMPLES = 400


@dataclass(frozen=True)
class ArmPath:
    """One arm's planned path.

    Attributes:
        configs: the 12-joint configurations of the path's vertices, start and goal included, shape (m, 12).
        length: its Euclidean joint-space length (OMPL's objective) [rad].
        planner: the planner whose path was kept (``"RRTConnect"`` or the optimal planner's name).
    """

    configs: NDArray[np.float64]
    length: float
    planner: str


def timed_motion(ws: Workspace, vertices: list[NDArray[np.float64]]) -> Motion:
    """The motion along straight edges between consecutive 12-joint ``vertices``, each timed by Ruckig."""
    p = ws.problem
    segs = [
        TimedSegment(a, b, p.v_max, p.a_max)
        for a, b in zip(vertices[:-1], vertices[1:], strict=True)
        if np.any(a != b)
    ]
    return Motion(tuple(segs))


def _objective_f(motion: Motion) -> float:
    """Table 4's F = T + Path of a motion [s + rad]."""
    return motion.duration + motion.path_length


def viapoint_targets(
    ws: Workspace, config: PlannerConfig, rng: np.random.Generator
) -> tuple[list[NDArray[np.float64]], dict[str, int]]:
    """Target configurations clear at the target and at the hand-over, best straight-line F first.

    Returns:
        (targets (12,) each, at most ``config.viapoints.targets`` of them, distinct branch pairs first;
        counts ``{"poses", "reachable", "clear"}``).
    """
    p, vs = ws.problem, config.viapoints
    poses = sample_poses(p.bounds, vs.target_samples, rng)
    table = branch_table(ws, poses)
    values = combo_values(ws, table, config.objective).reshape(len(poses), -1)
    rows, cols = np.nonzero(np.isfinite(values))
    counts = {"poses": len(poses), "reachable": int(rows.size), "clear": 0}
    if rows.size == 0:
        return [], counts
    q = table.targets(rows, cols // N_ARM_BRANCHES, cols % N_ARM_BRANCHES)
    keep = target_clear(ws, q)
    rows, cols, q = rows[keep], cols[keep], q[keep]
    mid = q.copy()
    mid[:, ARM2] = p.q_start[ARM2]
    if len(q):
        thr = p.clearance_threshold
        both = np.concatenate([q, mid])
        exact = ws.reference.distance_batch(both).distance >= thr
        env = target_clear(ws, mid)
        keep = exact[: len(q)] & exact[len(q) :] & env
        rows, cols, q = rows[keep], cols[keep], q[keep]
    counts["clear"] = int(len(q))
    if not len(q):
        return [], counts
    # Order by the straight-line F under the same timing: a lower bound of any motion to that target.
    lb = np.array([_objective_f(timed_motion(ws, _phase_vertices(p.q_start, qt))) for qt in q])
    order = np.argsort(lb, kind="stable")
    chosen: list[int] = []
    used: set[int] = set()
    for k in order:  # one per branch pair first: their paths differ most
        if int(cols[k]) not in used:
            used.add(int(cols[k]))
            chosen.append(int(k))
        if len(chosen) >= vs.targets:
            break
    for k in order:
        if len(chosen) >= vs.targets:
            break
        if int(k) not in chosen:
            chosen.append(int(k))
    chosen.sort(key=lambda k: lb[k])
    return [q[k] for k in chosen], counts


def _phase_vertices(q_start: NDArray, q_target: NDArray) -> list[NDArray]:
    mid = np.concatenate([q_target[ARM1], q_start[ARM2]])
    return [np.asarray(q_start, dtype=float), mid, np.asarray(q_target, dtype=float)]


class _Checks:
    """State and edge checks of one arm's planning problem (the other arm fixed), counting their use."""

    def __init__(self, ws: Workspace, config: PlannerConfig, arm: slice, fixed: NDArray[np.float64]) -> None:
        self.ws, self.arm, self.fixed = ws, arm, np.asarray(fixed, dtype=float)
        st = config.certification
        # An edge that grazes an obstacle is rejected after a short bisection (conservative: the planner
        # then tries another edge) rather than refined to the final certificate's resolution.
        self.cert = dataclasses.replace(
            st,
            initial_samples=config.viapoints.edge_samples,
            report_tol=1e9,
            self_samples=3,
            min_width=_EDGE_MIN_WIDTH,
            max_samples=_EDGE_MAX_SAMPLES,
        )
        self.thr = ws.problem.clearance_threshold
        self.states = self.edges = 0

    def full(self, x) -> NDArray[np.float64]:
        q = self.fixed.copy()
        q[self.arm] = [x[i] for i in range(6)]
        return q

    def state_ok(self, q: NDArray[np.float64]) -> bool:
        self.states += 1
        ws, st = self.ws, self.cert
        lb = float(ws.clearance.distance_batch(q[None]).lower_bound[0])
        if lb < self.thr + st.exact_near:
            lb = max(lb, float(ws.reference.distance_batch(q[None]).distance[0]) - st.exact_tolerance)
        if lb < self.thr:
            return False
        return (
            not st.check_self or float(ws.reference.self_distance_pairs(q[None]).min()) >= st.self_threshold
        )

    def edge_ok(self, qa: NDArray[np.float64], qb: NDArray[np.float64]) -> MotionCertificate:
        self.edges += 1
        return certify_motion(self.ws, Motion((TimedSegment(qa, qb, *self._limits()),)), self.cert)

    def _limits(self) -> tuple[NDArray, NDArray]:
        return self.ws.problem.v_max, self.ws.problem.a_max


def plan_arm_path(
    ws: Workspace,
    config: PlannerConfig,
    arm: slice,
    q_from: NDArray[np.float64],
    q_to: NDArray[np.float64],
    seed: int,
) -> ArmPath | None:
    """Plan ``arm``'s motion from ``q_from`` to ``q_to`` (12-joint configurations differing in that arm only).

    RRT-Connect within ``feasibility_time``, then the optimal planner within ``optimize_time``; the shorter
    simplified path is kept. Every edge of it is certified (module docstring).

    Returns:
        the path, or None when no path was found within the budget.
    """
    from ompl import base as ob
    from ompl import geometric as og

    vs = config.viapoints
    p = ws.problem
    _seed_once(seed)
    checks = _Checks(ws, config, arm, q_from)
    space = ob.RealVectorStateSpace(6)
    bounds = ob.RealVectorBounds(6)
    lo, hi = p.joint_lower[arm], p.joint_upper[arm]
    for i in range(6):
        bounds.setLow(i, float(lo[i]))
        bounds.setHigh(i, float(hi[i]))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(lambda s: checks.state_ok(checks.full(s)))

    class EdgeValidator(ob.MotionValidator):
        def checkMotion(self, s1, s2) -> bool:  # noqa: N802 - OMPL's name
            return checks.edge_ok(checks.full(s1), checks.full(s2)).ok

    validator = EdgeValidator(si)
    si.setMotionValidator(validator)
    si.setup()

    def state(q: NDArray) -> object:
        s = si.allocState()
        for i, v in enumerate(q[arm]):
            s[i] = float(v)
        return s

    start, goal = state(q_from), state(q_to)
    objective = ob.PathLengthOptimizationObjective(si)
    simplifier = og.PathSimplifier(si)

    def run(planner, budget: float):
        pdef = ob.ProblemDefinition(si)
        pdef.setStartAndGoalStates(start, goal)
        pdef.setOptimizationObjective(objective)
        planner.setProblemDefinition(pdef)
        planner.setup()
        planner.solve(float(budget))
        if not pdef.hasExactSolution():
            return None
        path = pdef.getSolutionPath()
        simplifier.simplifyMax(path)
        qs = np.array([checks.full(s) for s in path.getStates()])
        return qs, float(np.linalg.norm(np.diff(qs, axis=0), axis=1).sum())

    # OMPL's planners draw from one process-wide seed, which can only be set before its first sampler
    # exists: the first via-point search of a process is seeded, later ones are not reproducible.
    best: ArmPath | None = None
    if not checks.edge_ok(q_from, q_to).ok:
        rrt = og.RRTConnect(si)
        rrt.setRange(vs.range)
        found = run(rrt, vs.feasibility_time)
        if found is None:
            return None
        best = ArmPath(found[0], found[1], "RRTConnect")
        if vs.optimize_time > 0:
            opt = _optimal_planner(og, si, vs)
            better = run(opt, vs.optimize_time)
            if better is not None and better[1] < best.length - 1e-9:
                best = ArmPath(better[0], better[1], vs.planner)
    else:
        qs = np.array([q_from, q_to])
        best = ArmPath(qs, float(np.linalg.norm(q_to - q_from)), "straight")
    logger.debug("arm path: %s, %d states, %d edges checked", best.planner, checks.states, checks.edges)
    return best


_SEEDED: list[bool] = []


def _seed_once(seed: int) -> None:
    from ompl import util as ou

    if not _SEEDED:
        _SEEDED.append(True)
        ou.setLogLevel(ou.LogLevel.LOG_ERROR)
        ou.RNG.setSeed(int(seed) % (2**31 - 2) + 1)


def _optimal_planner(og, si, vs: ViaPointSettings):
    name = vs.planner
    if name == "bitstar":
        return og.BITstar(si)
    planner = {"rrtstar": og.RRTstar, "informedrrtstar": og.InformedRRTstar}[name](si)
    planner.setRange(vs.range)
    return planner
    raise ValueError(f"ViaPointSettings.planner: unknown planner {name!r}")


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
    candidates: list[tuple[float, Motion, str]] = []
    straight_f = float("inf")
    if vs.straight:
        from taccs.planning.direct import plan_direct

        search = dataclasses.replace(config.search, max_samples=config.search.samples)
        try:
            sol = plan_direct(ws, config.replace(search=search), rng)
        except PlanningError as exc:
            logger.info("%s: no straight motion (%s)", p.name, exc)
        else:
            m = timed_motion(ws, _phase_vertices(p.q_start, sol.q_target))
            straight_f = _objective_f(m)
            candidates.append((straight_f, m, "straight"))
    targets, counts = viapoint_targets(ws, config, rng)
    if not targets and not candidates:
        raise PlanningError(
            f"{p.name}: no target is reachable and clear: of {counts['reachable']} reachable targets of "
            f"{counts['poses']} frame-2 poses, none keeps the clearance >= "
            f"{p.clearance_threshold * 1e3:.1f} mm "
            "at the target and at the hand-over configuration (arm 1 at its target, arm 2 at its start)",
            constraint="target_clearance",
        )
    tried = 0
    for k, qt in enumerate(targets):
        lower = _objective_f(timed_motion(ws, _phase_vertices(p.q_start, qt)))
        if candidates and lower >= min(c[0] for c in candidates) - 1e-12:
            break  # sorted by this lower bound: no later target can do better
        tried += 1
        seed = int(rng.integers(1, 2**31 - 1))
        mid = np.concatenate([qt[ARM1], p.q_start[ARM2]])
        path1 = plan_arm_path(ws, config, ARM1, p.q_start, mid, seed)
        if path1 is None:
            continue
        path2 = plan_arm_path(ws, config, ARM2, mid, qt, seed + 1)
        if path2 is None:
            continue
        vertices = list(path1.configs) + list(path2.configs[1:])
        m = timed_motion(ws, vertices)
        candidates.append((_objective_f(m), m, f"{path1.planner}+{path2.planner}"))
        if progress is not None:
            progress("viapoints", k + 1, min(c[0] for c in candidates))
    candidates.sort(key=lambda c: c[0])
    for f, motion, how in candidates:
        cert = certify_motion(ws, motion, config.certification)
        if not cert.ok:  # pragma: no cover - every edge was certified with the same bounds
            logger.warning("%s: a %s motion failed its certificate: %s", p.name, how, cert.reason)
            continue
        qt = motion.q_end
        n1 = _phase_split(motion)
        times = np.array([motion.durations[:n1].sum(), motion.durations[n1:].sum()])
        return Solution(
            q_target=qt,
            times=times,
            objective=f,
            certificate=cert,
            branch=branch_of(ws, qt),
            objectives={
                "viapoints": {"F": f, **({"straight_F": straight_f} if np.isfinite(straight_f) else {})}
            },
            iterations={"targets": tried},
            stats={**counts, "via_points": len(motion.segments) - 2},
            motion=motion,
        )
    raise PlanningError(
        f"{p.name}: {counts['clear']} targets are reachable and clear, but no collision-free path to "
        f"the best {len(targets)} of them was found within the time budget "
        f"({vs.feasibility_time:g} s of RRT-Connect "
        f"per arm and target; {time.perf_counter() - t0:.1f} s in all)",
        constraint="no_path",
    )


def _phase_split(motion: Motion) -> int:
    """Number of leading segments in which only arm 1 moves."""
    for k, seg in enumerate(motion.segments):
        if np.any(seg.stroke[ARM2] != 0.0):
            return k
    return len(motion.segments)
