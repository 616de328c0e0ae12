"""Self-motions of the cascade: joint changes that leave the task-frame pose (frame 3) unchanged.

The TACCS has coaxial joints, so its IK solutions are not isolated points:

* arm-1 J6 and arm-2 J1 share their axis (arm 2's base sits on arm 1's flange): turning one by ``a`` and the
  other by ``-a`` moves frame 2 (its orientation about that axis) but not frame 3;
* at arm 1's wrist singularity (J5 = 0) arm-1 J4 joins them: J4, J6 and arm-2 J1 turn about one axis;
* at arm 2's wrist singularity (arm-2 J5 = 0) arm-2 J4 and J6 do.

The planners' objectives are flat or nearly so along these self-motions (the path energy is a sum of
|delta q|), while the clearance of the straight motions to the target is not: the swept volume of arm 1's
forearm and of the carried arm 2 changes with the split. :func:`self_motion_variants` samples them.
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["SINGULAR_J5", "self_motion_variants"]

#: A wrist whose J5 is within this of 0 [rad] is singular: its J4 and J6 axes coincide. Small, because the
#: tie then moves frame 3 by up to |J5| x the reach (< 1e-9 m); the refinements end at J5 = 0 to round-off.
SINGULAR_J5 = 1e-10

# Joint indices in the 12-vector (arm 1's then arm 2's, each J1..J6).
_A1_J4, _A1_J5, _A1_J6, _A2_J1, _A2_J4, _A2_J5, _A2_J6 = 3, 4, 5, 6, 9, 10, 11


def _wrap(a: NDArray[np.float64]) -> NDArray[np.float64]:
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def self_motion_variants(q: ArrayLike, steps: int = 8) -> NDArray[np.float64]:
    """Configurations with the same frame-3 pose as ``q``, on a grid of its self-motions (module docstring).

    Each tied rotation is shifted by ``2 pi k / steps`` (k = 0 .. steps-1) and the shifted angles wrapped to
    (-pi, pi]; the first row is ``q`` itself. Frame 2's orientation about arm 1's flange axis differs between
    rows, and the joint ranges are not checked: the caller filters.

    Args:
        q: a configuration, shape (12,) [rad].
        steps: grid points per tied rotation (>= 1).

    Returns:
        Shape (M, 12): ``steps`` rows, ``steps**2`` at arm 1's wrist singularity, times ``steps`` at arm 2's.
    """
    q = np.asarray(q, dtype=float)
    if q.shape != (12,):
        raise ValueError(f"q must have shape (12,), got {q.shape}")
    if steps < 1:
        raise ValueError(f"steps must be >= 1, got {steps}")
    shifts = 2.0 * np.pi * np.arange(steps) / steps
    # Each tie: the joints it turns and the weights of its one shift on them.
    ties: list[tuple[tuple[int, ...], tuple[float, ...]]] = [((_A1_J6, _A2_J1), (1.0, -1.0))]
    if abs(q[_A1_J5]) < SINGULAR_J5:
        ties.append(((_A1_J4, _A2_J1), (1.0, -1.0)))
    if abs(q[_A2_J5]) < SINGULAR_J5:
        ties.append(((_A2_J4, _A2_J6), (1.0, -1.0)))
    grid = np.array(list(itertools.product(shifts, repeat=len(ties))))  # (M, n_ties)
    out = np.repeat(q[None], len(grid), axis=0)
    moved: set[int] = set()
    for k, (joints, weights) in enumerate(ties):
        for j, w in zip(joints, weights, strict=True):
            out[:, j] += w * grid[:, k]
            moved.add(j)
    cols = sorted(moved)
    out[1:, cols] = _wrap(out[1:, cols])
    return out
