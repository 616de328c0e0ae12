"""Timing and objective of a path of straight edges: Ruckig's rest-to-rest profile per edge, Table 4's F.

The edges of a via-point path meet at corners, where a path-following profile must stop, so each edge is timed
by the time-optimal rest-to-rest profile under the joint v / a limits with the joints phase-synchronised
(:class:`taccs.trajectory.motion.TimedSegment`, checked there against Ruckig). The scalar ``s`` of an edge
with stroke ``d`` may move at most ``sdot = min_j v_j / |d_j|`` and accelerate at most ``sddot = min_j a_j /
|d_j|``, so the duration is ``2 / sqrt(sddot)`` (triangle, when ``sdot^2 / sddot >= 1``) or
``1 / sdot + sdot / sddot`` (trapezoid). :func:`edge_durations` evaluates that closed form for many edges at
once; the searches rank paths with it, and the returned motion is built from :class:`TimedSegment`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from taccs.description.joints import ARM1, ARM2
from taccs.planning.workspace import Workspace
from taccs.settings import ObjectiveSettings
from taccs.trajectory.motion import Motion, TimedSegment

__all__ = ["edge_durations", "eq8_value", "objective_f", "path_f", "phase_vertices", "timed_motion"]


def edge_durations(
    vertices: NDArray[np.float64], v_max: NDArray[np.float64], a_max: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Rest-to-rest durations of the edges between consecutive ``vertices`` (m, n) [s], shape (m - 1,).

    ``v_max``, ``a_max``: joint limits (n,) [rad/s, rad/s^2]. A zero edge takes 0 s.
    """
    d = np.abs(np.diff(np.asarray(vertices, dtype=float), axis=0))
    with np.errstate(divide="ignore"):
        sdot = np.min(np.where(d > 0, v_max / d, np.inf), axis=1)
        sddot = np.min(np.where(d > 0, a_max / d, np.inf), axis=1)
    out = np.zeros(len(d))
    moving = np.isfinite(sdot)
    v, a = sdot[moving], sddot[moving]
    out[moving] = np.where(v * v / a >= 1.0, 2.0 / np.sqrt(a), 1.0 / v + v / a)
    return out


def path_f(vertices: NDArray[np.float64], v_max: NDArray[np.float64], a_max: NDArray[np.float64]) -> float:
    """Table 4's F = T + Path of the rest-to-rest path through ``vertices`` (m, n) [s + rad]."""
    vertices = np.asarray(vertices, dtype=float)
    return float(edge_durations(vertices, v_max, a_max).sum() + np.abs(np.diff(vertices, axis=0)).sum())


def timed_motion(ws: Workspace, vertices: list[NDArray[np.float64]] | NDArray[np.float64]) -> Motion:
    """The motion along straight edges between consecutive 12-joint ``vertices``, each timed by Ruckig."""
    p = ws.problem
    vs = [np.asarray(v, dtype=float) for v in vertices]
    segs = [
        TimedSegment(a, b, p.v_max, p.a_max) for a, b in zip(vs[:-1], vs[1:], strict=True) if np.any(a != b)
    ]
    return Motion(tuple(segs))


def objective_f(motion: Motion) -> float:
    """Table 4's F = T + Path of a motion [s + rad]."""
    return motion.duration + motion.path_length


def eq8_value(motion: Motion, settings: ObjectiveSettings) -> float:
    """Eq. 8's w1 T + w2 w' E of a motion: the quantity ``Plan.objective`` is for every method.

    E is the energy term summed over the motion's edges, each with its own stroke and duration. For the
    ``"path"`` term (the default) that is exactly the travelled Path, so with the default weights the value is
    F / 2; another term is evaluated on each edge as it is defined (for ``"effort"``: Eq. 9's quintic
    effort of the edge's stroke in its duration, not the effort of the rest-to-rest profile). The via-point
    search itself ranks by F (:func:`objective_f`), which orders motions as this value does when w1 = w2 and
    the term is ``"path"``.
    """
    term = settings.energy_term()
    energy = sum(float(term(seg.q_from, seg.q_to, seg.duration)) for seg in motion.segments)
    return settings.w1 * motion.duration + settings.w2 * settings.w_prime * energy


def phase_vertices(q_start: NDArray[np.float64], q_target: NDArray[np.float64]) -> NDArray[np.float64]:
    """Start, hand-over (arm 1 at its target, arm 2 at its start) and target, shape (3, 12)."""
    qs, qt = np.asarray(q_start, dtype=float), np.asarray(q_target, dtype=float)
    mid = qs.copy()
    mid[ARM1] = qt[ARM1]
    assert np.array_equal(mid[ARM2], qs[ARM2])
    return np.stack([qs, mid, qt])
