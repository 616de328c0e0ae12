"""Read-only float arrays of a given shape, validated at a boundary (one helper for frozen dataclasses)."""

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
