"""Cheap clearance screens of the straight two-arm motions to many targets at once (not certificates).

The envelope DI (:mod:`taccs.collision.clearance`) or Coal's exact distance at a few path samples of both
segments (arm 1 moves, then arm 2), batched over the targets. DI can exceed the true distance by up to h/2
between and at samples; a screened target is a candidate, and a returned motion is certified separately
(:mod:`taccs.planning.certification`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from taccs.planning.workspace import Workspace
from taccs.trajectory.motion import two_arm_segments

__all__ = ["exact_clear", "sampled_clear", "sampled_distance", "target_clear"]


def _motion_samples(q_start: NDArray[np.float64], q_targets: NDArray[np.float64], n: int) -> NDArray:
    """Configurations at ``n`` samples per segment of each target's two-arm motion, the start left out (it is
    shared by all), shape (K, 2 (n - 1), 12); the target is the last."""
    sigma = np.linspace(0.0, 1.0, n)[1:]
    (a0, a1), (b0, b1) = two_arm_segments(q_start, q_targets)
    return np.concatenate(
        [
            a0[:, None] + sigma[:, None] * (a1 - a0)[:, None],
            b0[:, None] + sigma[:, None] * (b1 - b0)[:, None],
        ],
        axis=1,
    )


def _cap(threshold: float) -> float:
    """The envelope's distance cap for a yes/no test at ``threshold`` [m]: just above it, so the kernel culls
    every pair already known to be clear of it (:mod:`taccs.collision.clearance`)."""
    return max(threshold, 1e-6) * 1.0001


def sampled_distance(
    ws: Workspace, q_targets: NDArray[np.float64], n_samples: int, cap: float
) -> NDArray[np.float64]:
    """The least envelope DI [m] at ``n_samples`` path samples of both segments, per target (K,), capped
    at ``cap``. A screen's measure, not a certificate (:func:`sampled_clear`)."""
    if q_targets.shape[0] == 0:
        return np.zeros(0)
    configs = _motion_samples(ws.problem.q_start, q_targets, n_samples)
    d = ws.clearance.distance_batch(configs.reshape(-1, configs.shape[-1]), cap=cap).distance
    return np.minimum(d.reshape(len(q_targets), -1).min(axis=1), cap)


def sampled_clear(ws: Workspace, q_targets: NDArray[np.float64], n_samples: int) -> NDArray[np.bool_]:
    """Whether the envelope DI >= DI_thred at ``n_samples`` path samples of both segments, per target (K,).

    A screen, not a certificate: DI can exceed the true distance by up to h/2 between and at samples.
    """
    k = q_targets.shape[0]
    if k == 0:
        return np.zeros(0, dtype=bool)
    thr = ws.problem.clearance_threshold
    configs = _motion_samples(ws.problem.q_start, q_targets, n_samples)
    cap = _cap(thr)
    # The targets first (most failures are there), then arm 1's end and both segments' middles, then every
    # other sample of the survivors: each stage checks only what the ones before let through.
    m = n_samples - 1  # samples per segment in ``configs``: segment 0 is [0, m), segment 1 is [m, 2m)
    first = [2 * m - 1]
    second = sorted({m - 1, (m - 1) // 2, m + (m - 1) // 2} - set(first))
    rest = sorted(set(range(2 * m)) - set(first) - set(second))
    ok = np.ones(k, dtype=bool)
    for stage in (first, second, rest):
        rows = np.flatnonzero(ok)
        if rows.size == 0 or not stage:
            break
        batch = configs[rows][:, stage].reshape(-1, configs.shape[-1])
        d = ws.clearance.distance_batch(batch, cap=cap).distance.reshape(rows.size, -1)
        ok[rows[np.any(d < thr, axis=1)]] = False
    return ok


def exact_clear(ws: Workspace, q_targets: NDArray[np.float64], n_samples: int) -> NDArray[np.bool_]:
    """Per target (K,), whether Coal's exact distance >= DI_thred at ``n_samples`` samples per segment."""
    thr = ws.problem.clearance_threshold
    configs = _motion_samples(ws.problem.q_start, q_targets, n_samples)
    k, m = configs.shape[:2]
    d = ws.reference.distance_batch(configs.reshape(k * m, -1)).distance.reshape(k, m)
    return d.min(axis=1) >= thr


def target_clear(ws: Workspace, q_targets: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Envelope DI >= DI_thred at the target configurations themselves (Eq. 14's layer-1 constraint), (K,)."""
    thr = ws.problem.clearance_threshold
    if len(q_targets) == 0:
        return np.zeros(0, dtype=bool)
    return ws.clearance.distance_batch(q_targets, cap=_cap(thr)).distance >= thr
