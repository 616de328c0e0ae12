"""Screw kinematics and analytic IK against Pinocchio, the axis table of docs/decisions.md (Kinematic
reading) and closed forms."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from pinocchio_frames import pin_poses
from scipy.spatial.transform import Rotation

from taccs.errors import InvalidTransformError, RobotDescriptionError
from taccs.kinematics.ik import (
    angle_distance,
    arm_geometry,
    dedupe_solutions,
    ik,
    nearest_turn,
    wrap_angle,
)
from taccs.kinematics.pose import frame2_params, frame2_pose
from taccs.kinematics.robot import Arm, load_robot
from taccs.kinematics.screws import (
    check_transform,
    exp_twist,
    inverse_transform,
    poe_fk,
    poe_points,
    revolute_screw,
    space_jacobian,
    twist_from_pinocchio,
    twist_to_pinocchio,
)
from taccs.kinematics.subproblems import subproblem1, subproblem2, subproblem2_orthonormal, subproblem3

POSE_TOL = 1e-9  # m and rad: every IK solution must reproduce its pose this well
Q_TOL = 1e-9  # rad: the sampled configuration must be among the solutions this well
POSE_ROUNDOFF = 1e-13  # m / rad: bound on the FK round-off that moves the IK preimage (x 1/sigma_min)
FK_TOL = 1e-12  # m: screw FK vs Pinocchio
N_ROUND_TRIP = 2500
N_SINGLE = 2000  # poses per arm and limit set: single-pose IK vs batched IK
SINGLE_TOL = 1e-12  # rad: the two paths share every intermediate value; only atan2 may differ by an ulp

# docs/decisions.md, Kinematic reading: (axis, height of a point on it [mm]) of J1-J6 at home, in frame 1.
Z, Y = (0.0, 0.0, 1.0), (0.0, 1.0, 0.0)
DECISIONS_AXES = {
    "arm1": [(Z, 470), (Y, 1010), (Y, 2504), (Z, 2504), (Y, 3764), (Z, 3764)],
    "arm2": [(Z, 4516), (Y, 4816), (Y, 5646), (Z, 5646), (Y, 6346), (Z, 6346)],
}
DECISIONS_EE_HEIGHT = {"arm1": 4366.0, "arm2": 6680.5}


@pytest.fixture(scope="module")
def robot():
    return load_robot()


def _pin_arm_pose(robot, arm: str, q6: np.ndarray) -> np.ndarray:
    """Pinocchio pose of an arm's end frame in its base frame, (N, 6) -> (N, 4, 4); the other arm at 0."""
    q6 = np.atleast_2d(q6)
    q12 = np.zeros((q6.shape[0], 12))
    if arm == "arm1":
        q12[:, :6] = q6
        return pin_poses(robot, q12)[0]
    q12[:, 6:] = q6
    T2, T3 = pin_poses(robot, q12)
    return inverse_transform(T2) @ T3


def _pose_error(Ta: np.ndarray, Tb: np.ndarray) -> tuple[float, float]:
    """Max position error [m] and max rotation angle error [rad] over a batch."""
    dp = np.linalg.norm(Ta[..., :3, 3] - Tb[..., :3, 3], axis=-1)
    Rrel = np.swapaxes(Ta[..., :3, :3], -1, -2) @ Tb[..., :3, :3]
    ang = Rotation.from_matrix(Rrel.reshape(-1, 3, 3)).magnitude()
    return float(dp.max(initial=0.0)), float(ang.max(initial=0.0))


def _contains(solutions: np.ndarray, q: np.ndarray, tol: float = Q_TOL) -> bool:
    return bool(len(solutions)) and bool(np.any(angle_distance(solutions, q).max(axis=-1) < tol))


# --- screws and conventions ---------------------------------------------------------------------


