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
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from taccs.description.joints import ARM1, ARM2, N_JOINTS
from taccs.kinematics.pose import frame2_params
from taccs.planning.joint_space import JointSpaceProblem, full_angle_range, segment_configs, solve
from taccs.planning.objectives import f_b1, f_s
from taccs.planning.timing import best_times
from taccs.planning.workspace import Workspace
from taccs.settings import ObjectiveSettings, RefineSettings

__all__ = [
    "OBJECTIVES",
    "Refined",
    "branch_of",
    "check_target",
    "close_rows_at",
    "evaluate_target",
    "motion_clearance",
    "objective_value",
    "refine_target",
]

logger = logging.getLogger(__name__)

#: What a refinement minimises: Eq. 8 with its optimal times, or Eq. 11 (layer 1 of the bi-layer method).
OBJECTIVES = ("eq8", "eq11")
#: Largest FK error accepted after the final IK projection [m or rad].
_FK_TOL = 1e-9
#: The trust region of the constrained refinement stops shrinking below this [rad].
_MIN_RADIUS = 1e-3
#: Rejected steps in a row from a clear point that end the constrained refinement.
_MAX_REJECTED = 3
#: How far below the accepted level [m] a motion still counts as keeping it (SLSQP's round-off).
_ROUND_OFF = 1e-6
#: Steps of the search for a pair's true minimum between the samples (:func:`_pair_minima`).
_MINIMUM_STEPS = 4
#: A constrained refinement that must end below a bound (``refine_target(bound=...)``) stops above it once a
#: step from a clear point gains less than this fraction of its value (and moves less than half the radius).
_BOUNDED_GAIN = 1e-3
#: Rounds a constrained refinement may spend getting clear from a colliding start (each solve there carries
#: the rows of every overlapping pair; one bi-layer refinement spent 180 s restoring and never got clear).
_MAX_RESTORING = 10


@dataclass(frozen=True)
class Refined:
    """A refined target configuration.

    Attributes:
        q: target configuration, shape (12,) [rad].
        times: its optimal (T_A1, T_A2) [s].
        value: the refined objective (Eq. 8 value, or Eq. 11's f_b1) at ``q`` with ``times``.
        ok: the result meets the kinematic constraints (FK, box, ranges, T_max) and the sampled clearance.
        message: why not, when ``ok`` is False.
    """

    q: NDArray[np.float64]
    times: NDArray[np.float64]
    value: float
    ok: bool
    message: str = ""


