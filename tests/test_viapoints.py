"""Motions through via-points ("viapoints"): timed segments, a plan on a blocked scene, JSON, failures."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

import taccs
from taccs.collision.reference import exact_distance_batch
from taccs.data import CONFIGS_DIR
from taccs.errors import PlanningError
from taccs.planning.api import plan_problem
from taccs.planning.result import FORMAT, FORMAT_MOTION, Plan, load_plan
from taccs.planning.viapoints import plan_viapoints
from taccs.planning.viapoints.timing import objective_f
from taccs.planning.workspace import Workspace
from taccs.settings import ViaPointSettings
from taccs.trajectory.motion import Motion, Segment, TimedSegment

SCENE = CONFIGS_DIR / "scenes" / "viapoint_deck.yaml"
V = np.full(12, np.radians(120.0))
A = np.full(12, np.radians(200.0))


# ------------------------------------------------------------------------------------------ timed segments
@pytest.mark.parametrize("stroke", [0.05, 0.4, 2.0, 3.0])
def test_timed_segment_is_the_time_optimal_trapezoid(stroke: float) -> None:
    q0 = np.zeros(12)
    q1 = q0.copy()
    q1[[0, 3, 7]] = (stroke, -0.5 * stroke, 0.25 * stroke)
    seg = TimedSegment(q0, q1, V, A)
    v, a = V[0], A[0]
    # Joint 1 has the largest stroke and decides: bang-bang or bang-coast-bang.
    expect = 2.0 * np.sqrt(stroke / a) if stroke <= v * v / a else stroke / v + v / a
    assert seg.duration == pytest.approx(expect, rel=1e-9)
    assert seg.duration < _quintic_min(stroke)
    m = Motion((seg,))
    t = np.linspace(0.0, seg.duration, 2001)
    s = m.sample(t)
    np.testing.assert_allclose(s.q[0], q0, atol=1e-12)
    np.testing.assert_allclose(s.q[-1], q1, atol=1e-12)
    # On the straight line at every instant (phase synchronised), within the limits.
    sig = s.q[:, 0] / stroke
    np.testing.assert_allclose(s.q, seg.at(sig), atol=1e-12)
    assert np.all(np.abs(s.v) <= V * (1 + 1e-9)) and np.all(np.abs(s.a) <= A * (1 + 1e-9))
    # Velocity is the derivative of position (finite differences, away from the switching instants).
    dq = np.gradient(s.q[:, 0], t)
    assert np.max(np.abs(dq - s.v[:, 0])) < 1e-2 * v
    assert m.peak_velocity()[0] == pytest.approx(np.max(np.abs(s.v[:, 0])), rel=1e-3)
    # Path samples carry the times at which the profile reaches them.
    q, ts = m.path_samples(9)
    np.testing.assert_allclose(m.sample(ts).q, q, atol=1e-12)


def _quintic_min(stroke: float) -> float:
    """Eq. 9's shortest duration of the same stroke (the timed profile is never slower)."""
    return max(15 * stroke / (8 * V[0]), np.sqrt(10 * stroke / (np.sqrt(3) * A[0]))) + 1e-12


def test_motion_dict_round_trip_and_refusals() -> None:
    q0, q1, q2 = np.zeros(12), np.r_[0.3, np.zeros(11)], np.r_[0.3, np.zeros(5), 0.2, np.zeros(5)]
    m = Motion((TimedSegment(q0, q1, V, A), Segment(q1, q2, 0.7)))
    back = Motion.from_dict(json.loads(json.dumps(m.to_dict())))
    t = np.linspace(0.0, m.duration, 50)
    np.testing.assert_array_equal(back.sample(t).q, m.sample(t).q)
    np.testing.assert_array_equal(m.via_points, [q1])
    bad = m.to_dict()
    bad["segments"][0]["duration"] = 0.1
    with pytest.raises(ValueError, match=r"segments\[0\].*duration"):
        Motion.from_dict(bad)
    bad["segments"][0]["kind"] = "spline"
    with pytest.raises(ValueError, match="unknown segment kind"):
        Motion.from_dict(bad)


# ------------------------------------------------------------------------------------ a via-point plan
@pytest.fixture(scope="module")
def scene():
    return taccs.load_case(SCENE)


@pytest.fixture(scope="module")
def workspace(scene) -> Workspace:
    return Workspace.build(
        scene.problem, scene.robot, clearance=scene.clearance_model, reference=scene.reference_model
    )


def _config(scene, **changes):
    vs = dataclasses.replace(ViaPointSettings(), **changes)
    return scene.planner_config.replace(viapoints=vs)