@pytest.mark.parametrize("arm", ["arm1", "arm2"])
def test_screws_read_from_urdf_match_reading_table(robot, arm):
    a = getattr(robot, arm)
    base = 0.0 if arm == "arm1" else DECISIONS_EE_HEIGHT["arm1"] / 1000.0
    expected = np.array([revolute_screw(w, (0.0, 0.0, h / 1000.0 - base)) for w, h in DECISIONS_AXES[arm]])
    np.testing.assert_allclose(a.screws, expected, atol=1e-12)
    home = np.eye(4)
    home[2, 3] = (DECISIONS_EE_HEIGHT[arm] / 1000.0) - base
    np.testing.assert_allclose(a.home, home, atol=1e-12)
    np.testing.assert_allclose(a.lower, -np.pi)
    np.testing.assert_allclose(a.upper, np.pi)
    np.testing.assert_allclose(a.velocity_limit, np.deg2rad(120.0))


def test_twist_order_round_trip():
    rng = np.random.default_rng(0)
    t = rng.normal(size=(5, 6))
    np.testing.assert_array_equal(twist_from_pinocchio(twist_to_pinocchio(t)), t)
    s = revolute_screw((0, 0, 1), (1.0, 2.0, 3.0))
    m = pin.Motion(twist_to_pinocchio(s))
    np.testing.assert_allclose(m.angular, s[:3])
    np.testing.assert_allclose(m.linear, s[3:])


def test_exp_twist_matches_pinocchio_exp6():
    rng = np.random.default_rng(1)
    for _ in range(20):
        s = revolute_screw(rng.normal(size=3), rng.normal(size=3))
        theta = rng.uniform(-np.pi, np.pi)
        ref = pin.exp6(pin.Motion(twist_to_pinocchio(s) * theta)).homogeneous
        np.testing.assert_allclose(exp_twist(s, theta), ref, atol=1e-13)


def test_fk_matches_pinocchio(robot):
    rng = np.random.default_rng(2)
    q12 = rng.uniform(-np.pi, np.pi, (300, 12))
    T2_pin, T3_pin = pin_poses(robot, q12)
    T2, T3 = robot.fk(q12)
    assert np.abs(T2 - T2_pin).max() < FK_TOL
    assert np.abs(T3 - T3_pin).max() < FK_TOL
    np.testing.assert_allclose(robot.arm2.fk(q12[:, 6:]), inverse_transform(T2_pin) @ T3_pin, atol=FK_TOL)
    # batched == single
    for i in range(5):
        T2_i, T3_i = robot.fk(q12[i])
        np.testing.assert_array_equal(T2_i, T2[i])
        np.testing.assert_allclose(T3_i, T3[i], atol=1e-15)


def test_poe_points_eq7_matches_fk(robot):
    rng = np.random.default_rng(3)
    q = rng.uniform(-np.pi, np.pi, (50, 6))
    a = robot.arm1
    pts = np.array([[0.1, 0.2, 4.0], [0.0, 0.0, 4.366]])
    moved = poe_points(a.screws, q, pts)
    T = a.fk(q)
    expected = (pts - a.home[:3, 3]) @ np.swapaxes(T[:, :3, :3], 1, 2) + T[:, None, :3, 3]
    np.testing.assert_allclose(moved, expected, atol=1e-13)


# --- SE(3) validation -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("mutate", "match"),
    [
        (lambda T: T[:3, :3], "shape"),
        (lambda T: np.where(np.eye(4, dtype=bool), np.nan, T), "non-finite"),
        (lambda T: T @ np.diag([1.0, 1.0, 1.1, 1.0]), "orthonormal"),
        (lambda T: T @ np.diag([1.0, 1.0, -1.0, 1.0]), "det"),
        (lambda T: T + np.array([[0, 0, 0, 0]] * 3 + [[0.5, 0, 0, 0]]), "bottom row"),
    ],
)
def test_invalid_transform_raises_value_error(robot, mutate, match):
    T = robot.arm1.fk(np.full(6, 0.3))
    bad = mutate(T)
    with pytest.raises(ValueError, match=match):
        robot.arm1.ik(bad)
    with pytest.raises(InvalidTransformError, match=match):
        robot.arm1.ik_batch(np.stack([T, bad]) if bad.shape == (4, 4) else bad)
    with pytest.raises(ValueError, match=match):
        check_transform(bad)


