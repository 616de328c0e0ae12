"""Planner core: branch choice, certification, layer 2, and whole plans checked by independent oracles.

Oracles: brute force over all 64 IK branch combinations, closed forms of Eq. 9 (minimum T), a 1-D distance
function with a known minimum for the bisection certificate, Coal's exact distances at dense samples and the
Pinocchio FK of the robot for the returned plans.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from taccs.errors import PlanningError
from taccs.planning.branches import N_COMBOS, first_feasible, solve_branches
from taccs.planning.objectives import f_b1
from taccs.planning.plan import PlannerSettings
from taccs.planning.safety import certify_path, motion_segments
from taccs.planning.single import best_times, min_times

REPO = Path(__file__).resolve().parents[1]
CASES = {name: REPO / "configs" / f"{name}.yaml" for name in ("case1", "case2")}

#: FK of q_target against the case's target frame 3 (rotation entries and metres).
IK_TOL = 1e-9
#: Layer-2 PSO against the closed-form minimum T (issue 4 item 5).
LAYER2_RTOL = 5e-3
#: Slack on the velocity / acceleration limit checks (the limits are active at the optimum).
LIMIT_RTOL = 1e-9
#: Dense re-check samples per arm for the independent Coal check.
DENSE_SAMPLES = 201


@pytest.fixture(scope="module")
def case1():
    from taccs.case import load_case

    return load_case(CASES["case1"])


@pytest.fixture(scope="module")
def case2():
    from taccs.case import load_case

    return load_case(CASES["case2"])


# ----------------------------------------------------------------------------------------------------------
# first_feasible: the chosen combination equals brute force
# ----------------------------------------------------------------------------------------------------------
@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1), st.booleans())
def test_first_feasible_matches_brute_force(seed: int, use_limit: bool) -> None:
    rng = np.random.default_rng(seed)
    n, c = 7, N_COMBOS
    values = rng.random((n, c))
    values[rng.random((n, c)) < 0.2] = np.nan  # no IK solution
    cheap = rng.random((n, c)) < 0.7
    expensive_ok = rng.random((n, c)) < 0.4
    limit = rng.random(n) * 1.2 if use_limit else None
    calls = []

    def expensive(r: np.ndarray, k: np.ndarray) -> np.ndarray:
        calls.append(r.size)
        return expensive_ok[r, k]

    choice, best = first_feasible(values, cheap, expensive, limit=limit)
    ok = cheap & expensive_ok & np.isfinite(values)
    if limit is not None:
        ok &= values < limit[:, None]
    brute = np.where(ok, values, np.inf)
    for i in range(n):
        if np.isinf(brute[i]).all():
            assert choice[i] == -1 and np.isinf(best[i])
        else:
            assert choice[i] == int(np.argmin(brute[i]))
            assert best[i] == brute[i].min()
    # The expensive check is batched over the swarm: a handful of calls (doubling widths), never per particle.
    assert len(calls) <= int(np.ceil(np.log2(c + 1)))


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_first_feasible_with_known_bad_matches_brute_force(seed: int) -> None:
    """A check that also reports every combination sharing a failing arm-1 solution keeps the choice exact."""
    rng = np.random.default_rng(seed)
    n = 6
    values = rng.random((n, N_COMBOS))
    cheap = rng.random((n, N_COMBOS)) < 0.8
    arm1_bad = rng.random((n, 8)) < 0.5
    pair_ok = rng.random((n, N_COMBOS)) < 0.5
    truth = pair_ok & ~np.repeat(arm1_bad, 8, axis=1)

    def expensive(r: np.ndarray, k: np.ndarray):  # noqa: ANN202
        known = np.zeros((n, N_COMBOS), dtype=bool)
        bad = arm1_bad[r, k // 8]
        known[r[bad][:, None], (k[bad] // 8)[:, None] * 8 + np.arange(8)] = True
        return truth[r, k], known

    choice, _ = first_feasible(values, cheap, expensive)
    brute = np.where(cheap & truth, values, np.inf)
    for i in range(n):
        assert choice[i] == (-1 if np.isinf(brute[i]).all() else int(np.argmin(brute[i])))


def test_branch_choice_is_best_on_case1(case1) -> None:
    """Layer-1 rule on real IK: the combination chosen is the brute-force minimiser of Eq. 11 with DI_E ok."""
    from taccs.planning.safety import target_clearance, target_clearance_detail

    rng = np.random.default_rng(3)
    lo, hi = case1.bounds[:, 0], case1.bounds[:, 1]
    pose = lo + rng.random((40, 6)) * (hi - lo)
    bs = solve_branches(case1, pose)
    values = f_b1(bs.q[..., :6], bs.q[..., 6:])
    thr = case1.clearance_threshold

    def expensive(r: np.ndarray, c: np.ndarray):  # noqa: ANN202 - as layer 1 does it
        lb, arm1_fails = target_clearance_detail(case1, bs.q[r, c], thr)
        known = np.zeros(bs.valid.shape, dtype=bool)
        known[r[arm1_fails][:, None], (c[arm1_fails] // 8)[:, None] * 8 + np.arange(8)] = True
        return lb >= thr, known

    choice, best = first_feasible(values, bs.valid, expensive)
    n_checked = 0
    for i in range(pose.shape[0]):
        idx = np.flatnonzero(bs.valid[i])
        if idx.size == 0:
            assert choice[i] == -1
            continue
        di = target_clearance(case1, bs.q[i, idx])
        n_checked += idx.size
        good = idx[di >= thr]
        if good.size == 0:
            assert choice[i] == -1
        else:
            assert choice[i] == good[np.argmin(values[i, good])]
    assert n_checked > 0


# ----------------------------------------------------------------------------------------------------------
# certify_path: bisection certificate on a function with a known minimum
# ----------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("true_min", [0.08, 0.051, 0.2])
def test_certify_path_bounds_the_true_minimum(true_min: float) -> None:
    lip = 2.0

    def d(s: np.ndarray) -> np.ndarray:  # |d'| <= 2 = lip, minimum true_min at s = 0.377 (between samples)
        return true_min + 0.5 * (1 - np.cos(4 * (s - 0.377))) + 0.8 * np.abs(s - 0.377)

    cert = certify_path(lambda s: (d(s), ["pair"] * s.size), lip, 0.05, initial_samples=9, report_tol=1e-3)
    assert cert.ok
    assert cert.bound <= true_min + 1e-12  # a certified lower bound is never above the truth
    assert cert.bound >= true_min - 1e-3 - 1e-9  # ... and is refined to within report_tol
    assert cert.label == "pair"


def test_certify_path_rejects_a_dip_between_samples() -> None:
    """A narrow dip below the threshold between the initial samples is found (sampling would miss it)."""
    lip = 4.0

    def d(s: np.ndarray) -> np.ndarray:  # 4-Lipschitz, 0.3 except a dip down to 0.01 at s = 0.44
        return 0.3 - np.maximum(0.0, 0.29 - 4.0 * np.abs(s - 0.44))

    assert d(np.linspace(0, 1, 9)).min() >= 0.05  # the initial samples all look safe
    cert = certify_path(lambda s: (d(s), None), lip, 0.05, initial_samples=9)
    assert not cert.ok and "threshold" in cert.reason


# ----------------------------------------------------------------------------------------------------------
# Closed-form times and the layer-2 PSO
# ----------------------------------------------------------------------------------------------------------
def test_layer2_pso_reaches_closed_form_minimum(case1) -> None:
    from taccs.planning.bilayer import layer2_arm
    from taccs.planning.single import objective_settings, pso_settings

    rng = np.random.default_rng(11)
    qs = case1.q_start
    obj = objective_settings(case1)
    for trial in range(5):
        qt = qs + rng.uniform(-1.5, 1.5, 12)
        t1, t2, ok = best_times(case1, qs, qt, obj)
        assert ok
        for arm, t_opt in ((0, t1), (1, t2)):
            sl = slice(6 * arm, 6 * arm + 6)
            assert t_opt == pytest.approx(float(min_times(qt[sl] - qs[sl], case1.v_max[sl], case1.a_max[sl])))
            r = layer2_arm(
                case1,
                arm,
                qs,
                qt,
                (t_opt, t_opt + 5.0),
                t_opt,
                obj,
                pso_settings(case1, "layer2"),
                np.random.default_rng(trial),
                PlannerSettings(),
            )
            assert r.t_pso >= t_opt * (1 - 1e-9)
            assert r.t_pso == pytest.approx(t_opt, rel=LAYER2_RTOL)
            assert r.t_pol == pytest.approx(t_opt, rel=1e-12)


def test_layer2_pso_effort_energy_reaches_optimum(case1) -> None:
    """With the "effort" energy the optimum is interior: the PSO's objective is within 0.5 % of it."""
    from taccs.planning.bilayer import layer2_arm
    from taccs.planning.objectives import ObjectiveSettings, f_b2
    from taccs.planning.single import pso_settings

    obj = ObjectiveSettings(energy="effort")
    qs = case1.q_start
    qt = qs + np.linspace(-1.2, 1.2, 12)
    t1, _, _ = best_times(case1, qs, qt, obj)
    tmin = float(min_times(qt[:6] - qs[:6], case1.v_max[:6], case1.a_max[:6]))
    assert t1 > tmin * 1.01  # interior
    r = layer2_arm(
        case1,
        0,
        qs,
        qt,
        (tmin, 10.0),
        t1,
        obj,
        pso_settings(case1, "layer2"),
        np.random.default_rng(0),
        PlannerSettings(),
    )
    f_opt = float(f_b2(qs[:6], qt[:6], t1, obj))
    assert r.f_pso == pytest.approx(f_opt, rel=LAYER2_RTOL)
    assert r.f_pol == pytest.approx(f_opt, rel=1e-12)


