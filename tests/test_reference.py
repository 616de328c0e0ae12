"""Tests of the Coal reference (exact distances, self-distances) and of the certified lower bound against it.

Oracles: closed forms (the robot at home against obstacles placed at a known gap), the URDF read with yourdfpy
(part names), Coal's pairwise ``coal.distance`` called directly on Pinocchio's placements (self-distances),
and Coal itself for the envelope DI on >= 10,000 configurations per case.
"""

from __future__ import annotations

from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from taccs.case import load_case
from taccs.collision.clearance import min_distance_batch
from taccs.collision.reference import (
    ReferenceModel,
    exact_distance,
    exact_distance_batch,
    reference_model,
    self_distance,
    self_distance_pairs,
)
from taccs.collision.scene import Scene
from taccs.kinematics.pose import frame2_pose
from taccs.obstacles import BoxObstacle, CylinderObstacle

ROOT = Path(__file__).resolve().parents[1]
CASES = {name: ROOT / "configs" / f"{name}.yaml" for name in ("case1", "case2")}
#: R22, the tool, ends at 6680.5 mm (docs/decisions.md, Collision geometry); radius 85 mm.
TOOL_TOP, TOOL_RADIUS = 6.6805, 0.085
#: Accuracy of Coal's GJK/EPA distances [m] (observed errors ~1e-6 m on cylinders; margin 10x).
COAL_TOL = 1e-5
#: Configurations per case of the certified-bound test (the brief asks for >= 10,000).
N_CERTIFY = 10_000


@pytest.fixture(scope="module")
def cases():
    return {name: load_case(path) for name, path in CASES.items()}


def test_part_names_follow_the_urdf(cases):
    ref = ReferenceModel.for_problem(cases["case1"].robot, cases["case1"])
    urdf = yourdfpy.URDF.load(
        str(ROOT / "urdf" / "taccs.urdf"), build_collision_scene_graph=False, load_collision_meshes=False
    )
    expected = [col.name for link in urdf.robot.links for col in link.collisions]
    assert sorted(ref.part_names) == sorted(expected)
    for obj, name in zip(ref.geom.geometryObjects, ref.part_names, strict=False):
        link = ref.model.frames[obj.parentFrame].name
        assert name in [c.name for c in urdf.link_map[link].collisions]
    assert ref.obstacle_names[-1] == "capsule"


@pytest.mark.parametrize("gap", [0.02, 0.1])
def test_coal_matches_closed_forms_at_home(cases, gap):
    base = cases["case1"]
    q0 = np.zeros(12)
    box = BoxObstacle.axis_aligned("Otop", (-0.3, -0.3, TOOL_TOP + gap), (0.3, 0.3, TOOL_TOP + 0.4))
    res = exact_distance(base.with_settings(obstacles=(box,)), q0)
    assert res.pair == ("R22", "Otop")
    assert res.distance == pytest.approx(gap, abs=COAL_TOL)
    assert res.lower_bound == res.distance
    # A vertical cylinder beside the tool: axis distance minus both radii.
    side = CylinderObstacle("Oside", np.array([0.2 + gap, 0.0, 6.52]), np.array([0.2 + gap, 0.0, 6.66]), 0.1)
    res = exact_distance(base.with_settings(obstacles=(side,)), q0)
    assert res.pair == ("R22", "Oside")
    assert res.distance == pytest.approx(0.2 + gap - 0.1 - TOOL_RADIUS, abs=COAL_TOL)
    # A tilted horizontal cylinder above the tool: its placement must turn Coal's z axis onto p2 - p1.
    axis = np.array([1.0, 1.0, 0.0]) / np.sqrt(2)
    centre = np.array([0.0, 0.0, TOOL_TOP + gap + 0.05])
    rod = CylinderObstacle("Orod", centre - 0.4 * axis, centre + 0.4 * axis, 0.05)
    res = exact_distance(base.with_settings(obstacles=(rod,)), q0)
    assert res.pair == ("R22", "Orod")
    assert res.distance == pytest.approx(gap, abs=COAL_TOL)


def test_capsule_pairs_and_home(cases):
    case = cases["case1"]
    ref = reference_model(case)
    dists = ref.pair_distances(np.zeros(12))
    assert ("R1", "capsule") not in dists and ("R2", "capsule") not in dists and ("R3", "capsule") in dists
    # R3: radius 180 mm about y at z = 1010 mm over the capsule (radius 550 mm about x).
    assert dists[("R3", "capsule")] == pytest.approx(1.010 - 0.180 - 0.550, abs=COAL_TOL)
    assert exact_distance(case, np.zeros(12)).pair == ("R3", "capsule")