@pytest.mark.parametrize(
    "bad",
    [
        np.eye(3),
        np.full((4, 4), np.inf),
        np.diag([1.0, 1.0, 1.0 + 2e-9, 1.0]),
        np.diag([1.0, -1.0, -1.0, 1.0]) @ np.diag([1.0, 1.0, -1.0, 1.0]),
        np.array([[1.0, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1e-8, 1]]),
        np.tile(np.eye(4), (2, 1, 1)),
        [["a"] * 4] * 4,
    ],
)
def test_single_pose_ik_error_messages_unchanged(robot, bad):
    """The scalar SE(3) check hands every failure to check_transform: the same messages as before."""
    with pytest.raises(InvalidTransformError) as ref:
        T = check_transform(bad, "T_ee_in_base")
        if T.shape != (4, 4):
            raise InvalidTransformError(
                f"T_ee_in_base must have shape (4, 4) for a single pose, got {T.shape}; use ik_batch"
            )
    for call in (robot.arm1.ik, lambda T: ik(robot.arm2.geometry, T, robot.arm2.lower, robot.arm2.upper)):
        with pytest.raises(InvalidTransformError) as got:
            call(bad)
        assert str(got.value) == str(ref.value)
    good = robot.arm1.fk(np.full(6, 0.2))
    for args, name in (((bad, good), "T_2_in_1"), ((good, bad), "T_3_in_1")):
        with pytest.raises(InvalidTransformError) as got:
            robot.ik(*args)
        assert str(got.value) == str(ref.value).replace("T_ee_in_base", name)


@settings(max_examples=300, deadline=None)
@given(
    st.integers(0, 15),
    st.floats(-3e-9, 3e-9, allow_nan=False),
    st.sampled_from([0.0, 0.3, -2.0]),
)
def test_scalar_se3_check_agrees_with_check_transform(robot, entry, delta, angle):
    """Perturbations near the 1e-9 tolerance: the single-pose IK refuses exactly what check_transform does."""
    T = robot.arm1.fk(np.array([angle, 0.1, -0.2, 0.3, angle, 0.5]))
    T.flat[entry] += delta
    try:
        check_transform(T)
    except InvalidTransformError:
        with pytest.raises(InvalidTransformError):
            robot.arm1.ik(T)
    else:
        robot.arm1.ik(T)


def test_single_pose_ik_accepts_array_likes(robot):
    T = robot.arm1.fk(np.array([0.1, -0.4, 0.9, 0.2, 0.7, -1.0]))
    ref = robot.arm1.ik(T)
    assert len(ref) == 8
    for other in (T.tolist(), tuple(map(tuple, T)), np.asfortranarray(T), np.stack([T, T], axis=-1)[..., 1]):
        np.testing.assert_array_equal(robot.arm1.ik(other), ref)
    np.testing.assert_array_equal(robot.arm1.ik(np.eye(4, dtype=int)), robot.arm1.ik(np.eye(4)))


def test_invalid_batch_names_index():
    T = np.tile(np.eye(4), (3, 1, 1))
    T[2, 0, 0] = 2.0
    with pytest.raises(InvalidTransformError, match=r"T\[2\]"):
        check_transform(T)


# --- analytic IK ----------------------------------------------------------------------------------


@pytest.mark.parametrize("arm", ["arm1", "arm2"])
def test_ik_round_trip_against_pinocchio(robot, arm):
    """>= 2,000 samples: Pinocchio FK -> screw IK -> Pinocchio FK of every solution."""
    a = getattr(robot, arm)
    rng = np.random.default_rng(10 if arm == "arm1" else 11)
    q = rng.uniform(-np.pi, np.pi, (N_ROUND_TRIP, 6))
    T = _pin_arm_pose(robot, arm, q)
    sols, valid = a.ik_batch(T)
    assert sols.shape == (N_ROUND_TRIP, 8, 6)
    assert valid.shape == (N_ROUND_TRIP, 8)
    dist = np.where(valid, angle_distance(sols, q[:, None, :]).max(axis=-1), np.inf)
    assert dist.min(axis=1).max() < Q_TOL, "a sampled configuration is missing from its IK solutions"
    assert np.all(np.abs(sols[valid]) <= np.pi)
    idx = np.nonzero(valid)
    T_sol = _pin_arm_pose(robot, arm, sols[idx])
    pos_err, rot_err = _pose_error(T_sol, T[idx[0]])
    assert pos_err < POSE_TOL
    assert rot_err < POSE_TOL
    # generic poses have all 8 solutions
    assert np.bincount(valid.sum(axis=1), minlength=9)[8] > 0.99 * N_ROUND_TRIP


