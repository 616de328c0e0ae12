"""Single-layer optimisation (Eq. 10, Algorithm A1): the frame-2 pose and both motion times in one PSO.

Variables (8): the six layer-1 variables of Eq. 2 (dx, dy, dz, alpha, beta, gamma) in ``case.bounds``, and
T_A1, T_A2 in [``single_t_lower``, T_max]. Objective: f_s of Eq. 8 (energy term from ``case.objective``).
A particle stands for the best of the up to 64 IK branch combinations of its pose
(:func:`taccs.planning.branches.first_feasible`) that meets every constraint of Eq. 10:

* both IKs exist and every joint of the target lies in its range D. The joint path of each arm is the straight
  segment from start to target (Eq. 9: one T per arm), and D is a box, so the end points inside D imply the
  whole motion inside D: the end points suffice;
* peak |velocity| 15 |d| / (8 T) <= v_max and peak |acceleration| 10 |d| / (sqrt 3 T^2) <= a_max per joint
  (closed forms of Eq. 9);
* T_A1 + T_A2 <= T_max;
* clearance along the whole motion >= DI_thred. Inside the loop: the certified lower bound at
  ``safety.loop_samples`` path samples per arm, then ``loop_samples_fine`` for those that pass (cheap,
  vectorised over the swarm; :func:`taccs.planning.safety.motion_clear`), asked with ``safety.search_margin``.
  A candidate that would become the global best is certified over the whole motion first
  (:func:`taccs.planning.safety.certify_motion`, self-collision included); if that fails it is rejected and
  the particle's next combination is tried. So the global best is always certified.

Half the swarm (``single_init``) starts at Monte-Carlo feasible points (:func:`feasible_start`: the best of
``init_samples`` random poses by Eq. 8 at their shortest times, screened in objective order), the rest
uniformly at random: with no feasible particle to follow, the 8-variable swarm often finds none.

The T part of Eq. 8 is closed form: for a fixed target the best (T_A1, T_A2) are :func:`best_times` (with the
"path" energy the shortest times the limits allow), so the effective search is over the six pose variables.
The PSO still carries T_A1, T_A2 as variables (Algorithm A1); the polish and the returned plan use the closed
form. After the PSO (``PlannerSettings.polish``) up to ``polish_starts`` distinct personal bests (the global
best first) are polished by :func:`lazy_polish` (Nelder-Mead on the pose with the branch combination fixed and
the closed-form times, the sampled motion clearance screened once per round in a batched call;
``polish_method="nelder-mead"`` screens at every evaluation, as before). The results are certified in
increasing objective order and the first certified one that beats the PSO's certified result is returned;
otherwise the PSO's. So the polish never returns a worse or an uncertified plan. Both values are reported.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize, minimize_scalar

from taccs.errors import PlanningError
from taccs.planning.branches import (
    ARM1_GROUP,
    N_COMBOS,
    SwarmTracker,
    arm1_known_bad,
    combo_slots,
    first_feasible,
    screen_global_best,
    solve_branches,
)
from taccs.planning.objectives import ObjectiveSettings, f_s
from taccs.planning.plan import Plan, PlannerSettings
from taccs.planning.pso import PSOSettings, pso_minimize
from taccs.planning.safety import (
    MotionCertificate,
    certify_motion,
    motion_clear,
    motion_clear_detail,
    motion_clear_single_call,
    target_clearance,
)
from taccs.trajectory.quintic import ACCELERATION_PEAK_FACTOR, LIMIT_RTOL, VELOCITY_PEAK_FACTOR

__all__ = [
    "arm_limits_ok",
    "best_times",
    "feasible_start",
    "lazy_polish",
    "min_times",
    "plan_single",
    "polish_starts",
    "single_cheap",
    "single_screen",
]

logger = logging.getLogger(__name__)

Progress = Callable[[str, int, float], None]


# ----------------------------------------------------------------------------------------------------------
# Shared by both planners
# ----------------------------------------------------------------------------------------------------------
def pso_settings(case, layer: str) -> PSOSettings:  # noqa: ANN001
    """PSOSettings of one layer (``layer1``, ``layer2``, ``single``) from the case file."""
    return PSOSettings(**case.pso[layer])


def objective_settings(case) -> ObjectiveSettings:  # noqa: ANN001
    """ObjectiveSettings (w1, w2, w', energy) from the case file."""
    o = case.objective
    return ObjectiveSettings(w1=o["w1"], w2=o["w2"], w_prime=o["w_prime"], energy=o["energy"])


def arm_limits_ok(d: ArrayLike, duration: ArrayLike, v_max: ArrayLike, a_max: ArrayLike) -> NDArray[np.bool_]:
    """Velocity and acceleration limits of one arm's quintic motion (closed forms of Eq. 9), vectorised.

    Args:
        d: joint strokes theta_E - theta_S, shape (..., 6) [rad] (NaN rows are reported False).
        duration: T, shape (...) [s].
        v_max, a_max: limits, shape (6,) [rad/s, rad/s^2].

    Returns:
        Shape (...): 15 |d| / (8 T) <= v_max and 10 |d| / (sqrt 3 T^2) <= a_max for every joint
        (relative slack ``LIMIT_RTOL``, so T = :func:`min_times` passes).
    """
    ad = np.abs(np.asarray(d, dtype=float))
    T = np.asarray(duration, dtype=float)[..., None]
    with np.errstate(divide="ignore", invalid="ignore"):
        v = VELOCITY_PEAK_FACTOR * ad / T
        a = ACCELERATION_PEAK_FACTOR * ad / T**2
        ok = (ad == 0.0) | (
            (v <= np.asarray(v_max) * (1.0 + LIMIT_RTOL)) & (a <= np.asarray(a_max) * (1.0 + LIMIT_RTOL))
        )
    return np.all(ok, axis=-1)


def min_times(d: ArrayLike, v_max: ArrayLike, a_max: ArrayLike) -> NDArray[np.float64]:
    """Shortest T meeting the limits: max_j max(15 |d_j| / (8 v_j), sqrt(10 |d_j| / (sqrt 3 a_j))).

    Shapes: d (..., 6) [rad] -> (...) [s].
    """
    ad = np.abs(np.asarray(d, dtype=float))
    t = np.maximum(VELOCITY_PEAK_FACTOR * ad / v_max, np.sqrt(ACCELERATION_PEAK_FACTOR * ad / a_max))
    return np.max(t, axis=-1)


def best_times(
    case,  # noqa: ANN001
    q_start: ArrayLike,
    q_target: ArrayLike,
    obj: ObjectiveSettings | None = None,
) -> tuple[float, float, bool]:
    """Optimal (T_A1, T_A2) for a fixed geometry: min Eq. 12 + Eq. 13 s.t. limits and T_A1 + T_A2 <= T_max.

    * energy "path": the energy does not depend on T, so T_Ai = T_min,Ai (the limit is active; closed form);
    * energy "effort" (sum (10/7) d^2 / T): T_Ai = max(T_min,Ai, sqrt(w2 w' c_i / w1)); if the sum exceeds
      T_max the constraint is active and T_A1 = T_max sqrt(c1) / (sqrt c1 + sqrt c2), clipped (closed form);
    * any other registered energy: bounded scalar minimisation per arm (and along T_A1 + T_A2 = T_max).

    Returns:
        (T_A1 [s], T_A2 [s], feasible): feasible is False when T_min,A1 + T_min,A2 > T_max.
    """
    obj = obj or objective_settings(case)
    qs = np.asarray(q_start, dtype=float)
    qt = np.asarray(q_target, dtype=float)
    d = [qt[:6] - qs[:6], qt[6:] - qs[6:]]
    tmin = [
        float(min_times(d[k], case.v_max[6 * k : 6 * k + 6], case.a_max[6 * k : 6 * k + 6])) for k in (0, 1)
    ]
    t_max = float(case.T_max)
    if tmin[0] + tmin[1] > t_max * (1.0 + LIMIT_RTOL):
        return tmin[0], tmin[1], False
    term = obj.energy_term()

    def arm_f(k: int, T: float) -> float:
        z = np.zeros(6)
        return float(obj.w1 * T + obj.w2 * obj.w_prime * term(z, d[k], np.asarray(T)))

    if obj.energy == "path" or obj.w2 * obj.w_prime == 0.0:
        return tmin[0], tmin[1], True
    if obj.energy == "effort":
        c = [(10.0 / 7.0) * float(np.sum(dk**2)) for dk in d]
        scale = obj.w2 * obj.w_prime
        t = [
            max(tmin[k], np.sqrt(scale * c[k] / obj.w1) if obj.w1 > 0 else t_max) if c[k] > 0 else tmin[k]
            for k in (0, 1)
        ]
        if t[0] + t[1] > t_max:
            r = np.sqrt(c)
            t1 = t_max * r[0] / (r[0] + r[1]) if r.sum() > 0 else tmin[0]
            t1 = float(np.clip(t1, tmin[0], t_max - tmin[1]))
            t = [t1, t_max - t1]
        return float(t[0]), float(t[1]), True
    t = []
    for k in (0, 1):
        if tmin[k] == 0.0 and not np.any(d[k]):
            t.append(0.0)
            continue
        lo = max(tmin[k], 1e-9)
        res = minimize_scalar(lambda T, k=k: arm_f(k, T), bounds=(lo, t_max), method="bounded")
        t.append(float(res.x) if arm_f(k, res.x) < arm_f(k, lo) else lo)
    if t[0] + t[1] > t_max:
        res = minimize_scalar(
            lambda T1: arm_f(0, T1) + arm_f(1, t_max - T1),
            bounds=(tmin[0], t_max - tmin[1]),
            method="bounded",
        )
        t = [float(res.x), t_max - float(res.x)]
    return t[0], t[1], True


def check_start(case, start_bound: float) -> None:  # noqa: ANN001
    """The motion starts at q_start: raise PlanningError("clearance") if it is already too close."""
    if start_bound < case.clearance_threshold:
        raise PlanningError(
            f"case {case.name}: the start configuration's certified clearance {start_bound * 1e3:.1f} mm is "
            f"below the threshold DI_thred = {case.clearance_threshold * 1e3:.1f} mm, so no motion from it "
            "can meet the clearance constraint",
            constraint="clearance",
        )


def no_feasible_error(case, layer: str, stats: dict[str, int], n_iter: int) -> PlanningError:  # noqa: ANN001
    """PlanningError naming the constraint that kept every particle infeasible in a PSO loop."""
    order = [
        ("ik", "no pose had an IK solution for both arms within the joint ranges"),
        ("limits", "no IK solution met the velocity / acceleration limits and T_A1 + T_A2 <= T_max"),
        (
            "clearance",
            f"no IK solution kept the clearance >= DI_thred = {case.clearance_threshold * 1e3:.1f} mm",
        ),
        ("certification", "no candidate's clearance could be certified over the whole motion"),
    ]
    for key, message in order:
        if stats.get(key, 0) == 0:
            return PlanningError(
                f"case {case.name}, {layer}: {message} in {n_iter} iterations", constraint=key
            )
    return PlanningError(
        f"case {case.name}, {layer}: no feasible particle in {n_iter} iterations", "feasibility"
    )


class CertificationCache:
    """Memo of :func:`certify_motion` by target configuration (the start is fixed per run)."""

    def __init__(self, case, q_start: NDArray[np.float64], settings: PlannerSettings) -> None:  # noqa: ANN001
        self.case = case
        self.q_start = q_start
        self.settings = settings
        self._memo: dict[bytes, MotionCertificate] = {}
        self.calls = 0

    def __call__(self, q_target: NDArray[np.float64]) -> MotionCertificate:
        key = np.ascontiguousarray(q_target, dtype=float).tobytes()
        cert = self._memo.get(key)
        if cert is None:
            self.calls += 1
            cert = certify_motion(self.case, self.q_start, q_target, self.settings.safety)
            self._memo[key] = cert
        return cert


def nelder_mead(
    fun: Callable[[NDArray[np.float64]], float], u0: NDArray[np.float64], settings: PlannerSettings
) -> tuple[NDArray[np.float64], float]:
    """Nelder-Mead in variables scaled to [0, 1]; points outside [0, 1] are infeasible (inf)."""

    def wrapped(u: NDArray[np.float64]) -> float:
        if np.any(u < 0.0) or np.any(u > 1.0):
            return np.inf
        return fun(u)

    f0 = wrapped(u0)
    dim = u0.size
    # A small initial simplex: the PSO's best is close to a local optimum, and a large simplex would mostly
    # probe infeasible points. Steps point inwards at a bound.
    step = 0.02
    simplex = np.repeat(u0[None], dim + 1, axis=0)
    for j in range(dim):
        simplex[j + 1, j] += step if u0[j] + step <= 1.0 else -step
    res = minimize(
        wrapped,
        u0,
        method="Nelder-Mead",
        options={
            "maxfev": int(settings.polish_max_evals),
            "xatol": settings.polish_xatol,
            "fatol": settings.polish_fatol,
            "initial_simplex": simplex,
        },
    )
    if np.isfinite(res.fun) and res.fun < f0:
        return np.asarray(res.x, dtype=float), float(res.fun)
    return u0, f0


#: Fractions of the step from the current point to the cheap optimum screened together when the cheap
#: optimum itself fails the clearance screen (largest first).
BACKTRACK_FRACTIONS = (1.0, 0.7, 0.5, 0.3, 0.15, 0.05)


def lazy_polish(
    cheap: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    screen: Callable[[NDArray[np.float64]], NDArray[np.bool_]],
    u0: NDArray[np.float64],
    f0: float,
    settings: PlannerSettings,
) -> tuple[NDArray[np.float64], float, int]:
    """Nelder-Mead on the cheap objective, the clearance screened lazily (variables scaled to [0, 1]).

    A round runs Nelder-Mead (:func:`nelder_mead`) on the cheap objective alone (IK in the joint ranges, the
    closed-form times and T_max: inf where they fail) from the current point, then screens the result and
    points on the way back to the current point (``BACKTRACK_FRACTIONS``) in ONE batched clearance call,
    moving to the best point that passes. It stops when the cheap optimum itself passes (the clearance is
    not active), nothing improves, or after ``polish_rounds`` rounds. Nelder-Mead's simplex copes with the
    kinks of the objective (a max over joints of the shortest times, sums of |stroke|), which stall a
    compass search (tried); the screen costs one batched call per round instead of one per evaluation.

    Args:
        cheap: (m, dim) -> objective (m,), inf where a cheap constraint fails.
        screen: (k, dim) -> (k,) bool: the in-loop clearance check.
        u0: a screened start (dim,); f0: its objective.
        settings: ``polish_max_evals`` cheap evaluations per round, ``polish_xatol`` / ``polish_fatol``,
            ``polish_rounds``.

    Returns:
        (u, f, rounds): a screened point no worse than the start.
    """
    u, f = np.asarray(u0, dtype=float).copy(), float(f0)
    rounds = 0
    fr = np.asarray(BACKTRACK_FRACTIONS)
    while rounds < settings.polish_rounds:
        rounds += 1
        u_star, f_star = nelder_mead(lambda x: float(cheap(x[None])[0]), u, settings)
        if not f_star < f - settings.polish_fatol:
            break
        pts = np.clip(u[None] + fr[:, None] * (u_star - u)[None], 0.0, 1.0)
        fc = np.asarray(cheap(pts), dtype=float)
        fc[0] = f_star
        idx = np.flatnonzero(np.isfinite(fc) & (fc < f - settings.polish_fatol))
        if idx.size == 0:
            break
        ok = np.asarray(screen(pts[idx]), dtype=bool)
        if not np.any(ok):
            break
        k = idx[ok][np.argmin(fc[idx[ok]])]
        u, f = pts[k].copy(), float(fc[k])
        if k == 0:
            break  # the cheap optimum is screened: the clearance is not active here
    return u, f, rounds


def slsqp_polish(
    batch: Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]],
    u0: NDArray[np.float64],
    settings: PlannerSettings,
    fd_step: float = 1e-6,
    max_iter: int | None = None,
) -> tuple[NDArray[np.float64], float]:
    """SLSQP in variables scaled to [0, 1], with finite differences evaluated in ONE batched call per point.

    Args:
        batch: (m, dim) points -> (objective (m,), constraints (m, k)); feasible means constraints >= 0; an
            invalid point (no IK) has objective inf.
        u0: the start (a feasible point), shape (dim,).
        settings: ``polish_max_evals`` caps the SLSQP iterations (unless ``max_iter`` is given).
        fd_step: forward-difference step in scaled variables.
        max_iter: SLSQP iterations cap.

    Returns:
        (u, f): the best feasible point seen (checked by ``batch`` itself, so it meets the constraints), or
        ``u0`` and its value if SLSQP found nothing better.
    """
    dim = u0.size
    cache: dict[bytes, tuple[float, NDArray, NDArray, NDArray]] = {}
    best = [u0.copy(), np.inf]

    def point(u: NDArray[np.float64]) -> tuple[float, NDArray, NDArray, NDArray]:
        key = np.asarray(u, dtype=float).tobytes()
        hit = cache.get(key)
        if hit is not None:
            return hit
        step = np.where(u + fd_step <= 1.0, fd_step, -fd_step)
        pts = np.vstack([u, u + np.diag(step)])
        f, g = batch(np.clip(pts, 0.0, 1.0))
        g = np.atleast_2d(np.asarray(g, dtype=float).reshape(dim + 1, -1))
        ok = np.isfinite(f) & np.all(np.isfinite(g), axis=1)
        if not ok[0]:
            out = (np.inf, np.zeros(dim), np.full(g.shape[1], -1.0), np.zeros((g.shape[1], dim)))
        else:
            fd = np.where(ok[1:], f[1:], f[0])
            gd = np.where(ok[1:, None], g[1:], g[0])
            out = (float(f[0]), (fd - f[0]) / step, g[0], ((gd - g[0]) / step[:, None]).T)
            if np.all(g[0] >= 0.0) and f[0] < best[1]:
                best[0], best[1] = np.asarray(u, dtype=float).copy(), float(f[0])
        cache[key] = out
        return out

    f0 = point(u0)[0]
    if not np.isfinite(f0):
        return u0, f0
    try:
        minimize(
            lambda u: min(point(u)[0], 1e300),
            u0,
            jac=lambda u: point(u)[1],
            method="SLSQP",
            bounds=[(0.0, 1.0)] * dim,
            constraints=[{"type": "ineq", "fun": lambda u: point(u)[2], "jac": lambda u: point(u)[3]}],
            options={
                "maxiter": int(settings.polish_max_evals if max_iter is None else max_iter),
                "ftol": settings.polish_fatol,
            },
        )
    except (ValueError, FloatingPointError) as exc:  # pragma: no cover - keep the best feasible point seen
        logger.debug("slsqp_polish: %s", exc)
    return best[0], best[1]