def test_self_distance(cases):
    case = cases["case1"]
    ref = reference_model(case)
    pairs = set(ref.self_pairs)
    # Rigid or joint-adjacent pairs are out; pairs two links apart and across the arms are in.
    for a, b in (("R2", "R3"), ("R3", "R4"), ("R8", "R5"), ("R11", "R12"), ("R12", "R13"), ("R10", "R11")):
        assert (a, b) not in pairs and (b, a) not in pairs
    for a, b in (("R2", "R8"), ("R5", "R9"), ("R12", "R16"), ("R3", "R19"), ("R20", "R22")):
        assert (a, b) in pairs or (b, a) in pairs
    home = self_distance(case, np.zeros(12))
    # At home the closest pair is R20 (J5 housing of arm 2, radius 100 mm about y at z = 6346 mm) and R22
    # (starting 50 mm above it at 6496 mm).
    assert home.pair == ("R20", "R22")
    assert home.distance == pytest.approx(0.05, abs=COAL_TOL)
    # Against coal.distance called pair by pair on Pinocchio's placements.
    rng = np.random.default_rng(5)
    hits = 0
    qs = rng.uniform(-np.pi, np.pi, (15, 12))
    per_pair, names = self_distance_pairs(case, qs)
    assert names == ref.self_pairs and per_pair.shape == (15, len(names))
    moving = dict(zip(ref.part_names, ref._part_moving, strict=True))
    assert [tuple(m) for m in ref.self_pair_moving] == [
        tuple(sorted((moving[a], moving[b]))) for a, b in names
    ]
    for q, row in zip(qs, per_pair, strict=True):
        res = self_distance(case, q)
        data = ref.model.createData()
        gdata = pin.GeometryData(ref.geom)
        pin.updateGeometryPlacements(ref.model, data, ref.geom, gdata, q)
        best = np.inf
        pairs_seen = []
        index = {name: i for i, name in enumerate(ref.part_names)}
        for a, b in ref.self_pairs:
            ia, ib = index[a], index[b]
            out = coal.DistanceResult()
            coal.distance(
                ref.geom.geometryObjects[ia].geometry,
                gdata.oMg[ia],
                ref.geom.geometryObjects[ib].geometry,
                gdata.oMg[ib],
                coal.DistanceRequest(),
                out,
            )
            best = min(best, max(out.min_distance, 0.0))
            assert row[len(pairs_seen)] == pytest.approx(max(out.min_distance, 0.0), abs=COAL_TOL)
            pairs_seen.append((a, b))
        assert res.distance == pytest.approx(best, abs=COAL_TOL)
        assert row.min() == pytest.approx(res.distance, abs=COAL_TOL)
        hits += res.distance == 0.0
    assert hits > 0  # random configurations do fold the robot onto itself


def _certify_configs(case, rng: np.random.Generator, n: int) -> np.ndarray:
    """A quarter uniform over the joint ranges; the rest on the way from the start to IK solutions of random
    layer-1 poses (Table 4's bounds): the configurations the planner meets, many of them near obstacles."""
    n_rand = n // 4
    q_rand = rng.uniform(case.joint_lower, case.joint_upper, (n_rand, 12))
    x = rng.uniform(case.bounds[:, 0], case.bounds[:, 1], (300, 6))
    q_ik, valid = case.robot.ik_batch(frame2_pose(x), case.target)
    q_ik = q_ik[valid]
    goal = q_ik[rng.integers(len(q_ik), size=n - n_rand)]
    s = rng.uniform(0.0, 1.0, (n - n_rand, 1))
    return np.concatenate([q_rand, case.q_start + s * (goal - case.q_start)])


@pytest.mark.parametrize("name", ["case1", "case2"])
def test_lower_bound_is_certified_against_coal(cases, name):
    case = cases[name]
    q = _certify_configs(case, np.random.default_rng(2024), N_CERTIFY)
    assert len(q) >= 10_000
    env = min_distance_batch(case, q)
    exact = exact_distance_batch(case, q)
    # Never above the exact distance of the true shapes.
    excess = env.lower_bound - exact.distance
    assert excess.max() <= COAL_TOL, f"lower bound above Coal by {excess.max():.3g} m at {np.argmax(excess)}"
    # Where the true shapes are apart, DI errs by at most the prism's epsilon (below) or h/2 (above).
    free = exact.distance > COAL_TOL
    assert free.sum() >= 2_000
    eps = max(p.epsilon_actual for p in Scene.from_case(case).polytopes)
    half_h = case.slice_spacing / 2
    err = env.distance[free] - exact.distance[free]
    assert err.min() >= -eps - COAL_TOL and err.max() <= half_h + COAL_TOL
    assert (np.abs(err) <= case.epsilon + half_h).all()
    # Where they touch, the envelope says so within h/2.
    assert (env.distance[~free] <= half_h + COAL_TOL).all()


def test_exact_distance_rejects_nan(cases):
    q = np.zeros(12)
    q[0] = np.inf
    with pytest.raises(ValueError, match="q12 contains NaN/inf"):
        exact_distance(cases["case1"], q)