def _batched_sets(a: Arm, T: np.ndarray) -> list[np.ndarray]:
    """The batched IK's solution sets of poses (N, 4, 4), de-duplicated as the single-pose IK reports them."""
    q, valid = a.ik_batch(T)
    assert np.isnan(q[~valid]).all()
    return [dedupe_solutions(q[i][valid[i]]) for i in range(len(T))]


def _assert_same_sets(single: np.ndarray, batched: np.ndarray) -> None:
    """Same solutions in the same order, to SINGLE_TOL."""
    assert single.shape == batched.shape
    if len(single):
        assert np.abs(single - batched).max() <= SINGLE_TOL


def _limited(a: Arm, half_range: float) -> Arm:
    return Arm.from_screws(
        a.name, a.screws, a.home, lower=np.full(6, -half_range), upper=np.full(6, half_range)
    )


@pytest.mark.parametrize("arm", ["arm1", "arm2"])
@pytest.mark.parametrize("half_range", [np.pi, 2.0])
def test_single_pose_ik_equals_batched(robot, arm, half_range):
    """The scalar single-pose IK returns the batched IK's sets (same order) on >= 2,000 random poses."""
    a = _limited(getattr(robot, arm), half_range)
    rng = np.random.default_rng(13 if arm == "arm1" else 14)
    T = a.fk(rng.uniform(-np.pi, np.pi, (N_SINGLE, 6)))
    counts = []
    for Ti, b in zip(T, _batched_sets(a, T), strict=True):
        single = a.ik(Ti)
        _assert_same_sets(single, b)
        counts.append(len(single))
    counts = np.bincount(counts, minlength=9)
    if half_range == np.pi:
        assert counts[8] > 0.99 * N_SINGLE
    else:
        assert counts[0] > 0 and counts[1:8].sum() > 0, "the limits must cut some branches"
    # the module-level function with explicit limits is the same path
    np.testing.assert_array_equal(ik(a.geometry, T[0], a.lower, a.upper), a.ik(T[0]))


def _special_q(rng: np.random.Generator) -> np.ndarray:
    """Random q with some joints at singular or branch-boundary values."""
    special = np.array([0.0, np.pi / 2, -np.pi / 2, np.pi, 1e-7, 2e-7, 1e-12, 1e-9])
    q = rng.uniform(-np.pi, np.pi, 6)
    mask = rng.random(6) < 0.5
    q[mask] = rng.choice(special, mask.sum())
    return q


@pytest.mark.parametrize("arm", ["arm1", "arm2"])
def test_single_pose_ik_equals_batched_at_singular_poses(robot, arm):
    a = getattr(robot, arm)
    rng = np.random.default_rng(15)
    qs = [_special_q(rng) for _ in range(1000)]
    qs += [np.array([0.4, -0.7, 1.1, 0.9, q5, -0.5]) for q5 in (0.0, np.pi, 1e-13, 1e-12, 3e-12)]
    qs += [_shoulder_singular_q(a, q3) for q3 in (1.0, -2.0, 0.0)]
    qs += [np.array([0.3, 0.5, 0.0, -0.4, 1.0, 2.0]), np.zeros(6)]
    T = a.fk(np.array(qs))
    for Ti, b in zip(T, _batched_sets(a, T), strict=True):
        _assert_same_sets(a.ik(Ti), b)


def _assert_all_reproduce(robot, arm, sols, T):
    assert sols.ndim == 2 and sols.shape[1] == 6 and len(sols) > 0
    assert np.isfinite(sols).all()
    pos_err, rot_err = _pose_error(_pin_arm_pose(robot, arm, sols), np.broadcast_to(T, (len(sols), 4, 4)))
    assert pos_err < POSE_TOL and rot_err < POSE_TOL