def single_cheap(
    case,  # noqa: ANN001
    q_start: NDArray[np.float64],
    obj: ObjectiveSettings,
    pose: NDArray[np.float64],
    combo: int,
) -> NDArray[np.float64]:
    """Eq. 8 at the optimal times (:func:`best_times`) of poses (m, 6) with the branch combination fixed.

    inf where the IK of ``combo`` has no solution in the joint ranges or T_min,A1 + T_min,A2 > T_max (the
    cheap constraints of Eq. 10); the clearance is not checked. Shape (m,).
    """
    qs = q_start
    bs = solve_branches(case, pose)
    ok = bs.valid[:, combo]
    q = np.where(ok[:, None], bs.q[:, combo], qs)
    if obj.energy == "path" or obj.w2 * obj.w_prime == 0.0:
        t1 = min_times(q[:, :6] - qs[:6], case.v_max[:6], case.a_max[:6])
        t2 = min_times(q[:, 6:] - qs[6:], case.v_max[6:], case.a_max[6:])
        ok &= t1 + t2 <= case.T_max * (1.0 + LIMIT_RTOL)
    else:
        tt = [
            best_times(case, qs, qi, obj) if oki else (0.0, 0.0, False) for qi, oki in zip(q, ok, strict=True)
        ]
        t1 = np.array([t[0] for t in tt])
        t2 = np.array([t[1] for t in tt])
        ok &= np.array([t[2] for t in tt], dtype=bool)
    f = f_s(qs[:6], q[:, :6], qs[6:], q[:, 6:], t1, t2, obj)
    return np.where(ok, f, np.inf)