def test_best_times_effort_energy_is_interior(case1) -> None:
    from taccs.planning.objectives import ObjectiveSettings, f_b2

    obj = ObjectiveSettings(energy="effort", w1=0.5, w2=0.5)
    qs = case1.q_start
    qt = qs + 0.4
    t1, _, ok = best_times(case1, qs, qt, obj)
    assert ok
    grid = np.linspace(0.05, 10.0, 20001)
    tmin = float(min_times(qt[:6] - qs[:6], case1.v_max[:6], case1.a_max[:6]))
    grid = grid[grid >= tmin]
    f = f_b2(qs[:6], qt[:6], grid, obj)
    assert t1 == pytest.approx(grid[np.argmin(f)], abs=1e-3)


# ----------------------------------------------------------------------------------------------------------
# Whole plans: independent exact checks
# ----------------------------------------------------------------------------------------------------------
def _independent_check(case, plan) -> None:  # noqa: ANN001
    from taccs.collision.reference import exact_distance_batch

    qs, qt = np.asarray(plan.q_start), np.asarray(plan.q_target)
    np.testing.assert_allclose(qs, case.q_start)
    # IK consistency: FK of the target configuration reaches the target frame 3.
    _, T3 = case.robot.fk(qt)
    assert np.max(np.abs(T3 - case.target)) <= IK_TOL
    # Joint ranges (straight segments: the ends suffice) and limits from samples of the trajectory itself.
    assert np.all(qt >= case.joint_lower) and np.all(qt <= case.joint_upper)
    t = np.linspace(0.0, plan.T, 2001)
    s = plan.sample_full(t)
    assert np.all(s.q >= case.joint_lower - 1e-12) and np.all(s.q <= case.joint_upper + 1e-12)
    assert np.all(np.abs(s.v) <= case.v_max * (1 + LIMIT_RTOL))
    assert np.all(np.abs(s.a) <= case.a_max * (1 + LIMIT_RTOL))
    assert plan.T <= case.T_max
    assert plan.F == pytest.approx(plan.T + np.sum(np.abs(qt - qs)))
    # Coal exact distances at dense samples of both arm segments.
    sig = np.linspace(0.0, 1.0, DENSE_SAMPLES)
    q = np.concatenate([a + sig[:, None] * (b - a) for a, b in motion_segments(qs, qt)])
    exact = np.asarray(exact_distance_batch(case, q).distance)
    assert exact.min() >= case.clearance_threshold
    assert plan.min_clearance >= case.clearance_threshold
    assert plan.min_clearance <= exact.min() + 1e-9  # certified lower bound is below the truth
    assert plan.min_clearance_exact >= case.clearance_threshold


