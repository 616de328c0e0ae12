"""Quintic rest-to-rest joint trajectories (Eq. 9) and the two-arm motion of TACCS.

Every joint of one arm follows the quintic time scaling of Eq. 9 over the arm's motion time ``T``::

    S(t) = theta_S + (theta_E - theta_S) s(t / T),     s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5,

which is Eq. 9 with a1 = 6 d / T^5, a2 = -15 d / T^4, a3 = 10 d / T^3, a4 = a5 = 0, a6 = theta_S
(d = theta_E - theta_S). Because all joints of an arm share ``T`` and the same ``s``, the arm moves along the
straight joint-space segment from ``theta_S`` to ``theta_E`` whatever ``T`` is; ``T`` only decides how fast.
So the geometric questions (joint range, clearance along the motion) depend on the segment alone, and the
kinematic ones (peak velocity / acceleration) have closed forms:

    max |S'(t)|  = 15 |d| / (8 T)                 at tau = 1/2,
    max |S''(t)| = 10 |d| / (sqrt(3) T^2)         at tau = 1/2 -+ 1/(2 sqrt(3)),
    integral_0^T S'(t)^2 dt = (10/7) d^2 / T.

The whole two-arm motion (arm 1 first, then arm 2) is :class:`taccs.trajectory.motion.Motion`.

Units: rad, rad/s, rad/s^2, s. Batch axes come first; a single arm configuration has shape ``(6,)``, a
swarm of them ``(N, 6)`` with one motion time per row ``(N,)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "ACCELERATION_PEAK_FACTOR",
    "EFFORT_FACTOR",
    "LIMIT_RTOL",
    "VELOCITY_PEAK_FACTOR",
    "effort_integral",
    "min_duration",
    "peak_acceleration",
    "peak_velocity",
    "quintic_coefficients",
    "quintic_acceleration",
    "quintic_position",
    "quintic_velocity",
    "s",
    "s_ddot",
    "s_dot",
    "s_inverse",
    "segment_samples",
    "within_limits",
]

#: max over tau of |ds/dtau| (at tau = 1/2): peak |v| = 15 d / (8 T).
VELOCITY_PEAK_FACTOR = 15.0 / 8.0
#: max over tau of |d2s/dtau2| (at tau = 1/2 -+ 1/(2 sqrt 3)): peak |a| = 10 d / (sqrt(3) T^2).
ACCELERATION_PEAK_FACTOR = 10.0 / np.sqrt(3.0)
#: integral over [0, 1] of (ds/dtau)^2 = 900 B(5, 5): integral of v^2 dt = (10/7) d^2 / T.
EFFORT_FACTOR = 10.0 / 7.0

# Newton on s(tau) = sigma converges to machine precision from the linear guess in a handful of steps
# (s is monotone with s' > 0 inside (0, 1)); the bisection safeguard keeps it there near the flat ends.
_S_INVERSE_ITERATIONS = 60
_S_INVERSE_TOL = 1e-15
# Relative slack of the limit checks, so that T = min_duration(...) (the limit exactly active) is accepted
# despite the last-bit rounding of 15 d / (8 T) and 10 d / (sqrt(3) T^2).
LIMIT_RTOL = 1e-9


# ----------------------------------------------------------------------------------------------------------
# Normalised time scaling s(tau), tau = t / T in [0, 1]
# ----------------------------------------------------------------------------------------------------------
def s(tau: ArrayLike) -> NDArray[np.float64]:
    """Normalised quintic path parameter s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 (Eq. 9 divided by d).

    Args:
        tau: normalised time t / T, any shape. Values outside [0, 1] are held at s(0) = 0 / s(1) = 1
            (the arm is at rest before and after its motion).

    Returns:
        s, same shape as ``tau``, in [0, 1].
    """
    tau = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
    return tau**3 * (10.0 + tau * (-15.0 + 6.0 * tau))


def s_dot(tau: ArrayLike) -> NDArray[np.float64]:
    """ds/dtau = 30 tau^2 (1 - tau)^2 (zero outside [0, 1]); multiply by d / T for the joint velocity."""
    tau = np.asarray(tau, dtype=float)
    inside = (tau > 0.0) & (tau < 1.0)
    return np.where(inside, 30.0 * tau**2 * (1.0 - tau) ** 2, 0.0)


def s_ddot(tau: ArrayLike) -> NDArray[np.float64]:
    """d2s/dtau2 = 60 tau (1 - tau)(1 - 2 tau) (zero outside [0, 1]); times d / T^2 for the acceleration."""
    tau = np.asarray(tau, dtype=float)
    inside = (tau > 0.0) & (tau < 1.0)
    return np.where(inside, 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau), 0.0)


def s_inverse(sigma: ArrayLike) -> NDArray[np.float64]:
    """Normalised time tau at which the path parameter reaches ``sigma``: s(tau) = sigma.

    Used to place samples uniformly along the geometric path (uniform in ``sigma``), whatever ``T``.

    Args:
        sigma: path parameter, any shape, each in [0, 1].

    Returns:
        tau, same shape, in [0, 1], with |s(tau) - sigma| below 1e-14.

    Raises:
        ValueError: if a value of ``sigma`` is outside [0, 1] or not finite.
    """
    sigma = np.asarray(sigma, dtype=float)
    if not np.all(np.isfinite(sigma)) or np.any((sigma < 0.0) | (sigma > 1.0)):
        raise ValueError(f"s_inverse: sigma must lie in [0, 1], got values in [{sigma.min()}, {sigma.max()}]")
    lo = np.zeros_like(sigma)
    hi = np.ones_like(sigma)
    tau = sigma.copy()
    for _ in range(_S_INVERSE_ITERATIONS):
        r = s(tau) - sigma
        lo = np.where(r < 0.0, tau, lo)
        hi = np.where(r > 0.0, tau, hi)
        slope = s_dot(tau)
        with np.errstate(divide="ignore", invalid="ignore"):
            newton = tau - r / slope
        # Fall back to bisection where Newton leaves the bracket (or the slope vanishes at the ends).
        ok = np.isfinite(newton) & (newton > lo) & (newton < hi)
        tau = np.where(ok, newton, 0.5 * (lo + hi))
        if np.all(np.abs(r) <= _S_INVERSE_TOL):
            break
    return np.where(sigma <= 0.0, 0.0, np.where(sigma >= 1.0, 1.0, tau))


# ----------------------------------------------------------------------------------------------------------
# One arm: theta_S -> theta_E over T
# ----------------------------------------------------------------------------------------------------------
def _joint_arrays(
    theta_s: ArrayLike, theta_e: ArrayLike, duration: ArrayLike, *, allow_zero: bool = True
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Broadcast (…, n_joints) start / end and (…) durations; check durations against the strokes."""
    theta_s = np.asarray(theta_s, dtype=float)
    theta_e = np.asarray(theta_e, dtype=float)
    if theta_s.ndim == 0 or theta_e.ndim == 0:
        raise ValueError(
            "theta_s and theta_e must have a joint axis (..., n_joints); "
            f"got shapes {theta_s.shape}, {theta_e.shape}"
        )
    try:
        d = theta_e - theta_s
    except ValueError as exc:
        raise ValueError(f"theta_s {theta_s.shape} and theta_e {theta_e.shape} do not broadcast") from exc
    duration = np.asarray(duration, dtype=float)
    try:
        np.broadcast_shapes(duration.shape, d.shape[:-1])
    except ValueError as exc:
        raise ValueError(
            f"duration of shape {duration.shape} does not match the batch shape {d.shape[:-1]} of the joints"
        ) from exc
    if not (np.all(np.isfinite(d)) and np.all(np.isfinite(duration))):
        raise ValueError("theta_s, theta_e and duration must be finite")
    if np.any(duration < 0.0):
        raise ValueError(f"duration must be >= 0 s, got min {duration.min()} s")
    moving = np.any(d != 0.0, axis=-1)
    if np.any((duration == 0.0) & moving) or (not allow_zero and np.any(duration == 0.0)):
        raise ValueError("duration must be > 0 s for an arm whose start and end configurations differ")
    return theta_s, d, duration


