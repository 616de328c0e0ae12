"""Bi-layer optimisation (Eq. 14, Algorithm A2): the frame-2 pose first, then the two motion times.

**Layer 1** (A2 lines 3-28): PSO over the six pose variables of Eq. 2 in ``case.bounds`` with
``case.pso["layer1"]``, minimising f_B-1 of Eq. 11 (the norm of the 12 target joint angles). A particle stands
for its best feasible IK branch combination (:func:`taccs.planning.branches.first_feasible`): both IKs exist,
the target joints lie in their ranges D, and the clearance at the target configuration DI_E >= DI_thred
(certified lower bound, asked with ``safety.search_margin``). One more cheap condition is checked here rather
than failing later: T_min,A1 + T_min,A2 <= T_max (the shortest times the velocity / acceleration limits allow
must fit in T_max, else layer 2 has no solution). With ``PlannerSettings.polish`` the best particle is then
refined by SLSQP (branch fixed, same constraints, finite differences batched, ``layer1_polish_iters``
iterations); if the polished pose fails the gate below, the points back towards the PSO's are screened in one
batched call and the best that passes is kept.

**Deviation from Algorithm A2: the global-best gate** (``PlannerSettings.layer1_gate_samples``, default 9, and
``layer1_gate_fine``, default 33; ``layer1_gate_samples=0`` restores the paper's layer 1). Algorithm A2 checks
the motion only after layer 1 has converged (the global judgement, lines 29-33). On both cases the swarm then
often converges onto a target whose *motion* collides (seen: case 1 seeds 1 and 9, half of case 2's seeds,
with the judgement finding a lower bound of 0 m at sampled points of arm 2's segment), and the whole of layer
1 must be re-run, several times slower than a run that passes. Here a candidate that would become the new
global best must also pass the sampled clearance along its motion at ``layer1_gate_samples`` points per arm,
then (if it passes) at ``layer1_gate_fine`` points, each stage one batched call
(:func:`taccs.planning.safety.motion_clear_single_call`; 33 is the certification's first grid). If it fails,
the particle's next branch combination is tried (at most ``max_certifications`` gate checks per iteration; a
failure due to arm 1 rules out all 8 combinations with that arm-1 solution). Personal bests, the stopping
rule and the PSO settings are the paper's; only the global best is restricted to screened targets, so the
judgement rarely fails (with 9 samples alone, case 2 still failed it on 3 of 10 seeds, at sigma 0.8125 of arm
2's segment, between the samples). The gate is a screen, not a certificate: the judgement still certifies the
returned motion. If no candidate passes the gate within ``2 patience + 2`` iterations, layer 1 goes on as a
re-run (below).

**Initial swarm** (Algorithm A2 leaves it open): a third of the swarm (``layer1_init``) starts at the best of
``init_samples`` Monte-Carlo poses by f_B-1 that pass DI_E and the gate
(:func:`taccs.planning.single.feasible_start`), the rest uniformly at random. On case 1 this halved layer 1's
time (fewer iterations before the stopping rule fires) and narrowed the spread of f_B-1 over seeds (max
3.65 -> 3.10 over 10 seeds).

**Global judgement** (A2 lines 29-33): the clearance along both arms' motions (straight joint segments,
whatever the times) is certified over the whole motion, self-collision included
(:func:`taccs.planning.safety.certify_motion`). If it fails, the swarm's other personal bests (the next
layer-1 solutions, least f_B-1 first, screened by :func:`taccs.planning.safety.motion_clear`) are certified
(at most ``max_alternatives``), and if none passes layer 1 is run again with a new seed and the failed
solution excluded (its branch combination within ``exclusion_radius`` of its pose), at most ``max_restarts``
times; then :class:`~taccs.errors.PlanningError` names the constraint. A re-run starts half its swarm at
Monte-Carlo points whose sampled motion passes (:func:`taccs.planning.single.feasible_start`) and its gate
gets a second stage at ``safety.loop_samples_fine`` points per arm; without the gate (the paper's layer 1) a
re-run requires the sampled motion clearance of every candidate instead: without either the swarm tends to
return to the same failing basin (seen on case 2).

**Layer 2** (A2 lines 35-84): two independent one-variable PSOs (``case.pso["layer2"]``), T_A1 minimising
Eq. 12 and T_A2 minimising Eq. 13, subject to the velocity / acceleration limits (closed forms) and
T_Ai <= T_Ai,max; run in parallel in a thread pool. The joint ranges and the clearance do not depend on T (the
geometric path is fixed), so they were settled by the judgement. The paper does not define T_Ai,max; here the
slack of T_max over the optimal times (:func:`taccs.planning.single.best_times`) is split evenly, so any
feasible pair meets T_A1 + T_A2 <= T_max. The lower end of the search interval is, by default
(``layer2_interval="feasible"``), the shortest time the limits allow, T_min,Ai (closed form of Eq. 9): the
same reduction of the search box to the feasible space that Section 4 applies to the pose variables. (With
``"wide"``, [layer2_lower T_Ai,max, T_Ai,max], the paper's stopping rule, 0.001 over 15 iterations, stops the
1-D PSO about 0.6 % (median) above the optimum on case 1's strokes.) With the "path" energy the optimum is the
closed form T_Ai = T_min,Ai; the polish replaces the PSO's T by the closed-form optimum when better, and both
are reported.
"""

