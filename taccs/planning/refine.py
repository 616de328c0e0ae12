"""Local refinement of a target configuration in joint space (SLSQP with the FK equality).

The planners' search variables (the frame-2 pose and an IK branch pair) make the objective non-smooth where it
matters: optima sit on the bounds of the frame-2 box and at arm-1 J5 = 0, a wrist singularity where J4, J6 and
arm-2 J1 tie and the IK's angles are not differentiable in the pose. In joint space the same problem is
smooth:

    minimise   w1 (t1 + t2) + w2 w' E        (Eq. 8; or Eq. 11's sum of squared target angles)
    over       q (12 target joint angles), t (T_A1, T_A2), s (12 path slacks, s >= |q - q_start|)
    subject to FK_frame3(q) = T_3_in_1                             (6 equalities: position and log3 rotation)
               frame-2 position (FK of arm 1) inside the bounds box
               t_i >= 15 s_k / (8 v_k),  t_i^2 >= 10 s_k / (sqrt 3 a_k)    (the closed forms of Eq. 9)
               t1 + t2 <= T_max,  q within the joint ranges
               d_pair(q(sigma)) >= DI_thred + margin at path samples sigma of both straight segments,
               for every robot-obstacle pair closer than DI_thred + activation there (Coal, exact distances
               with their joint-space gradients, :class:`~taccs.collision.pair_gradients.PairDistances`).

The slacks make the path energy (sum |d|) and the minimum time (a max over joints) linear and smooth (the
problem is :class:`taccs.planning.joint_space.JointSpaceProblem`). With the clearance, the solves are a
trust-region sequence: the rows of pairs that come close are added after each solve, and a step is kept only
if Coal's clearance at the fine samples holds (or improves, from an uncleared start). At the end arm 2 is
re-solved by the analytic IK on the frame-2 pose of arm 1 (the nearest solution), so the FK equality holds to
machine precision; the times are then the closed forms of :func:`taccs.planning.timing.best_times`.

The result is a candidate, not a plan: the caller certifies it.
"""

from __future__ import annotations

import logging
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from taccs.planning.clearance_rows import close_rows, fine_samples
from taccs.planning.joint_space import JointSpaceProblem, solve
from taccs.planning.target_value import OBJECTIVES, Refined, evaluate_target
from taccs.planning.workspace import Workspace
from taccs.settings import ObjectiveSettings, RefineSettings

__all__ = ["refine_target"]

logger = logging.getLogger(__name__)

#: The trust region of the constrained refinement stops shrinking below this [rad].
_MIN_RADIUS = 1e-3
#: Rejected steps in a row from a clear point that end the constrained refinement.
_MAX_REJECTED = 3
#: How far below the accepted level [m] a motion still counts as keeping it (SLSQP's round-off).
_ROUND_OFF = 1e-6
#: A constrained refinement that must end below a bound (``refine_target(bound=...)``) stops above it once a
#: step from a clear point gains less than this fraction of its value (and moves less than half the radius).
_BOUNDED_GAIN = 1e-3
#: Rounds a constrained refinement may spend getting clear from a colliding start (each solve there carries
#: the rows of every overlapping pair; one bi-layer refinement spent 180 s restoring and never got clear).
_MAX_RESTORING = 10


