"""The TACCS motion as a sequence of straight joint-space segments, each timed by Eq. 9.

Section 4's motion is two segments: arm 1 moves from its start to its target while arm 2 holds its start
configuration, then arm 2 moves while arm 1 holds its target (:meth:`Motion.two_arm`). A segment moves all 12
joints from ``q_from`` to ``q_to`` along the straight line with the quintic time scaling of Eq. 9 over its
``duration``; joints that do not change stay at rest. The planners, the certification, the plan and the viewer
all use this one object, so the geometry (samples along the path), the timing (Eq. 9 sampling, peaks) and the
limits are computed in one place.

Motions through via-points (:mod:`taccs.planning.viapoints`) are longer sequences of straight segments whose
time law is the time-optimal rest-to-rest profile under the velocity and acceleration limits
(:class:`TimedSegment`, computed by Ruckig with phase synchronisation, so every joint stays on the straight
line). A segment of either kind answers the same questions (``at``, ``state``, ``time_at``, peaks), so the
certification, the plan and the viewer treat them alike; :meth:`Motion.to_dict` / :meth:`Motion.from_dict`
write and read them.

Shapes: configurations (12,), samples (n, 12); times [s], angles [rad].
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from taccs.description.joints import ARM1, ARM2, N_JOINTS
from taccs.trajectory.quintic import (
    LIMIT_RTOL,
    min_duration,
    peak_acceleration,
    peak_velocity,
    quintic_acceleration,
    quintic_position,
    quintic_velocity,
    s_inverse,
)

__all__ = [
    "Motion",
    "segment_from_dict",
    "MotionSample",
    "Segment",
    "TimedSegment",
    "fastest_two_arm_times",
    "two_arm_segments",
]


class MotionSample(NamedTuple):
    """Configuration, velocity and acceleration of the 12 joints; each (12,) or (n, 12) [rad, rad/s,
    rad/s^2]."""

    q: NDArray[np.float64]
    v: NDArray[np.float64]
    a: NDArray[np.float64]


def _config(name: str, value: ArrayLike) -> NDArray[np.float64]:
    arr = np.array(value, dtype=float)
    if arr.shape != (N_JOINTS,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be a finite array of shape ({N_JOINTS},), got {np.shape(value)}")
    arr.setflags(write=False)
    return arr


class _StraightEdge:
    """The geometry shared by every segment type: the straight joint-space line from q_from to q_to."""

    q_from: NDArray[np.float64]
    q_to: NDArray[np.float64]

    @property
    def stroke(self) -> NDArray[np.float64]:
        """q_to - q_from, shape (12,) [rad]."""
        return self.q_to - self.q_from

    def at(self, sigma: ArrayLike) -> NDArray[np.float64]:
        """Configurations at path parameters sigma in [0, 1], shape (n,) -> (n, 12) [rad]."""
        sig = np.asarray(sigma, dtype=float)
        return self.q_from + sig[..., None] * self.stroke


@dataclass(frozen=True)
class Segment(_StraightEdge):
    """A straight joint-space segment timed by the quintic of Eq. 9.

    Attributes:
        q_from, q_to: end configurations, shape (12,) [rad].
        duration: T of Eq. 9 [s]; 0 only if ``q_from == q_to``.
    """

    q_from: NDArray[np.float64]
    q_to: NDArray[np.float64]
    duration: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "q_from", _config("Segment.q_from", self.q_from))
        object.__setattr__(self, "q_to", _config("Segment.q_to", self.q_to))
        T = float(self.duration)
        if not np.isfinite(T) or T < 0.0 or (T == 0.0 and np.any(self.q_from != self.q_to)):
            raise ValueError(f"Segment.duration must be finite and >= 0 s (> 0 if it moves), got {T}")
        object.__setattr__(self, "duration", T)

    def peak_velocity(self) -> NDArray[np.float64]:
        """Per joint, 15 |d| / (8 T), shape (12,) [rad/s]."""
        return peak_velocity(self.q_from, self.q_to, self.duration)

    def peak_acceleration(self) -> NDArray[np.float64]:
        """Per joint, 10 |d| / (sqrt 3 T^2), shape (12,) [rad/s^2]."""
        return peak_acceleration(self.q_from, self.q_to, self.duration)

    def state(self, local_t: ArrayLike) -> MotionSample:
        """q, v, a at times (n,) from the segment's start, each (n, 12) (Eq. 9)."""
        t = np.asarray(local_t, dtype=float)
        return MotionSample(
            quintic_position(self.q_from, self.q_to, self.duration, t),
            quintic_velocity(self.q_from, self.q_to, self.duration, t),
            quintic_acceleration(self.q_from, self.q_to, self.duration, t),
        )

    def time_at(self, sigma: ArrayLike) -> NDArray[np.float64]:
        """Times from the segment's start at which path parameters sigma (n,) are reached [s]."""
        return self.duration * s_inverse(np.asarray(sigma, dtype=float))

    def to_dict(self) -> dict:
        """Plain data for JSON: ``{"kind": "quintic", "q_from", "q_to", "duration"}``."""
        return {
            "kind": "quintic",
            "q_from": self.q_from.tolist(),
            "q_to": self.q_to.tolist(),
            "duration": self.duration,
        }


