"""Array helpers below every layer: read-only float arrays validated at a boundary (one helper for frozen
dataclasses), and the small-array cross product the kinematics and geometry hot paths share."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray


def frozen_array(
    value: Any, shape: tuple[int, ...], name: str, *, finite: bool = True
) -> NDArray[np.float64]:
    """``value`` as a read-only float array of ``shape``; ValueError naming ``name`` otherwise.

    Args:
        value: anything ``numpy.array`` converts.
        shape: the required shape.
        name: how the error names the value (e.g. ``"Problem.q_start"``).
        finite: also require every entry finite.
    """
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be numbers of shape {shape}, got {value!r:.80}") from None
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got shape {arr.shape}")
    if finite and not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    arr.setflags(write=False)
    return arr


def cross(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Cross products along the last axis (broadcasting), without ``np.cross``'s axis bookkeeping.

    The same products and differences as ``np.cross`` (so the same bits) at a fraction of its cost on small
    arrays: ``np.cross`` of two (6, 3) arrays takes about 27 us, most of one arm's forward kinematics.
    """
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)