@pytest.fixture(scope="module")
def plan(scene, workspace) -> Plan:
    return plan_problem(workspace, _config(scene), "viapoints", seed=0, case_path=scene.path)


def test_scene_has_no_free_straight_motion(scene, workspace) -> None:
    # One round of the default method's screen finds no target with sampled-clear straight motions (the
    # scene's claim; its file says how it was shown with Coal and the full default method).
    cfg = scene.planner_config
    cfg = cfg.replace(search=dataclasses.replace(cfg.search, samples=1024, max_samples=1024))
    with pytest.raises(PlanningError) as err:
        plan_problem(workspace, cfg, "direct", seed=0)
    assert err.value.constraint == "clearance"


def test_viapoint_plan_is_safe_and_within_limits(scene, plan) -> None:
    p = scene.problem
    m = plan.motion
    assert plan.method == "viapoints" and len(m.segments) > 2 and plan.via_points.shape[0] >= 2
    # Coal's exact distance at dense samples of the timed path.
    t = np.linspace(0.0, plan.T, 600)
    q = plan.sample(t)
    d = exact_distance_batch(scene, q).distance
    assert d.min() >= p.clearance_threshold
    assert plan.min_clearance >= p.clearance_threshold and plan.min_clearance <= d.min() + 1e-9
    # Limits from the timed profile itself.
    s = plan.sample_full(t)
    assert np.all(np.abs(s.v) <= p.v_max * (1 + 1e-9)) and np.all(np.abs(s.a) <= p.a_max * (1 + 1e-9))
    assert plan.T <= p.T_max
    # Two phases: arm 2 holds its start while arm 1 moves, arm 1 holds its target while arm 2 moves.
    arm2_early = plan.sample(np.linspace(0.0, plan.T_A1, 50))[:, 6:]
    arm1_late = plan.sample(np.linspace(plan.T_A1, plan.T, 50))[:, :6]
    np.testing.assert_allclose(arm2_early, np.broadcast_to(p.q_start[6:], arm2_early.shape), atol=1e-12)
    np.testing.assert_allclose(arm1_late, np.broadcast_to(plan.q_target[:6], arm1_late.shape), atol=1e-12)
    # FK of the target.
    _, T3 = scene.robot.fk(plan.q_target)
    np.testing.assert_allclose(T3, p.target, atol=1e-9)
    # Table 4's F with the travelled path.
    path = sum(np.abs(seg.stroke).sum() for seg in m.segments)
    assert plan.path_length == pytest.approx(path) and plan.F == pytest.approx(plan.T + path)


def test_same_seed_same_plan(scene, workspace, plan) -> None:
    # OMPL is re-seeded before every run and its runs have work budgets, not wall-time ones.
    again = plan_problem(workspace, _config(scene), "viapoints", seed=0)
    assert again.F == plan.F
    np.testing.assert_array_equal(again.via_points, plan.via_points)


def test_ompl_reseeding_repeats_a_run() -> None:
    from ompl import base as ob
    from ompl import geometric as og

    from taccs.planning.viapoints import seed_ompl

    def run(seed: int) -> np.ndarray:
        seed_ompl(seed)
        space = ob.RealVectorStateSpace(2)
        space.setBounds(-1.0, 1.0)
        si = ob.SpaceInformation(space)
        si.setStateValidityChecker(lambda s: s[0] ** 2 + s[1] ** 2 > 0.25)
        si.setup()
        start, goal = si.allocState(), si.allocState()
        start[0], start[1], goal[0], goal[1] = -0.9, 0.0, 0.9, 0.01
        pdef = ob.ProblemDefinition(si)
        pdef.setStartAndGoalStates(start, goal)
        planner = og.RRTConnect(si)
        planner.setRange(0.1)
        planner.setProblemDefinition(pdef)
        planner.setup()
        planner.solve(5.0)
        return np.array([[s[0], s[1]] for s in pdef.getSolutionPath().getStates()])

    a, b, c = run(5), run(5), run(6)
    np.testing.assert_array_equal(a, b)
    assert a.shape != c.shape or not np.array_equal(a, c)


def test_viapoint_plan_json_round_trip(plan, tmp_path) -> None:
    out = plan.to_json(tmp_path / "vp.json")
    doc = json.loads(out.read_text())
    assert doc["format"] == FORMAT_MOTION and len(doc["via_points"]) == len(plan.motion.segments) - 1
    back = load_plan(out)
    assert back.verification.verified, back.verification.reason
    t = np.linspace(0.0, plan.T, 77)
    np.testing.assert_allclose(back.sample(t), plan.sample(t), atol=1e-12)
    # A hand-edited motion that no longer ends at q_target is refused by the limits check.
    doc["motion"]["segments"] = doc["motion"]["segments"][:-1]
    (tmp_path / "cut.json").write_text(json.dumps(doc))
    with pytest.raises(taccs.PlanFileError) as err:
        load_plan(tmp_path / "cut.json")
    assert err.value.check == "limits"


