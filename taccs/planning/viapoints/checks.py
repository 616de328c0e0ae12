"""The planning model of the via-point search: which states and straight edges of one arm are valid.

* **States.** A configuration is valid when the envelope's certified lower bound of the robot-obstacle
  distance (``max(0, DI - h/2)``, :mod:`taccs.collision.clearance`, the compiled kernel) is at least the
  threshold. Targets and hand-over configurations must also keep Coal's self distance between non-adjacent
  links >= ``self_threshold`` (:func:`clear_configs`).
* **Edges.** A straight edge is valid when :func:`taccs.planning.certification.certify_path` certifies the
  envelope's lower bound above the threshold over the whole edge: every robot point moves at most ``B dsigma``
  (``B = sum_j |dq_j| r_j``, ``ws.clearance.swept_radii``), so the edge is sampled from the start at
  ``ceil(B / edge_step) + 1`` points (no robot point moves more than ``edge_step`` between samples) and all
  of them are evaluated in one batched call; intervals still uncertified are bisected up to
  ``_EDGE_MAX_SAMPLES`` samples or intervals of ``_EDGE_MIN_WIDTH``, else the edge is rejected (conservative:
  the planner tries another). The envelope alone is a certified bound (its error is at most h/2), so an edge
  valid here passes the final certificate's robot-obstacle part, which uses the same bound or Coal's tighter
  one; Coal is not called per edge (it costs about 8x the envelope per configuration).
* **Self distance** is checked lazily: over each edge of a finished path by the full certificate
  (:func:`taccs.planning.certification.certify_motion`), which rejects the path if an edge fails (the arm's
  run then counts as failed). Coal's self distance costs about 8x the envelope per configuration and the
  arms rarely come close in the searched paths, so checking it at every state and edge cost more than the
  rare rejected run (measured on the canopy scenes).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from taccs.planning.certification import certify_path
from taccs.planning.workspace import Workspace
from taccs.settings import PlannerConfig

__all__ = ["ArmChecks", "clear_configs"]

#: An edge is rejected when an interval shorter than this (of the edge) is still uncertified ...
_EDGE_MIN_WIDTH = 1e-3
#: ... or after this many samples.
_EDGE_MAX_SAMPLES = 400
#: States are decided with the bound capped this far above the threshold [m].
_CAP_EPS = 1e-6
#: Samples of an edge's coarse first pass (a sample below the threshold rejects the edge at once).
_EDGE_COARSE = 9
#: At most this many initial samples per edge (longer edges are bisected from there).
_EDGE_MAX_INITIAL = 129


def _self_ok(ws: Workspace, config: PlannerConfig, q: NDArray[np.float64]) -> NDArray[np.bool_]:
    st = config.certification
    if not st.check_self or len(q) == 0:
        return np.ones(len(q), dtype=bool)
    return ws.reference.self_distance_pairs(q).min(axis=1) >= st.self_threshold


def clear_configs(
    ws: Workspace, config: PlannerConfig, q: NDArray[np.float64], self_distance: bool = True
) -> NDArray[np.bool_]:
    """Clear configurations among ``q`` (n, 12), shape (n,): the envelope's certified bound >= the threshold
    and (``self_distance``) Coal's self distance >= ``certification.self_threshold``."""
    q = np.asarray(q, dtype=float)
    if len(q) == 0:
        return np.zeros(0, dtype=bool)
    thr = ws.problem.clearance_threshold
    # Bounds above the cap are reported as the cap (the kernel culls more): enough to decide ">= thr".
    ok = np.asarray(ws.clearance.distance_batch(q, cap=thr + _CAP_EPS).lower_bound) >= thr
    if self_distance:
        rows = np.flatnonzero(ok)
        ok[rows] = _self_ok(ws, config, q[rows])
    return ok


class ArmChecks:
    """State and edge checks of one arm's planning problem (the other arm fixed), counting their use.

    Args:
        ws: the workspace.
        config: the planner configuration (``viapoints.edge_samples``, ``viapoints.edge_step``,
            ``certification.self_threshold``).
        arm: the moving arm's joints (``ARM1`` or ``ARM2``).
        fixed: the 12-joint configuration whose other arm's joints are held, shape (12,).
    """

    def __init__(self, ws: Workspace, config: PlannerConfig, arm: slice, fixed: NDArray[np.float64]) -> None:
        self.ws, self.config, self.arm = ws, config, arm
        self.fixed = np.asarray(fixed, dtype=float).copy()
        self.thr = ws.problem.clearance_threshold
        self.radii = np.asarray(ws.clearance.swept_radii, dtype=float)
        self.states = self.edges = self.edge_samples = 0

    @property
    def work(self) -> int:
        """State and edge checks so far (the unit of the runs' budgets)."""
        return self.states + self.edges

    def full(self, x) -> NDArray[np.float64]:
        """The 12-joint configuration of the arm's joint values ``x`` (an OMPL state or a (6,) array)."""
        q = self.fixed.copy()
        q[self.arm] = [x[i] for i in range(6)]
        return q

    def state_ok(self, q: NDArray[np.float64]) -> bool:
        """Whether the configuration (12,) is valid (module docstring)."""
        self.states += 1
        return bool(clear_configs(self.ws, self.config, q[None], self_distance=False)[0])

    def _lower_bound(self, qa: NDArray, d: NDArray):
        clearance = self.ws.clearance
        # Capped bounds are still lower bounds; with samples at most edge_step of motion apart, two capped
        # neighbours certify their interval, so nothing above the cap is needed.
        cap = self.thr + self.config.viapoints.edge_step

        def fn(sigma: NDArray[np.float64]):
            self.edge_samples += len(sigma)
            return np.asarray(clearance.distance_batch(qa + sigma[:, None] * d, cap=cap).lower_bound), None

        return fn

    def edge_ok(self, qa: NDArray[np.float64], qb: NDArray[np.float64]) -> bool:
        """Whether the straight edge from ``qa`` to ``qb`` (12,) is certified clear (module docstring)."""
        self.edges += 1
        d = np.asarray(qb, dtype=float) - qa
        lipschitz = float(np.sum(np.abs(d) * self.radii))
        vs = self.config.viapoints
        n0 = int(np.clip(np.ceil(lipschitz / vs.edge_step) + 1, vs.edge_samples, _EDGE_MAX_INITIAL))
        fn = self._lower_bound(np.asarray(qa, dtype=float), d)
        if n0 > _EDGE_COARSE:
            # Most rejected edges collide over a stretch that a coarse pass already hits: reject cheaply.
            lb, _ = fn(np.linspace(0.0, 1.0, _EDGE_COARSE))
            if lb.min() < self.thr:
                return False
        cert = certify_path(
            fn,
            lipschitz,
            self.thr,
            initial_samples=n0,
            min_width=_EDGE_MIN_WIDTH,
            report_tol=1e9,
            max_samples=_EDGE_MAX_SAMPLES,
        )
        return cert.ok
