"""The committed best-known optima (docs/results/best_known.json) re-verified independently of the search.

Nothing here comes from ``scripts/best_known.py``: FK is Pinocchio's on the case's robot model, the times are
the closed forms of the README ("Planning": peak |v| = 15 d / 8T, peak |a| = 10 d / (sqrt(3) T^2)), and the
clearance is the project's Coal reference model at dense samples of both straight motions.

The last tests run the script itself: its ``--candidates`` route on case 1 with tiny budgets, and its error
on a malformed candidate file.
"""

from __future__ import annotations

import importlib.util
import json
import math
import re
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from taccs.case import load_case
from taccs.collision.reference import exact_distance_batch, self_distance_pairs

REPO = Path(__file__).resolve().parents[1]
BEST = REPO / "docs" / "results" / "best_known.json"
#: A taccs plan file for case 1 (``Plan.to_json``; method "single", F 9.759655): the candidate.
CASE1_PLAN = REPO / "docs" / "results" / "best_known_case1.plan.json"
SCENES = sorted((REPO / "configs" / "scenes").glob("scene*.yaml"))  # the reference scenes (not viapoint_*)
#: The largest joint step between two checked samples of a motion [rad] (0.5 deg).
STEP = math.radians(0.5)


@pytest.fixture(scope="module")
def best() -> dict:
    return json.loads(BEST.read_text())["cases"]


def _min_time(d: np.ndarray, v: np.ndarray, a: np.ndarray) -> float:
    d = np.abs(d)
    return float(np.max(np.maximum(15.0 * d / (8.0 * v), np.sqrt(10.0 * d / (math.sqrt(3.0) * a)))))


def _frames(case, q: np.ndarray) -> tuple[pin.SE3, pin.SE3]:
    model = case.robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, case.robot.to_pinocchio_q(q))
    base = data.oMf[model.getFrameId("base")]
    return (
        base.inverse() * data.oMf[model.getFrameId("arm1_ee")],
        base.inverse() * data.oMf[model.getFrameId("arm2_ee")],
    )


def _motion(q_start: np.ndarray, q_T: np.ndarray) -> np.ndarray:
    """Samples of arm 1's straight motion (arm 2 at its start), then arm 2's (arm 1 at its target)."""
    out = []
    for arm in (slice(0, 6), slice(6, 12)):
        base = q_start.copy() if arm.start == 0 else np.r_[q_T[:6], q_start[6:]]
        d = q_T[arm] - q_start[arm]
        n = max(1, math.ceil(np.abs(d).max() / STEP))
        s = np.linspace(0.0, 1.0, n + 1)[:, None]
        block = np.repeat(base[None], n + 1, axis=0)
        block[:, arm] = q_start[arm] + s * d
        out.append(block)
    return np.concatenate(out)


@pytest.mark.parametrize("name", ["case1", "case2"])
def test_best_known_F_reverified(best: dict, name: str) -> None:
    case = load_case(REPO / "configs" / f"{name}.yaml")
    entry = best[name]["objectives"]["F"]
    q = np.array(entry["q_T"])
    assert q.shape == (12,)
    # frame 3 at the target, frame 2 in the box
    T2, T3 = _frames(case, q)
    err = pin.SE3(case.target).inverse() * T3
    assert np.linalg.norm(err.translation) < 1e-9
    assert np.linalg.norm(pin.log3(err.rotation)) < 1e-9
    assert np.all(T2.translation >= case.bounds[:3, 0]) and np.all(T2.translation <= case.bounds[:3, 1])
    assert np.all(q >= case.joint_lower) and np.all(q <= case.joint_upper)
    # F from the closed forms
    d = q - case.q_start
    t1 = _min_time(d[:6], case.v_max[:6], case.a_max[:6])
    t2 = _min_time(d[6:], case.v_max[6:], case.a_max[6:])
    assert t1 + t2 <= case.T_max
    F = t1 + t2 + float(np.abs(d).sum())
    assert F == pytest.approx(entry["F"], abs=1e-9)
    assert F == pytest.approx(best[name]["F"], abs=1e-9)
    assert entry["T_A1"] == pytest.approx(t1, abs=1e-9) and entry["T_A2"] == pytest.approx(t2, abs=1e-9)
    # the targets issue 9 names
    assert F <= {"case1": 9.662, "case2": 9.945}[name] + 5e-4
    # exact clearance and no self-contact along both motions
    qs = _motion(case.q_start, q)
    clear = exact_distance_batch(case, qs).distance
    assert clear.min() >= case.clearance_threshold
    assert clear.min() * 1e3 == pytest.approx(entry["min_clearance_project_model_mm"], abs=0.01)
    self_d, _pairs = self_distance_pairs(case, qs)
    assert self_d.min() > 0.0