from __future__ import annotations

import logging
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from numpy.typing import NDArray

from taccs.errors import PlanningError
from taccs.planning.branches import (
    ARM1_GROUP,
    SwarmTracker,
    arm1_known_bad,
    combo_slots,
    first_feasible,
    screen_global_best,
    solve_branches,
)
from taccs.planning.objectives import ObjectiveSettings, f_b1, f_b2
from taccs.planning.plan import Plan, PlannerSettings, make_plan
from taccs.planning.pso import PSOResult, PSOSettings, pso_minimize
from taccs.planning.safety import (
    motion_clear,
    motion_clear_detail,
    motion_clear_single_call,
    target_clearance,
    target_clearance_detail,
)
from taccs.planning.single import (
    BACKTRACK_FRACTIONS,
    CertificationCache,
    Progress,
    arm_limits_ok,
    best_times,
    check_start,
    feasible_start,
    min_times,
    no_feasible_error,
    objective_settings,
    pso_settings,
    slsqp_polish,
)

__all__ = ["Layer1Result", "Layer2Result", "layer1", "layer2_arm", "plan_bilayer"]

logger = logging.getLogger(__name__)


class Layer1Result:
    """Outcome of one layer-1 run: PSO best and (possibly) polished pose, branch and target configuration."""

    def __init__(
        self, pso: PSOResult, combo: int, q_pso: NDArray, pose_pol: NDArray, q_pol: NDArray, f_pol: float
    ):
        self.pso = pso
        self.combo = combo
        self.q_pso = q_pso
        self.pose_pol = pose_pol
        self.q_pol = q_pol
        self.f_pol = f_pol
        #: the swarm's other personal bests, (f_B-1, pose (6,), q (12,), combo), least first.
        self.alternatives: list[tuple[float, NDArray, NDArray, int]] = []


class Layer2Result:
    """Outcome of one layer-2 optimisation: PSO's T and value, the polished (optimal) T and value."""

    def __init__(self, pso: PSOResult | None, t_pso: float, f_pso: float, t_pol: float, f_pol: float):
        self.pso = pso
        self.t_pso = t_pso
        self.f_pso = f_pso
        self.t_pol = t_pol
        self.f_pol = f_pol