def _limits(name: str, value: ArrayLike) -> NDArray[np.float64]:
    arr = _config(name, value)
    if np.any(arr <= 0.0):
        raise ValueError(f"{name} must be > 0 for every joint")
    return arr


@dataclass(frozen=True, eq=False)
class TimedSegment(_StraightEdge):
    """A straight joint-space segment with the time-optimal rest-to-rest profile under v / a limits.

    Every joint follows ``q(t) = q_from + s(t) (q_to - q_from)`` with one scalar ``s`` rising from 0 to 1 with
    a trapezoidal (or triangular) speed profile: the joints are phase-synchronised, so the path is exactly the
    straight line (and its certificate is that of the line) and the slowest joint sets the duration. The
    profile is Ruckig's (``Synchronization.Phase``, unbounded jerk: a second-order, velocity- and
    acceleration-limited profile); it is rebuilt from the end points and limits, so the segment is plain data.

    Attributes:
        q_from, q_to: end configurations, shape (12,) [rad].
        v_limit, a_limit: joint limits the profile is computed for, shape (12,) [rad/s, rad/s^2].
        duration: the profile's duration [s] (computed).
    """

    q_from: NDArray[np.float64]
    q_to: NDArray[np.float64]
    v_limit: NDArray[np.float64]
    a_limit: NDArray[np.float64]

    def __post_init__(self) -> None:
        object.__setattr__(self, "q_from", _config("TimedSegment.q_from", self.q_from))
        object.__setattr__(self, "q_to", _config("TimedSegment.q_to", self.q_to))
        object.__setattr__(self, "v_limit", _limits("TimedSegment.v_limit", self.v_limit))
        object.__setattr__(self, "a_limit", _limits("TimedSegment.a_limit", self.a_limit))
        d = self.stroke
        moving = np.abs(d) > 0.0
        if not np.any(moving):
            object.__setattr__(self, "_sdot", 0.0)
            object.__setattr__(self, "_sddot", 0.0)
            object.__setattr__(self, "duration", 0.0)
            return
        # Limits of the scalar s: the joint with the least limit per unit stroke decides.
        sdot = float(np.min(self.v_limit[moving] / np.abs(d[moving])))
        sddot = float(np.min(self.a_limit[moving] / np.abs(d[moving])))
        object.__setattr__(self, "_sdot", sdot)
        object.__setattr__(self, "_sddot", sddot)
        object.__setattr__(self, "duration", _ruckig_duration(d, self.v_limit, self.a_limit))
        # Ruckig's phase-synchronised profile is the trapezoid of s; check its duration against the closed
        # form so that sampling (closed form, vectorised) and the library agree.
        closed = self._closed_duration()
        if abs(closed - self.duration) > 1e-6 * max(1.0, closed):
            raise RuntimeError(
                f"TimedSegment: Ruckig's duration {self.duration:.9g} s differs from the phase-synchronised "
                f"trapezoid's {closed:.9g} s"
            )
        object.__setattr__(self, "duration", closed)

    def _closed_duration(self) -> float:
        v, a = self._sdot, self._sddot
        return 2.0 * np.sqrt(1.0 / a) if v * v / a >= 1.0 else 1.0 / v + v / a

    def _profile(self) -> tuple[float, float, float]:
        """(peak s-speed reached, acceleration time, coast time) of the trapezoid of s."""
        v, a = self._sdot, self._sddot
        if v * v / a >= 1.0:  # triangle: the speed limit is not reached
            return float(np.sqrt(a)), float(np.sqrt(1.0 / a)), 0.0
        return v, v / a, 1.0 / v - v / a

    def _s(self, t: NDArray[np.float64]) -> tuple[NDArray, NDArray, NDArray]:
        if self.duration == 0.0:
            z = np.zeros_like(t)
            return z, z, z
        vp, ta, tc = self._profile()
        a = self._sddot
        t = np.clip(t, 0.0, self.duration)
        t2 = ta + tc
        s = np.where(
            t < ta,
            0.5 * a * t**2,
            np.where(t < t2, 0.5 * a * ta**2 + vp * (t - ta), 1.0 - 0.5 * a * (self.duration - t) ** 2),
        )
        sd = np.where(t < ta, a * t, np.where(t < t2, vp, a * (self.duration - t)))
        sdd = np.where(t < ta, a, np.where(t < t2, 0.0, -a))
        return s, sd, sdd

    def state(self, local_t: ArrayLike) -> MotionSample:
        """q, v, a at times (n,) from the segment's start, each (n, 12)."""
        s, sd, sdd = self._s(np.asarray(local_t, dtype=float))
        d = self.stroke
        return MotionSample(self.q_from + s[:, None] * d, sd[:, None] * d, sdd[:, None] * d)

    def time_at(self, sigma: ArrayLike) -> NDArray[np.float64]:
        """Times from the segment's start at which path parameters sigma (n,) are reached [s]."""
        sig = np.clip(np.asarray(sigma, dtype=float), 0.0, 1.0)
        if self.duration == 0.0:
            return np.zeros_like(sig)
        vp, ta, tc = self._profile()
        a = self._sddot
        s_a = 0.5 * a * ta**2
        return np.where(
            sig <= s_a,
            np.sqrt(2.0 * sig / a),
            np.where(
                sig <= 1.0 - s_a,
                ta + (sig - s_a) / vp,
                self.duration - np.sqrt(np.maximum(2.0 * (1.0 - sig) / a, 0.0)),
            ),
        )

    def peak_velocity(self) -> NDArray[np.float64]:
        """Per joint, the profile's peak |velocity|, shape (12,) [rad/s]."""
        return np.abs(self.stroke) * (self._profile()[0] if self.duration > 0 else 0.0)

    def peak_acceleration(self) -> NDArray[np.float64]:
        """Per joint, the profile's peak |acceleration|, shape (12,) [rad/s^2]."""
        return np.abs(self.stroke) * self._sddot

    def to_dict(self) -> dict:
        """Plain data for JSON: ``{"kind": "timed", "q_from", "q_to", "v_limit", "a_limit", "duration"}``."""
        return {
            "kind": "timed",
            "q_from": self.q_from.tolist(),
            "q_to": self.q_to.tolist(),
            "v_limit": self.v_limit.tolist(),
            "a_limit": self.a_limit.tolist(),
            "duration": self.duration,
        }