@pytest.mark.parametrize("arm", ["arm1", "arm2"])
@pytest.mark.parametrize("q5", [0.0, np.pi, 1e-13])
def test_wrist_singularity_gives_valid_solutions(robot, arm, q5):
    a = getattr(robot, arm)
    q = np.array([0.4, -0.7, 1.1, 0.9, q5, -0.5])
    T = a.fk(q)
    sols = a.ik(T)
    _assert_all_reproduce(robot, arm, sols, T)
    # J4 and J6 are aligned: the convention puts the whole rotation on J6.
    on_branch = sols[np.all(angle_distance(sols[:, :3], q[:3]) < 1e-9, axis=1)]
    assert len(on_branch) >= 1
    assert np.any(np.abs(on_branch[:, 3]) < 1e-12)


def _shoulder_singular_q(a: Arm, q3: float) -> np.ndarray:
    """q with the wrist centre on the J1 axis: l3 sin(q2) + l4 sin(q2 + q3) = 0."""
    g = a.geometry
    l3 = np.linalg.norm(g.points[2] - g.shoulder)
    l4 = np.linalg.norm(g.wrist - g.points[2])
    q2 = np.arctan2(-l4 * np.sin(q3), l3 + l4 * np.cos(q3))
    return np.array([0.8, q2, q3, 0.3, 0.6, -1.2])


@pytest.mark.parametrize("arm", ["arm1", "arm2"])
@pytest.mark.parametrize("q3", [1.0, -2.0, 0.0])
def test_shoulder_singularity_gives_valid_solutions(robot, arm, q3):
    a = getattr(robot, arm)
    q = _shoulder_singular_q(a, q3)
    T = a.fk(q)
    wrist = T[:3, :3] @ (a.geometry.wrist - a.home[:3, 3]) + T[:3, 3]
    assert np.hypot(wrist[0], wrist[1]) < 1e-12
    sols = a.ik(T)
    _assert_all_reproduce(robot, arm, sols, T)
    assert np.all(sols[:, 0] == 0.0), "shoulder singularity: J1 = 0 by convention"


@pytest.mark.parametrize("arm", ["arm1", "arm2"])
def test_stretched_elbow_double_root(robot, arm):
    a = getattr(robot, arm)
    q = np.array([0.3, 0.5, 0.0, -0.4, 1.0, 2.0])
    T = a.fk(q)
    sols = a.ik(T)
    _assert_all_reproduce(robot, arm, sols, T)
    assert _contains(sols, q, 1e-6)  # J3 at its double root is only determined to ~sqrt(eps)
    assert len(sols) == 4


@pytest.mark.parametrize("arm", ["arm1", "arm2"])
def test_unreachable_poses_are_empty(robot, arm):
    a = getattr(robot, arm)
    far = np.eye(4)
    far[:3, 3] = (10.0, 0.0, 0.0)
    assert a.ik(far).shape == (0, 6)
    # wrist centre on the shoulder point: closer than |l3 - l4|
    near = np.eye(4)
    near[:3, 3] = a.geometry.shoulder + (a.home[:3, 3] - a.geometry.wrist)
    assert a.ik(near).shape == (0, 6)
    q, valid = a.ik_batch(np.stack([far, near]))
    assert not valid.any() and np.isnan(q).all()
    # just out of reach along the stretched arm: the elbow test of both paths refuses it
    T = a.fk(np.array([0.3, 0.5, 0.0, -0.4, 1.0, 2.0]))
    reach = T[:3, 3] - a.geometry.shoulder
    T[:3, 3] += 1e-6 * reach / np.linalg.norm(reach)
    assert a.ik(T).shape == (0, 6)
    assert not a.ik_batch(T)[1].any()