#: Seeds of the whole-plan tests (any seed plans; these keep the tests short: no layer-1 re-run).
PLAN_SEEDS = {"case1": 0, "case2": 1}


@pytest.mark.parametrize("method", ["bilayer", "single"])
@pytest.mark.parametrize("name", ["case1", "case2"])
def test_plan_passes_independent_check(request, name: str, method: str) -> None:
    import taccs.planning.api as api

    case = request.getfixturevalue(name)
    seed = PLAN_SEEDS[name]
    # The default settings on case 1; a shorter polish on case 2 keeps the suite fast.
    settings = PlannerSettings() if name == "case1" else PlannerSettings(polish_max_evals=100)
    plan = api.plan(case, method=method, seed=seed, settings=settings)
    _independent_check(case, plan)
    assert plan.method == method and plan.seed == seed
    for layer, hist in plan.history.items():
        h = np.asarray(hist)
        assert np.all(np.diff(h[np.isfinite(h)]) <= 0), layer
    for layer, vals in plan.objectives.items():
        assert vals["polished"] <= vals["pso"] + 1e-12, layer
    if method == "bilayer":
        # Layer 2 with the "path" energy: the PSO reaches the closed-form minimum time to 0.5 %.
        for arm, key in ((0, "layer2_arm1"), (1, "layer2_arm2")):
            sl = slice(6 * arm, 6 * arm + 6)
            t_min = float(min_times(plan.q_target[sl] - plan.q_start[sl], case.v_max[sl], case.a_max[sl]))
            assert plan.objectives[key]["T_pso"] == pytest.approx(t_min, rel=LAYER2_RTOL)
            assert (plan.T_A1, plan.T_A2)[arm] == pytest.approx(t_min, rel=1e-12)


