"""Hostile input (issue 10): every class of bad input is refused by name, faults leave no wrong file behind.

The corpus is tests/data/hostile (README there). One test per class of the issue: inputs once silently
accepted, inputs that printed a traceback, inputs that exhausted memory or time, unclear messages, impossible
tasks found late, the installed package, and references outside the repository.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

import taccs
from taccs.campaign.spec import CampaignSpecError, load_spec
from taccs.case import INPUT_LIMITS, load_case
from taccs.cli import EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_OK, EXIT_PLANNING_FAILED, main
from taccs.errors import CaseFileError, PlanFileError, PlanningError, TaccsError
from taccs.planning import prechecks

ROOT = Path(__file__).resolve().parents[1]
HOSTILE = ROOT / "tests" / "data" / "hostile"
CASE1 = ROOT / "configs" / "case1.yaml"


@pytest.fixture(scope="module")
def case1():
    return load_case(CASE1)


def _case_error(name: str) -> CaseFileError:
    with pytest.raises(CaseFileError) as info:
        load_case(HOSTILE / name, load_robot=False)
    message = str(info.value)
    assert "\n" not in message and str(HOSTILE / name) in message  # one line naming the file
    return info.value


# ----------------------------------------------------------------------------- once silently accepted
def test_duplicate_key_is_refused_naming_key_and_lines() -> None:
    err = _case_error("duplicate_key.yaml")
    assert err.field == "clearance_threshold"
    assert "given twice" in str(err) and "lines 121 and 122" in str(err)


def test_both_objective_weights_zero_are_refused() -> None:
    err = _case_error("zero_weights.yaml")
    assert err.field == "objective.w1" and "0 for every motion" in str(err)


def test_nan_and_inf_are_refused_in_files_and_at_the_entries(case1) -> None:
    assert _case_error("nan_value.yaml").field == "start.q[0]"
    assert _case_error("inf_value.yaml").field == "distance.slice_spacing"
    q = np.zeros(12)
    q[4] = np.nan
    with pytest.raises(ValueError, match="finite"):
        case1.robot.fk(q)
    with pytest.raises(ValueError, match="finite"):
        case1.robot.arm2.fk(q[6:] + np.inf)
    with pytest.raises(ValueError, match="finite"):
        taccs.exact_distance(case1, q)


def test_a_bad_exact_distance_call_leaves_later_results_unchanged(case1) -> None:
    q0 = np.zeros(12)
    q1 = np.radians([10, 30, -40, 0, 60, 0, 0, 20, 0, 0, 0, 0])
    before = [taccs.exact_distance(case1, q).distance for q in (q0, q1)]
    bad = q1.copy()
    bad[2] = np.nan
    for _ in range(2):
        with pytest.raises(ValueError):
            taccs.exact_distance(case1, bad)
        with pytest.raises(ValueError):
            taccs.exact_distance_batch(case1, np.vstack([q0, bad]))
    after = [taccs.exact_distance(case1, q).distance for q in (q0, q1)]
    # Coal warm-starts GJK from the previous query of each pair, so results move within its tolerance
    # (~1e-6 m) with the call history; a poisoned model returned 0 for every later call.
    assert min(after) > 0.1
    np.testing.assert_allclose(after, before, rtol=0, atol=1e-5)


def test_tampered_plans_are_refused_by_load_plan_and_replay(case1, capsys) -> None:
    with pytest.raises(PlanFileError) as info:
        taccs.load_plan(HOSTILE / "plan_nan_angle.json", case=case1)
    assert info.value.check == "finite" and "q_target" in str(info.value)
    # another IK branch of the same target pose, consistent times and limits, through O1
    with pytest.raises(PlanFileError) as info:
        taccs.load_plan(HOSTILE / "plan_colliding_target.json", case=case1)
    assert info.value.check == "clearance" and "below the threshold 50.0 mm" in str(info.value)
    with pytest.raises(PlanFileError) as info:
        taccs.load_plan(HOSTILE / "plan_target_missed.json", case=case1)
    assert info.value.check == "target"
    code = main(
        ["replay", str(HOSTILE / "plan_colliding_target.json"), "--case", str(CASE1), "--html", "x.html"]
    )
    err = capsys.readouterr().err
    assert code == EXIT_BAD_INPUT and "check: clearance" in err and len(err.strip().splitlines()) == 1
    assert not Path("x.html").exists()


def test_a_genuine_plan_is_verified(case1) -> None:
    plan = taccs.load_plan(HOSTILE / "plan_valid.json", case=case1)
    assert plan.verification.verified
    assert {"limits", "target", "case", "clearance"} <= set(plan.verification.checks)
    assert plan.verification.min_exact >= plan.min_clearance
    unverified = taccs.load_plan(HOSTILE / "plan_valid.json", verify=False)
    assert not unverified.verification.verified and "verify=False" in unverified.verification.reason


# ------------------------------------------------------------------------------- once a traceback
@pytest.mark.parametrize(
    ("name", "field"),
    [
        ("unit_as_list.yaml", "units.length"),
        ("deep_nesting.yaml", None),
        ("huge_integer.yaml", "limits.T_max"),
        ("date_as_name.yaml", "name"),
        ("list_as_obstacle_kind.yaml", "kind"),
        ("not_a_mapping.yaml", None),
        ("empty.yaml", None),
    ],
)
def test_malformed_case_files_give_one_line_errors(name: str, field: str | None) -> None:
    assert _case_error(name).field == field


@pytest.mark.parametrize(
    ("name", "check", "fragment"),
    [
        ("plan_case_path_wrong_type.json", "format", "case.path"),
        ("plan_robot_hash_wrong_type.json", "format", "robot.sha256"),
        ("plan_deep.json", "file", "nested too deeply"),
        ("plan_duplicate_key.json", "file", "given twice"),
        ("plan_truncated.json", "file", "not valid JSON"),
        ("plan_binary.json", "file", "not a text file"),
    ],
)
def test_malformed_plan_files_name_the_check(name: str, check: str, fragment: str) -> None:
    with pytest.raises(PlanFileError) as info:
        taccs.load_plan(HOSTILE / name)
    assert info.value.check == check and fragment in str(info.value) and name in str(info.value)


@pytest.mark.parametrize(
    ("name", "field"),
    [
        ("spec_duplicate_key.yaml", "methods"),
        ("spec_unit_as_list.yaml", "units.length"),
        ("spec_deep_nesting.yaml", None),
        ("spec_huge_count.yaml", "seeds.count"),
        ("spec_case_as_mapping.yaml", "cases[0]"),
        ("spec_method_as_list.yaml", "methods[0]"),
        ("spec_tiny_epsilon.yaml", "distance.epsilon"),
        ("spec_binary.yaml", None),
    ],
)
def test_malformed_campaign_specs_give_one_line_errors(name: str, field: str | None) -> None:
    with pytest.raises(CampaignSpecError) as info:
        load_spec(HOSTILE / name)
    assert info.value.field == field and "\n" not in str(info.value) and name in str(info.value)


def test_ctrl_c_prints_interrupted_and_leaves_no_file(tmp_path: Path) -> None:
    import os
    import pty
    import select

    out = tmp_path / "plan.json"
    # stderr on a pseudo-terminal: the progress display writes as the search runs (to a pipe it writes only
    # once the plan is done, and the signal would land after the search).
    try:
        master, slave = pty.openpty()
    except OSError as exc:  # no /dev/ptmx in this sandbox
        pytest.skip(f"no pseudo-terminal: {exc}")
    proc = subprocess.Popen(
        # A plan of many seconds (case 1 and scene A may finish before the signal arrives).
        [sys.executable, "-m", "taccs.cli", "plan", "sceneC_under_shelf", "--method", "bilayer"]
        + ["--json", str(out)],
        stdout=subprocess.PIPE,
        stderr=slave,
        text=True,
        cwd=tmp_path,
        # A test run in the background inherits SIGINT ignored, and Python then keeps ignoring it.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    os.close(slave)
    seen = b""
    try:
        # wait until the search runs (the progress display starts), then interrupt it
        while b"layer" not in seen and b"single" not in seen:
            ready, _, _ = select.select([master], [], [], 120)
            assert ready, f"no progress within 120 s: {seen!r}"
            seen += os.read(master, 4096)
        assert proc.poll() is None, "the plan ended before the interrupt"
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=60)
        while select.select([master], [], [], 0.5)[0]:
            try:
                chunk = os.read(master, 4096)
            except OSError:  # the child's side is closed
                break
            if not chunk:
                break
            seen += chunk
    finally:
        os.close(master)
        if proc.poll() is None:
            proc.kill()
    err = seen.decode(errors="replace").replace("\r", "\n")
    assert proc.returncode == EXIT_INTERRUPTED
    assert err.strip().splitlines()[-1].strip() == "interrupted" and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------------- once out of memory or time
@pytest.mark.parametrize(
    ("name", "field", "bound"),
    [
        ("tiny_epsilon.yaml", "distance.epsilon", "[0.1, 500] mm"),
        ("tiny_slice_spacing.yaml", "distance.slice_spacing", "[1, 10000] mm"),
        ("huge_particles.yaml", "pso.layer1.n_particles", "[1, 10000]"),
    ],
)
def test_costly_settings_are_bounded_with_the_reason(name: str, field: str, bound: str) -> None:
    err = _case_error(name)
    assert err.field == field and bound in str(err) and "bounded because" in str(err)


def test_bounds_hold_for_settings_changed_in_code(case1) -> None:
    with pytest.raises(CaseFileError, match=r"field epsilon: must lie in \[0\.0001, 0\.5\] m"):
        case1.with_settings(epsilon=1e-12)
    with pytest.raises(CaseFileError, match="max_iter"):
        case1.with_pso("layer1", max_iter=10**9)
    with pytest.raises(CaseFileError, match="objective would be 0"):
        case1.with_objective(w1=0.0, w2=0.0)


def test_a_replay_of_a_huge_duration_is_refused() -> None:
    with pytest.raises(PlanFileError) as info:
        taccs.load_plan(HOSTILE / "plan_huge_duration.json")
    assert info.value.check == "limits" and "exceeds T_max" in str(info.value)


def test_ten_thousand_small_obstacles_load(tmp_path: Path) -> None:
    raw = yaml.safe_load(CASE1.read_text())
    boxes = []
    for i in range(10_000):
        x, y = 5000 + (i % 100) * 60, -3000 + (i // 100) * 60
        loop = [(x, y), (x + 20, y), (x + 20, y + 20), (x, y + 20)]
        boxes.append(
            {
                "name": f"B{i}",
                "kind": "box",
                "vertices": [[a, b, 2000] for a, b in loop] + [[a, b, 2020] for a, b in loop],
            }
        )
    raw["obstacles"] += boxes
    path = tmp_path / "many.yaml"
    path.write_text(yaml.safe_dump(raw, default_flow_style=None))
    case = load_case(path, load_robot=False)
    assert len(case.obstacles) == 10_008
    # the batched check gives the same polytope as the one-by-one check
    one = taccs.BoxObstacle("B0", np.asarray(case.obstacles[8].vertices))
    np.testing.assert_allclose(case.obstacles[8].normals, one.normals, atol=1e-15)
    np.testing.assert_allclose(case.obstacles[8].offsets, one.offsets, atol=1e-12)
    assert INPUT_LIMITS["n_obstacles"].upper >= 10_000


# -------------------------------------------------------------------------------------- once unclear
def test_binary_files_name_the_file() -> None:
    err = _case_error("binary.yaml")
    assert "not a text file" in str(err)


def test_json_over_an_existing_file_is_replaced_atomically(tmp_path: Path, capsys) -> None:
    out = tmp_path / "plan.json"
    out.write_text("old")
    assert main(["plan", "case1", "--quiet", "--json", str(out)]) == EXIT_OK
    assert json.loads(out.read_text())["format"] == "taccs.plan/1"
    assert [p.name for p in tmp_path.iterdir()] == ["plan.json"]


def test_a_failed_write_names_the_path_and_keeps_the_old_file(tmp_path: Path, capsys, monkeypatch) -> None:
    import os

    out = tmp_path / "plan.json"
    out.write_text("old")

    def full_disk(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", full_disk)
    code = main(["plan", "case1", "--quiet", "--json", str(out)])
    err = capsys.readouterr().err
    assert code == EXIT_BAD_INPUT and f"cannot write {out}: No space left on device" in err
    assert out.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["plan.json"]


def test_show_with_nan_angles_exits_2() -> None:
    with pytest.raises(SystemExit) as info:
        main(["show", "case1", "--q", "nan", *["0"] * 11, "--html", "x.html"])
    assert info.value.code == EXIT_BAD_INPUT


def test_an_unexpected_error_is_one_line_with_a_debug_hint(monkeypatch, capsys) -> None:
    import taccs.case

    def broken(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        raise ZeroDivisionError("boom")

    monkeypatch.setattr(taccs.case, "load_case", broken)
    assert main(["plan", "case1", "--quiet"]) == 1
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "ZeroDivisionError: boom" in err and "--debug" in err
    with pytest.raises(ZeroDivisionError):
        main(["--debug", "plan", "case1", "--quiet"])


# ------------------------------------------------------------------------ impossible tasks, at once
def _refused(problem, robot) -> PlanningError:  # noqa: ANN001
    t0 = time.perf_counter()
    with pytest.raises(PlanningError) as info:
        prechecks.run_prechecks(problem, robot)
    assert time.perf_counter() - t0 < 5.0  # a generous sanity bound; speed is in the bench scripts
    return info.value


def test_a_target_out_of_reach_is_refused_with_the_distances(case1) -> None:
    target = case1.target.copy()
    target[:3, 3] = [9.0, 0.0, 1.0]
    err = _refused(case1.with_settings(target=target), case1.robot)
    assert err.constraint == "reach" and "9000.0 mm" in str(err) and "5670.5 mm" in str(err)


def test_a_target_inside_an_obstacle_names_it_and_the_depth(case1) -> None:
    target = case1.target.copy()
    target[2, 3] = 0.80  # 50 mm below O5's top face
    err = _refused(case1.with_settings(target=target), case1.robot)
    assert err.constraint == "target_clearance" and "inside obstacle O5" in str(err)
    assert "penetration depth 50.0 mm" in str(err)


def test_a_start_in_collision_or_out_of_range_is_refused(case1) -> None:
    from taccs.obstacles import BoxObstacle

    around_r5 = BoxObstacle.axis_aligned("X", (-0.3, -1.0, 1.2), (0.3, 1.0, 2.0))
    err = _refused(case1.with_settings(obstacles=(*case1.obstacles, around_r5)), case1.robot)
    assert err.constraint == "start_clearance" and "in collision (R5-X)" in str(err)
    # a problem object (duck-typed, as the planner's problem type) whose start leaves the range
    fields = {
        k: getattr(case1, k)
        for k in (
            "name",
            "target",
            "bounds",
            "joint_lower",
            "joint_upper",
            "v_max",
            "a_max",
            "T_max",
            "clearance_threshold",
            "obstacles",
            "capsule",
        )
    }
    problem = SimpleNamespace(**fields, q_start=np.r_[np.radians(200.0), np.zeros(11)])
    err = _refused(problem, case1.robot)
    assert err.constraint == "start_joint_range" and "200.000 deg" in str(err)


def test_bounds_without_a_reachable_frame2_pose_are_refused(case1) -> None:
    bounds = case1.bounds.copy()
    bounds[0] = [7.0, 8.0]
    err = _refused(case1.with_settings(bounds=bounds), case1.robot)
    assert err.constraint == "frame2_ik" and "arm 1's reach" in str(err)
    # the sampled stage: frame 2 1.45 m from the target (within the sound bound), but its z axis points
    # away from it (beta = -90 deg), which puts arm 2's shoulder beyond arm 2's reach
    bounds = case1.bounds.copy()
    bounds[:3] = [[2.0, 2.001], [0.0, 0.001], [2.0, 2.001]]
    bounds[3:] = np.radians([[0.0, 1.0], [-90.0, -89.0], [0.0, 1.0]])
    with pytest.raises(PlanningError) as info:
        prechecks.check_frame2_ik(case1.with_settings(bounds=bounds), case1.robot)
    assert info.value.constraint == "frame2_ik" and "none of 2048 frame-2 poses sampled" in str(info.value)


def test_a_t_max_below_the_least_time_is_refused_and_the_bound_is_sound(case1) -> None:
    err = _refused(case1.with_settings(T_max=0.5), case1.robot)
    assert err.constraint == "T_max" and "0.931 s" in str(err)
    plan = taccs.load_plan(HOSTILE / "plan_valid.json", case=case1)
    assert prechecks.min_time_bound(case1, case1.robot) <= plan.T  # never above a real motion's T


def test_the_paper_cases_pass_every_precheck(case1) -> None:
    prechecks.run_prechecks(case1)
    prechecks.run_prechecks(load_case("case2"))


def test_the_cli_exits_3_with_the_precheck(tmp_path: Path, capsys) -> None:
    path = tmp_path / "short_t_max.yaml"
    path.write_text(CASE1.read_text().replace("T_max: 20", "T_max: 0.4"))
    assert main(["plan", str(path), "--quiet"]) == EXIT_PLANNING_FAILED
    err = capsys.readouterr().err
    assert "constraint: T_max" in err and len(err.strip().splitlines()) == 1


# ------------------------------------------------------------------------------ a real package
def test_shipped_examples_load_by_name_from_anywhere(tmp_path: Path, monkeypatch) -> None:
    from taccs import data

    monkeypatch.chdir(tmp_path)
    case = load_case("case1")
    assert case.path == data.example_case("case1") and case.robot_path == data.urdf_path()
    assert taccs.load_robot().urdf_path == data.urdf_path()
    assert load_spec("smoke").cases == (data.example_case("case1").resolve(),)
    scenes = {p.stem for p in (data.CONFIGS_DIR / "scenes").glob("*.yaml")}
    assert len(scenes) >= 3 and set(data.example_cases()) == {"case1", "case2"} | scenes
    assert set(data.example_specs()) == {"smoke", "table3"}
    assert load_case("sceneA_blocked_sweep").path == data.CONFIGS_DIR / "scenes" / "sceneA_blocked_sweep.yaml"
    with pytest.raises(CaseFileError, match="shipped examples, loadable by name: case1, case2"):
        load_case("case3")


def test_package_data_is_declared_for_the_wheel() -> None:
    import tomllib

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    patterns = project["tool"]["setuptools"]["package-data"]["taccs.data"]
    from taccs import data

    for pattern, example in zip(
        patterns, ("taccs.urdf", "case1.yaml", "table3.yaml", "viapoint_canopy.yaml"), strict=True
    ):
        assert any(p.name == example for p in data.DATA_DIR.glob(pattern)), pattern
    # the repository paths of a clone still work (links to the package data)
    assert (ROOT / "urdf" / "taccs.urdf").resolve() == data.urdf_path().resolve()
    assert (ROOT / "configs" / "case1.yaml").resolve() == data.example_case("case1").resolve()


# ----------------------------------------------------------------- nothing cited outside the repo
def test_nothing_cites_reading_md_or_a_machine_path() -> None:
    out = subprocess.run(
        ["git", "grep", "-n", "-I", "READ" + "ING", "--", "."],
        cwd=ROOT,
        capture_output=True,
        text=True,  # not itself
    )
    hits = [
        line
        for line in out.stdout.splitlines()
        if not line.startswith(("docs/decisions.md", "tests/test_hardening.py"))
    ]
    assert hits == []
    for path in (ROOT / "configs").rglob("*.yaml"):
        assert "/work/" not in path.read_text(), path


def test_every_error_is_a_taccs_error() -> None:
    for cls in (CaseFileError, PlanFileError, PlanningError, CampaignSpecError):
        assert issubclass(cls, TaccsError)


def test_a_plan_recorded_with_an_earlier_shipped_urdf_finds_the_shipped_robot(tmp_path) -> None:
    # Before 01c6928 the shipped taccs.urdf carried inertial values to the last bit (CPU-dependent); its
    # joints and collision geometry are the current file's, so a plan that records its SHA-256 (and no case to
    # take the robot from) is checked against the shipped URDF. An unknown SHA-256 still finds no robot.
    from types import SimpleNamespace

    from taccs.planning.verify import _SHIPPED_URDF_EARLIER, _robot_for

    gone = str(tmp_path / "gone.urdf")
    robot, why = _robot_for(
        SimpleNamespace(robot_urdf=gone, robot_sha256=next(iter(_SHIPPED_URDF_EARLIER))), None
    )
    assert robot is not None and why == ""
    robot, why = _robot_for(SimpleNamespace(robot_urdf=gone, robot_sha256="0" * 64), None)
    assert robot is None and "SHA-256" in why
