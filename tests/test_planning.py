"""Planner core: branch choice, closed-form times, certification, refinement, and whole plans.

Oracles: brute force over all 64 IK branch pairs, a dense scalar search for the optimal times, a 1-D distance
function with a known minimum for the bisection certificate, Pinocchio's FK and Coal's exact distances at
dense
samples for the returned plans, and the committed best-known optima (docs/results/best_known.json, found by a
search that shares no code with the planners).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from taccs.description.joints import ARM1, ARM2
from taccs.errors import PlanningError
from taccs.planning.branches import best_clear_combos, branch_table, combo_values, sample_poses
from taccs.planning.certification import certify_path
from taccs.planning.objectives import f_b1, f_b2, f_s
from taccs.planning.sampled_clearance import target_clear
from taccs.planning.timing import best_times
from taccs.planning.workspace import Workspace
from taccs.settings import ObjectiveSettings, PlannerConfig
from taccs.trajectory.motion import Motion
from taccs.trajectory.quintic import min_duration

REPO = Path(__file__).resolve().parents[1]
CASES = {name: REPO / "configs" / f"{name}.yaml" for name in ("case1", "case2")}
BEST_KNOWN = REPO / "docs" / "results" / "best_known.json"

#: FK of q_target against the task pose (rotation entries and metres).
IK_TOL = 1e-9
#: Slack on the velocity / acceleration limit checks (the limits are active at the optimum).
LIMIT_RTOL = 1e-9
#: Dense re-check samples per segment for the independent Coal check.
DENSE_SAMPLES = 201
#: The default method's F against the best-known F (issue 9: median +0.5 %, worst +2 %; every run here).
DIRECT_RTOL = 5e-3
#: Layer-2 PSO against the closed-form minimum time.
LAYER2_RTOL = 5e-3


@pytest.fixture(scope="module")
def case1():
    from taccs.case import load_case

    return load_case(CASES["case1"])


@pytest.fixture(scope="module")
def case2():
    from taccs.case import load_case

    return load_case(CASES["case2"])


def _workspace(case) -> Workspace:  # noqa: ANN001
    return Workspace.build(
        case.problem, case.robot, clearance=case.clearance_model, reference=case.reference_model
    )


@pytest.fixture(scope="module")
def case1_ws(case1) -> Workspace:  # noqa: ANN001
    return _workspace(case1)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1), st.sampled_from([2, 3, 4, 9, 17]))
def test_sampled_clear_is_the_threshold_on_every_sample(case1_ws, seed: int, n_samples: int) -> None:
    """The staged screen (targets, then arm 1's end and the middles, then the rest) passes exactly the
    targets whose least DI over all samples of both segments, computed in one call, is >= DI_thred."""
    from taccs.planning.sampled_clearance import sampled_clear, sampled_distance

    ws = case1_ws
    p = ws.problem
    rng = np.random.default_rng(seed)
    q = rng.uniform(np.maximum(p.joint_lower, -np.pi), np.minimum(p.joint_upper, np.pi), size=(64, 12))
    q[:16] = p.q_start + 0.05 * (q[:16] - p.q_start)  # short motions, so that some pass
    least = sampled_distance(ws, q, n_samples, cap=p.clearance_threshold + 1.0)
    np.testing.assert_array_equal(sampled_clear(ws, q, n_samples), least >= p.clearance_threshold)


# ----------------------------------------------------------------------------------------------------------
# Branch choice: equal to brute force
# ----------------------------------------------------------------------------------------------------------
@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_best_clear_combos_matches_brute_force(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 7
    values = rng.random((n, 64))
    values[rng.random((n, 64)) < 0.3] = np.inf  # cheap constraints fail
    truth = rng.random((n, 64)) < 0.4  # the expensive check
    table = type(
        "T", (), {"targets": staticmethod(lambda r, i, j: np.stack([r, i * 8 + j], axis=1).astype(float))}
    )

    def clear(q: np.ndarray) -> np.ndarray:
        return truth[q[:, 0].astype(int), q[:, 1].astype(int)]

    combo, best = best_clear_combos(None, table, values, clear)
    brute = np.where(truth, values, np.inf)
    for i in range(n):
        expect = -1 if np.isinf(brute[i]).all() else int(np.argmin(brute[i]))
        assert combo[i] == expect
        assert best[i] == brute[i].min()


def test_layer1_branch_choice_is_best_on_case1(case1) -> None:
    """Eq. 11 with DI at the target, on the real IK: the chosen pair is the brute-force minimiser."""
    ws = _workspace(case1)
    poses = sample_poses(case1.bounds, 32, np.random.default_rng(3))
    table = branch_table(ws, poses)
    values = combo_values(ws, table, case1.planner_config.objective, kind="eq11").reshape(len(poses), -1)
    combo, best = best_clear_combos(ws, table, values, lambda q: target_clear(ws, q))
    n_checked = 0
    for n in range(len(poses)):
        ok = np.flatnonzero(np.isfinite(values[n]))
        if ok.size == 0:
            assert combo[n] == -1
            continue
        q = table.targets(np.full(ok.size, n), ok // 8, ok % 8)
        np.testing.assert_allclose(values[n, ok], f_b1(q[:, ARM1], q[:, ARM2]), rtol=1e-12)
        di = ws.clearance.distance_batch(q).distance
        n_checked += ok.size
        good = ok[di >= case1.clearance_threshold]
        assert combo[n] == (-1 if good.size == 0 else good[np.argmin(values[n, good])])
    assert n_checked > 0


def test_per_arm_values_equal_the_objective(case1) -> None:
    """The per-arm fast path of the screen equals Eq. 8 evaluated per combination with optimal times."""
    from taccs.planning.target_value import objective_value

    ws = _workspace(case1)
    table = branch_table(ws, sample_poses(case1.bounds, 16, np.random.default_rng(1)))
    fast = combo_values(ws, table, case1.planner_config.objective)
    n, i, j = np.nonzero(np.isfinite(fast))
    slow, _, _ = objective_value(ws, table.targets(n, i, j), case1.planner_config.objective)
    np.testing.assert_allclose(fast[n, i, j], slow, rtol=1e-12)


# ----------------------------------------------------------------------------------------------------------
# Times: closed forms against a dense scalar search
# ----------------------------------------------------------------------------------------------------------
def test_best_times_path_energy_is_the_minimum_time(case1) -> None:
    rng = np.random.default_rng(11)
    p = case1.problem
    qt = p.q_start + rng.uniform(-1.5, 1.5, (5, 12))
    times, ok = best_times(p.q_start, qt, p.v_max, p.a_max, p.T_max, ObjectiveSettings())
    assert ok.all()
    for arm, k in ((ARM1, 0), (ARM2, 1)):
        np.testing.assert_allclose(
            times[:, k], min_duration(p.q_start[arm], qt[:, arm], p.v_max[arm], p.a_max[arm])
        )


def test_best_times_effort_energy_is_interior(case1) -> None:
    obj = ObjectiveSettings(energy="effort", w1=0.5, w2=0.5)
    p = case1.problem
    qt = p.q_start + 0.4
    times, ok = best_times(p.q_start, qt, p.v_max, p.a_max, p.T_max, obj)
    assert ok
    t_min = float(min_duration(p.q_start[ARM1], qt[ARM1], p.v_max[ARM1], p.a_max[ARM1]))
    grid = np.linspace(t_min, 10.0, 200001)
    f = f_b2(p.q_start[ARM1], qt[ARM1], grid, obj)
    assert times[0] > t_min * 1.01
    assert times[0] == pytest.approx(grid[np.argmin(f)], abs=1e-4)


def test_layer2_pso_reaches_closed_form_minimum(case1) -> None:
    from taccs.planning.bilayer import layer2

    ws = _workspace(case1)
    p = case1.problem
    rng = np.random.default_rng(11)
    for trial in range(3):
        qt = p.q_start + rng.uniform(-1.5, 1.5, 12)
        t_opt, _ = best_times(p.q_start, qt, p.v_max, p.a_max, p.T_max, ObjectiveSettings())
        t, _ = layer2(ws, case1.planner_config, qt, np.random.default_rng(trial))
        assert np.all(t >= t_opt * (1 - 1e-9))
        np.testing.assert_allclose(t, t_opt, rtol=LAYER2_RTOL)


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
# Whole plans: independent exact checks
# ----------------------------------------------------------------------------------------------------------
def _independent_check(case, plan) -> None:  # noqa: ANN001
    qs, qt = np.asarray(plan.q_start), np.asarray(plan.q_target)
    np.testing.assert_allclose(qs, case.q_start)
    _, T3 = case.robot.fk(qt)
    assert np.max(np.abs(T3 - case.target)) <= IK_TOL
    assert np.all(qt >= case.joint_lower) and np.all(qt <= case.joint_upper)
    t = np.linspace(0.0, plan.T, 2001)
    s = plan.sample_full(t)
    assert np.all(s.q >= case.joint_lower - 1e-12) and np.all(s.q <= case.joint_upper + 1e-12)
    assert np.all(np.abs(s.v) <= case.v_max * (1 + LIMIT_RTOL))
    assert np.all(np.abs(s.a) <= case.a_max * (1 + LIMIT_RTOL))
    assert plan.T <= case.T_max
    assert plan.F == pytest.approx(plan.T + np.sum(np.abs(qt - qs)))
    obj = case.planner_config.objective
    f = f_s(qs[ARM1], qt[ARM1], qs[ARM2], qt[ARM2], plan.T_A1, plan.T_A2, obj)
    assert plan.objective == pytest.approx(float(f), rel=1e-12)
    T2, _ = case.robot.fk(qt)
    assert np.all(T2[:3, 3] >= case.bounds[:3, 0] - 1e-9) and np.all(T2[:3, 3] <= case.bounds[:3, 1] + 1e-9)
    # Coal exact distances at dense samples of both segments (built here, not by the planner).
    q, _ = Motion.two_arm(qs, qt, plan.T_A1, plan.T_A2).path_samples(DENSE_SAMPLES)
    exact = np.asarray(case.reference_model.distance_batch(q).distance)
    assert exact.min() >= case.clearance_threshold
    assert plan.min_clearance >= case.clearance_threshold
    assert plan.min_clearance <= exact.min() + 1e-9  # a certified lower bound is below the truth


def _best_known(name: str, key: str = "F") -> float | None:
    if not BEST_KNOWN.is_file():
        return None
    entry = json.loads(BEST_KNOWN.read_text()).get("cases", {}).get(name)
    if not isinstance(entry, dict):
        return None
    value = entry.get(key)
    return float(value) if isinstance(value, int | float) else None


@pytest.mark.parametrize("name", ["case1", "case2"])
def test_direct_plan_is_at_the_optimum(request, name: str) -> None:
    import taccs.planning.api as api

    case = request.getfixturevalue(name)
    plan = api.plan(case, seed=0)
    _independent_check(case, plan)
    assert plan.method == "direct"
    # The independent search found F = 9.662 (case 1) and 9.945 (case 2) under these constraints.
    reference = _best_known(name) or {"case1": 9.662, "case2": 9.945}[name]
    assert plan.F <= reference * (1 + DIRECT_RTOL)
    # The clearance costs nothing at these optima: no second screen (it would only cost time).
    assert plan.iterations["screens"] == 1


@pytest.mark.parametrize("method", ["bilayer", "single"])
def test_paper_methods_plan_and_pass_the_independent_check(case1, method: str) -> None:
    import taccs.planning.api as api

    plan = api.plan(case1, method=method, seed=0)
    _independent_check(case1, plan)
    assert plan.method == method and plan.seed == 0
    for layer, hist in plan.history.items():
        h = np.asarray(hist)
        assert np.all(np.diff(h[np.isfinite(h)]) <= 1e-12), layer


def test_paper_methods_without_polish_are_still_certified(case1) -> None:
    import taccs.planning.api as api

    config = case1.planner_config.replace(polish=False)
    for method in ("single", "bilayer"):
        plan = api.plan(case1, method=method, seed=1, config=config)
        _independent_check(case1, plan)


def test_plan_is_reproducible(case1) -> None:
    import taccs.planning.api as api

    a = api.plan(case1, seed=3)
    b = api.plan(case1, seed=3)
    np.testing.assert_array_equal(a.q_target, b.q_target)
    assert a.T == b.T


def test_progress_is_reported(case1) -> None:
    import taccs.planning.api as api

    seen: dict[str, int] = {}

    def progress(stage: str, it: int, best: float) -> None:
        seen[stage] = it

    plan = api.plan(case1, method="bilayer", seed=0, progress=progress)
    assert seen["layer1"] >= plan.iterations["layer1"] > 0
    assert seen["layer2_arm1"] > 0 and seen["layer2_arm2"] > 0


def test_huge_threshold_raises_planning_error_naming_clearance(case1) -> None:
    import taccs.planning.api as api

    bad = case1.with_settings(clearance_threshold=5.0)
    for method in ("direct", "single", "bilayer"):
        with pytest.raises(PlanningError, match="clearance") as info:
            api.plan(bad, method=method, seed=0)
        # refused before the search: the end link at the target is closer than 5 m to O5 (issue 10)
        assert info.value.constraint == "target_clearance"


def test_short_t_max_raises_planning_error_naming_limits(case1) -> None:
    import taccs.planning.api as api

    bad = case1.with_settings(T_max=0.3)
    for method in ("direct", "single", "bilayer"):
        with pytest.raises(PlanningError) as info:
            api.plan(bad, method=method, seed=0)
        # refused before the search: no motion reaches the target in 0.3 s at these limits (issue 10)
        assert info.value.constraint == "T_max"


def test_unknown_method_is_refused(case1) -> None:
    import taccs.planning.api as api

    with pytest.raises(ValueError, match="unknown planning method"):
        api.plan(case1, method="fast")


def test_planner_config_round_trips() -> None:
    config = PlannerConfig(polish=False)
    again = PlannerConfig.from_dict(json.loads(json.dumps(config.to_dict())))
    assert again == config
    with pytest.raises(ValueError, match="unknown layer"):
        PlannerConfig(pso={"layer3": {}})


@pytest.mark.parametrize("method", ["direct", "single", "bilayer"])
def test_searches_name_the_constraint_themselves(case1, method: str) -> None:
    """Past the pre-checks, each search still says which constraint left nothing (no false success)."""
    from taccs.planning.api import METHODS

    for changes, constraint in (({"clearance_threshold": 5.0}, "clearance"), ({"T_max": 0.3}, "limits")):
        bad = case1.with_settings(**changes)
        config = bad.planner_config.replace(
            search=bad.planner_config.search.__class__(samples=256, max_samples=512)
        )
        with pytest.raises(PlanningError) as info:
            METHODS[method](_workspace(bad), config, np.random.default_rng(0))
        assert info.value.constraint == constraint


def test_an_enclosed_task_pose_is_told_from_blocked_motions(case1) -> None:
    """A lid over case 1's target (clear of the end link, so the pre-checks pass): no reachable target keeps
    the clearance even at the target configuration, and the refusal says so instead of pointing at
    via-points."""
    from taccs.obstacles import BoxObstacle
    from taccs.planning.direct import plan_direct

    lo, hi = np.array([2.747, -0.099, 1.328]), np.array([3.389, 0.156, 2.013])
    corners = [(lo[0], lo[1]), (hi[0], lo[1]), (hi[0], hi[1]), (lo[0], hi[1])]
    lid = BoxObstacle("LID", np.array([(x, y, z) for z in (lo[2], hi[2]) for x, y in corners]))
    bad = case1.with_settings(obstacles=(*case1.obstacles, lid))
    search = bad.planner_config.search.__class__(samples=512, max_samples=512)
    config = bad.planner_config.replace(search=search)
    with pytest.raises(PlanningError, match="even at the target configuration itself") as info:
        plan_direct(_workspace(bad), config, np.random.default_rng(0))
    assert info.value.constraint == "clearance" and "method 'viapoints'" not in str(info.value)
    # Without the lid the same screen finds starts: the message is the lid's doing.
    assert plan_direct(_workspace(case1), config, np.random.default_rng(0)).objective > 0
    # Without the diagnosis (a caller that discards the failure) the refusal cannot tell, and says so less.
    quiet = config.replace(search=search.__class__(samples=512, max_samples=512, diagnose=False))
    with pytest.raises(PlanningError, match="method 'viapoints'") as info:
        plan_direct(_workspace(bad), quiet, np.random.default_rng(0))
    assert "sampled" not in str(info.value)


# Seed 4 (default) and seed 0 (single) ended 10.5 % above the optimum before blocked kinematic optima were
# pushed from their clearest self-motion (taccs.kinematics.self_motion).
@pytest.mark.parametrize(("method", "seed"), [("direct", 0), ("direct", 4), ("single", 0)])
def test_direct_where_an_obstacle_decides_the_optimum(method: str, seed: int) -> None:
    """Scene A: an obstacle across case 1's optimal sweep. The clearance is active at the optimum, so the plan
    is at the best known within the target gap and its exact clearance is within a few mm of the threshold."""
    import taccs.planning.api as api
    from taccs.case import load_case

    case = load_case("sceneA_blocked_sweep")
    plan = api.plan(case, method=method, seed=seed)
    _independent_check(case, plan)
    reference = _best_known("sceneA_blocked_sweep") or 9.706
    assert plan.F <= reference * (1 + DIRECT_RTOL)
    case1_optimum = _best_known("case1") or 9.662
    assert plan.F > case1_optimum  # the obstacle costs something: case 1's optimum is blocked
    # Active clearance, certified close to the threshold (the refinement's margin is 1 mm; Coal's dense
    # samples may sit a little above it between the constraint samples).
    assert case.clearance_threshold <= plan.min_clearance_exact <= case.clearance_threshold + 0.005
    if method == "direct":  # the clearance costs something: a second, wider screen was searched
        assert plan.iterations["screens"] >= 2


def test_single_reaches_the_optimum_of_a_scene_drawn_at_random() -> None:
    """Scene D (three random boxes on case 1): single's refinement, with the paper methods' former smaller
    budget of refinements with the clearance, ended at F 10.4882 (+4.3 %) on this seed; with the default
    method's budget it reaches the best known, whose clearance is active."""
    import taccs.planning.api as api
    from taccs.case import load_case

    case = load_case("sceneD_random_blocks")
    assert case.planner_config.polish_search == case.planner_config.search  # the default's budget
    plan = api.plan(case, method="single", seed=0)
    _independent_check(case, plan)
    reference = _best_known("sceneD_random_blocks") or 10.054
    assert plan.F <= reference * (1 + DIRECT_RTOL)
    assert plan.F > (_best_known("case1") or 9.662)  # the random boxes block case 1's optimum
    assert case.clearance_threshold <= plan.min_clearance_exact <= case.clearance_threshold + 0.005


def test_constrained_starts_clear_first_and_skip_repeats() -> None:
    """A blocked optimum's constrained refinements: the clear starts by value, then the colliding ones by
    value; a start given twice (a seeded swarm's personal best equal to a screened start) is refined once."""
    from taccs.planning.certified import _constrained_starts
    from taccs.planning.screening import Start

    def start(value: float, k: int) -> Start:
        return Start(np.full(12, 0.1 * k), value, (0, 0), np.zeros(6))

    starts = [start(3.0, 0), start(2.0, 1), start(2.5, 2), start(2.5, 2), start(1.0, 3), start(4.0, 4)]
    clear = np.array([True, False, True, True, False, True])
    assert _constrained_starts(list(range(6)), starts, clear) == [2, 0, 5, 4, 1]


def test_rescreen_only_where_the_clearance_costs_something_until_two_rounds_agree(monkeypatch) -> None:
    """Wider screens run only when the certified value is above the least kinematic optimum; each screens
    ``rescreen_samples`` poses with the caller's objective kind, the best target is kept, and another round
    follows while a round's target differs from the best so far (at most ``rescreens`` rounds)."""
    from taccs.planning import basins
    from taccs.planning.certified import Found
    from taccs.planning.screening import Screen, Start
    from taccs.planning.target_value import Refined
    from taccs.settings import PlannerConfig

    def found(value: float, kinematic: float) -> Found:
        r = Refined(np.zeros(12), np.ones(2), value, True)
        return Found(r, object(), kinematic)

    calls = []
    rounds: list[float] = []

    def fake_screen(ws, objective, search, rng, *, kind="eq8"):  # noqa: ANN001, ANN202
        calls.append((search.samples, search.max_samples, kind))
        return Screen([Start(np.zeros(12), 1.0, (0, 0), np.zeros(6))], search.samples, 1, 1)

    monkeypatch.setattr(basins, "screen_starts", fake_screen)
    bounds: list[float] = []

    def fake_best(*a, **k):  # noqa: ANN002, ANN003, ANN202
        bounds.append(k["bound"])
        return found(rounds.pop(0), 3.0)

    monkeypatch.setattr(basins, "certified_best", fake_best)
    config = PlannerConfig()
    free = found(4.0, 4.0)  # the clearance costs nothing
    assert basins.rescreened(None, config, free, np.random.default_rng(0)) == (free, [])
    assert calls == []
    blocked = found(5.0, 4.0)
    rounds[:] = [4.5, 4.5002]  # the second round agrees with the first (within 0.1 %): no third
    best, screens = basins.rescreened(None, config, blocked, np.random.default_rng(0), kind="eq11")
    wide = config.search.rescreen_samples
    assert calls == [(wide, max(wide, config.search.max_samples), "eq11")] * 2
    assert [s.n_poses for s in screens] == [wide, wide]
    assert best.target.value == 4.5 and best.kinematic == 3.0  # the best target, the least kinematic value
    assert not best.settled  # the first rescreen round ended elsewhere (4.5 against 5.0)
    rounds[:] = [5.0002]  # the first rescreen round agrees with the search's first round: settled
    best, screens = basins.rescreened(None, config, blocked, np.random.default_rng(0))
    assert len(screens) == 1 and best.target.value == 5.0 and best.settled
    calls.clear()
    rounds[:] = [4.5, 4.2, 4.9, 4.0]  # never agree: ``rescreens`` rounds
    bounds.clear()
    best, screens = basins.rescreened(None, config, blocked, np.random.default_rng(0))
    assert len(calls) == len(screens) == config.search.rescreens and best.target.value == 4.2
    assert not best.settled
    # Each round's refinements are bounded by the best value so far (they stop above it when they gain
    # little).
    assert bounds == [5.0, 4.5, 4.2]
    rounds[:] = [4.5, 4.2, 4.2001]  # the second round ended elsewhere, the third agreed: not settled
    best, screens = basins.rescreened(None, config, blocked, np.random.default_rng(0))
    assert len(screens) == 3 and best.target.value == 4.2 and not best.settled
    off = config.replace(search=dataclasses.replace(config.search, rescreen_samples=0))
    assert basins.rescreened(None, off, blocked, np.random.default_rng(0)) == (blocked, [])


def test_pair_starts_are_clear_spread_and_of_the_given_pairs(case1_ws) -> None:  # noqa: ANN001
    """The sweep's starts: only the given branch pairs, sampled-clear, best first, at most ``count``, each
    more than a tenth of the box (largest variable) from the avoided pose and from one another."""
    from taccs.planning.sampled_clearance import sampled_clear
    from taccs.planning.screening import pair_starts, screen_starts

    search = PlannerConfig().search
    screened = screen_starts(case1_ws, ObjectiveSettings(), search, np.random.default_rng(0)).starts
    pairs = list(dict.fromkeys(s.branch for s in screened))[:2]
    avoid = screened[0].pose[None]
    starts = pair_starts(case1_ws, ObjectiveSettings(), search, np.random.default_rng(1), pairs, avoid, 6)
    assert 2 <= len(starts) <= 6
    assert all(s.branch in pairs for s in starts)
    values = [s.value for s in starts]
    assert values == sorted(values)
    assert sampled_clear(case1_ws, np.array([s.q for s in starts]), search.screen_samples).all()
    span = case1_ws.problem.bounds[:, 1] - case1_ws.problem.bounds[:, 0]
    poses = np.vstack([avoid, [s.pose for s in starts]])
    gaps = (np.abs(poses[:, None] - poses[None]) / span).max(axis=2)
    assert np.all(gaps[np.triu_indices(len(poses), 1)] > 0.1)


def test_near_pairs_meet_at_the_elbow_singularity() -> None:
    """At scene C's optimum arm 2's elbow is straight (J3 = 0), where its IK slots 2 and 6 meet: both pairs
    count as the target's own, its own pair first."""
    from taccs.case import load_case
    from taccs.planning.basins import near_pairs
    from taccs.planning.target_value import branch_of

    case = load_case("sceneC_under_shelf")
    ws = _workspace(case)
    entry = json.loads(BEST_KNOWN.read_text())["cases"]["sceneC_under_shelf"]["objectives"]["F"]
    q = np.radians(entry["q_T_deg"])
    pairs = near_pairs(ws, q)
    assert pairs[0] == branch_of(ws, q)
    assert {j for _, j in pairs} == {2, 6} and len({i for i, _ in pairs}) == 1


def test_pair_sweep_leaves_a_basin_the_screens_starts_end_in() -> None:
    """Scene C's 10.98 basin (seeds 6, 7, 13, 20-23 of 30 ended there): its pair's clear targets from across
    the box lead to the piece of the feasible set that holds the optimum (10.59), which the screens'
    lowest starts missed; the sweep returns a certified target there. Where the clearance costs nothing, or
    with ``sweep_starts`` 0, it returns its input."""
    from taccs.case import load_case
    from taccs.planning.basins import pair_sweep
    from taccs.planning.certification import certify_target
    from taccs.planning.certified import Found
    from taccs.planning.target_value import evaluate_target

    case = load_case("sceneC_under_shelf")
    ws, config = _workspace(case), case.planner_config
    # Seed 6's plan before the sweep (F 10.980): arm-1 J4 94 deg, J5 -52 deg, arm-2 J1 0 (the optimum:
    # 0, -15 deg, -88 deg).
    q = np.array(
        [0.44080666570589633, -0.06262024430716112, 1.9392376403572862, 1.6278227816734216,
         -0.9680749901551746, -0.45852920976556955, 1.3864643644051223e-14, 0.6723319562450121,
         -6.772089200524078e-08, -1.0362303488314712, -0.5876544896396423, -0.08669826252416699]
    )  # fmt: skip
    basin = evaluate_target(ws, q, config.objective)
    found = Found(basin, certify_target(ws, q, basin.times, config.certification), 3.5)
    assert found.certificate.ok
    better = pair_sweep(ws, config, found, np.random.default_rng(0))
    assert better.certificate.ok and better.target.value < 0.98 * basin.value
    assert better.kinematic == found.kinematic
    assert pair_sweep(
        ws, config, found._replace(kinematic=basin.value), np.random.default_rng(0)
    ) == found._replace(kinematic=basin.value)
    off = config.replace(search=dataclasses.replace(config.search, sweep_starts=0))
    assert pair_sweep(ws, off, found, np.random.default_rng(0)) is found


@pytest.mark.parametrize("unseen", [True, False])
def test_a_step_refused_for_want_of_rows_is_solved_again(case1_ws, monkeypatch, unseen: bool) -> None:  # noqa: ANN001
    """Three refused steps in a row from a clear point end the refinement (a local minimum, up to the rows),
    unless they came close where no row held the clearance yet: then each is solved again with those rows
    and the fourth step, clear and lower, is taken. Scripted solves and distances; value = q[0]."""
    from taccs.planning import refine
    from taccs.settings import ObjectiveSettings, RefineSettings

    level = case1_ws.problem.clearance_threshold + 0.001  # above the accepted level (DI_thred + margin/2)
    # Start q0 (value 5); three steps to 4.9, 4.8, 4.7 that collide between the rows; a clear one to 4.0.
    steps = [np.full(12, v) for v in (4.9, 4.8, 4.7, 4.0, 4.0)]
    least = {5.0: level, 4.9: 0.04, 4.8: 0.04, 4.7: 0.04, 4.0: level}
    solves = []

    def solve(prob, q, rows, settings, radius=np.inf, minima=frozenset()):  # noqa: ANN001, ANN202
        solves.append(len(rows))
        return steps[min(len(solves) - 1, len(steps) - 1)].copy()

    def close_rows(ws, q, n, reach, also=frozenset(), slack=0.0):  # noqa: ANN001, ANN202
        v = round(float(q[0]), 6)
        # A refused step's close rows: new ones (unseen) or the start's one again.
        rows = {(0, v, 1)} if unseen else {(0, 5.0, 1)}
        return rows, least[v], set()

    def evaluate(ws, q, objective, kind="eq8"):  # noqa: ANN001, ANN202
        return refine.Refined(q=q, times=np.ones(2), value=float(q[0]), ok=True)

    monkeypatch.setattr(refine, "solve", solve)
    monkeypatch.setattr(refine, "close_rows", close_rows)
    monkeypatch.setattr(refine, "evaluate_target", evaluate)
    r = refine.refine_target(case1_ws, np.full(12, 5.0), ObjectiveSettings(), RefineSettings(), margin=0.001)
    if unseen:
        assert r.value == pytest.approx(4.0) and solves[:4] == [1, 2, 3, 4]  # each retry holds one row more
    else:
        assert r.value == pytest.approx(5.0) and len(solves) == 3  # three refusals: a minimum up to the rows


@pytest.mark.parametrize(("bound", "ends"), [(np.inf, 3.0), (3.5, 3.999), (3.9995, 3.0)])
def test_a_refinement_bound_to_end_below_a_value_stops_above_it_when_its_steps_gain_little(
    case1_ws,  # noqa: ANN001
    monkeypatch,  # noqa: ANN001
    bound: float,
    ends: float,
) -> None:
    """From 5 (clear) the scripted steps go to 4.0, 3.999 (a gain of 0.025 %, a short move) and 3.0. A
    refinement that must end below 3.5 stops at 3.999; without a bound, or with one that 3.999 is below, it
    goes on to 3.0. Scripted solves and distances; value = q[0]."""
    from taccs.planning import refine
    from taccs.settings import ObjectiveSettings, RefineSettings

    level = case1_ws.problem.clearance_threshold + 0.001
    steps = [np.full(12, v) for v in (4.0, 3.999, 3.0, 3.0)]
    solves = []

    def solve(prob, q, rows, settings, radius=np.inf, minima=frozenset()):  # noqa: ANN001, ANN202
        solves.append(radius)
        return steps[min(len(solves) - 1, len(steps) - 1)].copy()

    def close_rows(ws, q, n, reach, also=frozenset(), slack=0.0):  # noqa: ANN001, ANN202
        return {(0, 0.5, 1)}, level, set()

    def evaluate(ws, q, objective, kind="eq8"):  # noqa: ANN001, ANN202
        return refine.Refined(q=q, times=np.ones(2), value=float(q[0]), ok=True)

    monkeypatch.setattr(refine, "solve", solve)
    monkeypatch.setattr(refine, "close_rows", close_rows)
    monkeypatch.setattr(refine, "evaluate_target", evaluate)
    r = refine.refine_target(
        case1_ws, np.full(12, 5.0), ObjectiveSettings(), RefineSettings(), margin=0.001, bound=bound
    )
    assert r.value == pytest.approx(ends)
    assert len(solves) == (2 if ends > 3.5 else 4)


def test_a_repair_asks_for_little_margin_first() -> None:
    """A refined scene C target whose certificate fails 0.4 mm below the threshold between samples: the
    repair certifies it within 0.3 % of the best known (the objective pays about 0.3 % per millimetre of
    clearance there; a repair asking for twice the refinement's margin ended 1.3-1.7 % above it)."""
    from taccs.case import load_case
    from taccs.planning.certification import certify_target
    from taccs.planning.certified import certify_or_repair
    from taccs.planning.target_value import evaluate_target

    case = load_case("sceneC_under_shelf")
    ws, config = _workspace(case), case.planner_config
    q = np.array(
        [0.12929680841351354, -0.18272078336550615, 2.1025434699561316, 0.0, -0.268822981086819,
         1.056503596906476, -1.516680965715376, 0.6396078943399434, 0.0, 0.24578669709266954,
         -0.6684791680552078, 0.2699248084108248]
    )  # fmt: skip
    r = evaluate_target(ws, q, config.objective)
    assert not certify_target(ws, q, r.times, config.certification).ok
    cert, repaired = certify_or_repair(ws, config, r, "eq8")
    reference = _best_known("sceneC_under_shelf") or 10.5859
    assert cert.ok and 2.0 * repaired.value <= reference * 1.003  # F = 2 f_s with w1 = w2 = 1/2


def test_scene_c_eq8_optimum_refines_to_the_eq11_optimum() -> None:
    """The start of ``PlannerConfig.layer1_from_eq8``: from scene C's best-known Eq. 8 target (the independent
    search's, docs/results/best_known.json), layer 1's constrained refinement (Eq. 11) is certified within
    0.2 % of the best-known Eq. 11 value with both motions clear (2.9329; the bi-layer's own sweep starts
    reach that piece about 1 in 8 times, and ended at 3.0015 = +2.3 % on 3 of 26 seeds without this start)."""
    from taccs.case import load_case
    from taccs.planning.basins import certified_below

    if not BEST_KNOWN.is_file():
        pytest.skip("docs/results/best_known.json is not in this checkout")
    objectives = json.loads(BEST_KNOWN.read_text())["cases"]["sceneC_under_shelf"]["objectives"]
    q_eq8, eq11_best = np.array(objectives["F"]["q_T"]), objectives["fb1_motion"]["value"]
    case = load_case("sceneC_under_shelf")
    ws, config = _workspace(case), case.planner_config
    found = certified_below(ws, config.replace(search=config.layer1_search), q_eq8, np.inf, "eq11")
    assert found is not None and found[1].ok
    assert found[0].value <= eq11_best * 1.002


@pytest.mark.parametrize("from_eq8", [True, False])
def test_bilayer_searches_the_eq8_optimum_once_when_asked(case1, monkeypatch, from_eq8: bool) -> None:  # noqa: ANN001
    """``layer1_from_eq8``: the bi-layer runs the default method's search once (not per layer-1 restart) and
    refines its target for Eq. 11; off, it never runs it. The plan is certified either way."""
    from taccs.planning import bilayer
    from taccs.planning.api import plan

    calls = []
    search = bilayer.eq8_search

    def counted(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        calls.append(1)
        return search(*args, **kwargs)

    monkeypatch.setattr(bilayer, "eq8_search", counted)
    config = case1.planner_config.replace(layer1_from_eq8=from_eq8)
    p = plan(case1, method="bilayer", seed=0, config=config)
    assert len(calls) == (1 if from_eq8 else 0)
    assert p.min_clearance_exact >= case1.problem.clearance_threshold


def test_settled_sweep_false_sweeps_and_hops_only_where_the_rounds_never_agreed() -> None:
    """A search with ``settled_sweep`` False (by default the bi-layer's layer 1's, which starts from the Eq. 8
    optimum too) skips the pair sweep and the hops on a target the first rescreen round agreed with; the
    other searches, and an unsettled target, keep them."""
    from taccs.planning import basins
    from taccs.planning.certified import Found
    from taccs.planning.target_value import Refined
    from taccs.settings import PlannerConfig

    config = PlannerConfig()
    assert not config.layer1_search.settled_sweep and config.polish_search.settled_sweep  # the defaults
    assert config.search.settled_sweep and config.layer1_from_eq8
    layer1 = config.replace(search=config.layer1_search)
    settled = Found(Refined(np.zeros(12), np.ones(2), 5.0, True), object(), 4.0, True, settled=True)
    # The workspace is never touched: both return before searching.
    assert basins.pair_sweep(None, layer1, settled, np.random.default_rng(0)) is settled
    assert basins.hopped(None, layer1, settled, np.random.default_rng(0)) is settled
    assert basins._settled(layer1, settled) and not basins._settled(layer1, settled._replace(settled=False))
    assert not basins._settled(config.replace(search=config.polish_search), settled)


def _tightening_setup(name: str):  # noqa: ANN202
    from taccs.case import load_case

    if not BEST_KNOWN.is_file():
        pytest.skip("docs/results/best_known.json is not in this checkout")
    q = np.array(json.loads(BEST_KNOWN.read_text())["cases"][name]["objectives"]["F"]["q_T"])
    case = load_case(name)
    return _workspace(case), case.planner_config, q


def test_tightening_an_active_clearance_lowers_F_and_stays_certified() -> None:
    """``SearchSettings.tighten``: scene C's best-known target, refined with the searches' 1 mm margin, is
    certified with its clearance constraint active (its least exact distance, at a pair's minimum between the
    fine samples, 0.1 mm above the threshold). Tightened to a tenth of the margin it is lower by more than
    0.1 % of F and certified, and that distance is less than 0.05 mm above the threshold."""
    from taccs.planning.certification import certify_target
    from taccs.planning.certified import tightened
    from taccs.planning.clearance_rows import motion_clearance
    from taccs.planning.refine import refine_target

    ws, config, q = _tightening_setup("sceneC_under_shelf")
    threshold = ws.problem.clearance_threshold
    loose = refine_target(ws, q, config.objective, config.refine, margin=config.search.margin)
    cert = certify_target(ws, loose.q, loose.times, config.certification)
    assert loose.ok and cert.ok
    assert threshold + 5e-5 <= motion_clearance(ws, loose.q, config.refine, 0.01) < threshold + 2e-4
    tight, tight_cert = tightened(ws, config, loose, cert, "eq8")
    assert tight is not loose and tight_cert.ok and tight_cert.min_clearance >= threshold
    assert tight.value < loose.value * (1.0 - 1e-3)
    least = motion_clearance(ws, tight.q, config.refine, 0.01)
    assert threshold <= least < threshold + 5e-5


def test_tightening_leaves_an_inactive_clearance_alone(monkeypatch) -> None:  # noqa: ANN001
    """Where the motion stays farther than twice the margin from every obstacle (case 1's optimum keeps
    96.9 mm against the threshold's 50 mm), ``tightened`` returns its inputs without refining; with
    ``tighten = 0`` it never refines."""
    from taccs.planning import certified
    from taccs.planning.certification import certify_target
    from taccs.planning.target_value import evaluate_target

    def refuse(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        raise AssertionError("refined")

    ws, config, q = _tightening_setup("case1")
    r = evaluate_target(ws, q, config.objective)
    cert = certify_target(ws, r.q, r.times, config.certification)
    monkeypatch.setattr(certified, "refine_target", refuse)
    assert certified.tightened(ws, config, r, cert, "eq8") == (r, cert)
    ws_c, config_c, q_c = _tightening_setup("sceneC_under_shelf")
    r_c = evaluate_target(ws_c, q_c, config_c.objective)
    off = config_c.replace(search=dataclasses.replace(config_c.search, tighten=0.0))
    assert certified.tightened(ws_c, off, r_c, cert, "eq8") == (r_c, cert)


@pytest.mark.parametrize("value", [-0.1, 1.0, float("nan")])
def test_a_tighten_outside_zero_to_one_is_refused_by_name(value: float) -> None:
    from taccs.settings import SearchSettings

    with pytest.raises(ValueError, match=r"SearchSettings\.tighten must be"):
        SearchSettings(tighten=value)


def test_certified_best_bounds_its_constrained_refinements(case1_ws, monkeypatch) -> None:
    # certified_best(bound=b) hands b to every refinement with the clearance constraints (the pushes and
    # the refinements from the starts), none to the kinematic ones; the default is no bound.
    from taccs.planning import certified
    from taccs.planning.screening import Start
    from taccs.planning.target_value import Refined
    from taccs.settings import PlannerConfig

    seen = []

    def fake_refine(ws, q0, objective, settings, **k):  # noqa: ANN001, ANN003, ANN202
        seen.append((k.get("clearance", True), k.get("bound", np.inf)))
        # The kinematic optimum is blocked (its motion collides), the constrained ones are not.
        return Refined(q0 + (0.0 if k.get("clearance", True) else 1e-3), np.ones(2), 5.0, True)

    monkeypatch.setattr(certified, "refine_target", fake_refine)
    monkeypatch.setattr(certified, "motion_clearance", lambda ws, q, *a: 0.0 if q[0] > 1e-4 else 1.0)
    monkeypatch.setattr(certified, "_clearest_variant", lambda ws, obj, r, kind: r.q)
    monkeypatch.setattr(certified, "certify_or_repair", lambda ws, config, r, kind, repair=True: (_Ok(), r))
    monkeypatch.setattr(certified, "sampled_clear", lambda ws, q, n: np.ones(len(q), dtype=bool))
    monkeypatch.setattr(
        certified, "evaluate_target", lambda ws, q, obj, kind: Refined(q, np.ones(2), 9.0, True)
    )
    starts = [Start(np.zeros(12), 9.0, (0, 0), np.zeros(6))]
    for bound in (np.inf, 7.5):
        seen.clear()
        kwargs = {} if bound == np.inf else {"bound": bound}
        found = certified.certified_best(
            case1_ws, PlannerConfig(), starts, np.random.default_rng(0), **kwargs
        )
        assert found is not None and found.target.value == 5.0
        assert [c for c, _ in seen] == [False, True, True]  # kinematic, push, from the start
        assert [b for c, b in seen if c] == [bound, bound] and seen[0][1] == np.inf


class _Ok:
    ok = True
