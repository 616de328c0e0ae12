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

Half the swarm (``single_init``) starts at Monte-Carlo feasible points (:func:`feasible_start`), the rest
uniformly at random: with no feasible particle to follow, the 8-variable swarm often finds none.

After the PSO the best particle is polished (``PlannerSettings.polish``): Nelder-Mead over the pose with the
branch combination fixed, the times set to their optimum for that geometry (:func:`best_times`; closed form
for the "path" and "effort" energies), infeasible points rejected. The polished result is certified again; if
that fails the PSO's result is kept. Both values are reported.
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
    SwarmTracker,
    arm1_known_bad,
    combo_slots,
    first_feasible,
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
    target_clearance,
)
from taccs.trajectory.quintic import ACCELERATION_PEAK_FACTOR, LIMIT_RTOL, VELOCITY_PEAK_FACTOR

__all__ = ["arm_limits_ok", "best_times", "min_times", "plan_single"]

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


def slsqp_polish(
    batch: Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]],
    u0: NDArray[np.float64],
    settings: PlannerSettings,
    fd_step: float = 1e-6,
) -> tuple[NDArray[np.float64], float]:
    """SLSQP in variables scaled to [0, 1], with finite differences evaluated in ONE batched call per point.

    Args:
        batch: (m, dim) points -> (objective (m,), constraints (m, k)); feasible means constraints >= 0; an
            invalid point (no IK) has objective inf.
        u0: the start (a feasible point), shape (dim,).
        settings: ``polish_max_evals`` caps the SLSQP iterations.
        fd_step: forward-difference step in scaled variables.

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
            options={"maxiter": int(settings.polish_max_evals), "ftol": settings.polish_fatol},
        )
    except (ValueError, FloatingPointError) as exc:  # pragma: no cover - keep the best feasible point seen
        logger.debug("slsqp_polish: %s", exc)
    return best[0], best[1]


def feasible_start(
    case,  # noqa: ANN001
    n: int,
    rng: np.random.Generator,
    threshold: float,
    settings: PlannerSettings,
    start_bound: float,
    batch: int = 128,
    max_batches: int = 16,
    layer1: bool = False,
) -> NDArray[np.float64] | None:
    """Monte-Carlo feasible points for the single-layer swarm (the sampling of Section 4's feasible space).

    Poses are drawn uniformly in ``case.bounds``; a pose is kept when one of its IK branch combinations meets
    every constraint of Eq. 10 with the shortest times the limits allow (T_Ai = T_min,Ai) at the in-loop
    sampling (:func:`taccs.planning.safety.motion_clear`). Without such points the swarm has no feasible
    particle to follow and, in 8 variables, often finds none (seen on case 1).

    With ``layer1`` the objective is f_B-1 (Eq. 11) and the rows are poses only (the bi-layer re-runs).

    Returns:
        Up to ``n`` rows (it stops once ``n // 3`` are found) (pose, T_A1, T_A2), shape (k, 8) (poses (k, 6)
        with ``layer1``), the best first; None if none was found.
    """
    obj = objective_settings(case)
    qs = np.asarray(case.q_start, dtype=float)
    v1, a1, v2, a2 = case.v_max[:6], case.a_max[:6], case.v_max[6:], case.a_max[6:]
    lo, hi = case.bounds[:, 0], case.bounds[:, 1]
    found: list[tuple[float, NDArray[np.float64]]] = []
    for _ in range(max_batches):
        pose = lo + rng.random((batch, 6)) * (hi - lo)
        bs = solve_branches(case, pose)
        qz = np.where(bs.valid[..., None], bs.q, qs)
        t1 = min_times(qz[..., :6] - qs[:6], v1, a1)
        t2 = min_times(qz[..., 6:] - qs[6:], v2, a2)
        if layer1:
            values = np.where(bs.valid, np.sqrt(np.sum(qz**2, axis=-1)), np.inf)
        else:
            values = f_s(qs[:6], qz[..., :6], qs[6:], qz[..., 6:], t1, t2, obj)
        cheap = bs.valid & (t1 + t2 <= case.T_max)

        def expensive(r: NDArray[np.intp], c: NDArray[np.intp], bs=bs) -> tuple[NDArray, NDArray]:
            ok, arm1_fails = motion_clear_detail(case, qs, bs.q[r, c], threshold, settings.safety)
            return ok, arm1_known_bad(bs.valid.shape, r, c, arm1_fails)

        choice, best = first_feasible(values, cheap, expensive)
        for i in np.flatnonzero(choice >= 0):
            c = choice[i]
            row = pose[i] if layer1 else np.concatenate([pose[i], [t1[i, c], t2[i, c]]])
            found.append((float(best[i]), row))
        # A few feasible particles are enough for the others to follow (the social term); stop early.
        if len(found) >= max(1, n // 3):
            break
    if not found:
        return None
    found.sort(key=lambda item: item[0])
    return np.array([x for _, x in found[:n]])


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
        choice, best = first_feasible(values, cheap, expensive, limit=limit)
        # Certify every candidate that would become the new global best, least value first.
        excluded = np.zeros_like(cheap)
        n_cert = 0
        while True:
            cand = np.flatnonzero((choice >= 0) & (best < tracker.global_best))
            if cand.size == 0:
                break
            i = int(cand[np.argmin(best[cand])])
            if n_cert >= st.max_certifications:
                # Budget spent: report the remaining would-be global bests infeasible this iteration (they
                # keep flying; nothing uncertified becomes the global best).
                choice[cand], best[cand] = -1, np.inf
                break
            n_cert += 1
            if certify(bs.q[i, choice[i]]).ok:
                stats["certification"] += 1
                break
            excluded[i, choice[i]] = True
            ci, bi = first_feasible(
                values[i : i + 1],
                cheap[i : i + 1],
                lambda r, c, i=i: expensive(np.full_like(r, i), c),
                limit=None if limit is None else limit[i : i + 1],
                excluded=excluded[i : i + 1],
            )
            choice[i], best[i] = ci[0], bi[0]
        feasible = choice >= 0
        rows = rows_all[:n]
        q_chosen = bs.q[rows, np.maximum(choice, 0)]
        tracker.update(best, feasible)
        return best, feasible, {"combo": choice, "q": q_chosen}

    rng = np.random.default_rng(seed)
    initial = None
    if st.single_init > 0:
        initial = feasible_start(
            case, int(np.ceil(st.single_init * pso_st.n_particles)), rng, thr, st, start_lb
        )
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

    # Polish: the same geometry with optimal times first (certified already), then Nelder-Mead on the pose.
    T1b, T2b, ok_t = best_times(case, qs, q_pso, obj)
    if not ok_t:  # pragma: no cover - the PSO's point meets T_max
        T1b, T2b = float(res.x[6]), float(res.x[7])
    f_best = float(f_s(qs[:6], q_pso[:6], qs[6:], q_pso[6:], T1b, T2b, obj))
    if f_best > f_pso:
        T1b, T2b, f_best = float(res.x[6]), float(res.x[7]), f_pso
    pose_best, q_best, cert = pose_pso, q_pso, certify(q_pso)
    if st.polish:
        lo, hi = case.bounds[:, 0], case.bounds[:, 1]
        span = np.where(hi > lo, hi - lo, 1.0)

        def polish_f(u: NDArray[np.float64]) -> float:
            p = lo + u * span
            b = solve_branches(case, p[None])
            if not b.valid[0, combo]:
                return np.inf
            q = b.q[0, combo]
            t1, t2, ok = best_times(case, qs, q, obj)
            if not ok:
                return np.inf
            if not motion_clear(case, qs, q[None], thr, st.safety, start_lb)[0]:
                return np.inf
            return float(f_s(qs[:6], q[:6], qs[6:], q[6:], t1, t2, obj))

        u0 = np.clip((pose_pso - lo) / span, 0.0, 1.0)
        u, f_pol = nelder_mead(polish_f, u0, st)
        if f_pol < f_best - 1e-12:
            p = lo + u * span
            q = solve_branches(case, p[None]).q[0, combo]
            c = certify(q)
            if c.ok:
                t1, t2, _ = best_times(case, qs, q, obj)
                pose_best, q_best, cert, T1b, T2b, f_best = p, q, c, t1, t2, f_pol
            else:
                logger.info("single: polished result not certified (%s); keeping the PSO's", c.reason)
    if not cert.ok:  # pragma: no cover - the global best is certified in the loop
        raise PlanningError(f"case {case.name}: {cert.reason}", constraint=cert.constraint)
    i1, i2 = combo_slots(combo)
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
        objectives={"single": {"pso": f_pso, "polished": f_best}},
        certificate=cert,
        history={"single": res.history.tolist()},
        iterations={"single": int(res.n_iterations)},
        restarts=0,
        t0=t0,
        settings=st,
    )