def test_replay_draws_the_via_points(plan, scene, tmp_path) -> None:
    import base64
    import re

    import umsgpack

    from taccs.viz.playback import replay

    html = replay(plan.to_dict(), html=tmp_path / "vp.html", case=scene, fps=5.0)
    text = (tmp_path / "vp.html").read_text()
    blobs = re.findall(r'_taccsB64\("([A-Za-z0-9+/=]+)"\)', text)
    paths = {umsgpack.unpackb(base64.b64decode(b)).get("path", "") for b in blobs}
    markers = {p for p in paths if "/via_points/" in p and p.endswith("frame3")}
    assert str(html).endswith("vp.html") and len(markers) == plan.via_points.shape[0]
    assert any(p.endswith("via_points/tool_path") for p in paths)


def test_cli_summary_counts_the_via_points(plan) -> None:
    from taccs.cli import format_summary

    text = format_summary(plan)
    n = plan.via_points.shape[0]
    assert f"via-points {n} (arm 1 " in text and "hand-over 1" in text and f"F {plan.F:.3f}" in text


def test_straight_plans_keep_format_1(plan) -> None:
    straight = dataclasses.replace(plan, timed_motion=None)
    assert straight.to_dict()["format"] == FORMAT and "motion" not in straight.to_dict()


def test_settings_read_old_plans_and_refuse_unknown_values() -> None:
    assert ViaPointSettings(straight=False).straight == "never"
    assert ViaPointSettings(straight=True).straight == "always"
    with pytest.raises(ValueError, match="straight must be one of"):
        ViaPointSettings(straight="sometimes")


# ----------------------------------------------------------------------------------------- failures
def test_failure_no_target_clear(scene, workspace) -> None:
    ws = dataclasses.replace(workspace, problem=scene.problem.replace(clearance_threshold=0.8))
    with pytest.raises(PlanningError, match="no target is reachable and clear") as err:
        plan_viapoints(ws, _config(scene, target_samples=256), np.random.default_rng(0))
    assert err.value.constraint == "target_clearance"


def test_failure_no_path_within_budget(scene, workspace) -> None:
    cfg = _config(scene, run_checks=1, runs=1, target_samples=256)
    with pytest.raises(PlanningError, match=r"no collision-free path .* time budget \(up to 1 RRT") as err:
        plan_viapoints(workspace, cfg, np.random.default_rng(0))
    assert err.value.constraint == "no_path"


def test_objective_is_eq8_like_every_method(plan, tmp_path) -> None:
    # Plan.objective is Eq. 8's w1 T + w2 w' Path for every method (F = T + Path is Plan.F), so a via-point
    # plan's objective compares with a straight plan's.
    from taccs.cli import format_summary
    from taccs.planning.viapoints.timing import eq8_value
    from taccs.settings import ObjectiveSettings

    w = plan.settings["planner"]["objective"]
    assert w["energy"] == "path"
    expected = w["w1"] * plan.T + w["w2"] * w["w_prime"] * plan.path_length
    assert plan.objective == pytest.approx(expected, rel=1e-12)
    assert plan.objective != pytest.approx(plan.F)  # it was F before
    back = load_plan(plan.to_json(tmp_path / "vp.json"))
    assert back.objective == plan.objective and f"objective {plan.objective:.6f}" in format_summary(back)
    other = ObjectiveSettings(w1=0.3, w2=0.7, w_prime=2.0)
    assert eq8_value(plan.motion, other) == pytest.approx(0.3 * plan.T + 1.4 * plan.path_length, rel=1e-12)


# ------------------------------------------------------------------------- straight or via-points (policy)
@pytest.fixture(scope="module")
def case1():
    return taccs.load_case("case1")


@pytest.fixture(scope="module")
def case1_ws(case1) -> Workspace:
    return Workspace.build(
        case1.problem, case1.robot, clearance=case1.clearance_model, reference=case1.reference_model
    )


def _vp(plan: Plan) -> dict[str, float]:
    return plan.objectives["viapoints"]


