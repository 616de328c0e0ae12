"""Feasible-space analysis (Section 5, Fig. 7): IK validity of the samples, box selection (Figs. 9/10)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from taccs.case import load_case
from taccs.kinematics.pose import frame2_pose
from taccs.kinematics.robot import FRAME2, FRAME3
from taccs.kinematics.screws import inverse_transform
from taccs.planning.feasible_space import (
    BOX_RULES,
    FULL_ANGLE_RANGES,
    box_fraction,
    default_sample_bounds,
    feasible_bounds,
    reach_radius,
    sample_feasible_space,
    select_box,
)

REPO = Path(__file__).resolve().parents[1]

#: FK of an IK solution must reproduce the pose to this [m] / [-] (rotation-matrix entries).
POSE_TOLERANCE = 1e-8

#: Monte Carlo samples of the IK-validity tests (small: the check is per sample, not statistical).
N_SAMPLES = 20_000


@pytest.fixture(scope="module")
def case1():
    return load_case(REPO / "configs" / "case1.yaml")


@pytest.fixture(scope="module")
def space1(case1):
    return sample_feasible_space(
        case1.robot,
        case1.target,
        N_SAMPLES,
        seed=3,
        joint_lower=case1.joint_lower,
        joint_upper=case1.joint_upper,
    )


def test_valid_samples_are_ik_valid_by_pinocchio_fk(case1, space1):
    """Each valid sample's IK solutions put frame 2 at the sample's pose and frame 3 on the target."""
    assert space1.points.shape[0] > 50
    robot = case1.robot
    model = robot.model
    data = model.createData()
    fid2, fid3 = model.getFrameId(FRAME2), model.getFrameId(FRAME3)
    T2 = frame2_pose(space1.points)
    q12 = np.concatenate([space1.q_arm1, space1.q_arm2], axis=1)
    assert np.all(q12 >= case1.joint_lower) and np.all(q12 <= case1.joint_upper)
    for i in range(0, q12.shape[0], max(1, q12.shape[0] // 40)):
        pin.framesForwardKinematics(model, data, robot.to_pinocchio_q(q12[i]))
        # Frame 1 = the URDF's "base"; the Pinocchio world is frame 1 if base is at the origin, which the
        # screw FK checks below do not assume.
        np.testing.assert_allclose(robot.fk(q12[i])[0], T2[i], atol=POSE_TOLERANCE)
        np.testing.assert_allclose(robot.fk(q12[i])[1], case1.target, atol=POSE_TOLERANCE)
        T_base = data.oMf[model.getFrameId("base")].homogeneous
        T2_pin = inverse_transform(T_base) @ data.oMf[fid2].homogeneous
        T3_pin = inverse_transform(T_base) @ data.oMf[fid3].homogeneous
        np.testing.assert_allclose(T2_pin, T2[i], atol=POSE_TOLERANCE)
        np.testing.assert_allclose(T3_pin, case1.target, atol=POSE_TOLERANCE)


def test_invalid_samples_have_no_solution_of_either_arm(case1, space1):
    """The rejected samples are really unreachable: the scalar IK finds no solution for arm 1 or arm 2."""
    robot = case1.robot
    bad = space1.samples[~space1.valid][:200]
    for x in bad:
        T2 = frame2_pose(x)
        n1 = robot.arm1.ik(T2).shape[0]
        n2 = robot.arm2.ik(inverse_transform(T2) @ case1.target).shape[0]
        assert n1 == 0 or n2 == 0


def test_samples_are_seeded_and_inside_the_sampling_box(case1):
    a = sample_feasible_space(case1.robot, case1.target, 500, seed=11)
    b = sample_feasible_space(case1.robot, case1.target, 500, seed=11, chunk=137)
    np.testing.assert_array_equal(a.samples, b.samples)
    np.testing.assert_array_equal(a.valid, b.valid)
    box = default_sample_bounds(case1.robot)
    assert np.all(a.samples >= box[:, 0]) and np.all(a.samples <= box[:, 1])
    np.testing.assert_allclose(box[3:], FULL_ANGLE_RANGES)


def test_reach_radius_of_arm1_matches_table_a1(case1):
    """Shoulder (0, 0, 1010) mm; reach l3 + l4 + l5 + l6 = 1494 + 1260 + 602 mm (docs/decisions.md,
    Kinematic reading)."""
    centre, radius = reach_radius(case1.robot.arm1.geometry)
    np.testing.assert_allclose(centre, [0.0, 0.0, 1.010], atol=1e-9)
    assert radius == pytest.approx(1.494 + 1.260 + 0.602, abs=1e-9)


def test_no_valid_point_beyond_the_reach_of_arm1(case1, space1):
    centre, radius = reach_radius(case1.robot.arm1.geometry)
    assert np.all(np.linalg.norm(space1.points[:, :3] - centre, axis=1) <= radius + 1e-9)


def test_feasible_bounds_keep_the_angle_ranges_and_hold_p(space1):
    for p in (0.5, 0.7, 0.9, 1.0):
        b = feasible_bounds(space1, p)
        np.testing.assert_array_equal(b[3:], space1.sample_bounds[3:])
        assert box_fraction(space1.points[:, :3], b[:3]) >= p - 1e-12
    # The boxes shrink as p falls (not guaranteed by the rule, but the cloud has sparse edges).
    volume = [np.prod(np.diff(feasible_bounds(space1, p)[:3], axis=1)) for p in (0.5, 0.9, 1.0)]
    assert volume[0] < volume[1] < volume[2]


_points = st.integers(min_value=1, max_value=120).flatmap(
    lambda n: arrays(np.float64, (n, 3), elements=st.floats(-1e3, 1e3, allow_nan=False, width=32))
)


@settings(max_examples=60, deadline=None)
@given(pts=_points, p=st.floats(min_value=0.01, max_value=1.0), rule=st.sampled_from(BOX_RULES))
def test_box_holds_at_least_the_proportion(pts, p, rule):
    box = select_box(pts, p, rule)
    inside = np.all((pts >= box[:, 0]) & (pts <= box[:, 1]), axis=1).sum()
    assert inside >= math.ceil(p * pts.shape[0] - 1e-9)
    # Inside the bounding box of the points.
    assert np.all(box[:, 0] >= pts.min(axis=0)) and np.all(box[:, 1] <= pts.max(axis=0))


@settings(max_examples=20, deadline=None)
@given(pts=_points, rule=st.sampled_from(BOX_RULES))
def test_box_of_all_points_is_the_bounding_box(pts, rule):
    box = select_box(pts, 1.0, rule)
    np.testing.assert_array_equal(box, np.stack([pts.min(axis=0), pts.max(axis=0)], axis=1))


def test_box_finds_the_dense_cluster():
    """A dense cube plus sparse far outliers: the 90 % box is the cube's, not the outliers'."""
    rng = np.random.default_rng(0)
    dense = rng.uniform(-1.0, 1.0, size=(900, 3))
    sparse = rng.uniform(-50.0, 50.0, size=(100, 3))
    pts = np.vstack([dense, sparse])
    box = select_box(pts, 0.9)
    assert np.all(box[:, 0] > -3.0) and np.all(box[:, 1] < 3.0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"proportion": 0.0}, "proportion"),
        ({"proportion": 1.5}, "proportion"),
        ({"proportion": 0.9, "rule": "greedy"}, "unknown rule"),
    ],
)
def test_select_box_rejects_bad_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        select_box(np.zeros((4, 3)), **kwargs)


def test_sampler_rejects_bad_arguments(case1):
    with pytest.raises(ValueError, match="n_samples"):
        sample_feasible_space(case1.robot, case1.target, 0)
    bad = default_sample_bounds(case1.robot)
    bad[1] = bad[1, ::-1]
    with pytest.raises(ValueError, match="row 1"):
        sample_feasible_space(case1.robot, case1.target, 10, sample_bounds=bad)


def test_an_unreachable_sampling_box_gives_no_point_and_a_clear_error(case1):
    box = default_sample_bounds(case1.robot)
    box[0] = [50.0, 51.0]  # 50 m away: arm 1 reaches about 3.4 m
    space = sample_feasible_space(case1.robot, case1.target, 100, seed=0, sample_bounds=box)
    assert space.points.shape == (0, 6) and space.q_arm1.shape == (0, 6)
    with pytest.raises(ValueError, match="no valid sample among 100"):
        feasible_bounds(space, 0.9)
