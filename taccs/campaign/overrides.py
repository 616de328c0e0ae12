"""Override keys of a campaign spec: what each changes in a case, its aliases, and its value in SI.

Override keys (:data:`OVERRIDE_KEYS` lists the canonical ones; the aliases of :data:`ALIASES` are accepted):

========================================  ==================================================  ============
key                                       what it changes                                     unit
========================================  ==================================================  ============
``pso.<layer>.<name>``                    ``case.with_pso(layer, name=value)``; layer in        -
                                          ``layer1, layer2, single``, name a key of
                                          ``taccs.case.PSO_KEYS`` (``N_p`` = ``n_particles``)
``objective.<name>``                      ``case.with_objective(name=value)``                 -
``distance.epsilon`` (``epsilon``)        ``case.with_settings(epsilon=...)``                 length
``distance.clearance_threshold``          ``case.with_settings(clearance_threshold=...)``     length
(``clearance_threshold``, ``threshold``,
``DI_thred``)
``distance.slice_spacing``                ``case.with_settings(slice_spacing=...)``           length
``limits.T_max`` (``T_max``)              ``case.with_settings(T_max=...)``                   time
``limits.v_max``, ``limits.a_max``        every joint's limit (a number) or a list of 12      angle/time^k
``limits.joint_lower``, ``joint_upper``   joint ranges D (a number or a list of 12)           angle
``bounds.<var>``                          one row of ``case.bounds``: [min, max];             length/angle
                                          var in dx, dy, dz, alpha, beta, gamma
``feasible.proportion`` (``proportion``)  bounds of (dx, dy, dz) from the feasible-space box   -
                                          holding this share of the valid samples
                                          (Section 5, Fig. 11; ``feasible_space.feasible_bounds``)
``feasible.n_samples``, ``.seed``,        Monte Carlo samples / seed / box rule of that        -
``.rule``                                 analysis (defaults :data:`FEASIBLE_DEFAULTS`)
``planner.<name>``                        keyword argument ``name`` of the run function       as given
========================================  ==================================================  ============

Values are converted to SI by :func:`convert_overrides`; a run's identity (:mod:`taccs.campaign.runner`)
hashes the SI values. Unknown keys, a key given twice (alias and canonical), or a value of the wrong shape
raise :class:`~taccs.campaign.errors.CampaignSpecError` naming the spec file and the key.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from taccs.campaign.errors import CampaignSpecError
from taccs.case.schema import (
    ANGLE_UNITS,
    INPUT_LIMITS,
    LENGTH_UNITS,
    N_JOINTS,
    OBJECTIVE_KEYS,
    PSO_KEYS,
    PSO_LAYERS,
    TIME_UNITS,
    VARIABLE_NAMES,
)

__all__ = ["ALIASES", "FEASIBLE_DEFAULTS", "OVERRIDE_KEYS", "canonical_key", "convert_overrides"]

#: Short names accepted in a spec -> canonical key.
ALIASES: dict[str, str] = {
    "epsilon": "distance.epsilon",
    "clearance_threshold": "distance.clearance_threshold",
    "threshold": "distance.clearance_threshold",
    "DI_thred": "distance.clearance_threshold",
    "slice_spacing": "distance.slice_spacing",
    "T_max": "limits.T_max",
    "proportion": "feasible.proportion",
}

#: Defaults of the feasible-space analysis behind ``feasible.proportion``.
#: (``rule`` None: the default of ``taccs.planning.feasible_space.feasible_bounds``.)
FEASIBLE_DEFAULTS: dict[str, Any] = {"n_samples": 100_000, "seed": 0, "rule": None}

_PSO_ALIASES = {"N_p": "n_particles", "Np": "n_particles"}
_LENGTH_KEYS = ("distance.epsilon", "distance.clearance_threshold", "distance.slice_spacing")
_LIMIT_KEYS = ("limits.T_max", "limits.v_max", "limits.a_max", "limits.joint_lower", "limits.joint_upper")
_FEASIBLE_KEYS = ("feasible.proportion", "feasible.n_samples", "feasible.seed", "feasible.rule")

#: Every fixed canonical key (``planner.<name>`` keys are open).
OVERRIDE_KEYS: tuple[str, ...] = (
    *(f"pso.{layer}.{name}" for layer in PSO_LAYERS for name in PSO_KEYS),
    *(f"objective.{name}" for name in OBJECTIVE_KEYS),
    *_LENGTH_KEYS,
    *_LIMIT_KEYS,
    *(f"bounds.{var}" for var in VARIABLE_NAMES),
    *_FEASIBLE_KEYS,
)


def canonical_key(key: str, path: str | Path | None = None) -> str:
    """The canonical name of an override key (aliases and ``N_p`` resolved).

    Raises:
        CampaignSpecError: an unknown key (the message lists the known forms).
    """
    if not isinstance(key, str):
        raise CampaignSpecError(f"override keys must be strings, got {key!r}", path)
    key = ALIASES.get(key, key)
    parts = key.split(".")
    if len(parts) == 3 and parts[0] == "pso":
        key = f"pso.{parts[1]}.{_PSO_ALIASES.get(parts[2], parts[2])}"
    if key in OVERRIDE_KEYS or (key.startswith("planner.") and len(key) > len("planner.")):
        return key
    if key in ("w", "phi", "n_particles", *_PSO_ALIASES):
        hint = f"; name the layer, e.g. pso.layer1.{key} (layers: {', '.join(PSO_LAYERS)})"
    else:
        hint = (
            f"; known: pso.<{'|'.join(PSO_LAYERS)}>.<{'|'.join(PSO_KEYS)}|N_p>, objective.<name>, "
            f"{', '.join(_LENGTH_KEYS + _LIMIT_KEYS + _FEASIBLE_KEYS)}, bounds.<var>, planner.<kwarg>, "
            f"or an alias ({', '.join(ALIASES)})"
        )
    raise CampaignSpecError(f"unknown override key {key!r}{hint}", path, field=key)


def _number(value: Any, key: str, path: Any, integer: bool = False) -> float:
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 2**63:
        raise CampaignSpecError(
            f"must be a number of sensible size, got {value.bit_length()} bits", path, key
        )
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise CampaignSpecError(f"must be a finite number, got {value!r}", path, field=key)
    if integer and int(value) != value:
        raise CampaignSpecError(f"must be an integer, got {value!r}", path, field=key)
    return int(value) if integer else float(value)


def _bounded(value: float, limit: str, key: str, path: Any, scale: float, unit: str) -> None:
    """Refuse an SI value outside ``taccs.case.INPUT_LIMITS[limit]`` (the message in the spec's units)."""
    message = INPUT_LIMITS[limit].refusal(value, scale, unit)
    if message is not None:
        raise CampaignSpecError(message, path, field=key)


def _per_joint(value: Any, factor: float, key: str, path: Any) -> float | list[float]:
    if isinstance(value, list):
        if len(value) != N_JOINTS:
            raise CampaignSpecError(
                f"needs {N_JOINTS} values (one per joint), got {len(value)}", path, field=key
            )
        return [_number(v, key, path) * factor for v in value]
    return _number(value, key, path) * factor


def convert_overrides(
    overrides: Mapping[str, Any], units: Mapping[str, str], path: str | Path | None = None
) -> dict[str, Any]:
    """Canonical keys and SI values of spec overrides.

    Args:
        overrides: key (canonical or alias) -> value in ``units``.
        units: ``{"length": "mm"|"m", "angle": "deg"|"rad", "time": "s"}``.
        path: the spec file, for error messages.

    Returns:
        canonical key -> value in SI (m, rad, s); lists for per-joint and bounds values.

    Raises:
        CampaignSpecError: unknown key, key given twice, malformed value.
    """
    length = LENGTH_UNITS[units["length"]]
    angle = ANGLE_UNITS[units["angle"]]
    time = TIME_UNITS[units["time"]]
    out: dict[str, Any] = {}
    for raw_key, value in overrides.items():
        key = canonical_key(raw_key, path)
        if key in out:
            raise CampaignSpecError(f"given twice (as {raw_key!r} and another alias)", path, field=key)
        if key.startswith("pso."):
            name = key.split(".")[2]
            integer = PSO_KEYS[name][0] is int
            out[key] = _number(value, key, path, integer=integer)
            if name in INPUT_LIMITS:
                _bounded(out[key], name, key, path, 1.0, "")
        elif key == "objective.energy":
            if not isinstance(value, str):
                raise CampaignSpecError(f"must be an energy term's name, got {value!r}", path, field=key)
            out[key] = value
        elif key.startswith("objective."):
            out[key] = _number(value, key, path)
        elif key in _LENGTH_KEYS:
            out[key] = _number(value, key, path) * length
            _bounded(out[key], key.split(".")[1], key, path, length, units["length"])
        elif key == "limits.T_max":
            out[key] = _number(value, key, path) * time
        elif key == "limits.v_max":
            out[key] = _per_joint(value, angle / time, key, path)
        elif key == "limits.a_max":
            out[key] = _per_joint(value, angle / time**2, key, path)
        elif key in ("limits.joint_lower", "limits.joint_upper"):
            out[key] = _per_joint(value, angle, key, path)
        elif key.startswith("bounds."):
            var = key.split(".")[1]
            factor = length if VARIABLE_NAMES.index(var) < 3 else angle
            if not isinstance(value, list) or len(value) != 2:
                raise CampaignSpecError(f"must be [min, max], got {value!r}", path, field=key)
            lo, hi = (_number(v, key, path) * factor for v in value)
            if lo > hi:
                raise CampaignSpecError(f"min {value[0]} > max {value[1]}", path, field=key)
            out[key] = [lo, hi]
        elif key == "feasible.proportion":
            p = _number(value, key, path)
            if not 0.0 < p <= 1.0:
                raise CampaignSpecError(f"must lie in (0, 1], got {value!r}", path, field=key)
            out[key] = p
        elif key in ("feasible.n_samples", "feasible.seed"):
            out[key] = _number(value, key, path, integer=True)
        elif key == "feasible.rule":
            out[key] = str(value)
        else:  # planner.<kwarg>: passed through; must be JSON for the run's hash
            try:
                json.dumps(value)
            except TypeError as exc:
                raise CampaignSpecError(f"must be a JSON value, got {value!r}", path, field=key) from exc
            out[key] = value
    return out