def test_auto_returns_the_straight_plan_where_the_clearance_costs_nothing(case1, case1_ws) -> None:
    # Case 1's kinematic optimum is clear: the straight motion is returned at once, no via-point search,
    # the default method's target and its F (quintic) reported beside the rest-to-rest F.
    plan = plan_problem(case1_ws, _config(case1), "viapoints", seed=0)
    direct = plan_problem(case1_ws, case1.planner_config, "direct", seed=0)
    vp = _vp(plan)
    assert vp["searched"] == 0.0 and vp["clearance_cost"] <= ViaPointSettings().via_above
    assert plan.via_points.shape[0] == 1  # the hand-over only: two straight segments
    assert vp["straight_F"] == pytest.approx(direct.F, rel=1e-9)
    assert plan.F == vp["straight_timed_F"] == vp["F"] and plan.F <= direct.F
    assert plan.path_length == pytest.approx(direct.path_length, rel=1e-9)
    from taccs.cli import format_summary

    assert "via-points not searched" in format_summary(plan)


def test_auto_searches_via_points_and_returns_the_better_when_straight_is_poor(
    case1, case1_ws, monkeypatch
) -> None:
    # A default method that found only a poor straight motion (a target whose straight motion is free but
    # about 60 % above the optimum, clearance cost 60 %): "auto" searches the via-points and returns the
    # better motion, with the straight F beside it.
    from taccs.planning.branches import N_ARM_BRANCHES, branch_table, combo_values, sample_poses
    from taccs.planning.certification import certify_motion
    from taccs.planning.sampled_clearance import sampled_clear
    from taccs.planning.viapoints import planner
    from taccs.planning.viapoints.timing import objective_f, path_f, phase_vertices, timed_motion

    cfg, p = _config(case1), case1.problem
    poses = sample_poses(p.bounds, 64, np.random.default_rng(5))
    table = branch_table(case1_ws, poses)
    rows, cols = np.nonzero(np.isfinite(combo_values(case1_ws, table, cfg.objective).reshape(64, -1)))
    q = table.targets(rows, cols // N_ARM_BRANCHES, cols % N_ARM_BRANCHES)
    q = q[sampled_clear(case1_ws, q, 17)]
    f = np.array([path_f(phase_vertices(p.q_start, qt), p.v_max, p.a_max) for qt in q])
    worst = q[np.argmin(np.abs(f - 15.0))]
    motion = timed_motion(case1_ws, phase_vertices(p.q_start, worst))
    cert = certify_motion(case1_ws, motion, cfg.certification)
    assert cert.ok and objective_f(motion) > 14.0
    poor = planner.Straight(motion, cert, objective_f(motion) + 1.0, 0.6)
    monkeypatch.setattr(planner, "_straight", lambda *args: poor)
    plan = plan_problem(case1_ws, cfg, "viapoints", seed=0)
    vp = _vp(plan)
    assert vp["searched"] == 1.0 and vp["straight_timed_F"] == objective_f(motion)
    assert plan.F == vp["via_F"] < objective_f(motion) - 0.5
    assert not np.allclose(plan.q_target, worst)
    # With the cost below via_above the same poor straight motion is returned at once.
    lenient = _config(case1, via_above=0.7)
    assert _vp(plan_problem(case1_ws, lenient, "viapoints", seed=0))["searched"] == 0.0
    # After the search the straight motion is tightened only where it is the best candidate or within 1 % of
    # it: not here (the via-point motion is 0.5 below it); with no via-point motion found, it is.
    tightened = []
    monkeypatch.setattr(planner, "_tightened", lambda ws, config, st: tightened.append(st) or st)
    plan_problem(case1_ws, cfg, "viapoints", seed=0)
    assert tightened == []
    monkeypatch.setattr(planner, "_search_targets", lambda *args: [])
    plan = plan_problem(case1_ws, cfg, "viapoints", seed=0)
    assert tightened == [poor] and np.allclose(plan.q_target, worst)


def test_auto_searches_where_the_clearance_is_costly_and_returns_the_best() -> None:
    # The canopy scene (a tight default-method budget, so the test is fast): straight motions exist but
    # their clearance costs > 5 %, so the via-points are searched; the better of both is returned.
    canopy = taccs.load_case(CONFIGS_DIR / "scenes" / "viapoint_canopy.yaml")
    ws = Workspace.build(
        canopy.problem, canopy.robot, clearance=canopy.clearance_model, reference=canopy.reference_model
    )
    cfg = _config(canopy)
    cfg = cfg.replace(
        search=dataclasses.replace(cfg.search, max_constrained=1, hops=0, pushes=0, constrained_per_basin=1)
    )
    plan = plan_problem(ws, cfg, "viapoints", seed=1)
    vp = _vp(plan)
    assert vp["clearance_cost"] > cfg.viapoints.via_above and vp["searched"] == 1.0
    assert plan.F == pytest.approx(min(vp["straight_timed_F"], vp.get("via_F", np.inf)), rel=1e-12)


def test_never_and_always(case1, case1_ws) -> None:
    # "never": no straight competitor (an arm whose screened straight edge is free still moves straight);
    # "always": the via-points are searched even though the clearance costs nothing, the best returned.
    never = plan_problem(case1_ws, _config(case1, straight="never"), "viapoints", seed=0)
    assert _vp(never)["searched"] == 1.0 and "straight_F" not in _vp(never)
    always = plan_problem(case1_ws, _config(case1, straight="always"), "viapoints", seed=0)
    vp = _vp(always)
    assert vp["searched"] == 1.0 and vp["clearance_cost"] == 0.0
    assert always.F <= vp["straight_timed_F"] and always.F <= never.F + 1e-9


@pytest.mark.parametrize("bad", [-0.01, float("nan"), float("inf"), "5%", True, None])
def test_via_above_refuses_bad_values(bad) -> None:
    with pytest.raises(ValueError, match=r"ViaPointSettings\.via_above must be a finite number >= 0"):
        ViaPointSettings(via_above=bad)
    from taccs.settings import PlannerConfig

    with pytest.raises(ValueError, match=r"ViaPointSettings\.via_above"):
        PlannerConfig.from_dict({"viapoints": {"via_above": bad}})


def test_straight_budget_is_one_screen_round_and_straight_hops(case1, case1_ws, monkeypatch) -> None:
    # The straight motion is planned by the default method with the search's settings but one screen round,
    # no rescreen or pair sweep, no diagnosis of a failed screen, no tightening (done only once it is
    # returned: _tightened), and ViaPointSettings.straight_hops perturbation restarts (hops cost 6-13 s per
    # deck seed for < 0.05 % of F).
    from taccs.planning import direct
    from taccs.planning.viapoints import planner

    seen = []

    def fake(ws, config, rng):
        seen.append(config.search)
        raise PlanningError("none", constraint="clearance")

    monkeypatch.setattr(direct, "plan_direct", fake)
    for hops in (0, 3):
        cfg = _config(case1, straight_hops=hops)
        assert planner._straight(case1_ws, cfg, np.random.default_rng(0)) is None
    search = case1.planner_config.search
    assert [s.hops for s in seen] == [0, 3]
    assert all(s.max_samples == s.samples == search.samples for s in seen)
    # Nothing else of the search's settings is changed.
    assert all(s.rescreen_samples == 0 and s.sweep_starts == 0 and s.diagnose is False for s in seen)
    assert all(s.tighten == 0.0 for s in seen)
    restored = [
        dataclasses.replace(
            s,
            hops=search.hops,
            max_samples=search.max_samples,
            rescreen_samples=search.rescreen_samples,
            sweep_starts=search.sweep_starts,
            tighten=search.tighten,
            diagnose=search.diagnose,
        )
        for s in seen
    ]
    assert restored == [search, search]


def test_returned_straight_motion_is_tightened(case1, case1_ws, monkeypatch) -> None:
    # The straight attempt is not tightened, the straight motion that is returned is: _tightened is called
    # on it with the planner's own config (tighten > 0), and what it returns is the plan's motion.
    from taccs.planning.viapoints import planner

    calls = []
    real = planner._tightened

    def spy(ws, config, straight):
        calls.append(config.search.tighten)
        out = real(ws, config, straight)
        calls.append(out)
        return out

    monkeypatch.setattr(planner, "_tightened", spy)
    cfg = _config(case1)
    plan = plan_problem(case1_ws, cfg, "viapoints", seed=0)
    assert calls[0] == cfg.search.tighten > 0.0
    assert np.allclose(plan.q_target, calls[1].motion.q_end)
    assert _vp(plan)["straight_timed_F"] == pytest.approx(objective_f(calls[1].motion), rel=1e-12)


@pytest.mark.parametrize("bad", [-1, 1.5, float("nan")])
def test_straight_hops_refuses_bad_values(bad) -> None:
    with pytest.raises(ValueError, match=r"ViaPointSettings\.straight_hops must be an integer >= 0"):
        ViaPointSettings(straight_hops=bad)


def test_straight_hops_is_recorded_in_the_plan_settings() -> None:
    from taccs.settings import PlannerConfig

    cfg = PlannerConfig(viapoints=ViaPointSettings(straight_hops=2))
    assert cfg.to_dict()["viapoints"]["straight_hops"] == 2
    assert PlannerConfig.from_dict(json.loads(json.dumps(cfg.to_dict()))).viapoints.straight_hops == 2
    assert PlannerConfig.from_dict({"viapoints": {}}).viapoints.straight_hops == 0