def test_joint_limits_filter_solutions(robot):
    a = robot.arm1
    narrow = Arm.from_screws("arm1", a.screws, a.home, lower=np.full(6, -0.5), upper=np.full(6, 0.5))
    q = np.array([0.1, -0.2, 0.3, 0.1, 0.4, -0.3])
    sols = narrow.ik(a.fk(q))
    assert len(sols) == 1 and _contains(sols, q)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.floats(-np.pi, np.pi, allow_nan=False), min_size=6, max_size=6),
    st.sampled_from(["arm1", "arm2"]),
)
@example(q=[0.0, 0.0, 6.103515625e-05, 1.0, 0.0078125, 0.0], arm="arm1")  # near-stretched elbow and wrist
def test_hypothesis_round_trip(robot, q, arm):
    a = getattr(robot, arm)
    q = np.array(q)
    T = a.fk(q)
    sols = a.ik(T)
    pos_err, rot_err = _pose_error(a.fk(sols), np.broadcast_to(T, (len(sols), 4, 4)))
    assert pos_err < POSE_TOL and rot_err < POSE_TOL
    # A pose fixes q only to (pose round-off) / sigma_min(J): near-singular draws (hypothesis likes 0, pi and
    # tiny angles; e.g. q3 = 6e-5 with q5 = 0.008 has sigma_min = 5e-7) are recovered to that, exactly
    # singular ones (sigma_min ~ 0) only reproduced.
    sigma_min = np.linalg.svd(space_jacobian(a.screws, q), compute_uv=False)[-1]
    if sigma_min > 1e-9:
        assert _contains(sols, q, tol=max(Q_TOL, POSE_ROUNDOFF / sigma_min))


def test_wrap_angle():
    x = np.array([np.pi, -np.pi, 3 * np.pi, -3 * np.pi + 1e-3, 0.0, 7.0])
    w = wrap_angle(x)
    assert np.all((w > -np.pi) & (w <= np.pi))
    assert w[0] == np.pi and w[1] == np.pi and w[2] == np.pi
    np.testing.assert_allclose(angle_distance(w, x), 0.0, atol=1e-12)


# --- TACCS IK (Eqs. 2, 3) -------------------------------------------------------------------------


@settings(max_examples=200, deadline=None)
@given(
    q=st.lists(st.floats(-np.pi, np.pi), min_size=6, max_size=6),
    ref=st.lists(st.floats(-np.pi, np.pi), min_size=6, max_size=6),
    width=st.sampled_from([np.pi, 1.5 * np.pi, 2 * np.pi]),
)
@example(q=[np.pi] * 6, ref=[-3.0] * 6, width=np.pi)
def test_nearest_turn_moves_whole_turns_toward_the_reference_within_the_limits(q, ref, width):
    """The same angles mod 2 pi, within the limits, and none farther from the reference than the equivalent
    nearest it within the limits (brute force over -2..2 turns); a solution at +pi with limits +-pi comes
    back at -pi for a reference below 0."""
    q, ref = np.array(q), np.array(ref)
    lo, hi = np.full(6, -width), np.full(6, width)
    out = nearest_turn(q, ref, lo, hi)
    np.testing.assert_allclose(wrap_angle(out - q), 0.0, atol=1e-12)
    assert np.all((out >= lo) & (out <= hi))
    turns = q[None] + 2 * np.pi * np.arange(-2, 3)[:, None]
    gap = np.where((turns >= lo - 1e-12) & (turns <= hi + 1e-12), np.abs(turns - ref), np.inf)
    np.testing.assert_allclose(np.abs(out - ref), gap.min(axis=0), atol=1e-12)
    if np.all(q == np.pi) and width == np.pi:
        np.testing.assert_array_equal(out, -np.pi)


def test_taccs_ik_round_trip(robot):
    rng = np.random.default_rng(20)
    q12 = rng.uniform(-np.pi, np.pi, (200, 12))
    T2, T3 = robot.fk(q12)
    qb, valid = robot.ik_batch(T2, T3)
    assert qb.shape == (200, 64, 12) and valid.shape == (200, 64)
    dist = np.where(valid, angle_distance(qb, q12[:, None]).max(-1), np.inf)
    assert dist.min(axis=1).max() < Q_TOL
    idx = np.nonzero(valid)
    T2s, T3s = pin_poses(robot, qb[idx][::37])
    for Ts, Tt in ((T2s, T2[idx[0]][::37]), (T3s, T3[idx[0]][::37])):
        pe, re = _pose_error(Ts, Tt)
        assert pe < POSE_TOL and re < POSE_TOL
    for i in range(len(q12)):
        single = robot.ik(T2[i], T3[i])
        _assert_same_sets(single, qb[i][valid[i]])
        assert _contains(single, q12[i])


