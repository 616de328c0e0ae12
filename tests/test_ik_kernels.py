"""The compiled IK kernels (taccs.kinematics._compiled_ik) against their references: the scalar Python
single-pose IK (taccs.kinematics._scalar_ik) and the numpy batched IK, to 1e-12 rad, singular poses
included; and the same refusals of bad poses (NaN, inf, not rigid) with the same error types and messages."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from taccs._jit import LazyKernel
from taccs.errors import InvalidTransformError
from taccs.kinematics import _ik_kernels
from taccs.kinematics.ik import ik, ik_batch, ik_batch_reference, ik_reference
from taccs.kinematics.robot import Arm, load_robot
from taccs.kinematics.screws import check_transform

KERNEL_TOL = 1e-12  # rad: the kernels repeat the references' arithmetic; only atan2 may round differently
N_POSES = 1500  # random poses per arm and limit set

#: joint values where branches meet or sub-problems degenerate (hypothesis and the seeded draws use them)
SPECIAL = (0.0, np.pi / 2, -np.pi / 2, np.pi, -np.pi, 1e-7, 2e-7, 1e-12, 1e-9, -1e-13)


@pytest.fixture(scope="module")
def robot():
    return load_robot()


@pytest.fixture(scope="module", autouse=True)
def compiled():
    """Every test here runs the compiled kernels (compiled now if numba's cache is cold)."""
    assert _ik_kernels.wait_all(), "numba is a dependency: the compiled IK must be available"


def _limited(a: Arm, half_range: float) -> Arm:
    return Arm.from_screws(
        a.name, a.screws, a.home, lower=np.full(6, -half_range), upper=np.full(6, half_range)
    )


def _shoulder_singular_q(a: Arm, q3: float) -> np.ndarray:
    """q with the wrist centre on the J1 axis: l3 sin(q2) + l4 sin(q2 + q3) = 0."""
    g = a.geometry
    l3 = np.linalg.norm(g.points[2] - g.shoulder)
    l4 = np.linalg.norm(g.wrist - g.points[2])
    q2 = np.arctan2(-l4 * np.sin(q3), l3 + l4 * np.cos(q3))
    return np.array([0.8, q2, q3, 0.3, 0.6, -1.2])


def _test_configurations(a: Arm, rng: np.random.Generator, n: int) -> np.ndarray:
    """Random q, half of them with some joints at SPECIAL values, plus singular wrists, shoulders, elbows."""
    q = rng.uniform(-np.pi, np.pi, (n, 6))
    mask = (rng.random((n, 6)) < 0.5) & (np.arange(n) % 2 == 0)[:, None]
    q[mask] = rng.choice(np.array(SPECIAL), mask.sum())
    extra = [np.array([0.4, -0.7, 1.1, 0.9, q5, -0.5]) for q5 in (0.0, np.pi, 1e-13, 1e-12, 3e-12)]
    extra += [_shoulder_singular_q(a, q3) for q3 in (1.0, -2.0, 0.0)]
    extra += [np.array([0.3, 0.5, 0.0, -0.4, 1.0, 2.0]), np.zeros(6)]
    return np.vstack([q, extra])


def _assert_same(fast: np.ndarray, ref: np.ndarray) -> None:
    """Same shape, same order, equal to KERNEL_TOL."""
    assert fast.shape == ref.shape
    assert fast.dtype == np.float64
    if fast.size:
        assert np.abs(fast - ref).max() <= KERNEL_TOL


def _assert_same_slots(fast: tuple, ref: tuple) -> None:
    (q, valid), (q_ref, valid_ref) = fast, ref
    np.testing.assert_array_equal(valid, valid_ref)
    np.testing.assert_array_equal(np.isnan(q), np.isnan(q_ref))
    assert np.isnan(q[~valid]).all()
    if valid.any():
        assert np.abs(q[valid] - q_ref[valid]).max() <= KERNEL_TOL


@pytest.mark.parametrize("arm", ["arm1", "arm2"])
@pytest.mark.parametrize("half_range", [np.pi, 2.0, 0.8])
def test_compiled_arm_ik_equals_references(robot, arm, half_range):
    """Arm.ik, ik() and ik_batch (compiled) against the scalar and the numpy references, the limits cutting
    no, some, or most branches."""
    a = _limited(getattr(robot, arm), half_range)
    rng = np.random.default_rng(40 if arm == "arm1" else 41)
    T = a.fk(_test_configurations(a, rng, N_POSES))
    counts = np.zeros(9, int)
    for Ti in T:
        ref = a._ik_reference(Ti)
        _assert_same(a.ik(Ti), ref)
        counts[len(ref)] += 1
    _assert_same(ik(a.geometry, T[0], a.lower, a.upper), ik_reference(a.geometry, T[0], a.lower, a.upper))
    _assert_same_slots(a.ik_batch(T), ik_batch_reference(a.geometry, T, a.lower, a.upper))
    _assert_same_slots(
        ik_batch(a.geometry, T, a.lower, a.upper, check=False),
        ik_batch_reference(a.geometry, T, a.lower, a.upper, check=False),
    )
    if half_range == np.pi:
        assert counts[8] > 0.5 * len(T) and counts[1:8].sum() > 0  # generic and singular poses
    else:
        assert counts[0] > 0 and counts[1:8].sum() > 0  # the limits cut some branches


@settings(max_examples=300, deadline=None)
@given(
    st.lists(
        st.one_of(st.floats(-np.pi, np.pi, allow_nan=False), st.sampled_from(SPECIAL)), min_size=6, max_size=6
    ),
    st.sampled_from(["arm1", "arm2"]),
)
@example(q=[0.0, 0.0, 6.103515625e-05, 1.0, 0.0078125, 0.0], arm="arm1")  # near-stretched elbow and wrist
@example(q=[0.0, 0.0, 0.0, 0.0, 0.0, 0.0], arm="arm2")  # stretched, wrist and shoulder singular
def test_hypothesis_compiled_equals_reference(robot, q, arm):
    a = getattr(robot, arm)
    T = a.fk(np.array(q))
    _assert_same(a.ik(T), a._ik_reference(T))
    _assert_same_slots(a.ik_batch(T), ik_batch_reference(a.geometry, T, a.lower, a.upper))


def test_compiled_robot_ik_equals_references(robot):
    """Robot.ik (64 combinations) and Robot.ik_batch, per-pose and shared task poses, reachable or not."""
    rng = np.random.default_rng(42)
    q12 = np.hstack([_test_configurations(robot.arm1, rng, 400), _test_configurations(robot.arm2, rng, 400)])
    T2, T3 = robot.fk(q12)
    T3_far = T3[0].copy()
    T3_far[:3, 3] += (9.0, 0.0, 0.0)  # no arm-2 solution for any T2
    for i in range(len(T2)):
        _assert_same(robot.ik(T2[i], T3[i]), robot._ik_reference(T2[i], T3[i]))
    _assert_same(robot.ik(T2[0], T3_far), robot._ik_reference(T2[0], T3_far))
    for target in (T3, T3[0], T3[:1], T3_far):
        _assert_same_slots(robot.ik_batch(T2, target), robot._ik_batch_reference(T2, target))
    _assert_same_slots(robot.ik_batch(T2[0], T3[0]), robot._ik_batch_reference(T2[0], T3[0]))


BAD_POSES = [
    ("nan", lambda T: np.where(np.eye(4, dtype=bool), np.nan, T)),
    ("inf", lambda T: np.where(np.eye(4, dtype=bool), np.inf, T)),
    ("-inf in p", lambda T: T + np.array([[0, 0, 0, -np.inf], [0] * 4, [0] * 4, [0] * 4])),
    ("scaled", lambda T: T @ np.diag([1.0, 1.0, 1.0 + 2e-9, 1.0])),
    ("reflection", lambda T: T @ np.diag([1.0, 1.0, -1.0, 1.0])),
    ("bottom row", lambda T: T + np.array([[0] * 4] * 3 + [[0, 0, 1e-8, 0]])),
    ("huge", lambda T: T * 1e100),
]


@pytest.mark.parametrize(("label", "mutate"), BAD_POSES, ids=[b[0] for b in BAD_POSES])
def test_compiled_paths_refuse_bad_poses_as_before(robot, label, mutate):
    """Every compiled entry point refuses what check_transform refuses, with the same error and message."""
    good = robot.arm1.fk(np.array([0.3, -0.2, 0.5, 0.1, 0.4, -0.6]))
    bad = mutate(good)

    def message(T, name):
        with pytest.raises(InvalidTransformError) as exc:
            check_transform(T, name)
        return str(exc.value)

    for call in (robot.arm1.ik, lambda T: ik(robot.arm2.geometry, T, robot.arm2.lower, robot.arm2.upper)):
        with pytest.raises(InvalidTransformError) as got:
            call(bad)
        assert str(got.value) == message(bad, "T_ee_in_base")
    batch = np.stack([good, good, bad])
    with pytest.raises(InvalidTransformError, match=r"T_ee_in_base\[2\]") as got:
        robot.arm1.ik_batch(batch)
    assert str(got.value) == message(batch, "T_ee_in_base")
    for args, name in (((bad, good), "T_2_in_1"), ((good, bad), "T_3_in_1"), ((bad, bad), "T_2_in_1")):
        with pytest.raises(InvalidTransformError) as got:
            robot.ik(*args)
        assert str(got.value) == message(bad, name)
    for args, name in (((batch, good), "T_2_in_1"), ((np.stack([good] * 3), batch), "T_3_in_1")):
        with pytest.raises(InvalidTransformError) as got:
            robot.ik_batch(*args)
        assert str(got.value) == message(batch, name)


def test_rigid_pose_whose_entries_overflow_a_sum_is_solved(robot):
    """A rigid transform with a translation of 1.5e308 m passes check_transform but not the kernels'
    finiteness test (an overflowing sum): the references decide, and find it out of reach."""
    T = np.eye(4)
    T[:3, 3] = (1.5e308, 1.5e308, 0.0)
    check_transform(T)
    assert robot.arm1.ik(T).shape == (0, 6)
    assert robot.ik(T, np.eye(4)).shape == (0, 12)
    assert robot.ik(np.eye(4), T).shape == (0, 12)
    for q, valid in (robot.arm1.ik_batch(np.stack([np.eye(4), T])), robot.ik_batch(np.stack([T, T]), T)):
        assert not valid[-1].any() and np.isnan(q[-1]).all()


def test_compiled_paths_take_array_likes(robot):
    """Lists, Fortran-ordered, strided and integer arrays go through the same kernel with the same result."""
    a = robot.arm2
    T = a.fk(np.array([0.1, -0.4, 0.9, 0.2, 0.7, -1.0]))
    ref = a._ik_reference(T)
    for other in (T.tolist(), np.asfortranarray(T), np.stack([T, T], axis=-1)[..., 1]):
        np.testing.assert_array_equal(a.ik(other), ref)
        _assert_same(robot.ik(other, other), robot._ik_reference(T, T))
    np.testing.assert_array_equal(a.ik(np.eye(4, dtype=int)), a._ik_reference(np.eye(4)))
    batch = np.stack([T, T, T])
    ref_b = ik_batch_reference(a.geometry, batch, a.lower, a.upper)
    for other in (batch.tolist(), np.asfortranarray(batch), batch[::-1]):
        _assert_same_slots(a.ik_batch(other), ref_b)
    with pytest.raises(InvalidTransformError, match="shape"):
        a.ik(batch)


def test_lazy_kernel_serves_none_when_disabled(monkeypatch):
    """TACCS_KERNELS=numpy: a kernel not yet loaded stays unloaded, and the callers use the references."""
    monkeypatch.setenv("TACCS_KERNELS", "numpy")
    lazy = LazyKernel("taccs.kinematics._compiled_ik", "arm_pose", "test", "int64(float64)")
    assert lazy.get() is None
    assert lazy.wait() is None


def _fake_compiles(monkeypatch, spare_core: bool) -> list[str]:  # noqa: ANN001
    """Compile children that start nothing: returns the list of the modules they were started for."""
    from taccs import _jit

    class FakeProc:
        returncode = None

        def poll(self):
            return self.returncode

        def wait(self):
            self.returncode = 0
            return 0

    started: list[str] = []

    def fake_spawn(self):
        self._proc = FakeProc()
        started.append(self.module)
        return True

    monkeypatch.setattr(_jit.CompileProcess, "_spawn", fake_spawn)
    monkeypatch.setattr(_jit, "_QUEUE", [])
    monkeypatch.setattr(_jit, "_RUNNING", [None])
    monkeypatch.setattr(_jit.atexit, "register", lambda fn: None)
    monkeypatch.setattr(_jit, "_STATE", {"first_queued": None, "defer": False})
    monkeypatch.setattr(_jit, "_spare_core", lambda: spare_core)
    return started


def test_compile_children_run_one_at_a_time_most_urgent_first(monkeypatch):
    """One child at a time; a queued group starts when the running one has exited, lower priority first."""
    from taccs import _jit

    started = _fake_compiles(monkeypatch, spare_core=True)
    first = _jit.CompileProcess("first", (), priority=1)
    late = _jit.CompileProcess("late", (), priority=1)
    urgent = _jit.CompileProcess("urgent", (), priority=0)
    assert first.start() and late.start() and urgent.start()
    assert started == ["first"]
    assert not urgent.finished()
    first._proc.wait()
    urgent._next_poll = 0.0
    assert not urgent.finished()  # started now
    assert started == ["first", "urgent"]
    late.wait()
    assert started == ["first", "urgent", "late"] and late.finished()


def test_compile_children_wait_when_no_core_is_spare(monkeypatch):
    """No spare core: the child starts only after DEFER_SECONDS (or at once for a caller that waits)."""
    from taccs import _jit

    started = _fake_compiles(monkeypatch, spare_core=False)
    clock = [100.0]
    monkeypatch.setattr(_jit.time, "monotonic", lambda: clock[0])
    group = _jit.CompileProcess("group", ())
    assert group.start() and started == []
    clock[0] += _jit.DEFER_SECONDS / 2
    assert not group.finished() and started == []
    clock[0] += _jit.DEFER_SECONDS
    assert not group.finished() and started == ["group"]
    other = _jit.CompileProcess("other", ())
    monkeypatch.setattr(_jit, "_STATE", {"first_queued": None, "defer": False})
    monkeypatch.setattr(_jit, "_RUNNING", [None])
    assert other.start() and started == ["group"]
    other.wait()
    assert started == ["group", "other"]