def _ruckig_duration(stroke: NDArray, v_limit: NDArray, a_limit: NDArray) -> float:
    """Duration of Ruckig's phase-synchronised rest-to-rest profile over ``stroke`` (12,) [s]."""
    from ruckig import InputParameter, Result, Ruckig, Synchronization, Trajectory

    n = stroke.size
    inp = InputParameter(n)
    inp.current_position = [0.0] * n
    inp.target_position = stroke.tolist()
    inp.max_velocity = v_limit.tolist()
    inp.max_acceleration = a_limit.tolist()
    inp.max_jerk = [float("inf")] * n
    inp.synchronization = Synchronization.Phase
    traj = Trajectory(n)
    result = Ruckig(n).calculate(inp, traj)
    if result != Result.Working:
        raise RuntimeError(f"Ruckig could not time the segment: {result}")
    return float(traj.duration)


def segment_from_dict(d: dict) -> Segment | TimedSegment:
    """Inverse of ``Segment.to_dict`` / ``TimedSegment.to_dict``.

    Raises:
        ValueError: an unknown kind, a missing key, or a recorded duration that the data does not give.
    """
    kind = d.get("kind") if isinstance(d, dict) else None
    try:
        if kind == "quintic":
            return Segment(d["q_from"], d["q_to"], float(d["duration"]))
        if kind == "timed":
            seg = TimedSegment(d["q_from"], d["q_to"], d["v_limit"], d["a_limit"])
            if abs(seg.duration - float(d["duration"])) > 1e-9 * max(1.0, seg.duration):
                raise ValueError(
                    f"timed segment: recorded duration {d['duration']} s, the profile gives {seg.duration} s"
                )
            return seg
    except KeyError as exc:
        raise ValueError(f"segment lacks the key {exc.args[0]!r}") from None
    raise ValueError(f"unknown segment kind {kind!r} (known: quintic, timed)")