def layer1(
    case,  # noqa: ANN001
    rng: np.random.Generator,
    settings: PlannerSettings,
    exclusions: list[tuple[int, NDArray[np.float64]]],
    progress: Progress | None = None,
    motion_check: bool = False,
    iteration_offset: int = 0,
) -> Layer1Result:
    """Layer 1 of Eq. 14: minimise f_B-1 (Eq. 11) over the frame-2 pose s.t. IK, D, DI_E >= DI_thred.

    Args:
        case: the case.
        rng: random generator of this run.
        settings: planner settings.
        exclusions: (branch combination, pose scaled to [0, 1]) of solutions rejected by the judgement.
        progress: ``progress("layer1", iteration, best)``.
        motion_check: the re-run mode after a failed judgement: half the swarm starts at Monte-Carlo points
            whose sampled motion clearance passes, and the gate gets a fine second stage
            (``safety.loop_samples_fine``); without the gate every candidate's sampled motion clearance
            (:func:`motion_clear`) is required instead.
        iteration_offset: added to the iteration numbers reported to ``progress`` (earlier attempts).

    Raises:
        PlanningError: no feasible particle (naming the constraint).
    """
    pso_st = pso_settings(case, "layer1")
    qs = np.asarray(case.q_start, dtype=float)
    # The search asks for a small margin above DI_thred so that the certificate between samples has room.
    thr = float(case.clearance_threshold) + settings.safety.search_margin
    lo, hi = case.bounds[:, 0], case.bounds[:, 1]
    span = np.where(hi > lo, hi - lo, 1.0)
    v1, a1, v2, a2 = case.v_max[:6], case.a_max[:6], case.v_max[6:], case.a_max[6:]
    tracker = SwarmTracker(pso_st.n_particles, "layer1", progress, iteration_offset)
    start_lb = float(target_clearance(case, qs[None])[0])
    stats = {"ik": 0, "limits": 0, "clearance": 0, "certification": 1}
    # The global-best gate (a deviation from Algorithm A2, see the module docstring); in a re-run it has a
    # second, finer stage. Without the gate a re-run checks the sampled motion of every candidate instead.
    gate = settings.layer1_gate_samples > 0
    fine = settings.layer1_gate_fine
    if motion_check:
        fine = max(fine, settings.safety.loop_samples_fine)
    all_motion = motion_check and not gate

    def evaluate(pose: NDArray[np.float64], limit: NDArray | None):
        bs = solve_branches(case, pose)
        valid = bs.valid
        values = f_b1(bs.q[..., :6], bs.q[..., 6:])
        qz = np.where(valid[..., None], bs.q, qs)
        t_need = min_times(qz[..., :6] - qs[:6], v1, a1) + min_times(qz[..., 6:] - qs[6:], v2, a2)
        cheap = valid & (t_need <= case.T_max)
        for combo, u_ex in exclusions:
            near = np.linalg.norm((pose - lo) / span - u_ex, axis=1) < settings.exclusion_radius
            cheap[near, combo] = False
        stats["ik"] += int(valid.sum())
        stats["limits"] += int(cheap.sum())

        def expensive(
            r: NDArray[np.intp], c: NDArray[np.intp]
        ) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
            # A failure due to arm 1 alone rules out all 8 combinations with that arm-1 solution.
            if all_motion:
                ok, arm1_fails = motion_clear_detail(case, qs, bs.q[r, c], thr, settings.safety)
            else:
                lb, arm1_fails = target_clearance_detail(case, bs.q[r, c], thr)
                ok = lb >= thr
            stats["clearance"] += int(ok.sum())
            return ok, arm1_known_bad(valid.shape, r, c, arm1_fails)

        choice, best = first_feasible(values, cheap, expensive, limit=limit, group=ARM1_GROUP)
        return bs, choice, best, values, cheap, expensive

    # Mirror of the personal bests' positions (the PSO keeps them private): the fallbacks of the judgement.
    pb_x = np.zeros((pso_st.n_particles, 6))
    pb_q = np.zeros((pso_st.n_particles, 12))
    pb_c = np.full(pso_st.n_particles, -1)

    def gate_batch(q: NDArray[np.float64]) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        # Coarse stage for all (one call), the fine stage for those that pass (one call).
        ok, arm1 = motion_clear_single_call(case, qs, q, thr, settings.layer1_gate_samples)
        idx = np.flatnonzero(ok)
        if idx.size and fine > 0:
            ok[idx], arm1[idx] = motion_clear_single_call(case, qs, q[idx], thr, fine)
        return ok, arm1

    def gate_ok(q: NDArray[np.float64]) -> tuple[bool, bool]:
        ok, arm1 = gate_batch(q[None])
        return bool(ok[0]), bool(arm1[0])

    def objective(x: NDArray[np.float64]):
        n = x.shape[0]
        limit = tracker.personal_best[:n] if settings.prune else None
        bs, choice, best, values, cheap, expensive = evaluate(x, limit)
        if gate:
            # Deviation from Algorithm A2 (documented in the module docstring): a candidate that would become
            # the global best must also pass the coarse sampled clearance along its motion; if not, the
            # particle's next branch combination is tried (as the single-layer planner does with its
            # certification), so the swarm does not converge onto a target the judgement rejects.
            def gate_check(i: int, c: int) -> tuple[bool, NDArray[np.intp]]:
                ok, arm1 = gate_ok(bs.q[i, c])
                # A failure of arm 1's motion rules out every combination sharing its arm-1 solution.
                return ok, np.arange(8 * (c // 8), 8 * (c // 8) + 8) if arm1 else np.array([c])

            budget = settings.max_certifications
            screen_global_best(
                choice, best, tracker.global_best, budget, gate_check, values, cheap, expensive, limit
            )
        feasible = choice >= 0
        q_chosen = bs.q[np.arange(n), np.maximum(choice, 0)]
        better = feasible & (best < tracker.personal_best[:n])
        pb_x[:n][better], pb_q[:n][better], pb_c[:n][better] = x[better], q_chosen[better], choice[better]
        tracker.update(best, feasible)
        return best, feasible, {"combo": choice, "q": q_chosen}

    # Part of the swarm starts at Monte-Carlo points ranked by f_B-1 that meet the constraints (a documented
    # initialisation; Algorithm A2 leaves it open): in a re-run those whose sampled motion passes (hard to
    # meet by chance), else those that pass DI_E and the gate (``layer1_init``).
    initial = None
    if motion_check:
        initial = feasible_start(
            case, int(np.ceil(0.5 * pso_st.n_particles)), rng, thr, settings, layer1=True, check="motion"
        )
    elif settings.layer1_init > 0:
        initial = feasible_start(
            case,
            int(np.ceil(settings.layer1_init * pso_st.n_particles)),
            rng,
            thr,
            settings,
            layer1=True,
            check="gate" if gate else "target",
        )
    try:
        res = pso_minimize(
            objective,
            case.bounds,
            pso_st,
            rng=rng,
            initial=initial,
            # With the gate a run may find no candidate whose motion passes; the caller then re-runs layer 1
            # from Monte-Carlo points that do (motion_check), so do not spend max_iter on it.
            max_iter_infeasible=(2 * pso_st.patience + 2) if gate and not motion_check else None,
        )
    except PlanningError as exc:
        if exc.constraint == "feasibility":
            raise no_feasible_error(case, "layer 1 (Eq. 11)", stats, tracker.iteration) from None
        raise
    combo = int(res.info["combo"])
    q_pso = np.asarray(res.info["q"], dtype=float)
    pose_pol, q_pol, f_pol = res.x, q_pso, float(res.f)
    if settings.polish:
        # Constraint values in metres / seconds: DI_E - DI_thred >= 0 and T_max - T_min,A1 - T_min,A2 >= 0.
        cap = thr + 0.5

        def polish_batch(u: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
            bs = solve_branches(case, lo + u * span)
            ok = bs.valid[:, combo]
            q = np.where(ok[:, None], bs.q[:, combo], qs)
            f = np.where(ok, f_b1(q[:, :6], q[:, 6:]), np.inf)
            t_need = min_times(q[:, :6] - qs[:6], v1, a1) + min_times(q[:, 6:] - qs[6:], v2, a2)
            g = np.stack([target_clearance(case, q, cap=cap) - thr, case.T_max - t_need], axis=1)
            return f, g

        u0 = np.clip((res.x - lo) / span, 0.0, 1.0)
        u, f = slsqp_polish(polish_batch, u0, settings, max_iter=settings.layer1_polish_iters)
        if f < f_pol:
            # The polished target must pass the same motion screening as the PSO's. SLSQP only sees DI_E, so
            # its point may fail; then the points on the way back to the PSO's (BACKTRACK_FRACTIONS) are
            # screened in one batched call and the best that passes is taken.
            fr = np.asarray(BACKTRACK_FRACTIONS)
            pts = u0[None] + fr[:, None] * (u - u0)[None]
            fp, gp = polish_batch(pts)
            idx = np.flatnonzero(np.isfinite(fp) & np.all(gp >= 0.0, axis=1) & (fp < f_pol))
            if idx.size:
                q_idx = solve_branches(case, lo + pts[idx] * span).q[:, combo]
                if all_motion:
                    ok = motion_clear(case, qs, q_idx, thr, settings.safety, start_lb)
                elif gate:
                    ok = gate_batch(q_idx)[0]
                else:
                    ok = np.ones(idx.size, dtype=bool)
                if np.any(ok):
                    k = int(np.flatnonzero(ok)[np.argmin(fp[idx[ok]])])
                    pose_pol, q_pol, f_pol = lo + pts[idx[k]] * span, q_idx[k], float(fp[idx[k]])
    out = Layer1Result(res, combo, q_pso, pose_pol, q_pol, f_pol)
    for i in np.argsort(tracker.personal_best):
        f = float(tracker.personal_best[i])
        if np.isfinite(f) and not np.array_equal(pb_q[i], q_pso):
            out.alternatives.append((f, pb_x[i].copy(), pb_q[i].copy(), int(pb_c[i])))
    return out


def layer2_arm(
    case,  # noqa: ANN001
    arm: int,
    q_start: NDArray[np.float64],
    q_target: NDArray[np.float64],
    t_bounds: tuple[float, float],
    t_opt: float,
    obj: ObjectiveSettings,
    pso_st: PSOSettings,
    rng: np.random.Generator,
    settings: PlannerSettings,
    progress: Progress | None = None,
) -> Layer2Result:
    """One layer-2 optimisation (Eq. 12 for arm 1, Eq. 13 for arm 2): T_Ai in ``t_bounds`` by PSO.

    Args:
        arm: 0 for arm 1 (Eq. 12), 1 for arm 2 (Eq. 13).
        q_start, q_target: 12-joint start / target configurations [rad].
        t_bounds: the search interval [lower, T_Ai,max] of T_Ai [s].
        t_opt: the optimal T (:func:`best_times`), used by the polish [s].

    Returns:
        :class:`Layer2Result` (PSO and polished values; a non-moving arm gets T = 0 without a PSO).
    """
    sl = slice(6 * arm, 6 * arm + 6)
    qa, qb = q_start[sl], q_target[sl]
    d = qb - qa
    name = f"layer2_arm{arm + 1}"

    def f(T: NDArray[np.float64]) -> NDArray[np.float64]:
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.asarray(f_b2(qa, qb, T, obj), dtype=float)

    if not np.any(d):
        return Layer2Result(None, 0.0, 0.0, 0.0, 0.0)
    tracker = SwarmTracker(pso_st.n_particles, name, progress)
    v, a = case.v_max[sl], case.a_max[sl]

    def objective(x: NDArray[np.float64]):
        T = x[:, 0]
        feasible = arm_limits_ok(np.broadcast_to(d, (T.size, 6)), T, v, a) & (T <= t_bounds[1])
        values = np.where(feasible, f(T), np.inf)
        tracker.update(values, feasible)
        return values, feasible

    res = pso_minimize(objective, np.array([t_bounds], dtype=float), pso_st, rng=rng)
    t_pso, f_pso = float(res.x[0]), float(res.f)
    t_pol, f_pol = t_pso, f_pso
    if settings.polish:
        f_opt = float(f(np.asarray([t_opt]))[0])
        if f_opt <= f_pso:
            t_pol, f_pol = float(t_opt), f_opt
    return Layer2Result(res, t_pso, f_pso, t_pol, f_pol)


def plan_bilayer(
    case,  # noqa: ANN001
    seed: int | None = None,
    progress: Progress | None = None,
    settings: PlannerSettings | None = None,
) -> Plan:
    """Plan with the bi-layer optimisation (Eq. 14, Algorithm A2); see the module docstring.

    Args:
        case: a loaded :class:`taccs.case.Case` (with its robot).
        seed: seed of all PSO runs (None: fresh entropy).
        progress: called as ``progress(layer, iteration, best)`` with layer ``"layer1"``, ``"layer2_arm1"``,
            ``"layer2_arm2"``.
        settings: planner settings.

    Returns:
        The certified :class:`Plan`.

    Raises:
        PlanningError: naming the constraint that could not be met.
    """
    t0 = time.perf_counter()
    st = settings or PlannerSettings()
    obj = objective_settings(case)
    qs = np.asarray(case.q_start, dtype=float)
    start_lb = float(target_clearance(case, qs[None])[0])
    check_start(case, start_lb)
    certify = CertificationCache(case, qs, st)
    thr_search = float(case.clearance_threshold) + st.safety.search_margin
    seeds = np.random.SeedSequence(seed)
    attempt_seeds = seeds.spawn(st.max_restarts + 2)
    lo, hi = case.bounds[:, 0], case.bounds[:, 1]
    span = np.where(hi > lo, hi - lo, 1.0)
    exclusions: list[tuple[int, NDArray[np.float64]]] = []
    l1_iterations = 0
    failure: tuple[str, str] = ("", "")
    chosen = None
    for attempt in range(st.max_restarts + 1):
        # Attempt 1 is the paper's layer 1 (DI_E only). After a failed judgement, excluding the failed
        # solution alone rarely moves the swarm out of a failing basin, so the re-runs also ask for the
        # sampled clearance along the motion (the cheap in-loop check of the single-layer planner).
        try:
            r1 = layer1(
                case,
                np.random.default_rng(attempt_seeds[attempt]),
                st,
                exclusions,
                progress,
                motion_check=attempt > 0,
                iteration_offset=l1_iterations,
            )
        except PlanningError as exc:
            # Without the gate the paper's layer 1 found no feasible pose at all: nothing to re-run. With it,
            # the poses may exist but no motion passed the gate: the re-runs start from points that do.
            if attempt == 0 and (st.layer1_gate_samples == 0 or exc.constraint != "feasibility"):
                raise
            failure = (exc.constraint or "clearance", str(exc))
            continue
        l1_iterations += r1.pso.n_iterations
        # Global judgement (A2 lines 29-33): the polished solution first, else the PSO's.
        candidates = [(r1.pose_pol, r1.q_pol, r1.f_pol)]
        if r1.f_pol < r1.pso.f:
            candidates.append((r1.pso.x, r1.q_pso, float(r1.pso.f)))
        for pose, q, f in candidates:
            cert = certify(q)
            if cert.ok:
                chosen = (pose, q, f, cert, r1.combo, float(r1.pso.f))
                break
            failure = (cert.constraint, cert.reason)
            exclusions.append((r1.combo, np.clip((pose - lo) / span, 0.0, 1.0)))
        # Before re-running layer 1: the swarm's other personal bests, least f_B-1 first, within
        # ``alternative_rtol`` of the PSO's best (a much worse one would cost more F than a re-run costs
        # time), screened with the sampled check and certified (at most ``max_alternatives``).
        alts = [a for a in r1.alternatives if a[0] <= (1.0 + st.alternative_rtol) * float(r1.pso.f)]
        if chosen is None and alts:
            q_alt = np.array([a[2] for a in alts])
            ok = motion_clear(case, qs, q_alt, thr_search, st.safety, start_lb)
            for k in np.flatnonzero(ok)[: st.max_alternatives]:
                f, pose, q, combo = alts[k]
                cert = certify(q)
                if cert.ok:
                    chosen = (pose, q, f, cert, combo, f)
                    break
        if chosen is not None:
            break
        logger.info(
            "bilayer: judgement failed on attempt %d (%s); re-running layer 1", attempt + 1, failure[1]
        )
    n_restarts = attempt
    if chosen is None:
        raise PlanningError(
            f"case {case.name}: global judgement failed {st.max_restarts + 1} times; last: {failure[1]}",
            constraint=failure[0] or "clearance",
        )
    pose, q_t, f1, cert, combo, f1_pso = chosen

    t1_opt, t2_opt, ok = best_times(case, qs, q_t, obj)
    if not ok:  # pragma: no cover - layer 1 enforces T_min,A1 + T_min,A2 <= T_max
        raise PlanningError(f"case {case.name}: minimum motion times exceed T_max", constraint="T_max")
    slack = max(case.T_max - t1_opt - t2_opt, 0.0)
    opts = (t1_opt, t2_opt)
    t_bounds = []
    for k in (0, 1):
        sl = slice(6 * k, 6 * k + 6)
        upper = opts[k] + 0.5 * slack
        if st.layer2_interval == "feasible":
            lower = float(min_times(q_t[sl] - qs[sl], case.v_max[sl], case.a_max[sl]))
        else:
            lower = st.layer2_lower * upper
        t_bounds.append((lower, upper))
    l2_st = pso_settings(case, "layer2")
    l2_rngs = [np.random.default_rng(s) for s in attempt_seeds[-1].spawn(2)]

    def run(arm: int) -> Layer2Result:
        return layer2_arm(
            case, arm, qs, q_t, t_bounds[arm], opts[arm], obj, l2_st, l2_rngs[arm], st, progress
        )

    if st.parallel_layer2:
        with ThreadPoolExecutor(max_workers=2) as pool:
            r2 = list(pool.map(run, (0, 1)))
    else:
        r2 = [run(0), run(1)]

    i1, i2 = combo_slots(combo)
    history = {"layer1": r1.pso.history.tolist()}
    iterations = {"layer1": int(l1_iterations)}
    objectives = {"layer1": {"pso": f1_pso, "polished": float(f1)}}
    for k, r in enumerate(r2):
        name = f"layer2_arm{k + 1}"
        history[name] = [] if r.pso is None else r.pso.history.tolist()
        iterations[name] = 0 if r.pso is None else int(r.pso.n_iterations)
        objectives[name] = {"pso": r.f_pso, "polished": r.f_pol, "T_pso": r.t_pso, "T_polished": r.t_pol}
    return make_plan(
        case,
        method="bilayer",
        seed=seed,
        q_target=q_t,
        frame2_pose=pose,
        branch=(int(i1), int(i2)),
        T_A1=r2[0].t_pol,
        T_A2=r2[1].t_pol,
        objective=r2[0].f_pol + r2[1].f_pol,
        objectives=objectives,
        certificate=cert,
        history=history,
        iterations=iterations,
        restarts=n_restarts,
        t0=t0,
        settings=st,
    )
