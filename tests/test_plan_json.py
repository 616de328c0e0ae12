"""Plan JSON (format taccs.plan/1): round trip, required keys, hashes and versions."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from taccs.planning.result import FORMAT, Plan, load_plan

REPO = Path(__file__).resolve().parents[1]
CASE1 = REPO / "configs" / "case1.yaml"

#: Keys the viewer depends on.
REQUIRED_KEYS = (
    "format",
    "robot",
    "case",
    "method",
    "seed",
    "q_start",
    "q_target",
    "T_A1",
    "T_A2",
    "min_clearance",
    "min_clearance_pair",
    "settings",
    "versions",
)


@pytest.fixture(scope="module")
def plan() -> Plan:
    import taccs.planning.api as api

    return api.plan(CASE1, method="bilayer", seed=0)


def test_round_trip(plan: Plan, tmp_path: Path) -> None:
    path = plan.to_json(tmp_path / "sub" / "plan.json")
    back = Plan.from_json(path)
    again = load_plan(path)
    for other in (back, again):
        for name in ("q_start", "q_target", "frame2_pose"):
            np.testing.assert_array_equal(getattr(other, name), getattr(plan, name))
        for name in (
            "method",
            "seed",
            "T_A1",
            "T_A2",
            "T",
            "F",
            "objective",
            "min_clearance",
            "branch",
            "min_clearance_pair",
            "min_clearance_exact",
            "history",
            "iterations",
            "settings",
            "versions",
            "objectives",
            "frame2_pose_names",
            "case_sha256",
            "robot_sha256",
            "min_self_distance",
        ):
            assert getattr(other, name) == getattr(plan, name), name
        np.testing.assert_allclose(
            other.sample(np.linspace(0, plan.T, 7)), plan.sample(np.linspace(0, plan.T, 7))
        )


def test_required_keys_and_hashes(plan: Plan, tmp_path: Path) -> None:
    d = json.loads(plan.to_json(tmp_path / "plan.json").read_text())
    for key in REQUIRED_KEYS:
        assert key in d, key
    assert d["format"] == FORMAT
    assert set(d["robot"]) >= {"name", "urdf", "sha256"} and set(d["case"]) >= {"name", "path", "sha256"}
    assert d["case"]["sha256"] == hashlib.sha256(CASE1.read_bytes()).hexdigest()
    assert d["robot"]["sha256"] == hashlib.sha256(Path(d["robot"]["urdf"]).read_bytes()).hexdigest()
    assert set(d["versions"]) >= {"numpy", "pinocchio", "coal", "taccs", "python"}
    assert d["method"] == "bilayer" and d["seed"] == 0
    assert len(d["q_start"]) == 12 and len(d["q_target"]) == 12
    assert d["frame2_pose_names"] == ["dx", "dy", "dz", "alpha", "beta", "gamma"]
    assert d["units"]["min_clearance"] == "m" and d["units"]["T_A1"] == "s"
    assert d["settings"]["case"]["clearance_threshold"] == pytest.approx(0.05)
    assert d["settings"]["planner"]["polish"] is True
    assert set(d["history"]) == {"layer1", "layer2_arm1", "layer2_arm2"}


def test_plan_sample_shapes(plan: Plan) -> None:
    assert plan.sample(0.0).shape == (12,)
    np.testing.assert_allclose(plan.sample(0.0), plan.q_start)
    np.testing.assert_allclose(plan.sample(plan.T), plan.q_target, atol=1e-12)
    assert plan.sample(np.linspace(0.0, plan.T, 5)).shape == (5, 12)


def test_refuses_other_formats(tmp_path: Path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "something/else"}))
    with pytest.raises(ValueError, match="not a taccs plan"):
        load_plan(bad)
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="not valid JSON"):
        load_plan(bad)


def test_missing_key_is_named(plan: Plan, tmp_path: Path) -> None:
    d = plan.to_dict()
    del d["q_target"]
    p = tmp_path / "p.json"
    p.write_text(json.dumps(d))
    with pytest.raises(ValueError, match="q_target"):
        load_plan(p)