def test_plan_is_reproducible(case1) -> None:
    import taccs.planning.api as api

    a = api.plan(case1, method="bilayer", seed=0)
    b = api.plan(case1, method="bilayer", seed=0)
    np.testing.assert_array_equal(a.q_target, b.q_target)
    assert a.T == b.T


def test_progress_is_reported(case1) -> None:
    import taccs.planning.api as api

    seen: dict[str, int] = {}

    def progress(layer: str, it: int, best: float) -> None:
        seen[layer] = it

    plan = api.plan(case1, method="bilayer", seed=0, progress=progress)
    assert seen["layer1"] == plan.iterations["layer1"]
    assert seen["layer2_arm1"] == plan.iterations["layer2_arm1"]
    assert seen["layer2_arm2"] == plan.iterations["layer2_arm2"]


def test_huge_threshold_raises_planning_error_naming_clearance(case1) -> None:
    import taccs.planning.api as api

    bad = case1.with_settings(clearance_threshold=5.0)
    for method in ("bilayer", "single"):
        with pytest.raises(PlanningError, match="clearance") as info:
            api.plan(bad, method=method, seed=0)
        # refused before the search: the end link at the target is closer than 5 m to O5 (issue 10)
        assert info.value.constraint == "target_clearance"


def test_short_t_max_raises_planning_error(case1) -> None:
    import taccs.planning.api as api

    bad = case1.with_settings(T_max=0.3).with_pso("layer1", max_iter=20).with_pso("single", max_iter=20)
    for method in ("bilayer", "single"):
        with pytest.raises(PlanningError) as info:
            api.plan(bad, method=method, seed=0)
        # refused before the search: no motion reaches the target in 0.3 s at these limits (issue 10)
        assert info.value.constraint == "T_max"


def test_unknown_method_is_refused(case1) -> None:
    import taccs.planning.api as api

    with pytest.raises(ValueError, match="unknown planning method"):
        api.plan(case1, method="fast")