def test_taccs_ik_shared_task_pose(robot):
    T3 = frame2_pose([3.0, 0.6, 0.7, 0.0, 0.0, 0.0]) @ np.diag([1.0, -1.0, -1.0, 1.0])
    T2 = frame2_pose(np.array([[2.0, 0.0, 1.5, 0.1, 0.2, 0.3], [2.5, 0.3, 1.0, -0.2, 0.1, 0.0]]))
    qb, valid = robot.ik_batch(T2, T3)
    _, vb2 = robot.ik_batch(T2, np.stack([T3, T3]))
    np.testing.assert_array_equal(valid, vb2)
    for i in range(2):
        s = robot.ik(T2[i], T3)
        assert s.shape[0] == valid[i].sum()
        if len(s):
            T2s, T3s = robot.fk(s)
            assert _pose_error(T3s, np.broadcast_to(T3, T3s.shape))[0] < POSE_TOL


def test_taccs_ik_unreachable_is_empty(robot):
    T2 = robot.arm1.fk(np.zeros(6))
    T3 = T2.copy()
    T3[:3, 3] += (5.0, 0.0, 0.0)
    assert robot.ik(T2, T3).shape == (0, 12)


def test_frame2_pose_eq2_matches_scipy_and_inverts():
    rng = np.random.default_rng(30)
    x = np.column_stack(
        [
            rng.uniform(-3, 3, (100, 3)),
            rng.uniform(-np.pi, np.pi, 100),
            rng.uniform(-np.pi / 2, np.pi / 2, 100),
            rng.uniform(-np.pi, np.pi, 100),
        ]
    )
    T = frame2_pose(x)
    R_ref = Rotation.from_euler("ZYX", x[:, 3:]).as_matrix()  # intrinsic Z-Y-X = Rz(a) Ry(b) Rx(g)
    np.testing.assert_allclose(T[:, :3, :3], R_ref, atol=1e-14)
    np.testing.assert_allclose(T[:, :3, 3], x[:, :3])
    np.testing.assert_allclose(frame2_pose(x[0]), T[0])
    back = frame2_params(T)
    np.testing.assert_allclose(frame2_pose(back), T, atol=1e-13)
    np.testing.assert_allclose(back, x, atol=1e-9)
    lock = frame2_pose([0.0, 0.0, 0.0, 0.5, np.pi / 2, 0.2])
    np.testing.assert_allclose(frame2_pose(frame2_params(lock)), lock, atol=1e-12)


# --- sub-problems ---------------------------------------------------------------------------------


def _rot(w, t):
    return (
        Rotation.from_rotvec(np.multiply.outer(t, w).reshape(-1, 3)).as_matrix().reshape(np.shape(t) + (3, 3))
    )


def test_subproblems_solve_their_equations():
    rng = np.random.default_rng(40)
    w1 = rng.normal(size=3)
    w1 /= np.linalg.norm(w1)
    w2 = rng.normal(size=3)
    w2 /= np.linalg.norm(w2)
    t1, t2 = rng.uniform(-np.pi, np.pi, (2, 500))
    u = rng.normal(size=(500, 3))
    v = np.einsum("nij,nj->ni", _rot(w1, t1), np.einsum("nij,nj->ni", _rot(w2, t2), u))
    # 1
    x = np.einsum("nij,nj->ni", _rot(w1, t1), u)
    np.testing.assert_allclose(angle_distance(subproblem1(w1, u, x), t1), 0.0, atol=1e-9)
    # 2 (general axes)
    s1, s2, ok, _ = subproblem2(w1, w2, u, v)
    assert ok.all()
    for k in range(2):
        got = np.einsum("nij,nj->ni", _rot(w1, s1[:, k]), np.einsum("nij,nj->ni", _rot(w2, s2[:, k]), u))
        np.testing.assert_allclose(got, v, atol=1e-9)
    hit = (angle_distance(s1, t1[:, None]) < 1e-7) & (angle_distance(s2, t2[:, None]) < 1e-7)
    assert hit.any(axis=1).all()
    # 3
    p = rng.normal(size=3)
    delta = np.linalg.norm(x - p, axis=1)
    th, ok3 = subproblem3(w1, u, p, delta)
    assert ok3.all()
    for k in range(2):
        d = np.linalg.norm(np.einsum("nij,nj->ni", _rot(w1, th[:, k]), u) - p, axis=1)
        np.testing.assert_allclose(d, delta, atol=1e-9)
    _, bad = subproblem3(w1, u, p, delta + 10.0)
    assert not bad.any()