def objective_value(
    ws: Workspace, q: NDArray[np.float64], objective: ObjectiveSettings, kind: str = "eq8"
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """Objective value, optimal times and feasibility of targets q (..., 12).

    ``kind`` ``"eq8"``: f_s (Eq. 8) at the optimal times; ``"eq11"``: f_b1 (Eq. 11).
    Returns values (...), times (..., 2) [s], feasible (...) (T_min,A1 + T_min,A2 <= T_max).
    """
    p = ws.problem
    times, feasible = best_times(p.q_start, q, p.v_max, p.a_max, p.T_max, objective)
    if kind == "eq11":
        value = f_b1(q[..., ARM1], q[..., ARM2])
    else:
        qs = p.q_start
        value = f_s(qs[ARM1], q[..., ARM1], qs[ARM2], q[..., ARM2], times[..., 0], times[..., 1], objective)
    return np.where(feasible, value, np.inf), times, feasible


def _close_rows(
    ws: Workspace,
    q: NDArray[np.float64],
    n_samples: int,
    reach: float,
    also: frozenset[tuple[int, float]] = frozenset(),
    slack: float = 0.0,
) -> tuple[set[tuple[int, float, int]], float, set[tuple[int, float, int]]]:
    """(segment, sigma, pair) rows whose exact distance is below DI_thred + reach, and the least distance, at
    ``n_samples`` even samples per segment and the (segment, sigma) samples ``also``, and at the close pairs'
    minima between them (counted ``slack`` [m] higher); and the rows at those minima (a subset)."""
    qs = ws.problem.q_start
    sigma = np.linspace(0.0, 1.0, n_samples)
    rows: set[tuple[int, float, int]] = set()
    minima: set[tuple[int, float, int]] = set()
    least = np.inf
    level = ws.problem.clearance_threshold + reach
    half_h = 0.5 * ws.problem.slice_spacing
    for seg in (0, 1):
        sig = np.union1d(sigma, [t for s_, t in also if s_ == seg])
        sig = sig[1:] if seg == 0 else sig  # sigma 0 of segment 0 is the start: it cannot be changed
        configs = segment_configs(qs, q, seg, sig)
        # The envelope bounds every true distance from below by DI - h/2: far configurations need no Coal.
        di = ws.clearance.distance_batch(configs, cap=level + half_h).distance
        near = di - half_h < level
        if not np.all(near):
            least = min(least, level)  # the others are known to be >= level
        if not np.any(near):
            continue
        d = np.full((len(sig), len(ws.pairs)), np.inf)
        d[near] = ws.pairs.all_distances(configs[near])
        least = min(least, float(d.min()))
        # Along the segment a pair's distance is smooth: constraining it at its local minima keeps it above
        # the level (the exchange rounds add the minima that move to new samples).
        padded = np.vstack([np.full((1, d.shape[1]), np.inf), d, np.full((1, d.shape[1]), np.inf)])
        minimum = (d <= padded[:-2]) & (d <= padded[2:]) & (d < level)
        for i, c in zip(*np.nonzero(minimum), strict=True):
            rows.add((seg, float(sig[i]), int(c)))
        # The true minimum of a pair lies between samples, and near an obstacle's edge it dips steeply (on
        # scene A 6 mm below the samples, within 1/64 of sigma): locate it (:func:`_pair_minima`), count
        # its distance in ``least`` (else a step is accepted whose motion dips below the threshold between
        # samples, and the certificate refuses it) and impose a row there.
        # A minimum at a segment's end sample is searched for too, on its one side: the distance can turn
        # just before the end (scene A: 1.7 mm below the last sample, at sigma 0.993). So is one whose
        # neighbour is far (not evaluated here; _pair_minima evaluates the bracket's ends itself): on scene
        # A a pair fell from 126 mm to 86 mm between samples, its neighbour beyond the envelope's reach.
        i_min, c_min = np.nonzero(minimum)
        if i_min.size:
            sig_star, d_star = _pair_minima(ws, seg, q, sig, d, i_min, c_min)
            least = min(least, float(d_star.min()) + slack)
            moved = sig_star != sig[i_min]  # else the minimum is the sample itself
            for t, c in zip(sig_star[moved].tolist(), c_min[moved].tolist(), strict=True):
                minima.add((seg, round(t, 6), int(c)))
    return rows | minima, least, minima


def _pair_minima(
    ws: Workspace,
    seg: int,
    q: NDArray[np.float64],
    sig: NDArray[np.float64],
    d: NDArray[np.float64],
    i_min: NDArray[np.intp],
    c_min: NDArray[np.intp],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Where between its neighbouring samples each sampled minimum ``d[i_min, c_min]`` of a pair's exact
    distance along segment ``seg`` really lies, and its distance there: shapes (K,), (K,) [-, m]. A minimum
    at an end sample is searched for between it and its one neighbour.

    Near an obstacle's edge the distance along a segment has a kink (a V), where parabolic interpolation
    converges slowly: the bracket is cut instead where the tangents at its ends meet (exact for a V, and
    superlinear on a smooth minimum), the slope being Coal's gradient along the segment. All K minima are
    searched at once, one batch of :meth:`~taccs.collision.pair_gradients.PairDistances.evaluate` per step.
    """
    qs = ws.problem.q_start
    stroke = np.zeros(N_JOINTS)
    arm = ARM1 if seg == 0 else ARM2
    stroke[arm] = q[arm] - qs[arm]  # d config / d sigma on this segment
    k = i_min.size
    select = np.zeros((3 * k, len(ws.pairs)), dtype=bool)
    select[np.arange(3 * k), np.tile(c_min, 3)] = True

    def value_slope(s: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        n = s.size
        rows = np.arange(n)
        dist, grad = ws.pairs.evaluate(segment_configs(qs, q, seg, s), select[:n], gradient=True)
        cols = np.tile(c_min, n // k)
        return dist[rows, cols], grad[rows, cols] @ stroke

    last = len(sig) - 1
    x3 = np.concatenate([sig[np.maximum(i_min - 1, 0)], sig[i_min], sig[np.minimum(i_min + 1, last)]])
    y3, s3 = value_slope(x3)
    (xa, xb, xc), (ya, yb, yc), (sa, sb, sc) = x3.reshape(3, k), y3.reshape(3, k), s3.reshape(3, k)
    best_x, best_y = xb.copy(), yb.copy()
    # The half of the bracket that the middle sample's slope points into.
    down = sb < 0.0
    xa, ya, sa = np.where(down, xb, xa), np.where(down, yb, ya), np.where(down, sb, sa)
    xc, yc, sc = np.where(down, xc, xb), np.where(down, yc, yb), np.where(down, sc, sb)
    for _ in range(_MINIMUM_STEPS):
        with np.errstate(divide="ignore", invalid="ignore"):
            u = (yc - ya + sa * xa - sc * xc) / (sa - sc)
        ok = (sa < 0.0) & (sc > 0.0) & (u > xa) & (u < xc)
        u = np.where(ok, u, 0.5 * (xa + xc))
        yu, su = value_slope(u)
        better = yu < best_y
        best_x, best_y = np.where(better, u, best_x), np.where(better, yu, best_y)
        left = su < 0.0  # the minimum lies right of u
        xa, ya, sa = np.where(left, u, xa), np.where(left, yu, ya), np.where(left, su, sa)
        xc, yc, sc = np.where(left, xc, u), np.where(left, yc, yu), np.where(left, sc, su)
    return best_x, best_y


def close_rows_at(
    ws: Workspace, q: NDArray[np.float64], segment: int, sigma: float, settings: RefineSettings
) -> set[tuple[int, float, int]]:
    """Clearance rows at ``sigma`` of a segment and its two neighbours at the fine spacing: the pairs there
    closer than DI_thred + activation (for a certificate that failed near ``sigma``)."""
    step = 1.0 / (4 * (settings.constraint_samples - 1))
    sig = np.unique(np.clip([sigma - step, sigma, sigma + step], 0.0, 1.0))
    if segment == 0:
        sig = sig[sig > 0.0]
    d = ws.pairs.all_distances(segment_configs(ws.problem.q_start, q, segment, sig))
    level = ws.problem.clearance_threshold + settings.activation
    return {(segment, float(sig[i]), int(c)) for i, c in zip(*np.nonzero(d < level), strict=True)}


def motion_clearance(ws: Workspace, q: NDArray[np.float64], settings: RefineSettings, reach: float) -> float:
    """Least exact distance [m] along the two straight motions to target q at the refinement's fine samples,
    or DI_thred + ``reach`` if the motion stays farther than that from every obstacle."""
    least = _close_rows(ws, q, 4 * (settings.constraint_samples - 1) + 1, reach)[1]
    return min(least, ws.problem.clearance_threshold + reach)


def check_target(ws: Workspace, q: NDArray[np.float64]) -> str:
    """Why target q (12,) violates a kinematic constraint (FK, frame-2 box, joint ranges), or ""."""
    p = ws.problem
    if np.any(q < p.joint_lower - 1e-12) or np.any(q > p.joint_upper + 1e-12):
        return "a target joint is outside its range"
    T2, T3 = ws.robot.fk(q)
    if np.abs(T3 - p.target).max() > _FK_TOL:
        return f"FK of the target misses the task pose by {np.abs(T3 - p.target).max():.2e}"
    if np.any(T2[:3, 3] < p.bounds[:3, 0] - 1e-12) or np.any(T2[:3, 3] > p.bounds[:3, 1] + 1e-12):
        return "frame 2 is outside the bounds box"
    x = frame2_params(T2)
    lo, hi = p.bounds[3:, 0], p.bounds[3:, 1]
    full = full_angle_range(p.bounds[3:])
    if np.any(~full & ((x[3:] < lo - 1e-12) | (x[3:] > hi + 1e-12))):
        return "the frame-2 orientation is outside the bounds"
    return ""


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
    fine = 4 * (settings.constraint_samples - 1) + 1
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
    rows, least, minima = _close_rows(ws, q0, fine, settings.activation, also, slack)
    rows |= extra_rows or set()
    if hint is not None:
        hint_rows, _, hint_minima = _close_rows(ws, hint, fine, settings.activation)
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
        new_rows, new_least, new_minima = _close_rows(ws, q_new, fine, settings.activation, also, slack)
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


def evaluate_target(
    ws: Workspace, q: NDArray[np.float64], objective: ObjectiveSettings, kind: str = "eq8"
) -> Refined:
    """A target q (12,) as a :class:`Refined`: its objective, optimal times and kinematic feasibility."""
    value, times, feasible = objective_value(ws, q, objective, kind)
    message = check_target(ws, q)
    if not message and not feasible:
        message = "T_min,A1 + T_min,A2 exceeds T_max"
    return Refined(q=q, times=times, value=float(value), ok=not message, message=message)


def branch_of(ws: Workspace, q: NDArray[np.float64]) -> tuple[int, int]:
    """The IK branch slots (arm 1, arm 2) that reproduce target q (12,) (the nearest solution of each arm)."""
    robot = ws.robot
    T2 = robot.arm1.fk(q[ARM1])
    slots = []
    for arm, T in ((robot.arm1, T2), (robot.arm2, robot.arm2_target(T2, ws.problem.target))):
        sol, valid = arm.ik_batch(T[None])
        err = np.where(
            valid[0], np.nansum(np.abs(sol[0] - q[ARM1 if arm is robot.arm1 else ARM2]), axis=1), np.inf
        )
        slots.append(int(np.argmin(err)))
    return slots[0], slots[1]