@pytest.mark.parametrize("name", ["case1", "case2"])
def test_best_known_fb1_entries_consistent(best: dict, name: str) -> None:
    case = load_case(REPO / "configs" / f"{name}.yaml")
    for objective in ("fb1_target", "fb1_motion"):
        entry = best[name]["objectives"][objective]
        q = np.array(entry["q_T"])
        assert entry["value"] == pytest.approx(float(np.linalg.norm(q)), abs=1e-9)
        _T2, T3 = _frames(case, q)
        err = pin.SE3(case.target).inverse() * T3
        assert np.linalg.norm(err.translation) < 1e-9
        assert exact_distance_batch(case, q[None]).distance[0] >= case.clearance_threshold
    # (a) relaxes (b): its optimum can only be lower
    objs = best[name]["objectives"]
    assert objs["fb1_target"]["value"] <= objs["fb1_motion"]["value"] + 1e-6


@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_scene_loads_with_a_verified_best_known(best: dict, path: Path) -> None:
    case = load_case(path)
    assert case.name == path.stem
    assert len(case.obstacles) > 8  # case 1's eight and at least one more
    entry = best[case.name]["objectives"]["F"]
    assert entry["verified"] and entry["min_clearance_mm"] >= case.clearance_threshold * 1e3


def test_at_least_three_scenes() -> None:
    assert len(SCENES) >= 3


# ------------------------------------------------------------------------------------- the candidate route
@pytest.fixture(scope="module")
def best_known_script():
    spec = importlib.util.spec_from_file_location("best_known_script", REPO / "scripts" / "best_known.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    yield module
    sys.modules.pop(spec.name, None)


#: Tiny budgets: no sampled starts are solved (time budget 0), no DE, no hops.
TINY = [
    "--cases", str(REPO / "configs" / "case1.yaml"), "--objectives", "F", "--samples", "20",
    "--screen-budget", "1", "--starts", "1", "--de-iter", "0", "--hops", "0", "--time-budget", "0",
    "--maxiter", "30", "--solve-cap", "3",
]  # fmt: skip


def test_candidate_route_verifies_and_reports_a_plan(best_known_script, tmp_path: Path) -> None:
    out = tmp_path / "bk.json"
    assert best_known_script.main([*TINY, "--candidates", str(CASE1_PLAN), "--out", str(out)]) == 0
    plan = json.loads(CASE1_PLAN.read_text())
    entry = json.loads(out.read_text())["cases"]["case1"]["objectives"]["F"]
    (report,) = entry["candidates"]
    assert report["file"] == "docs/results/best_known_case1.plan.json"
    assert report["method"] == plan["method"] and report["q_start_matches"]
    # the script's own numbers for the plan's q_target: verified, and F as the planner claims it
    assert report["verified"] and report["failed_checks"] == []
    assert report["F"] == pytest.approx(plan["F"], abs=1e-9) and report["F_claimed"] == plan["F"]
    assert report["min_clearance_mm"] >= 50.0 and report["min_clearance_project_model_mm"] >= 50.0
    assert report["fk_residual"]["position_m"] < 1e-9
    # the only route that ran: the best is the candidate (as given or polished), re-verified
    assert entry["route"] == "candidate"
    assert entry["candidate_file"] == "docs/results/best_known_case1.plan.json"
    assert entry["verified"] and entry["value"] <= report["F"] + 1e-12
    assert report["polished_value"] is None or entry["value"] <= report["polished_value"] + 1e-12
    assert entry["search"]["candidates"] == ["docs/results/best_known_case1.plan.json"]


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda d: d.pop("q_target"), "field q_target: missing"),
        (lambda d: d.update(q_target=d["q_target"][:11]), "field q_target: must be 12 finite numbers"),
        (lambda d: d.update(q_target=[*d["q_target"][:11], "x"]), "field q_target: must be 12 finite"),
        (lambda d: d.update(format="taccs.best_known/2"), "field format: expected one of taccs.plan/1"),
        (lambda d: d.update(case={"path": "x.yaml"}), "field case.name: must name the plan's case"),
        (lambda d: d["case"].update(name="case9"), "field case.name: 'case9' is none of the --cases"),
    ],
)
def test_malformed_candidate_names_file_and_field(
    best_known_script, tmp_path: Path, capsys, edit, field: str
) -> None:
    doc = json.loads(CASE1_PLAN.read_text())
    edit(doc)
    bad = tmp_path / "bad.plan.json"
    bad.write_text(json.dumps(doc))
    with pytest.raises(SystemExit) as exc:
        best_known_script.main([*TINY, "--candidates", str(bad), "--out", str(tmp_path / "bk.json")])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert f"candidate {bad}: {field}" in err
    assert not (tmp_path / "bk.json").exists()  # nothing searched, nothing written


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (None, "cannot read the plan file"),
        ("{", "not valid JSON (line 1"),
        ("[1, 2]", "expected a JSON object"),
    ],
)
def test_unreadable_candidate_file(best_known_script, tmp_path: Path, text: str | None, message: str) -> None:
    path = tmp_path / "candidate.json"
    if text is not None:
        path.write_text(text)
    expected = "candidate .*candidate.json: " + re.escape(message)
    with pytest.raises(best_known_script.CandidateFileError, match=expected):
        best_known_script.load_candidate(path)