def single_screen(
    case,  # noqa: ANN001
    q_start: NDArray[np.float64],
    pose: NDArray[np.float64],
    combo: int,
    threshold: float,
    settings: PlannerSettings,
) -> NDArray[np.bool_]:
    """The in-loop clearance screen (:func:`motion_clear`) of poses (k, 6) with ``combo``; shape (k,)."""
    bs = solve_branches(case, pose)
    ok = bs.valid[:, combo].copy()
    idx = np.flatnonzero(ok)
    if idx.size:
        ok[idx] = motion_clear(case, q_start, bs.q[idx, combo], threshold, settings.safety)
    return ok


def polish_starts(
    case,  # noqa: ANN001
    q_start: NDArray[np.float64],
    obj: ObjectiveSettings,
    best: tuple[NDArray[np.float64], NDArray[np.float64], int],
    pb_pose: NDArray[np.float64],
    pb_q: NDArray[np.float64],
    pb_combo: NDArray[np.intp],
    pb_value: NDArray[np.float64],
    settings: PlannerSettings,
) -> list[tuple[float, NDArray[np.float64], NDArray[np.float64], int]]:
    """Starting points of the single-layer polish: the global best, then distinct personal bests.

    Ranked by Eq. 8 at their optimal times (:func:`single_cheap`); a personal best counts as distinct when
    its branch combination differs from, or its scaled pose lies farther than ``exclusion_radius`` from,
    every start taken so far. At most ``polish_starts`` rows (f, pose (6,), q (12,), combo), the global best
    first.
    """
    lo, hi = case.bounds[:, 0], case.bounds[:, 1]
    span = np.where(hi > lo, hi - lo, 1.0)
    pose0, q0, c0 = best
    out = [(float(single_cheap(case, q_start, obj, pose0[None], c0)[0]), pose0, q0, c0)]
    have = np.isfinite(pb_value) & (pb_combo >= 0)
    cand = []
    for i in np.flatnonzero(have):
        f = float(single_cheap(case, q_start, obj, pb_pose[i][None], int(pb_combo[i]))[0])
        if np.isfinite(f):
            cand.append((f, pb_pose[i].copy(), pb_q[i].copy(), int(pb_combo[i])))
    for f, pose, q, c in sorted(cand, key=lambda r: r[0]):
        if len(out) >= settings.polish_starts:
            break
        u = (pose - lo) / span
        far = [
            c != c1 or np.linalg.norm(u - (p1 - lo) / span) > settings.exclusion_radius
            for _, p1, _, c1 in out
        ]
        if all(far):
            out.append((f, pose, q, c))
    return out