def test_subproblem2_orthonormal_matches_general():
    rng = np.random.default_rng(41)
    w1, w2 = np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0])
    n = np.cross(w1, w2)
    u = rng.normal(size=(300, 3))
    t1, t2 = rng.uniform(-np.pi, np.pi, (2, 300))
    v = np.einsum("nij,nj->ni", _rot(w1, t1), np.einsum("nij,nj->ni", _rot(w2, t2), u))
    basis = np.stack([w1, w2, n])
    a1, a2, ok_a, _ = subproblem2(w1, w2, u, v)
    b1, b2, ok_b, _ = subproblem2_orthonormal(tuple((u @ basis.T).T), tuple((v @ basis.T).T))
    assert ok_a.all() and ok_b.all()
    np.testing.assert_allclose(angle_distance(a1, b1), 0.0, atol=1e-9)
    np.testing.assert_allclose(angle_distance(a2, b2), 0.0, atol=1e-9)


# --- robot description ----------------------------------------------------------------------------


def test_missing_urdf_names_path(tmp_path):
    missing = tmp_path / "nope.urdf"
    with pytest.raises(RobotDescriptionError, match="nope.urdf"):
        load_robot(missing)


def test_urdf_outside_family_is_refused(robot, tmp_path):
    text = Path(robot.urdf_path).read_text()
    start = text.index('<joint name="arm1_joint3"')
    axis = text.index("<axis", start)
    end = text.index("/>", axis)
    bad = text[:axis] + '<axis xyz="1 0 0"' + text[end:]
    path = tmp_path / "bad.urdf"
    path.write_text(bad)
    with pytest.raises(RobotDescriptionError, match="J2 and J3 are not parallel"):
        load_robot(path)


def test_load_robot_from_copy(robot, tmp_path):
    path = tmp_path / "copy.urdf"
    shutil.copy(robot.urdf_path, path)
    other = load_robot(path)
    assert other.urdf_path == path
    assert other.joint_names == robot.joint_names
    np.testing.assert_array_equal(other.arm2.screws, robot.arm2.screws)


def test_arm_geometry_refuses_offset_wrist(robot):
    s = robot.arm1.screws.copy()
    s[5] = revolute_screw((0, 0, 1), (0.1, 0.0, 0.0))
    with pytest.raises(RobotDescriptionError, match="J4, J5, J6 do not meet"):
        arm_geometry(s, robot.arm1.home)


def test_arm_from_poe_matches_arm_fk(robot):
    q = np.random.default_rng(50).uniform(-np.pi, np.pi, (10, 6))
    np.testing.assert_array_equal(robot.arm2.fk(q), poe_fk(robot.arm2.screws, robot.arm2.home, q))


def test_space_jacobian_matches_pinocchio_world_jacobian(robot):
    model = robot.model
    data = model.createData()
    rng = np.random.default_rng(60)
    q12 = rng.uniform(-np.pi, np.pi, (20, 12))
    J = space_jacobian(robot.arm1.screws, q12[:, :6])
    for i in range(len(q12)):
        pin.computeJointJacobians(model, data, robot.to_pinocchio_q(q12[i]))
        J_pin = twist_from_pinocchio(np.asarray(data.J).T).T  # rows [w; v]
        np.testing.assert_allclose(J[i], J_pin[:, :6], atol=1e-12)