def refine_target(
    ws: Workspace,
    q0: NDArray[np.float64],
    objective: ObjectiveSettings,
    settings: RefineSettings,
    *,
    kind: str = "eq8",
    margin: float = 0.0005,
    clearance: bool = True,
    extra_rows: set[tuple[int, float, int]] | None = None,
    hint: NDArray[np.float64] | None = None,
    bound: float = np.inf,
) -> Refined:
    """Refine target q0 (12,) to a local minimum of the objective under every constraint (module docstring).

    Args:
        ws: the workspace.
        q0: the start, a target configuration (e.g. a screened IK branch combination), shape (12,) [rad].
        objective: weights and energy (Eq. 8).
        settings: iterations, tolerances, clearance sampling.
        kind: ``"eq8"`` (F) or ``"eq11"`` (the bi-layer's layer-1 objective).
        margin: the clearance constraints ask for DI_thred + margin [m].
        clearance: impose the clearance constraints; False solves the kinematic problem alone (cheap: the
            clearance is often not active, which :func:`motion_clearance` then shows).
        extra_rows: clearance rows (segment, sigma, pair index) to impose from the start (e.g. where a
            certificate failed).
        hint: a target whose close rows are imposed from the start too (e.g. the kinematic optimum of the
            same start, which shows where the clearance will bind).
        bound: the value the caller needs the result below (a search's incumbent): the refinement stops above
            it once a step from a clear point gains less than ``_BOUNDED_GAIN`` of its value while moving
            less than half the trust radius. The steps it then leaves out gain tenths of a per cent (the
            rows' levels settling into the margin, a quarter of it per solve): on case 1's bi-layer 3-4 of
            each sweep refinement's 7-15 solves, all of which ended above the incumbent.

    Returns:
        :class:`Refined`: with the clearance constraints, the best point whose motion kept the clearance at
        the fine samples (``ok`` False if none did); ``ok`` reports the kinematic constraints too.
    """
    if kind not in OBJECTIVES:
        raise ValueError(f"kind must be one of {OBJECTIVES}, got {kind!r}")
    prob = JointSpaceProblem(ws, objective, kind, margin)
    q0 = np.asarray(q0, dtype=float).copy()
    fine = fine_samples(settings)
    # Round-off's room: the solves push a colliding start out to the accepted level itself, and land a hair
    # below it (a start so never got clear, and a repair never certified: scene C, viapoint_canopy_backwall).
    level = prob.accepted - _ROUND_OFF
    if not clearance:
        q_free = solve(prob, q0, [], settings)
        return evaluate_target(ws, q0 if q_free is None else q_free, objective, kind)
    # With the clearance: a trust-region sequence of SLSQP solves. The clearance rows are the pairs that
    # come within ``activation`` of the threshold at the current point's motion samples (and at the
    # kinematic optimum ``hint``, which shows where they bind), kept from round to round. A step is taken
    # only if it keeps (or, from an infeasible start, improves) the exact clearance at the fine samples and
    # does not raise the objective; otherwise the trust region shrinks (unless the step came close where
    # no row held it yet: then it is solved again with those rows). SLSQP alone would jump across
    # obstacles that no row yet describes, since the problem is nearly linear.
    # The extra rows' samples count for the clearance of every step (else a start that is clear at the even
    # samples but not there would be "clear" already, and a repair would never move).
    also = frozenset((seg, sigma) for seg, sigma, _ in extra_rows or ())
    # The minima between the samples need keep less than the samples (ACCEPT_MINIMA, ACCEPT_SAMPLES): asking
    # as much there stalled the refinement where a pair's distance has a kink (each step along the boundary
    # moves the kink's minimum to where no row yet holds it, a little below the rows), 2-3 mm (0.8 % of F)
    # above scene C's optimum; asking only the threshold left the certificate no room to prove them.
    slack = prob.accepted - prob.accepted_minima
    rows, least, minima = close_rows(ws, q0, fine, settings.activation, also, slack)
    rows |= extra_rows or set()
    if hint is not None:
        hint_rows, _, hint_minima = close_rows(ws, hint, fine, settings.activation)
        rows |= hint_rows
        minima |= hint_minima
    q = q0
    value = evaluate_target(ws, q, objective, kind).value
    radius = settings.trust_radius
    rejected = 0
    for round_ in range(settings.rounds):
        if least < level and round_ >= _MAX_RESTORING:
            break  # still not clear: restoring from deep in a collision rarely ends anywhere good
        q_new = solve(prob, q, sorted(rows), settings, radius, frozenset(minima))
        if q_new is None:
            radius *= 0.5
            continue
        new_rows, new_least, new_minima = close_rows(ws, q_new, fine, settings.activation, also, slack)
        # A step that comes close where no row held the clearance yet was rejected for want of those rows,
        # which says nothing of a local minimum: the same step is solved again with them, the radius kept.
        # Counting it as a rejection stalled starts where they began (three halvings, each step colliding
        # between the last one's rows): of 9 starts on one face of scene C's box, 1 reached the bi-layer's
        # Eq. 11 optimum that way, 4 this way.
        unseen = not (new_rows <= rows and new_minima <= minima)
        rows |= new_rows
        minima |= new_minima
        new_value = evaluate_target(ws, q_new, objective, kind).value
        feasible_step = new_least >= level and new_value <= value + 1e-12
        restoring = least < level and new_least > least
        moved = float(np.max(np.abs(q_new - q)))
        logger.debug(
            "round %d, radius %.3g: %.7g -> %.7g, least %.4g -> %.4g m, moved %.3g%s",
            round_,
            radius,
            value,
            new_value,
            least,
            new_least,
            moved,
            " (new rows)" if unseen else "",
        )
        if feasible_step or restoring:
            small = least >= level and moved < 0.5 * radius
            converged = small and value - new_value < settings.ftol_outer
            above = small and new_value > bound and value - new_value < _BOUNDED_GAIN * abs(value)
            q, least, value = q_new, new_least, new_value
            if converged or above:
                break
            if moved > 0.5 * radius:
                radius = min(2.0 * radius, np.pi)
            rejected = 0
        elif not unseen:
            radius *= 0.5
            rejected += 1
            # From a clear point a few rejected steps in a row mean a local minimum (up to the rows).
            if radius < _MIN_RADIUS or (least >= level and rejected >= _MAX_REJECTED):
                break
    if least < level:
        # Never got clear (from a colliding start, e.g. a blocked kinematic optimum): no result. Returning
        # the start would put a colliding target at the head of the caller's queue.
        r = evaluate_target(ws, q0, objective, kind)
        return replace(r, ok=False, message=f"the motion never kept the clearance (least {least:.4g} m)")
    return evaluate_target(ws, q, objective, kind)