def feasible_start(
    case,  # noqa: ANN001
    n: int,
    rng: np.random.Generator,
    threshold: float,
    settings: PlannerSettings,
    start_bound: float | None = None,
    layer1: bool = False,
    check: str = "motion",
) -> NDArray[np.float64] | None:
    """Monte-Carlo feasible starting points, best objective first (sampling Section 4's feasible space).

    ``settings.init_samples`` (``single_init_samples`` for the single planner) poses are drawn uniformly in
    ``case.bounds`` and all their IK branch
    combinations evaluated with the cheap quantities only (IK in the joint ranges, the shortest times the
    limits allow, T_max) in one batched call; the (pose, combination) pairs are then checked in increasing
    objective order, ``2 n`` at a time (one batched clearance call per chunk, at most one pair per pose),
    until ``n`` pass or ``init_max_checks`` pairs were checked. Without such points a swarm has no feasible
    particle to follow and, in 8 variables, often finds none (seen on case 1); ranking by the objective
    first makes them good ones as well.

    Args:
        n: points wanted.
        threshold: clearance asked for [m].
        start_bound: unused (kept for callers that pass the start's lower bound).
        layer1: objective f_B-1 (Eq. 11) and rows are poses only; else Eq. 8 at T_Ai = T_min,Ai and rows are
            (pose, T_A1, T_A2).
        check: ``"motion"``: the in-loop sampled motion clearance (:func:`motion_clear_detail`);
            ``"gate"``: DI_E and layer 1's gate (:func:`motion_clear_single_call` at
            ``layer1_gate_samples``, then ``layer1_gate_fine`` points per arm); ``"target"``: DI_E only.

    Returns:
        Up to ``n`` rows, shape (k, 8) (poses (k, 6) with ``layer1``), the best first; None if none passed.
    """
    obj = objective_settings(case)
    qs = np.asarray(case.q_start, dtype=float)
    lo, hi = case.bounds[:, 0], case.bounds[:, 1]
    n_samples = settings.init_samples if layer1 else settings.single_init_samples
    pose = lo + rng.random((int(n_samples), 6)) * (hi - lo)
    bs = solve_branches(case, pose)
    qz = np.where(bs.valid[..., None], bs.q, qs)
    t1 = min_times(qz[..., :6] - qs[:6], case.v_max[:6], case.a_max[:6])
    t2 = min_times(qz[..., 6:] - qs[6:], case.v_max[6:], case.a_max[6:])
    if layer1:
        values = np.sqrt(np.sum(qz**2, axis=-1))
    else:
        values = f_s(qs[:6], qz[..., :6], qs[6:], qz[..., 6:], t1, t2, obj)
    key = np.where(bs.valid & (t1 + t2 <= case.T_max), values, np.inf).ravel()
    order = np.argsort(key, kind="stable")
    order = order[np.isfinite(key[order])]
    used = np.zeros(pose.shape[0], dtype=bool)
    alive = np.ones(order.size, dtype=bool)
    found: list[tuple[float, NDArray[np.float64]]] = []
    n_checked = 0
    chunk = max(2 * int(n), 4)
    while len(found) < n and n_checked < settings.init_max_checks:
        # The next pairs in objective order, at most one per pose not yet taken (its best unchecked pair).
        live = np.flatnonzero(alive)
        pose_of = order[live] // N_COMBOS
        _, first = np.unique(pose_of, return_index=True)
        first = np.sort(first[~used[pose_of[first]]])[:chunk]
        if first.size == 0:
            break
        alive[live[first]] = False
        take = order[live[first]]
        rows, cols = np.divmod(take, N_COMBOS)
        q = bs.q[rows, cols]
        if check == "motion":
            ok = motion_clear_detail(case, qs, q, threshold, settings.safety)[0]
        else:
            ok = target_clearance(case, q, cap=threshold) >= threshold
            if check == "gate":
                for n_gate in (settings.layer1_gate_samples, settings.layer1_gate_fine):
                    idx = np.flatnonzero(ok)
                    if idx.size and n_gate > 0:
                        ok[idx] = motion_clear_single_call(case, qs, q[idx], threshold, n_gate)[0]
        n_checked += rows.size
        for k in np.flatnonzero(ok):
            r, c = int(rows[k]), int(cols[k])
            if used[r] or len(found) >= n:
                continue
            used[r] = True
            row = pose[r] if layer1 else np.concatenate([pose[r], [t1[r, c], t2[r, c]]])
            found.append((float(values[r, c]), row))
    if not found:
        return None
    found.sort(key=lambda item: item[0])
    return np.array([x for _, x in found])


