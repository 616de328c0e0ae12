"""Self-motions (taccs.kinematics.self_motion) against Pinocchio's forward kinematics.

Oracle: Pinocchio's frame placements from the URDF, which share no code with the variant grid. Every variant
must reproduce frame 3's pose (and frame 2's position) of its configuration; at a singular wrist the grid
must grow by the extra tie, and a shift that is not a self-motion must move frame 3 (so the check can fail).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pinocchio_frames import pin_poses

from taccs.kinematics.robot import load_robot
from taccs.kinematics.self_motion import SINGULAR_J5, self_motion_variants

#: Pinocchio and the variants agree on frame 3 to this [m, and entries of the rotation matrix].
POSE_TOL = 1e-9


@pytest.fixture(scope="module")
def robot():
    return load_robot()


angles = st.lists(st.floats(-np.pi, np.pi), min_size=12, max_size=12)


@settings(max_examples=40, deadline=None)
@given(q=angles, singular1=st.booleans(), singular2=st.booleans(), steps=st.integers(1, 6))
def test_variants_keep_frame3_pose(robot, q, singular1, singular2, steps):
    q = np.array(q)
    if singular1:
        q[4] = 0.0
    if singular2:
        q[10] = 0.0
    v = self_motion_variants(q, steps)
    n_ties = 1 + int(abs(q[4]) < SINGULAR_J5) + int(abs(q[10]) < SINGULAR_J5)
    assert v.shape == (steps**n_ties, 12)
    np.testing.assert_array_equal(v[0], q)
    assert np.all(np.abs(v[1:]) <= np.pi + 1e-12)
    T2, T3 = pin_poses(robot, v)
    np.testing.assert_allclose(T3, np.broadcast_to(T3[0], T3.shape), atol=POSE_TOL)
    # Frame 2 only turns about arm 1's flange axis: its position stays.
    np.testing.assert_allclose(T2[:, :3, 3], np.broadcast_to(T2[0, :3, 3], (len(v), 3)), atol=POSE_TOL)
    if steps > 1:
        assert len(np.unique(np.round(v, 9), axis=0)) == len(v)


def test_a_shift_that_is_no_self_motion_moves_frame3(robot):
    # Away from the singularity arm-1 J4 is not tied: the same shift as the singular tie moves frame 3.
    q = np.full(12, 0.3)
    moved = q.copy()
    moved[3] += 0.5
    moved[6] -= 0.5
    _, T3 = pin_poses(robot, np.stack([q, moved]))
    assert np.abs(T3[1] - T3[0]).max() > 1e-2
    assert self_motion_variants(q, 4).shape == (4, 12)  # only the J6 / arm-2 J1 tie


@pytest.mark.parametrize(
    ("q", "steps", "match"),
    [(np.zeros(11), 4, "shape"), (np.zeros(12), 0, "steps")],
)
def test_bad_input_names_the_argument(q, steps, match):
    with pytest.raises(ValueError, match=match):
        self_motion_variants(q, steps)
