"""The wrist pre-check (taccs/planning/prechecks/wrist.py): the parts that arm-2 J6 alone moves at the target.

Judged against Pinocchio's placements of the whole robot and Coal's distances of whole configurations that
reach the target (IK over the frame-2 box), which share nothing with the check's one-parameter formula.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from taccs.case import load_case
from taccs.errors import PlanningError
from taccs.obstacles import BoxObstacle
from taccs.planning import prechecks
from taccs.planning.branches import branch_table
from taccs.planning.prechecks.clearance import _coal_obstacle, posed_parts
from taccs.planning.prechecks.wrist import wrist_poses
from taccs.planning.workspace import Workspace

#: A plate beside arm 2's wrist, in frame 3's coordinates [m]: the J5 housing R20 (radius 100 mm, reaching
#: 150 mm either side of J6's axis, centred 334.5 mm behind frame 3) comes within 37 mm of it at every J6
#: angle; R21 and the end link R22 stay more than 50 mm away.
_PLATE = ((0.12, -0.40, -0.60), (0.40, 0.40, -0.40))


@pytest.fixture(scope="module")
def case1():
    return load_case("case1")


@pytest.fixture(scope="module")
def wrist(case1):
    return prechecks.wrist_parts(case1.robot)


def _plate(target: np.ndarray, shift: float = 0.0) -> BoxObstacle:
    (x0, y0, z0), (x1, y1, z1) = _PLATE
    local = BoxObstacle.axis_aligned("X", (x0 + shift, y0, z0), (x1 + shift, y1, z1)).vertices
    return BoxObstacle(name="X", vertices=local @ target[:3, :3].T + target[:3, 3])


def _exact_distance(shape_a, T_a, shape_b, T_b) -> float:  # noqa: ANN001
    import coal

    req, res = coal.DistanceRequest(), coal.DistanceResult()
    req.gjk_tolerance = 1e-12
    ta = coal.Transform3s(T_a[:3, :3].copy(), T_a[:3, 3].copy())
    tb = coal.Transform3s(T_b[:3, :3].copy(), T_b[:3, 3].copy())
    return float(coal.distance(shape_a, ta, shape_b, tb, req, res))


def test_the_wrist_parts_are_r20_and_r21(wrist) -> None:
    assert [p.name for p in wrist.parts] == ["R20", "R21"]


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-np.pi, np.pi), min_size=12, max_size=12))
def test_the_wrist_poses_give_coal_the_distances_of_the_whole_configuration(case1, wrist, q) -> None:  # noqa: ANN001
    """At any configuration, the poses from the target and arm-2 J6 alone give every obstacle the same Coal
    distance as Pinocchio's placement of the part in the whole configuration (R20 up to J5's turn about its
    own axis, which leaves the cylinder in place), to 1e-9 m with GJK run to 1e-12."""
    q = np.asarray(q)
    robot = case1.robot
    placed = {name: (shape, T) for name, shape, T in posed_parts(robot, q)}
    poses = wrist_poses(wrist, robot.fk(q)[1], q[11])[0]
    for part, T in zip(wrist.parts, poses, strict=True):
        shape, T_true = placed[part.name]
        for obs in case1.obstacles:
            g, T_obs = _coal_obstacle(obs)
            expected = _exact_distance(shape, T_true, g, T_obs)
            assert _exact_distance(part.shape, T, g, T_obs) == pytest.approx(expected, abs=1e-9)


def test_a_plate_beside_the_wrist_is_refused_at_once_and_rightly(case1) -> None:
    """The plate leaves R20 within the threshold at every J6 angle: the pre-checks refuse the task in well
    under a second, naming the check, the part and the plate. Rightly: of the configurations that reach the
    target from 300 random frame-2 poses (every IK branch pair in the ranges), none keeps 50 mm from the plate
    (Coal on the whole configuration)."""
    problem = case1.with_settings(obstacles=(*case1.obstacles, _plate(case1.target)))
    t0 = time.perf_counter()
    with pytest.raises(PlanningError) as info:
        prechecks.run_prechecks(problem, case1.robot)
    assert time.perf_counter() - t0 < 5.0  # a generous sanity bound; speed is in the bench scripts
    err = info.value
    assert err.constraint == "wrist_clearance" and "R20-X" in str(err) and "every arm-2 J6 angle" in str(err)
    ws = Workspace.build(problem.problem, problem.robot, reference=problem.reference_model)
    p = ws.problem
    rng = np.random.default_rng(0)
    poses = p.bounds[:, 0] + rng.random((300, 6)) * (p.bounds[:, 1] - p.bounds[:, 0])
    table = branch_table(ws, poses)
    i, a, b = np.nonzero(table.ok1[:, :, None] & table.ok2[:, None, :])
    assert i.size > 100
    configs = table.targets(i, a, b)
    plate = [k for k, (_, obs) in enumerate(ws.pairs.pairs) if obs == "X"]
    assert ws.pairs.all_distances(configs)[:, plate].min(axis=1).max() < p.clearance_threshold


def test_the_plate_moved_30_mm_away_leaves_a_free_angle(case1) -> None:
    """30 mm farther from the axis the plate is about 64 mm from R20 when the housing lies along it: the check
    finds that angle and refuses nothing (and the paper cases pass it)."""
    problem = case1.with_settings(obstacles=(*case1.obstacles, _plate(case1.target, shift=0.03)))
    prechecks.check_wrist_clearance(problem, case1.robot)
    prechecks.check_wrist_clearance(case1, case1.robot)
    prechecks.check_wrist_clearance(load_case("case2"), case1.robot)


def test_the_planner_refuses_the_plate_through_the_precheck(case1) -> None:
    import taccs

    problem = case1.with_settings(obstacles=(*case1.obstacles, _plate(case1.target)))
    with pytest.raises(PlanningError) as info:
        taccs.plan(problem, seed=0)
    assert info.value.constraint == "wrist_clearance"
