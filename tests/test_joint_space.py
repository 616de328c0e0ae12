"""The refinement's SLSQP problem: its constraint Jacobians against central finite differences.

SLSQP trusts the analytic Jacobians; a wrong sign or frame in them would stall the refinement far from the
optimum without any error. Oracle: central differences of the same functions (step 1e-3), on scene C (whose
frame-2 yaw bounds add the orientation rows) with clearance rows at the pairs closest along the motion.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from taccs.case import load_case
from taccs.planning.arm2_projection import project_arm2
from taccs.planning.joint_space import ACCEPT_MINIMA, ACCEPT_SAMPLES, JointSpaceProblem, segment_configs
from taccs.planning.workspace import Workspace

#: Central differences with this step [rad or s] (Coal's distances carry up to ~1e-8 m of GJK noise, which
#: a smaller step would amplify) ...
STEP = 1e-3
#: ... agree with the analytic Jacobian to this, per entry (rows are O(1) m or rad per rad, so a wrong sign,
#: frame or column is off by O(0.1 .. 1); the tolerance covers GJK's noise and the step's truncation).
JAC_ATOL = 1e-4
JAC_RTOL = 1e-3


@pytest.fixture(scope="module")
def problem() -> JointSpaceProblem:
    case = load_case("sceneC_under_shelf")
    ws = Workspace.build(
        case.problem, case.robot, clearance=case.clearance_model, reference=case.reference_model
    )
    prob = JointSpaceProblem(ws, case.planner_config.objective, "eq8", margin=0.001)
    assert prob.angle_rows.size > 0, "scene C must exercise the frame-2 orientation rows"
    return prob


def _numeric(fun, x: np.ndarray, side: int = 0, step: float = STEP) -> np.ndarray:  # noqa: ANN001
    """Central differences (side 0), or one-sided ones (1 forward, -1 backward) with a tenth of the step."""
    if side:
        f0 = fun(x)
        cols = []
        for i in range(x.size):
            e = np.zeros_like(x)
            e[i] = 0.1 * step * side
            diff = fun(x + e) - f0
            cols.append(((diff + np.pi) % (2 * np.pi) - np.pi) / e[i])
        return np.stack(cols, axis=1)
    cols = []
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = step
        # Wrapped: an orientation row jumps by 2 pi where its angle crosses +-pi (every true difference
        # over the step is far below pi).
        diff = fun(x + e) - fun(x - e)
        cols.append(((diff + np.pi) % (2 * np.pi) - np.pi) / (2 * step))
    return np.stack(cols, axis=1)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_constraint_jacobians_match_finite_differences(problem: JointSpaceProblem, seed: int) -> None:
    rng = np.random.default_rng(seed)
    p = problem.ws.problem
    q = rng.uniform(np.maximum(p.joint_lower, -2.5), np.minimum(p.joint_upper, 2.5))
    # Clearance rows at a few (segment, sigma) samples for the pairs nearest there.
    rows = []
    for seg, sigma in ((0, 0.5), (1, 0.25), (1, 1.0)):
        d = problem.ws.pairs.all_distances(segment_configs(p.q_start, q, seg, np.array([sigma])))[0]
        rows += [(seg, sigma, int(c)) for c in np.argsort(d)[:2] if np.isfinite(d[c]) and d[c] > 1e-2]
    problem.set_rows(rows, q)
    # Times and slacks off their tight values (q itself stays where the rows were chosen: apart shapes).
    x = problem.pack(q)
    x[q.size :] += rng.uniform(0.0, 0.1, x.size - q.size)

    def eq(y: np.ndarray) -> np.ndarray:
        problem._cache_x = None
        return problem.eq(y)

    def ineq(y: np.ndarray) -> np.ndarray:
        problem._cache_x = None
        return problem.ineq(y)

    problem._cache_x = None
    np.testing.assert_allclose(problem.eq_jac(x), _numeric(eq, x), rtol=JAC_RTOL, atol=JAC_ATOL)
    problem._cache_x = None
    analytic = problem.ineq_jac(x)
    # A clearance row is only piecewise smooth: where the closest features of a pair switch within the step
    # (an edge passing a corner), the analytic derivative is one of the one-sided ones. Where a close pair's
    # distance is strongly curved, the central difference's truncation error exceeds the tolerance (seed
    # 4745: 1.1e-3 relative); a quarter step cuts it 16-fold, and GJK's noise stays below JAC_ATOL there.
    central, forward, backward = (_numeric(ineq, x, side) for side in (0, 1, -1))
    fine = _numeric(ineq, x, step=STEP / 4)
    estimates = (central, forward, backward, fine)
    close = [np.isclose(analytic, fd, rtol=JAC_RTOL, atol=JAC_ATOL) for fd in estimates]
    bad = ~np.logical_or.reduce(close)
    assert not bad.any(), (np.argwhere(bad), analytic[bad], central[bad])


def test_rows_ask_for_the_margin_or_a_little_less_than_the_start_keeps_but_what_is_accepted(
    problem: JointSpaceProblem,
) -> None:
    """A row that the start keeps within the margin asks for a quarter margin less than it keeps, but never
    for less than the refinement accepts (DI_thred + ACCEPT_SAMPLES margins; a row at a located minimum
    everything (ACCEPT_SAMPLES - ACCEPT_MINIMA) margins less); one beyond the margin for the margin; one below
    the accepted level for that level (so a colliding start is still pushed out)."""
    p = problem.ws.problem
    rng = np.random.default_rng(3)
    q = rng.uniform(np.maximum(p.joint_lower, -2.5), np.minimum(p.joint_upper, 2.5))
    d = problem.ws.pairs.all_distances(segment_configs(p.q_start, q, 1, np.array([0.5])))[0]
    c = int(next(c for c in np.argsort(d) if np.isfinite(d[c]) and d[c] > 1e-2))
    row = (1, 0.5, c)
    margin = 0.004
    lower = ACCEPT_SAMPLES - ACCEPT_MINIMA
    # (row's distance above DI_thred [margins], at a minimum, what it asks for above DI_thred [margins]).
    for above, at_minimum, asks in (
        (0.9, False, 0.65),  # a quarter margin less than it keeps
        (0.6, False, ACCEPT_SAMPLES),  # not below the accepted level
        (0.2, False, ACCEPT_SAMPLES),  # a collision: pushed out to it
        (1.5, False, 1.0),  # beyond the margin: the margin
        (0.5, True, 0.25),
        (0.2, True, ACCEPT_MINIMA),
        (1.5, True, 1.0 - lower),
    ):
        threshold = d[c] - above * margin
        prob = JointSpaceProblem(problem.ws, problem.obj, "eq8", margin=margin)
        prob.level, prob.accepted = threshold + margin, threshold + ACCEPT_SAMPLES * margin
        prob.accepted_minima = threshold + ACCEPT_MINIMA * margin
        prob.set_rows([row], q, frozenset({row}) if at_minimum else frozenset())
        assert prob.row_levels[0] == pytest.approx(threshold + asks * margin, abs=1e-9), (above, at_minimum)
        # The inequality's value at the start: > 0 where the row may come closer, < 0 where it is pushed.
        value = prob._clearance(q)[0][0]
        assert (value > 0) == (asks < above), (above, at_minimum, value)


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_segment_configs_follow_the_two_straight_segments(seed: int) -> None:
    """Segment 0 moves arm 1 alone from the start, segment 1 arm 2 alone to the target; they meet at q_mid,
    and a batch of mixed segments is the samples one by one."""
    rng = np.random.default_rng(seed)
    qs, q = rng.uniform(-np.pi, np.pi, (2, 12))
    sigma = rng.uniform(0.0, 1.0, 9)
    seg = rng.integers(0, 2, 9)
    mixed = segment_configs(qs, q, seg, sigma)
    for k in range(9):
        np.testing.assert_array_equal(mixed[k], segment_configs(qs, q, int(seg[k]), sigma[k : k + 1])[0])
    ends = segment_configs(qs, q, np.array([0, 0, 1, 1]), np.array([0.0, 1.0, 0.0, 1.0]))
    mid = np.concatenate([q[:6], qs[6:]])
    np.testing.assert_allclose(ends, [qs, mid, mid, q], rtol=0, atol=1e-15)
    first = segment_configs(qs, q, 0, sigma)
    np.testing.assert_array_equal(first[:, 6:], np.broadcast_to(qs[6:], (9, 6)))
    np.testing.assert_allclose(first[:, :6], qs[:6] + sigma[:, None] * (q[:6] - qs[:6]), rtol=0, atol=1e-15)


@pytest.mark.parametrize("joint", [6, 9, 11])
@pytest.mark.parametrize("end", [-np.pi, np.pi])
def test_projection_keeps_an_arm2_joint_at_its_limit_on_its_own_side(
    problem: JointSpaceProblem, joint: int, end: float
) -> None:
    """An arm-2 joint at -pi (+pi) with limits +-pi comes back from the projection at -pi (+pi), not at the
    IK's other end of (-pi, pi]: the same configuration, but a motion from the start the other way round
    (such steps were refused until refinements stalled at their starts on scene C)."""
    ws = problem.ws
    rng = np.random.default_rng(joint)
    q = rng.uniform(-2.5, 2.5, 12)
    q[joint] = end
    # The task pose that q reaches, so that q itself is one of arm 2's IK solutions there.
    T3 = ws.robot.fk(q)[1]
    lo = np.full(12, -np.pi)
    problem_at_q = dataclasses.replace(ws.problem, target=T3, joint_lower=lo, joint_upper=-lo)
    ws_at_q = dataclasses.replace(ws, problem=problem_at_q)
    out = project_arm2(ws_at_q, q)
    assert out is not None
    np.testing.assert_allclose(out, q, rtol=0, atol=1e-9)


def test_orientation_rows_have_finite_gradients_at_gimbal_lock() -> None:
    """At beta = +-pi/2, Eq. 2's alpha and gamma are not differentiable (0/0); their gradients are 0 there,
    never NaN (SLSQP would take a NaN row's step)."""
    from taccs.kinematics.pose import zyx_angles_with_gradients

    w = np.random.default_rng(0).normal(size=(6, 3))
    for beta in (np.pi / 2, -np.pi / 2):
        c, s = np.cos(beta), np.sin(beta)
        R = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
        angles, grads = zyx_angles_with_gradients(R, w)
        assert angles[1] == pytest.approx(beta)
        assert np.all(np.isfinite(grads))
    # Exactly singular (cos beta = 0 in floating point, as the solve's iterates can be): still finite.
    R = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    assert np.all(np.isfinite(zyx_angles_with_gradients(R, w)[1]))


@pytest.mark.parametrize("split", [(0.8, -0.3), (-1.2, 1.6), (0.0, 0.4)])
def test_projection_keeps_the_solves_split_at_arm2s_singular_wrist(
    problem: JointSpaceProblem, split: tuple[float, float]
) -> None:
    """At arm 2's wrist singularity (J5 = 0) the IK picks J4 = 0 and puts the whole rotation in J6; the
    projection keeps the solve's own split of it between J4 and J6 (Newton steps onto the pose), with FK
    within 1e-10 of the task pose. On a random scene the IK's split moved J4 and J6 by 1.5 rad at every
    step, and each step was refused as dearer."""
    from taccs.description.joints import ARM2

    ws = problem.ws
    q = np.random.default_rng(7).uniform(-1.5, 1.5, 12)
    q[9], q[10], q[11] = split[0], 0.0, split[1]
    T3 = ws.robot.fk(q)[1]
    ws_at_q = dataclasses.replace(ws, problem=dataclasses.replace(ws.problem, target=T3))
    q_solve = q + np.r_[np.zeros(6), 1e-9 * np.ones(6)]  # a solve ends a little off the pose
    out = project_arm2(ws_at_q, q_solve)
    assert out is not None
    np.testing.assert_allclose(out[ARM2], q[ARM2], rtol=0, atol=1e-6)
    assert np.abs(ws.robot.fk(out)[1] - T3).max() < 1e-10


def test_newton_to_pose_converges_to_machine_precision_off_the_singularity() -> None:
    """From 1e-4 rad off a configuration the steps reach its pose to 1e-13 (Pinocchio's FK of the arm as the
    reference pose), and at a singular wrist they leave the tied joints' split where it was."""
    import taccs
    from taccs.kinematics.newton import newton_to_pose

    arm = taccs.load_robot().arm2
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(-2.0, 2.0, 6)
        q[4] = rng.choice([-1.0, 1.0]) * rng.uniform(0.3, 2.0)  # away from J5 = 0
        goal = arm.fk(q)
        out, error = newton_to_pose(arm.screws, arm.home, goal, q + rng.normal(0.0, 1e-4, 6))
        assert error < 1e-13
        np.testing.assert_allclose(out, q, rtol=0, atol=1e-9)
    q = np.array([0.3, -0.5, 1.1, 0.9, 0.0, -0.2])
    out, error = newton_to_pose(arm.screws, arm.home, arm.fk(q), q + 1e-9)
    assert error < 1e-10 and abs(out[3] - q[3]) < 1e-6