# ----------------------------------------------------------------------------------------------------------
# Speed-ups that must not change answers
# ----------------------------------------------------------------------------------------------------------
@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.booleans())
def test_first_feasible_with_groups_matches_brute_force(seed: int, use_limit: bool) -> None:
    """One candidate per arm-1 group and round: the choice is still the brute-force minimiser."""
    from taccs.planning.branches import ARM1_GROUP

    rng = np.random.default_rng(seed)
    n = 6
    values = rng.random((n, N_COMBOS))
    cheap = rng.random((n, N_COMBOS)) < 0.8
    arm1_bad = rng.random((n, 8)) < 0.6
    pair_ok = rng.random((n, N_COMBOS)) < 0.5
    truth = pair_ok & ~np.repeat(arm1_bad, 8, axis=1)
    limit = rng.random(n) * 1.2 if use_limit else None

    def expensive(r: np.ndarray, k: np.ndarray):  # noqa: ANN202
        # Within one call, a row never gets two combinations of the same arm-1 group.
        pairs = list(zip(r.tolist(), (k // 8).tolist(), strict=True))
        assert len(pairs) == len(set(pairs))
        known = np.zeros((n, N_COMBOS), dtype=bool)
        bad = arm1_bad[r, k // 8]
        known[r[bad][:, None], (k[bad] // 8)[:, None] * 8 + np.arange(8)] = True
        return truth[r, k], known

    choice, best = first_feasible(values, cheap, expensive, limit=limit, group=ARM1_GROUP)
    ok = cheap & truth
    if limit is not None:
        ok &= values < limit[:, None]
    brute = np.where(ok, values, np.inf)
    for i in range(n):
        assert choice[i] == (-1 if np.isinf(brute[i]).all() else int(np.argmin(brute[i])))
        assert best[i] == brute[i].min()


def test_single_call_motion_screen_matches_samples(case1) -> None:
    """motion_clear_single_call equals the minimum of the lower bounds at its samples (brute force)."""
    from taccs.planning.safety import motion_clear_single_call, target_clearance

    rng = np.random.default_rng(5)
    lo, hi = case1.bounds[:, 0], case1.bounds[:, 1]
    bs = solve_branches(case1, lo + rng.random((30, 6)) * (hi - lo))
    q = bs.q[bs.valid][:25]
    thr, n = case1.clearance_threshold, 9
    ok, arm1 = motion_clear_single_call(case1, case1.q_start, q, thr, n)
    sig = np.linspace(0.0, 1.0, n)
    for i in range(len(q)):
        (a1, b1), (a2, b2) = motion_segments(case1.q_start, q[i])
        lb1 = target_clearance(case1, a1 + sig[1:, None] * (b1 - a1))
        lb2 = target_clearance(case1, a2 + sig[1:-1, None] * (b2 - a2))
        assert arm1[i] == (lb1.min() < thr)
        assert ok[i] == (lb1.min() >= thr and lb2.min() >= thr)


def test_lazy_polish_returns_screened_improvement() -> None:
    """The polish of a kinked objective under a screen: never worse than the start, always screened."""
    from taccs.planning.single import lazy_polish

    target = np.array([0.8, 0.2, 0.5])

    def cheap(u: np.ndarray) -> np.ndarray:  # a max of |.|: kinks like the shortest-time objective
        return np.max(np.abs(u - target), axis=1) + 0.1 * np.sum(np.abs(u - target), axis=1)

    def screen(u: np.ndarray) -> np.ndarray:  # the unconstrained optimum is screened out
        return u[:, 0] <= 0.6

    u0 = np.array([0.3, 0.6, 0.4])
    u, f, _ = lazy_polish(cheap, screen, u0, float(cheap(u0[None])[0]), PlannerSettings())
    assert screen(u[None])[0]
    assert f <= float(cheap(u0[None])[0])
    assert f == pytest.approx(float(cheap(u[None])[0]))
    assert f < 0.5 * float(cheap(u0[None])[0])  # it got most of the way to the screened optimum


def test_single_polish_is_certified_and_not_worse(case1) -> None:
    """The single planner's polish (several starts) never returns a worse or uncertified plan than its PSO."""
    import taccs.planning.api as api
    from taccs.planning.objectives import f_s
    from taccs.planning.safety import certify_motion
    from taccs.planning.single import objective_settings

    plan = api.plan(
        case1, method="single", seed=PLAN_SEEDS["case1"], settings=PlannerSettings(polish_starts=2)
    )
    pso_only = api.plan(
        case1, method="single", seed=PLAN_SEEDS["case1"], settings=PlannerSettings(polish=False)
    )
    obj = objective_settings(case1)
    qs, qt = plan.q_start, plan.q_target
    f_plan = float(f_s(qs[:6], qt[:6], qs[6:], qt[6:], plan.T_A1, plan.T_A2, obj))
    assert plan.objective == pytest.approx(f_plan)
    assert plan.objective <= pso_only.objective + 1e-12
    assert plan.objectives["single"]["polished"] <= plan.objectives["single"]["pso"] + 1e-12
    assert certify_motion(case1, qs, qt).ok
    _independent_check(case1, plan)


def test_layer1_gate_keeps_the_global_best_motion_clear(case2) -> None:
    """With the gate (the default) the layer-1 global best passes the sampled motion screen (case 2's seed 0
    failed the paper's global judgement without it)."""
    from taccs.planning.bilayer import layer1
    from taccs.planning.safety import motion_clear_single_call

    st = PlannerSettings()
    rng = np.random.default_rng(np.random.SeedSequence(0).spawn(st.max_restarts + 2)[0])
    r1 = layer1(case2, rng, st, [])
    thr = case2.clearance_threshold + st.safety.search_margin
    for q in (r1.q_pso, r1.q_pol):
        ok, _ = motion_clear_single_call(case2, case2.q_start, q[None], thr, st.layer1_gate_samples)
        assert ok[0]
    assert r1.f_pol <= r1.pso.f + 1e-12


def test_primed_samples_change_no_certificate() -> None:
    """certify_motion hands the bisection its initial samples: the certificate is the one of a fresh run."""
    from taccs.planning.safety import _primed

    def d(s: np.ndarray):  # noqa: ANN202 - 3-Lipschitz, dips to 0.06 between samples
        return 0.3 - np.maximum(0.0, 0.24 - 3.0 * np.abs(s - 0.41)), ["p"] * s.size

    sig0 = np.linspace(0.0, 1.0, 9)
    lb0, lab0 = d(sig0)
    calls = []

    def counted(s: np.ndarray):  # noqa: ANN202
        calls.append(s.size)
        return d(s)

    fresh = certify_path(d, 3.0, 0.05, initial_samples=9, report_tol=1e-3)
    primed = certify_path(_primed(counted, sig0, lb0, lab0), 3.0, 0.05, initial_samples=9, report_tol=1e-3)
    assert primed == fresh
    assert sum(calls) == fresh.n_samples - sig0.size  # the initial samples were not evaluated again


def test_feasible_start_rows_are_ranked_and_pass(case1) -> None:
    """Monte-Carlo starting points: best objective first, each passing the check it was asked for."""
    from taccs.planning.safety import motion_clear, motion_clear_single_call, target_clearance
    from taccs.planning.single import feasible_start, objective_settings, single_cheap

    st = PlannerSettings(init_samples=256, single_init_samples=256)
    obj = objective_settings(case1)
    thr = case1.clearance_threshold + st.safety.search_margin
    rows = feasible_start(case1, 4, np.random.default_rng(1), thr, st)
    assert rows is not None and rows.shape[1] == 8
    obj_rows = []
    for r in rows:
        bs = solve_branches(case1, r[:6])
        # Some branch combination of the pose passes the sampled motion check with these (shortest) times.
        good = [
            c
            for c in np.flatnonzero(bs.valid[0])
            if motion_clear(case1, case1.q_start, bs.q[0, c][None], thr, st.safety)[0]
        ]
        assert good
        obj_rows.append(min(single_cheap(case1, case1.q_start, obj, r[None, :6], c)[0] for c in good))
    assert np.all(np.diff(obj_rows) >= -1e-9)
    poses = feasible_start(case1, 3, np.random.default_rng(2), thr, st, layer1=True, check="gate")
    assert poses is not None and poses.shape[1] == 6
    for p in poses:
        bs = solve_branches(case1, p)
        idx = np.flatnonzero(bs.valid[0])
        q = bs.q[0, idx]
        ok = target_clearance(case1, q) >= thr
        for n_gate in (st.layer1_gate_samples, st.layer1_gate_fine):
            ok[ok] = motion_clear_single_call(case1, case1.q_start, q[ok], thr, n_gate)[0]
        assert ok.any()
