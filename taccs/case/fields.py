"""Typed readers of a case file's fields: each checks one value and fails naming the file and field.

Every failure goes through :meth:`_Context.fail`, which raises :class:`~taccs.errors.CaseFileError` with
the file, the obstacle (when inside one) and the field.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from taccs._messages import short_repr
from taccs.case.schema import (
    ANGLE_UNITS,
    INPUT_LIMITS,
    LENGTH_UNITS,
    MAX_NAME_CHARS,
    N_JOINTS,
    TIME_UNITS,
)
from taccs.errors import CaseFileError


class _Context:
    """Where we are in the file, for error messages."""

    def __init__(self, path: Path | None, obstacle: str | None = None) -> None:
        self.path = path
        self.obstacle = obstacle

    def fail(self, message: str, field: str | None = None) -> None:
        raise CaseFileError(
            message, path=str(self.path) if self.path else None, obstacle=self.obstacle, field=field
        )

    def at(self, obstacle: str) -> _Context:
        return _Context(self.path, obstacle)


def _check_limit(ctx: _Context, value: float, key: str, field: str, scale: float, unit: str) -> None:
    """Refuse ``value`` (SI) outside ``INPUT_LIMITS[key]``; the message is in the file's units (``scale``)."""
    message = INPUT_LIMITS[key].refusal(value, scale, unit)
    if message is not None:
        ctx.fail(message, field=field)


def _check_limits(ctx: _Context, values: np.ndarray, key: str, field: str, scale: float, unit: str) -> None:
    """:func:`_check_limit` for every element of an array (SI); names the first element at fault."""
    values = np.asarray(values, dtype=float)
    lim = INPUT_LIMITS[key]
    low_ok = values >= lim.lower if lim.lower_inclusive else values > lim.lower
    bad = np.flatnonzero(~(low_ok & (values <= lim.upper)))
    if bad.size:
        i = int(bad[0])
        index = (
            ""
            if values.ndim == 0
            else f"[{i}]"
            if values.ndim == 1
            else f"[{np.unravel_index(i, values.shape)}]"
        )
        _check_limit(ctx, float(values.flat[i]), key, f"{field}{index}", scale, unit)


def _text(ctx: _Context, value: Any, field: str, limit: int = MAX_NAME_CHARS) -> str:
    """A non-empty one-line string of at most ``limit`` characters (names end up in messages and folders)."""
    if not isinstance(value, str) or not value:
        ctx.fail(f"must be a non-empty string, got {short_repr(value)}", field=field)
    if len(value) > limit:
        ctx.fail(f"must be at most {limit} characters, got {len(value)}", field=field)
    if any(ord(c) < 32 or ord(c) == 127 for c in value):
        ctx.fail(
            f"must not hold control characters (newline, tab, ...), got {short_repr(value)}", field=field
        )
    return value


def _mapping(
    ctx: _Context, value: Any, field: str, required: tuple[str, ...], optional: tuple[str, ...] = ()
) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        ctx.fail(f"must be a mapping, got {type(value).__name__}", field=field or None)
    for key in required:
        if key not in value:
            ctx.fail(f"missing field {key!r}", field=f"{field}.{key}" if field else key)
    unknown = [k for k in value if k not in required and k not in optional]
    if unknown:
        ctx.fail(
            f"unknown field {short_repr(unknown[0])}; allowed: {', '.join(required + optional)}",
            field=f"{field}.{unknown[0]}" if field else str(unknown[0]),
        )
    return value


#: Integers beyond this are refused before any conversion (float() of a 400-digit integer overflows).
_MAX_INT = 2**63


def _number(ctx: _Context, value: Any, field: str) -> float:
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > _MAX_INT:
        ctx.fail(
            f"must be a finite number of sensible size, got an integer of {value.bit_length()} bits", field
        )
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        hint = ""
        if isinstance(value, str):
            try:
                float(value)
                hint = " (YAML 1.1 reads exponents without a dot, like 1e-3, as text: write 1.0e-3)"
            except ValueError:
                pass
        ctx.fail(f"must be a finite number, got {short_repr(value)}{hint}", field=field)
    return float(value)


def _integer(ctx: _Context, value: Any, field: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        ctx.fail(f"must be an integer, got {short_repr(value)}", field=field)
    if abs(value) > _MAX_INT:
        ctx.fail(f"must be an integer of sensible size, got one of {value.bit_length()} bits", field=field)
    return int(value)


def _vector(ctx: _Context, value: Any, n: int, field: str) -> np.ndarray:
    if not isinstance(value, list | tuple) or len(value) != n:
        got = f"{len(value)} values" if isinstance(value, list | tuple) else short_repr(value)
        ctx.fail(f"must be a list of {n} numbers, got {got}", field=field)
    return np.array([_number(ctx, v, f"{field}[{i}]") for i, v in enumerate(value)])


def _per_joint(ctx: _Context, value: Any, field: str) -> np.ndarray:
    if isinstance(value, list | tuple):
        return _vector(ctx, value, N_JOINTS, field)
    return np.full(N_JOINTS, _number(ctx, value, field))


def _units(ctx: _Context, raw: Any) -> tuple[float, float, float]:
    units = _mapping(ctx, raw, "units", ("length", "angle", "time"))
    factors = []
    for key, known in (("length", LENGTH_UNITS), ("angle", ANGLE_UNITS), ("time", TIME_UNITS)):
        if not isinstance(units[key], str) or units[key] not in known:
            ctx.fail(
                f"unknown {key} unit {short_repr(units[key])}; known: {', '.join(known)}",
                field=f"units.{key}",
            )
        factors.append(known[units[key]])
    return factors[0], factors[1], factors[2]


def _positive(ctx: _Context, value: float, field: str, unit: str, allow_zero: bool = False) -> float:
    if value < 0 or (value == 0 and not allow_zero):
        ctx.fail(f"must be {'>= 0' if allow_zero else '> 0'}, got {value:g} {unit}", field=field)
    return value