def _normalised_time(t: ArrayLike, duration: NDArray[np.float64]) -> tuple[NDArray[np.float64], bool]:
    """tau = t / T with shape (…, n_times); a zero duration (no motion) maps every t to the end, tau = 1."""
    t = np.asarray(t, dtype=float)
    if t.ndim > 1:
        raise ValueError(f"times must be a scalar or of shape (n,), got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError("times must be finite")
    scalar = t.ndim == 0
    tt = np.atleast_1d(t)
    T = duration[..., None]
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.where(T > 0.0, tt / np.where(T > 0.0, T, 1.0), 1.0)
    return tau, scalar


def _finish(values: NDArray[np.float64], scalar: bool) -> NDArray[np.float64]:
    # (..., n_times, n_joints) -> (..., n_joints) for a scalar time.
    return values[..., 0, :] if scalar else values


def quintic_coefficients(theta_s: ArrayLike, theta_e: ArrayLike, duration: ArrayLike) -> NDArray[np.float64]:
    """Coefficients a1..a6 of Eq. 9, S(t) = a1 t^5 + a2 t^4 + a3 t^3 + a4 t^2 + a5 t + a6.

    Args:
        theta_s: start angles, shape (..., n_joints) [rad].
        theta_e: end angles, shape (..., n_joints) [rad].
        duration: motion time T, shape (...) [s], > 0.

    Returns:
        Shape (..., n_joints, 6): (6 d / T^5, -15 d / T^4, 10 d / T^3, 0, 0, theta_S), d = theta_E - theta_S.
    """
    theta_s, d, T = _joint_arrays(theta_s, theta_e, duration, allow_zero=False)
    T = T[..., None]
    zero = np.zeros_like(d)
    return np.stack(
        np.broadcast_arrays(6.0 * d / T**5, -15.0 * d / T**4, 10.0 * d / T**3, zero, zero, theta_s), axis=-1
    )


def quintic_position(theta_s: ArrayLike, theta_e: ArrayLike, duration: ArrayLike, t: ArrayLike) -> NDArray:
    """Joint angles S(t) of Eq. 9 at time(s) ``t`` (held at theta_S before 0 and at theta_E after T).

    Args:
        theta_s: start angles, shape (..., n_joints) [rad].
        theta_e: end angles, shape (..., n_joints) [rad].
        duration: motion time T, shape (...) [s]; 0 is allowed only when the arm does not move.
        t: time(s) [s], scalar or shape (n,).

    Returns:
        Shape (..., n_joints) for a scalar ``t``, else (..., n, n_joints) [rad];
        e.g. (6,), (6,), T, (n,) -> (n, 6).
    """
    theta_s, d, T = _joint_arrays(theta_s, theta_e, duration)
    tau, scalar = _normalised_time(t, T)
    return _finish(theta_s[..., None, :] + d[..., None, :] * s(tau)[..., None], scalar)


def quintic_velocity(theta_s: ArrayLike, theta_e: ArrayLike, duration: ArrayLike, t: ArrayLike) -> NDArray:
    """Joint velocities S'(t) = d s'(t/T) / T [rad/s] (0 outside [0, T]); shapes as in quintic_position."""
    theta_s, d, T = _joint_arrays(theta_s, theta_e, duration)
    tau, scalar = _normalised_time(t, T)
    inv_T = np.where(T > 0.0, 1.0 / np.where(T > 0.0, T, 1.0), 0.0)
    return _finish(d[..., None, :] * (s_dot(tau) * inv_T[..., None])[..., None], scalar)


def quintic_acceleration(
    theta_s: ArrayLike, theta_e: ArrayLike, duration: ArrayLike, t: ArrayLike
) -> NDArray:
    """Joint accelerations S''(t) = d s''(t/T) / T^2 [rad/s^2]; shapes as :func:`quintic_position`."""
    theta_s, d, T = _joint_arrays(theta_s, theta_e, duration)
    tau, scalar = _normalised_time(t, T)
    inv_T2 = np.where(T > 0.0, 1.0 / np.where(T > 0.0, T, 1.0) ** 2, 0.0)
    return _finish(d[..., None, :] * (s_ddot(tau) * inv_T2[..., None])[..., None], scalar)


def peak_velocity(theta_s: ArrayLike, theta_e: ArrayLike, duration: ArrayLike) -> NDArray[np.float64]:
    """Closed-form max over t of |S'(t)| per joint: 15 |d| / (8 T).

    Args:
        theta_s, theta_e: shape (..., n_joints) [rad], e.g. a swarm (N, 6).
        duration: T, shape (...) [s], e.g. (N,).

    Returns:
        Shape (..., n_joints) [rad/s] (0 for a joint that does not move).
    """
    _, d, T = _joint_arrays(theta_s, theta_e, duration)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = VELOCITY_PEAK_FACTOR * np.abs(d) / T[..., None]
    return np.where(d == 0.0, 0.0, out)


def peak_acceleration(theta_s: ArrayLike, theta_e: ArrayLike, duration: ArrayLike) -> NDArray[np.float64]:
    """Closed-form max over t of |S''(t)| per joint: 10 |d| / (sqrt(3) T^2); shapes as in peak_velocity."""
    _, d, T = _joint_arrays(theta_s, theta_e, duration)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = ACCELERATION_PEAK_FACTOR * np.abs(d) / T[..., None] ** 2
    return np.where(d == 0.0, 0.0, out)


def effort_integral(theta_s: ArrayLike, theta_e: ArrayLike, duration: ArrayLike) -> NDArray[np.float64]:
    """Closed-form integral over [0, T] of S'(t)^2 dt per joint: (10/7) d^2 / T [rad^2/s].

    Shapes as :func:`peak_velocity`. A joint that does not move contributes 0 (also for T = 0).
    """
    _, d, T = _joint_arrays(theta_s, theta_e, duration)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = EFFORT_FACTOR * d**2 / T[..., None]
    return np.where(d == 0.0, 0.0, out)


def _positive_limit(name: str, value: ArrayLike, n_joints: int) -> NDArray[np.float64]:
    value = np.asarray(value, dtype=float)
    if value.ndim > 1 or (value.ndim == 1 and value.shape[0] != n_joints):
        raise ValueError(f"{name} must be a scalar or of shape ({n_joints},), got shape {value.shape}")
    if not np.all(np.isfinite(value)) or np.any(value <= 0.0):
        raise ValueError(f"{name} must be finite and > 0, got {value}")
    return value


def min_duration(
    theta_s: ArrayLike, theta_e: ArrayLike, v_max: ArrayLike, a_max: ArrayLike
) -> NDArray[np.float64]:
    """Shortest motion time T the joint limits allow for one arm (the limit is then exactly active).

    T_min = max over joints of max(15 d / (8 v_max), sqrt(10 d / (sqrt(3) a_max))), d = |theta_E - theta_S|.

    Args:
        theta_s, theta_e: shape (..., n_joints) [rad], e.g. (6,) or a swarm (N, 6).
        v_max: velocity limit, scalar or (n_joints,) [rad/s], > 0.
        a_max: acceleration limit, scalar or (n_joints,) [rad/s^2], > 0.

    Returns:
        T_min, shape (...) [s] (0 for an arm that does not move).
    """
    theta_s, d, _ = _joint_arrays(theta_s, theta_e, 1.0)
    n = d.shape[-1]
    v_max = _positive_limit("v_max", v_max, n)
    a_max = _positive_limit("a_max", a_max, n)
    dist = np.abs(d)
    t_v = VELOCITY_PEAK_FACTOR * dist / v_max
    t_a = np.sqrt(ACCELERATION_PEAK_FACTOR * dist / a_max)
    return np.max(np.maximum(t_v, t_a), axis=-1)


def within_limits(
    theta_s: ArrayLike,
    theta_e: ArrayLike,
    duration: ArrayLike,
    v_max: ArrayLike,
    a_max: ArrayLike,
    q_lower: ArrayLike | None = None,
    q_upper: ArrayLike | None = None,
) -> NDArray[np.bool_]:
    """Whether each arm motion meets the constraints of Eq. 10 / Eq. 14 that do not involve clearance.

    Checks max |S'| <= v_max, max |S''| <= a_max (closed forms, with relative slack :data:`LIMIT_RTOL` so that
    T = :func:`min_duration` passes) and, if given, S(t) in [q_lower, q_upper] for all t
    (the path is a straight segment, so its extreme angles are the end points).

    Args:
        theta_s, theta_e: shape (..., n_joints) [rad].
        duration: T, shape (...) [s].
        v_max, a_max: scalar or (n_joints,) [rad/s], [rad/s^2].
        q_lower, q_upper: joint range D, scalar or (n_joints,) [rad], or None to skip the range check.

    Returns:
        Boolean, shape (...).
    """
    theta_s_arr, d, T = _joint_arrays(theta_s, theta_e, duration)
    n = d.shape[-1]
    v_max = _positive_limit("v_max", v_max, n)
    a_max = _positive_limit("a_max", a_max, n)
    ok = np.all(peak_velocity(theta_s, theta_e, T) <= v_max * (1.0 + LIMIT_RTOL), axis=-1)
    ok &= np.all(peak_acceleration(theta_s, theta_e, T) <= a_max * (1.0 + LIMIT_RTOL), axis=-1)
    theta_e_arr = theta_s_arr + d
    if q_lower is not None:
        ok &= np.all(np.minimum(theta_s_arr, theta_e_arr) >= np.asarray(q_lower, dtype=float), axis=-1)
    if q_upper is not None:
        ok &= np.all(np.maximum(theta_s_arr, theta_e_arr) <= np.asarray(q_upper, dtype=float), axis=-1)
    return ok


def segment_samples(theta_s: ArrayLike, theta_e: ArrayLike, n_samples: int) -> NDArray[np.float64]:
    """Configurations evenly spaced along the straight joint-space path (the geometric path of any T).

    Args:
        theta_s, theta_e: shape (..., n_joints) [rad], e.g. a swarm (N, 6).
        n_samples: number of samples >= 2, end points included.

    Returns:
        Shape (..., n_samples, n_joints) [rad]; consecutive samples differ by |d| / (n_samples - 1) per joint.
    """
    if int(n_samples) != n_samples or n_samples < 2:
        raise ValueError(f"n_samples must be an integer >= 2, got {n_samples}")
    theta_s, d, _ = _joint_arrays(theta_s, theta_e, 1.0)
    sigma = np.linspace(0.0, 1.0, int(n_samples))
    return theta_s[..., None, :] + d[..., None, :] * sigma[:, None]
