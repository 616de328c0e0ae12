"""Tests of taccs.trajectory.quintic: Eq. 9, its closed-form peaks, T_min and effort (one arm)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from taccs.trajectory.quintic import (
    LIMIT_RTOL,
    effort_integral,
    min_duration,
    peak_acceleration,
    peak_velocity,
    quintic_acceleration,
    quintic_coefficients,
    quintic_position,
    quintic_velocity,
    s,
    s_ddot,
    s_dot,
    s_inverse,
    within_limits,
)

EXACT = 1e-12  # closed forms evaluated two ways
DENSE_REL = 1e-6  # dense sampling (200k points) of a smooth peak
FD_REL = 1e-6  # central finite differences, step 1e-5 T
QUAD_REL = 1e-9  # scipy quad of a polynomial
V_MAX = np.radians(120.0)  # Table 4 limits
A_MAX = np.radians(200.0)

angles = st.lists(st.floats(-np.pi, np.pi), min_size=6, max_size=6).map(np.array)
durations = st.floats(0.2, 20.0)


def _random_arm(rng: np.random.Generator, n: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    shape = (6,) if n is None else (n, 6)
    return rng.uniform(-np.pi, np.pi, shape), rng.uniform(-np.pi, np.pi, shape)


# ------------------------------------------------------------------------------------------------ s(tau)
def test_s_boundary_values_and_derivatives():
    assert s(0.0) == 0.0 and s(1.0) == 1.0
    for fn in (s_dot, s_ddot):
        assert fn(0.0) == 0.0 and fn(1.0) == 0.0
    tau = np.linspace(0.0, 1.0, 1001)
    assert np.all(np.diff(s(tau)) > 0.0)
    # Held outside [0, 1]: at rest before and after the motion.
    assert s(-0.5) == 0.0 and s(1.5) == 1.0 and s_dot(1.5) == 0.0 and s_ddot(-0.1) == 0.0


def test_s_inverse_round_trip():
    sigma = np.linspace(0.0, 1.0, 2001)
    tau = s_inverse(sigma)
    np.testing.assert_allclose(s(tau), sigma, atol=1e-14)
    assert np.all(np.diff(tau) > 0.0)
    with pytest.raises(ValueError, match="sigma"):
        s_inverse(np.array([0.5, 1.2]))


# ------------------------------------------------------------------------------------------------ one arm
@settings(max_examples=40, deadline=None)
@given(theta_s=angles, theta_e=angles, T=durations)
def test_boundary_conditions_eq9(theta_s, theta_e, T):
    np.testing.assert_allclose(quintic_position(theta_s, theta_e, T, 0.0), theta_s, atol=EXACT)
    np.testing.assert_allclose(quintic_position(theta_s, theta_e, T, T), theta_e, atol=EXACT)
    for fn in (quintic_velocity, quintic_acceleration):
        np.testing.assert_allclose(fn(theta_s, theta_e, T, np.array([0.0, T])), 0.0, atol=EXACT)


def test_matches_eq9_polynomial_coefficients():
    """Oracle: numpy.polyval of the printed coefficients a1..a6 of Eq. 9 and of their derivatives."""
    rng = np.random.default_rng(0)
    theta_s, theta_e = _random_arm(rng)
    T = 3.7
    t = np.linspace(0.0, T, 57)
    coef = quintic_coefficients(theta_s, theta_e, T)  # (6, 6), highest power first
    d = theta_e - theta_s
    np.testing.assert_allclose(coef[:, 0], 6 * d / T**5, rtol=EXACT)
    np.testing.assert_allclose(coef[:, 5], theta_s, rtol=EXACT)
    pos = np.stack([np.polyval(c, t) for c in coef], axis=-1)
    vel = np.stack([np.polyval(np.polyder(c), t) for c in coef], axis=-1)
    acc = np.stack([np.polyval(np.polyder(c, 2), t) for c in coef], axis=-1)
    np.testing.assert_allclose(quintic_position(theta_s, theta_e, T, t), pos, atol=EXACT)
    np.testing.assert_allclose(quintic_velocity(theta_s, theta_e, T, t), vel, atol=EXACT)
    np.testing.assert_allclose(quintic_acceleration(theta_s, theta_e, T, t), acc, atol=EXACT)


def test_shapes_scalar_vector_and_swarm():
    rng = np.random.default_rng(1)
    theta_s, theta_e = _random_arm(rng)
    assert quintic_position(theta_s, theta_e, 2.0, 1.0).shape == (6,)
    assert quintic_position(theta_s, theta_e, 2.0, np.linspace(0, 2, 5)).shape == (5, 6)
    S, E = _random_arm(rng, 4)
    T = rng.uniform(1, 3, 4)
    out = quintic_velocity(S, E, T, np.linspace(0, 1, 7))
    assert out.shape == (4, 7, 6)
    for k in range(4):
        np.testing.assert_allclose(
            out[k], quintic_velocity(S[k], E[k], T[k], np.linspace(0, 1, 7)), rtol=EXACT
        )


@settings(max_examples=25, deadline=None)
@given(theta_s=angles, theta_e=angles, T=durations)
def test_peaks_match_dense_sampling(theta_s, theta_e, T):
    t = np.linspace(0.0, T, 200_001)
    v_dense = np.abs(quintic_velocity(theta_s, theta_e, T, t)).max(axis=0)
    a_dense = np.abs(quintic_acceleration(theta_s, theta_e, T, t)).max(axis=0)
    d = np.abs(theta_e - theta_s)
    np.testing.assert_allclose(peak_velocity(theta_s, theta_e, T), 15 * d / (8 * T), rtol=EXACT)
    np.testing.assert_allclose(
        peak_acceleration(theta_s, theta_e, T), 10 * d / (np.sqrt(3) * T**2), rtol=EXACT
    )
    np.testing.assert_allclose(v_dense, peak_velocity(theta_s, theta_e, T), rtol=DENSE_REL, atol=1e-15)
    np.testing.assert_allclose(a_dense, peak_acceleration(theta_s, theta_e, T), rtol=DENSE_REL, atol=1e-15)
    # No sample exceeds the closed-form peak.
    assert np.all(v_dense <= peak_velocity(theta_s, theta_e, T) * (1 + EXACT) + 1e-15)


def test_derivatives_match_finite_differences():
    rng = np.random.default_rng(2)
    theta_s, theta_e = _random_arm(rng)
    T = 2.5
    h = 1e-5 * T
    t = np.linspace(0.05 * T, 0.95 * T, 31)
    fd_v = (quintic_position(theta_s, theta_e, T, t + h) - quintic_position(theta_s, theta_e, T, t - h)) / (
        2 * h
    )
    fd_a = (quintic_velocity(theta_s, theta_e, T, t + h) - quintic_velocity(theta_s, theta_e, T, t - h)) / (
        2 * h
    )
    scale_v = np.abs(theta_e - theta_s).max() / T
    np.testing.assert_allclose(quintic_velocity(theta_s, theta_e, T, t), fd_v, atol=FD_REL * scale_v)
    np.testing.assert_allclose(quintic_acceleration(theta_s, theta_e, T, t), fd_a, atol=FD_REL * scale_v / T)


def test_min_duration_makes_a_limit_exactly_active():
    rng = np.random.default_rng(3)
    S, E = _random_arm(rng, 200)
    T = min_duration(S, E, V_MAX, A_MAX)
    assert T.shape == (200,)
    ratio_v = peak_velocity(S, E, T).max(axis=-1) / V_MAX
    ratio_a = peak_acceleration(S, E, T).max(axis=-1) / A_MAX
    active = np.maximum(ratio_v, ratio_a)
    np.testing.assert_allclose(active, 1.0, rtol=EXACT)
    assert np.all(within_limits(S, E, T, V_MAX, A_MAX))
    assert not np.any(within_limits(S, E, T * (1 - 10 * LIMIT_RTOL), V_MAX, A_MAX))
    # Batched result equals the per-arm one; per-joint limits work as well.
    for k in range(5):
        assert min_duration(S[k], E[k], V_MAX, A_MAX) == pytest.approx(T[k], rel=EXACT)
    per_joint = min_duration(S, E, np.full(6, V_MAX), np.full(6, A_MAX))
    np.testing.assert_allclose(per_joint, T, rtol=EXACT)


def test_min_duration_closed_form_example():
    # A 95 deg stroke (docs/decisions.md, Energy term): velocity limit 120 deg/s gives 15*95/(8*120) s,
    # acceleration
    # limit 200 deg/s^2 gives sqrt(10*95/(sqrt(3)*200)) s; the larger wins.
    d = np.radians(95.0)
    expected = max(15 * 95 / (8 * 120), np.sqrt(10 * 95 / (np.sqrt(3) * 200)))
    got = min_duration(np.zeros(6), np.array([d, 0, 0, 0, 0, 0]), V_MAX, A_MAX)
    assert got == pytest.approx(expected, rel=EXACT)
    assert min_duration(np.ones(6), np.ones(6), V_MAX, A_MAX) == 0.0


def test_within_limits_joint_range():
    S = np.zeros(6)
    E = np.array([1.0, 0, 0, 0, 0, 0])
    assert within_limits(S, E, 10.0, V_MAX, A_MAX, -np.pi, np.pi)
    assert not within_limits(S, E, 10.0, V_MAX, A_MAX, -np.pi, 0.5)
    assert not within_limits(S, E, 0.1, V_MAX, A_MAX)


@settings(max_examples=20, deadline=None)
@given(theta_s=angles, theta_e=angles, T=durations)
def test_effort_integral_matches_quadrature(theta_s, theta_e, T):
    got = effort_integral(theta_s, theta_e, T)
    for i in range(6):
        ref, _ = quad(lambda t, i=i: quintic_velocity(theta_s, theta_e, T, t)[i] ** 2, 0.0, T, epsabs=1e-14)
        assert got[i] == pytest.approx(ref, rel=QUAD_REL, abs=1e-13)


def test_invalid_inputs_raise():
    z, o = np.zeros(6), np.ones(6)
    with pytest.raises(ValueError, match="duration"):
        quintic_position(z, o, 0.0, 0.5)
    with pytest.raises(ValueError, match="duration"):
        peak_velocity(z, o, -1.0)
    with pytest.raises(ValueError, match="v_max"):
        min_duration(z, o, 0.0, A_MAX)
    with pytest.raises(ValueError, match="a_max"):
        min_duration(z, o, V_MAX, np.ones(5))
    # An arm that does not move may have T = 0.
    np.testing.assert_allclose(quintic_position(o, o, 0.0, 0.3), o)
