"""Tests of taccs.trajectory.motion: the motion as segments (Section 4: arm 1, then arm 2), Eq. 9 per
segment."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from taccs.description.joints import ARM1, ARM2
from taccs.trajectory.motion import Motion, Segment, fastest_two_arm_times, two_arm_segments
from taccs.trajectory.quintic import min_duration, quintic_position, segment_samples

EXACT = 1e-12
DENSE_REL = 1e-6
V_MAX = np.radians(120.0)
A_MAX = np.radians(200.0)


def _motion(seed: int = 4, t_a1: float = 2.3, t_a2: float = 1.7) -> tuple[Motion, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    qs, qt = rng.uniform(-np.pi, np.pi, 12), rng.uniform(-np.pi, np.pi, 12)
    return Motion.two_arm(qs, qt, t_a1, t_a2), qs, qt


def test_two_arm_motion_sequencing():
    m, qs, qt = _motion()
    t_a1 = m.durations[0]
    assert m.duration == pytest.approx(4.0)
    np.testing.assert_allclose(m.sample(0.0).q, qs, atol=EXACT)
    np.testing.assert_allclose(m.sample(m.duration).q, qt, atol=EXACT)
    mid = m.sample(t_a1)
    np.testing.assert_allclose(mid.q, np.concatenate([qt[ARM1], qs[ARM2]]), atol=EXACT)
    np.testing.assert_allclose(mid.v, 0.0, atol=EXACT)
    np.testing.assert_allclose(mid.a, 0.0, atol=EXACT)
    t1 = np.linspace(0.0, t_a1, 50)
    during1 = m.sample(t1)
    assert during1.q.shape == (50, 12)
    np.testing.assert_allclose(during1.q[:, ARM2], np.broadcast_to(qs[ARM2], (50, 6)))
    np.testing.assert_allclose(during1.v[:, ARM2], 0.0)
    np.testing.assert_allclose(during1.q[:, ARM1], quintic_position(qs[ARM1], qt[ARM1], t_a1, t1), atol=EXACT)
    t2 = np.linspace(t_a1, m.duration, 50)
    during2 = m.sample(t2)
    np.testing.assert_allclose(during2.q[:, ARM1], np.broadcast_to(qt[ARM1], (50, 6)), atol=EXACT)
    np.testing.assert_allclose(during2.a[:, ARM1], 0.0, atol=EXACT)
    np.testing.assert_allclose(
        during2.q[:, ARM2], quintic_position(qs[ARM2], qt[ARM2], m.durations[1], t2 - t_a1), atol=EXACT
    )


def test_velocity_matches_finite_differences():
    m, _, _ = _motion(5)
    h = 1e-6
    t = np.linspace(0.1, m.duration - 0.1, 41)
    fd = (m.sample(t + h).q - m.sample(t - h).q) / (2 * h)
    np.testing.assert_allclose(m.sample(t).v, fd, atol=1e-6)


def test_geometric_samples_do_not_depend_on_the_times():
    m, qs, qt = _motion(6)
    n = 9
    q, t = m.path_samples(n)
    assert q.shape == (2 * n - 1, 12) and t[0] == 0.0 and t[-1] == m.duration
    assert np.all(np.diff(t) > 0.0)
    np.testing.assert_allclose(m.sample(t).q, q, atol=1e-12)
    np.testing.assert_allclose(q[:n, ARM1], segment_samples(qs[ARM1], qt[ARM1], n), atol=1e-12)
    np.testing.assert_allclose(q[n - 1 :, ARM2], segment_samples(qs[ARM2], qt[ARM2], n), atol=1e-12)
    slower = Motion.two_arm(qs, qt, 7.0, 11.0)
    np.testing.assert_allclose(slower.path_samples(n)[0], q, atol=1e-12)


def test_peaks_limits_and_validation():
    m, qs, qt = _motion(7)
    t = np.linspace(0.0, m.duration, 100_001)
    smp = m.sample(t)
    np.testing.assert_allclose(np.abs(smp.v).max(axis=0), m.peak_velocity(), rtol=DENSE_REL)
    np.testing.assert_allclose(np.abs(smp.a).max(axis=0), m.peak_acceleration(), rtol=1e-4)
    assert m.path_length == pytest.approx(np.abs(qt - qs).sum())
    with pytest.raises(ValueError, match=r"t must lie in"):
        m.sample(m.duration + 0.1)
    with pytest.raises(ValueError, match="duration"):
        Motion.two_arm(qs, qt, 0.0, 1.0)
    with pytest.raises(ValueError, match="q_to"):
        Segment(qs, np.zeros(5), 1.0)
    with pytest.raises(ValueError, match="does not start where"):
        Motion((Segment(qs, qt, 1.0), Segment(qs, qt, 1.0)))


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 10_000))
def test_fastest_times_meet_the_limits_exactly(seed):
    rng = np.random.default_rng(seed)
    qs, qt = rng.uniform(-np.pi, np.pi, 12), rng.uniform(-np.pi, np.pi, 12)
    v, a = np.full(12, V_MAX), np.full(12, A_MAX)
    t = fastest_two_arm_times(qs, qt, v, a)
    assert t[0] == pytest.approx(float(min_duration(qs[ARM1], qt[ARM1], V_MAX, A_MAX)), rel=1e-15)
    m = Motion.two_arm(qs, qt, *t)
    assert m.within_limits(v, a)
    assert not Motion.two_arm(qs, qt, *(t * (1 - 1e-6))).within_limits(v, a)
    (a0, a1), (b0, b1) = two_arm_segments(qs, qt)
    np.testing.assert_array_equal(a1, b0)
    np.testing.assert_array_equal(a0, qs)
    np.testing.assert_array_equal(b1, qt)