def two_arm_segments(q_start: ArrayLike, q_target: ArrayLike) -> tuple[tuple[NDArray, NDArray], ...]:
    """End configurations of Section 4's two segments: ((q_start, q_mid), (q_mid, q_target)).

    ``q_mid`` is arm 1 at its target and arm 2 still at its start. Shapes (12,) each; batched (..., 12) works.
    """
    qs = np.asarray(q_start, dtype=float)
    qt = np.asarray(q_target, dtype=float)
    mid = np.concatenate(np.broadcast_arrays(qt[..., ARM1], qs[..., ARM2]), axis=-1)
    return (np.broadcast_to(qs, mid.shape), mid), (mid, np.broadcast_to(qt, mid.shape))


def fastest_two_arm_times(
    q_start: ArrayLike, q_target: ArrayLike, v_max: ArrayLike, a_max: ArrayLike
) -> NDArray[np.float64]:
    """Shortest (T_A1, T_A2) the limits allow (Eq. 9 closed forms), batched: (..., 12) -> (..., 2) [s].

    Args:
        q_start, q_target: shape (..., 12) [rad].
        v_max, a_max: limits of the 12 joints, shape (12,) [rad/s, rad/s^2].
    """
    qs = np.asarray(q_start, dtype=float)
    qt = np.asarray(q_target, dtype=float)
    v, a = np.asarray(v_max, dtype=float), np.asarray(a_max, dtype=float)
    return np.stack(
        [min_duration(qs[..., arm], qt[..., arm], v[arm], a[arm]) for arm in (ARM1, ARM2)], axis=-1
    )