# ----------------------------------------------------------------------------------------------------------
# Algorithm A1
# ----------------------------------------------------------------------------------------------------------
def plan_single(
    case,  # noqa: ANN001
    seed: int | None = None,
    progress: Progress | None = None,
    settings: PlannerSettings | None = None,
) -> Plan:
    """Plan with the single-layer optimisation (Eq. 10, Algorithm A1); see the module docstring.

    Args:
        case: a loaded :class:`taccs.case.Case` (with its robot).
        seed: PSO seed (None: fresh entropy).
        progress: called as ``progress("single", iteration, best_value)`` after each PSO iteration.
        settings: planner settings.

    Returns:
        The certified :class:`Plan`.

    Raises:
        PlanningError: naming the constraint that could not be met.
    """
    from taccs.planning.plan import make_plan

    t0 = time.perf_counter()
    st = settings or PlannerSettings()
    obj = objective_settings(case)
    pso_st = pso_settings(case, "single")
    qs = np.asarray(case.q_start, dtype=float)
    # The search asks for a small margin above DI_thred so that the certificate between samples has room.
    thr = float(case.clearance_threshold) + st.safety.search_margin
    start_lb = float(target_clearance(case, qs[None])[0])
    check_start(case, start_lb)
    certify = CertificationCache(case, qs, st)
    v1, a1, v2, a2 = case.v_max[:6], case.a_max[:6], case.v_max[6:], case.a_max[6:]
    t_lo = float(st.single_t_lower)
    bounds = np.vstack([case.bounds, [[t_lo, case.T_max], [t_lo, case.T_max]]])
    tracker = SwarmTracker(pso_st.n_particles, "single", progress)
    stats = {"ik": 0, "limits": 0, "clearance": 0, "certification": 0}
    rows_all = np.arange(pso_st.n_particles)
    # Mirror of the personal bests' poses (the PSO keeps them private): the polish's other starting points.
    pb_x = np.zeros((pso_st.n_particles, 6))
    pb_q = np.zeros((pso_st.n_particles, 12))
    pb_c = np.full(pso_st.n_particles, -1)

    def objective(x: NDArray[np.float64]) -> tuple[NDArray, NDArray, dict]:
        n = x.shape[0]
        pose, T1, T2 = x[:, :6], x[:, 6], x[:, 7]
        bs = solve_branches(case, pose)
        valid = bs.valid
        qz = np.where(valid[..., None], bs.q, qs)
        d1 = qz[..., :6] - qs[:6]
        d2 = qz[..., 6:] - qs[6:]
        values = f_s(qs[:6], qz[..., :6], qs[6:], qz[..., 6:], T1[:, None], T2[:, None], obj)
        cheap = valid & arm_limits_ok(d1, T1[:, None], v1, a1) & arm_limits_ok(d2, T2[:, None], v2, a2)
        cheap &= (T1 + T2 <= case.T_max * (1.0 + 1e-12))[:, None]
        stats["ik"] += int(valid.sum())
        stats["limits"] += int(cheap.sum())

        def expensive(r: NDArray[np.intp], c: NDArray[np.intp]) -> tuple[NDArray, NDArray]:
            ok, arm1_fails = motion_clear_detail(case, qs, bs.q[r, c], thr, st.safety)
            stats["clearance"] += int(ok.sum())
            return ok, arm1_known_bad(valid.shape, r, c, arm1_fails)

        limit = tracker.personal_best[:n] if st.prune else None
        choice, best = first_feasible(values, cheap, expensive, limit=limit, group=ARM1_GROUP)

        # Certify every candidate that would become the new global best, least value first.
        def certified(i: int, c: int) -> tuple[bool, NDArray[np.intp]]:
            return bool(certify(bs.q[i, c]).ok), np.array([c])

        budget = st.max_certifications
        stats["certification"] += screen_global_best(
            choice, best, tracker.global_best, budget, certified, values, cheap, expensive, limit
        )
        feasible = choice >= 0
        rows = rows_all[:n]
        q_chosen = bs.q[rows, np.maximum(choice, 0)]
        better = feasible & (best < tracker.personal_best[:n])
        pb_x[:n][better], pb_q[:n][better], pb_c[:n][better] = pose[better], q_chosen[better], choice[better]
        tracker.update(best, feasible)
        return best, feasible, {"combo": choice, "q": q_chosen}

    rng = np.random.default_rng(seed)
    initial = None
    if st.single_init > 0:
        initial = feasible_start(case, int(np.ceil(st.single_init * pso_st.n_particles)), rng, thr, st)
        if initial is not None:
            initial[:, 6:] = np.clip(initial[:, 6:], t_lo, case.T_max)
    try:
        res = pso_minimize(objective, bounds, pso_st, rng=rng, initial=initial)
    except PlanningError as exc:
        if exc.constraint == "feasibility":
            raise no_feasible_error(case, "single-layer PSO", stats, tracker.iteration) from None
        raise
    combo = int(res.info["combo"])
    q_pso = np.asarray(res.info["q"], dtype=float)
    pose_pso = res.x[:6]
    f_pso = float(res.f)

    # Polish: the same geometry with optimal times first (certified already), then a local search on the pose
    # from the global best and other distinct personal bests; the best certified result is kept.
    T1b, T2b, ok_t = best_times(case, qs, q_pso, obj)
    if not ok_t:  # pragma: no cover - the PSO's point meets T_max
        T1b, T2b = float(res.x[6]), float(res.x[7])
    f_best = float(f_s(qs[:6], q_pso[:6], qs[6:], q_pso[6:], T1b, T2b, obj))
    if f_best > f_pso:
        T1b, T2b, f_best = float(res.x[6]), float(res.x[7]), f_pso
    pose_best, q_best, combo_best, cert = pose_pso, q_pso, combo, certify(q_pso)
    n_polished = 0
    if st.polish:
        lo, hi = case.bounds[:, 0], case.bounds[:, 1]
        span = np.where(hi > lo, hi - lo, 1.0)
        starts = polish_starts(
            case, qs, obj, (pose_pso, q_pso, combo), pb_x, pb_q, pb_c, tracker.personal_best, st
        )
        results = []
        for f0, pose0, _, c0 in starts:
            u0 = np.clip((pose0 - lo) / span, 0.0, 1.0)
            if st.polish_method == "lazy":
                u, f_pol, _ = lazy_polish(
                    lambda u, c0=c0: single_cheap(case, qs, obj, lo + u * span, c0),
                    lambda u, c0=c0: single_screen(case, qs, lo + u * span, c0, thr, st),
                    u0,
                    f0,
                    st,
                )
            else:

                def polish_f(u: NDArray[np.float64], c0: int = c0) -> float:
                    p = lo + u[None] * span
                    f = single_cheap(case, qs, obj, p, c0)[0]
                    if not np.isfinite(f) or not single_screen(case, qs, p, c0, thr, st)[0]:
                        return np.inf
                    return float(f)

                u, f_pol = nelder_mead(polish_f, u0, st)
            n_polished += 1
            results.append((f_pol, lo + u * span, c0))
        # Certify in increasing objective; the first certified one that beats the PSO's result wins.
        for f_pol, p, c0 in sorted(results, key=lambda r: r[0]):
            if not f_pol < f_best - 1e-12:
                break
            q = solve_branches(case, p[None]).q[0, c0]
            c = certify(q)
            if c.ok:
                t1, t2, _ = best_times(case, qs, q, obj)
                pose_best, q_best, combo_best, cert, T1b, T2b = p, q, c0, c, t1, t2
                f_best = float(f_s(qs[:6], q[:6], qs[6:], q[6:], t1, t2, obj))
                break
            logger.info("single: polished result not certified (%s); trying the next", c.reason)
    if not cert.ok:  # pragma: no cover - the global best is certified in the loop
        raise PlanningError(f"case {case.name}: {cert.reason}", constraint=cert.constraint)
    i1, i2 = combo_slots(combo_best)
    return make_plan(
        case,
        method="single",
        seed=seed,
        q_target=q_best,
        frame2_pose=pose_best,
        branch=(int(i1), int(i2)),
        T_A1=T1b,
        T_A2=T2b,
        objective=f_best,
        objectives={"single": {"pso": f_pso, "polished": f_best, "polish_starts": n_polished}},
        certificate=cert,
        history={"single": res.history.tolist()},
        iterations={"single": int(res.n_iterations)},
        restarts=0,
        t0=t0,
        settings=st,
    )
