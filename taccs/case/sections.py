"""The structured sections of a case file: target rotation, bounds, joint limits, PSO, objective, robot.

:class:`~taccs.case.case.Case` checks its settings with the same functions when it is built in code.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from taccs._messages import short_repr
from taccs.case.fields import (
    _check_limit,
    _check_limits,
    _Context,
    _integer,
    _mapping,
    _number,
    _positive,
    _vector,
)
from taccs.case.schema import MAX_NAME_CHARS, OBJECTIVE_KEYS, PSO_KEYS, VARIABLE_IS_LENGTH
from taccs.data import DATA_DIR
from taccs.trajectory.energy import get_energy


def _rotation(ctx: _Context, raw: Any, angle: float) -> np.ndarray:
    """Rotation matrix (3, 3) from ``{rpy: [roll, pitch, yaw]}`` or ``{axis_angle: {axis, angle}}``."""
    if not isinstance(raw, Mapping) or len(raw) != 1 or next(iter(raw)) not in ("rpy", "axis_angle"):
        ctx.fail(
            f"must be exactly one of {{rpy: [roll, pitch, yaw]}} or {{axis_angle: {{axis, angle}}}}, "
            f"got {short_repr(raw)}",
            field="target.rotation",
        )
    if "rpy" in raw:
        rpy = _vector(ctx, raw["rpy"], 3, "target.rotation.rpy") * angle
        _check_limits(ctx, rpy, "angle", "target.rotation.rpy", angle, "")
        roll, pitch, yaw = rpy
        return _rz(yaw) @ _ry(pitch) @ _rx(roll)
    spec = _mapping(ctx, raw["axis_angle"], "target.rotation.axis_angle", ("axis", "angle"))
    axis = _vector(ctx, spec["axis"], 3, "target.rotation.axis_angle.axis")
    norm = float(np.linalg.norm(axis))
    if not (1e-12 <= norm <= 1e12):
        ctx.fail(
            f"axis must be non-zero and finite, got length {norm:g}", field="target.rotation.axis_angle.axis"
        )
    k = axis / norm
    theta = _number(ctx, spec["angle"], "target.rotation.axis_angle.angle") * angle
    _check_limit(ctx, theta, "angle", "target.rotation.axis_angle.angle", angle, "")
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(theta) * kx + (1.0 - math.cos(theta)) * kx @ kx  # Rodrigues


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _check_bounds_order(ctx: _Context, bounds: np.ndarray, names: tuple[str, ...]) -> None:
    bad = np.flatnonzero(bounds[:, 0] > bounds[:, 1])
    if bad.size:
        i = int(bad[0])
        unit = "m" if i < len(VARIABLE_IS_LENGTH) and VARIABLE_IS_LENGTH[i] else "rad"
        ctx.fail(f"min > max: [{bounds[i, 0]:g}, {bounds[i, 1]:g}] {unit}", field=f"bounds.{names[i]}")


def _check_joint_limits(ctx: _Context, q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> None:
    bad = np.flatnonzero(lower >= upper)
    if bad.size:
        ctx.fail(
            f"joint {bad[0] + 1}: lower {lower[bad[0]]:g} rad >= upper {upper[bad[0]]:g} rad",
            field="limits.joint_lower",
        )
    bad = np.flatnonzero((q < lower) | (q > upper))
    if bad.size:
        ctx.fail(
            f"joint {bad[0] + 1} starts at {q[bad[0]]:g} rad, outside "
            f"[{lower[bad[0]]:g}, {upper[bad[0]]:g}] rad",
            field=f"start.q[{bad[0]}]",
        )


def _parse_pso_layer(ctx: _Context, raw: Any, layer: str) -> dict[str, float | int]:
    settings = _mapping(ctx, raw, f"pso.{layer}", tuple(PSO_KEYS))
    out: dict[str, float | int] = {}
    for key, (kind, low, inclusive) in PSO_KEYS.items():
        field = f"pso.{layer}.{key}"
        raw_value = settings[key]
        if kind is float and isinstance(raw_value, np.floating | np.integer):
            raw_value = float(raw_value)  # numpy scalars from code (with_pso), not from a file
        if kind is int and isinstance(raw_value, np.integer):
            raw_value = int(raw_value)
        value = _integer(ctx, raw_value, field) if kind is int else _number(ctx, raw_value, field)
        if value < low or (value == low and not inclusive):
            ctx.fail(f"must be {'>=' if inclusive else '>'} {low:g}, got {value:g}", field=field)
        if key in ("n_particles", "max_iter", "patience"):
            _check_limit(ctx, value, key, field, 1.0, "")
        elif key == "tol":
            _check_limit(ctx, value, "weight", field, 1.0, "")
        else:
            _check_limit(ctx, value, "pso_coefficient", field, 1.0, "")
        out[key] = value
    return out


def _parse_objective(ctx: _Context, raw: Any) -> dict[str, Any]:
    obj = _mapping(ctx, raw, "objective", OBJECTIVE_KEYS)
    if not isinstance(obj["energy"], str) or not obj["energy"] or len(obj["energy"]) > MAX_NAME_CHARS:
        ctx.fail(
            f"must be the name of an energy term (e.g. 'path'), got {short_repr(obj['energy'])}",
            field="objective.energy",
        )
    try:
        get_energy(obj["energy"])
    except ValueError as exc:
        ctx.fail(str(exc), field="objective.energy")
    out: dict[str, Any] = {"energy": obj["energy"]}
    for key in ("w1", "w2", "w_prime"):
        value = obj[key]
        if isinstance(value, np.floating | np.integer):
            value = float(value)
        out[key] = _positive(
            ctx, _number(ctx, value, f"objective.{key}"), f"objective.{key}", "", allow_zero=True
        )
        _check_limit(ctx, out[key], "weight", f"objective.{key}", 1.0, "")
    if out["w1"] == 0 and out["w2"] * out["w_prime"] == 0:
        ctx.fail(
            f"w1 = {out['w1']:g} and w2 x w_prime = {out['w2'] * out['w_prime']:g}: the objective would be 0 "
            "for every motion, so any plan would be optimal; give the time or the energy a positive weight",
            field="objective.w1",
        )
    return out


def _resolve_robot(ctx: _Context, raw: Any) -> Path:
    """The URDF: absolute as given; relative, beside the case file if there, else in the shipped data."""
    if not isinstance(raw, str) or not raw or len(raw) > 4096 or "\x00" in raw:
        ctx.fail(f"must be a path to a URDF, got {short_repr(raw)}", field="robot")
    p = Path(raw)
    if p.is_absolute():
        return p
    if ctx.path is not None:
        beside = Path(ctx.path).parent / p
        if beside.is_file():
            return beside.resolve()
    return (DATA_DIR / p).resolve()