@dataclass(frozen=True)
class Motion:
    """A rest-to-rest motion: segments executed one after the other.

    Attributes:
        segments: the segments, each starting where the previous one ends.
    """

    segments: tuple[Segment | TimedSegment, ...]

    def __post_init__(self) -> None:
        segs = tuple(self.segments)
        if not segs:
            raise ValueError("a Motion needs at least one segment")
        for k in range(1, len(segs)):
            if not np.array_equal(segs[k - 1].q_to, segs[k].q_from):
                raise ValueError(f"Motion: segment {k} does not start where segment {k - 1} ends")
        object.__setattr__(self, "segments", segs)

    # -------------------------------------------------------------------------------------- construction
    @classmethod
    def two_arm(cls, q_start: ArrayLike, q_target: ArrayLike, t_a1: float, t_a2: float) -> Motion:
        """Section 4's motion: arm 1 over [0, T_A1] (arm 2 holds), then arm 2 over [T_A1, T_A1 + T_A2]."""
        (a0, a1), (b0, b1) = two_arm_segments(q_start, q_target)
        return cls((Segment(a0, a1, t_a1), Segment(b0, b1, t_a2)))

    # ---------------------------------------------------------------------------------------- properties
    @property
    def durations(self) -> NDArray[np.float64]:
        """Duration of each segment, shape (n_segments,) [s] (T_A1, T_A2 for the two-arm motion)."""
        return np.array([s.duration for s in self.segments])

    @property
    def duration(self) -> float:
        """Total time T [s]."""
        return float(self.durations.sum())

    @property
    def q_start(self) -> NDArray[np.float64]:
        """First configuration, shape (12,) [rad]."""
        return self.segments[0].q_from

    @property
    def q_end(self) -> NDArray[np.float64]:
        """Last configuration, shape (12,) [rad]."""
        return self.segments[-1].q_to

    @property
    def path_length(self) -> float:
        """Joint path length, the sum over segments and joints of |stroke| [rad] ("Path" of Table 4)."""
        return float(sum(np.abs(s.stroke).sum() for s in self.segments))

    def peak_velocity(self) -> NDArray[np.float64]:
        """Peak |velocity| of each joint over the motion, shape (12,) [rad/s]."""
        return np.max([s.peak_velocity() for s in self.segments], axis=0)

    def peak_acceleration(self) -> NDArray[np.float64]:
        """Peak |acceleration| of each joint over the motion, shape (12,) [rad/s^2]."""
        return np.max([s.peak_acceleration() for s in self.segments], axis=0)

    def within_limits(self, v_max: ArrayLike, a_max: ArrayLike) -> bool:
        """Peak velocity and acceleration within the limits (12,) (relative slack ``LIMIT_RTOL``)."""
        tol = 1.0 + LIMIT_RTOL
        return bool(
            np.all(self.peak_velocity() <= np.asarray(v_max) * tol)
            and np.all(self.peak_acceleration() <= np.asarray(a_max) * tol)
        )

    # ------------------------------------------------------------------------------------------ sampling
    def _locate(self, t: ArrayLike) -> tuple[NDArray[np.float64], bool]:
        t = np.asarray(t, dtype=float)
        if t.ndim > 1:
            raise ValueError(f"Motion.sample: t must be a scalar or of shape (n,), got shape {t.shape}")
        # A few ulps of slack so that a sample placed at the end by float arithmetic is accepted.
        slack = 8.0 * np.finfo(float).eps * max(self.duration, 1.0)
        if not np.all(np.isfinite(t)) or np.any((t < -slack) | (t > self.duration + slack)):
            raise ValueError(f"Motion.sample: t must lie in [0, {self.duration}] s, got {t}")
        return np.atleast_1d(t), t.ndim == 0

    def sample(self, t: ArrayLike) -> MotionSample:
        """Configuration, velocity and acceleration at time(s) t in [0, T] (Eq. 9 per segment).

        Args:
            t: time(s) [s], scalar or (n,).

        Returns:
            :class:`MotionSample`, each (12,) or (n, 12).
        """
        tt, scalar = self._locate(t)
        starts = np.concatenate([[0.0], np.cumsum(self.durations)[:-1]])
        # Segment k owns [start_k, start_k + T_k); the last one also owns the end time.
        k = np.clip(np.searchsorted(starts, tt, side="right") - 1, 0, len(self.segments) - 1)
        q = np.empty((tt.size, N_JOINTS))
        v = np.zeros_like(q)
        a = np.zeros_like(q)
        for i, seg in enumerate(self.segments):
            m = k == i
            if not np.any(m):
                continue
            q[m], v[m], a[m] = seg.state(tt[m] - starts[i])
        return MotionSample(q[0], v[0], a[0]) if scalar else MotionSample(q, v, a)

    def path_samples(self, n_per_segment: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Configurations evenly spaced in the path parameter of every segment, and their times.

        Each segment contributes ``n_per_segment`` samples, end points included; a shared end point appears
        once. These are geometric samples (independent of the durations).

        Returns:
            ``(q, t)``: shape (n, 12) [rad] and (n,) [s], increasing t from 0 to T.
        """
        n = int(n_per_segment)
        if n != n_per_segment or n < 2:
            raise ValueError(f"n_per_segment must be an integer >= 2, got {n_per_segment}")
        sigma = np.linspace(0.0, 1.0, n)
        qs, ts = [], []
        t0 = 0.0
        for i, seg in enumerate(self.segments):
            keep = slice(0 if i == 0 else 1, None)
            qs.append(seg.at(sigma[keep]))
            ts.append(t0 + seg.time_at(sigma[keep]))
            t0 += seg.duration
        t = np.concatenate(ts)
        t[-1] = self.duration
        return np.concatenate(qs), t

    # ------------------------------------------------------------------------------------------ via-points
    @property
    def via_points(self) -> NDArray[np.float64]:
        """The configurations where one segment ends and the next starts, shape (n_segments - 1, 12) [rad]."""
        if len(self.segments) < 2:
            return np.zeros((0, N_JOINTS))
        return np.array([s.q_to for s in self.segments[:-1]])

    def to_dict(self) -> dict:
        """Plain data for JSON: ``{"segments": [segment dicts]}`` (:func:`segment_from_dict` reads them)."""
        return {"segments": [s.to_dict() for s in self.segments]}

    @classmethod
    def from_dict(cls, d: dict) -> Motion:
        """Inverse of :meth:`to_dict`.

        Raises:
            ValueError: naming the segment at fault.
        """
        segs = d.get("segments") if isinstance(d, dict) else None
        if not isinstance(segs, list) or not segs:
            raise ValueError("a motion needs a non-empty list 'segments'")
        out = []
        for k, sd in enumerate(segs):
            try:
                out.append(segment_from_dict(sd))
            except (ValueError, TypeError) as exc:
                raise ValueError(f"segments[{k}]: {exc}") from None
        return cls(tuple(out))
