"""Shortening a path of certified straight edges for Table 4's F, deterministically.

OMPL's simplifier shortens the Euclidean length and may add vertices (B-spline smoothing); under the
rest-to-rest timing every vertex is a stop, so F = T + Path rewards few vertices as much as a short path.
Here, with an explicit ``numpy.random.Generator`` (reproducible):

1. **String pulling**: from each kept vertex, the farthest later vertex reachable by one valid edge.
2. **Partial shortcuts**: two random points on the path (on edges i < j) are joined by one edge when it is
   valid and lowers F; the pieces of the old edges kept are sub-segments of certified edges, hence certified.
3. **Vertex removal** and string pulling once more.

Every new edge is checked with ``edge_ok`` (the planning model's edge check).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from taccs.planning.viapoints.timing import path_f

__all__ = ["pull_string", "shorten"]

EdgeOk = Callable[[NDArray[np.float64], NDArray[np.float64]], bool]

#: A shortcut must lower F by more than this to be taken [s + rad].
_F_TOL = 1e-9


def pull_string(path: NDArray[np.float64], edge_ok: EdgeOk) -> NDArray[np.float64]:
    """From each kept vertex, keep the farthest later vertex of ``path`` (m, n) one valid edge reaches."""
    keep = [0]
    i, m = 0, len(path)
    while i < m - 1:
        j = m - 1
        while j > i + 1 and not edge_ok(path[i], path[j]):
            j -= 1
        keep.append(j)
        i = j
    return path[keep]


def shorten(
    path: NDArray[np.float64],
    edge_ok: EdgeOk,
    v_max: NDArray[np.float64],
    a_max: NDArray[np.float64],
    rng: np.random.Generator,
    iterations: int,
) -> NDArray[np.float64]:
    """A path (k, n) with the same end points and F no higher than ``path`` (m, n)'s (module docstring).

    ``v_max``, ``a_max`` (n,): the joint limits of the rest-to-rest timing.
    """
    path = pull_string(np.asarray(path, dtype=float), edge_ok)
    best = path_f(path, v_max, a_max)
    for _ in range(int(iterations)):
        if len(path) <= 2:
            break
        i, j = np.sort(rng.choice(len(path) - 1, size=2, replace=True))
        s, t = rng.uniform(0.0, 1.0, 2)
        a = path[i] + s * (path[i + 1] - path[i])
        b = path[j] + t * (path[j + 1] - path[j])
        if i == j:
            continue  # a shortcut within one straight edge changes nothing
        cand = np.concatenate([path[: i + 1], [a, b], path[j + 1 :]])
        cand = _drop_repeats(cand)
        f = path_f(cand, v_max, a_max)
        if f < best - _F_TOL and edge_ok(a, b):
            path, best = cand, f
    # Vertex removal: each interior vertex whose neighbours see each other.
    k = 1
    while k < len(path) - 1:
        cand = np.delete(path, k, axis=0)
        f = path_f(cand, v_max, a_max)
        if f < best - _F_TOL and edge_ok(path[k - 1], path[k + 1]):
            path, best = cand, f
        else:
            k += 1
    return path


def _drop_repeats(path: NDArray[np.float64]) -> NDArray[np.float64]:
    keep = np.ones(len(path), dtype=bool)
    keep[1:] = np.any(np.diff(path, axis=0) != 0.0, axis=1)
    return path[keep]
