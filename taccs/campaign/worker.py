"""What a worker does with one run: load the case, apply the overrides, call the run function.

Everything here runs in the worker process (pool process or Dask worker) and must be importable there:
:class:`RunTask` is plain data, :func:`execute` turns any exception of the run into a failure record, and
the run function is picklable by reference (a module-level function). Cases and feasible spaces are cached
per process (both are immutable once built).
"""

from __future__ import annotations

import dataclasses
import datetime
import inspect
import json
import math
import os
import socket
import time
import traceback
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from taccs.campaign.spec import FEASIBLE_DEFAULTS, CampaignSpecError

__all__ = [
    "DEFAULT_RUNNER",
    "accepted_kwargs",
    "RunFunction",
    "RunTask",
    "apply_overrides",
    "default_run",
    "execute",
    "killed_failure",
    "raised_failure",
    "runner_name",
]


#: Name recorded in a run's settings for the default run function.
DEFAULT_RUNNER = "taccs.planning.api:plan"
#: Feasible spaces kept per worker process (each ~15 MB at 100 000 samples).
_FEASIBLE_CACHE_SIZE = 4

RunFunction = Callable[..., Any]


def default_run(case: Any, method: str, seed: int, **planner_settings: Any) -> Any:
    """The default run function: ``taccs.planning.api.plan(case, method=..., seed=..., config=...)``.

    Args:
        case: the :class:`taccs.case.Case` (robot loaded).
        method: a name of ``taccs.planning.api.METHODS`` (``"direct"``, ``"bilayer"``, ``"single"``).
        seed: the planner's seed.
        planner_settings: fields of :class:`~taccs.settings.PlannerConfig` (the ``planner.<name>`` overrides
            of a spec, e.g. ``polish: false``; a nested settings object such as ``search`` as a mapping of
            its fields, e.g. ``search: {samples: 8192}``).
    """
    from taccs.planning.api import plan  # lazy: a worker imports the planner when it runs

    config = case.planner_config
    if planner_settings:
        changes = {}
        for name, value in planner_settings.items():
            current = getattr(config, name)
            if dataclasses.is_dataclass(current) and isinstance(value, dict):
                value = dataclasses.replace(current, **value)
            changes[name] = value
        config = config.replace(**changes)
    return plan(case, method=method, seed=seed, config=config)


def accepted_kwargs(run_fn: RunFunction) -> set[str] | None:
    """Keyword arguments ``run_fn`` takes beyond (case, method, seed); None if it takes any."""
    if run_fn is default_run:
        from taccs.settings import PlannerConfig

        return {f.name for f in dataclasses.fields(PlannerConfig)}
    try:
        params = inspect.signature(run_fn).parameters
    except (TypeError, ValueError):  # no signature to read: the run will report a bad argument
        return None
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return None
    return {n for n in params if n not in ("case", "method", "seed")}


def runner_name(run_fn: RunFunction) -> str:
    if run_fn is default_run:
        return DEFAULT_RUNNER
    module = getattr(run_fn, "__module__", None) or type(run_fn).__module__
    name = getattr(run_fn, "__qualname__", None) or type(run_fn).__qualname__
    return f"{module}:{name}"


# ----------------------------------------------------------------------------------------------------------
# Tasks and their identity
# ----------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RunTask:
    """One run of a campaign, as sent to a worker (plain, picklable data).

    Attributes:
        key: sha256 of ``settings`` (:func:`taccs.campaign.store.run_key`).
        settings: what identifies the run (:func:`run_settings`).
        case_path: the case file, absolute.
        case_name: the case's ``name``.
        method: ``"bilayer"`` or ``"single"``.
        seed: the planner's seed.
        overrides: canonical override key -> SI value (:mod:`taccs.campaign.spec`).
        point: the grid values of this run's parameter point, in the spec's units.
        point_label: ``Point.label``.
    """

    key: str
    settings: Mapping[str, Any]
    case_path: str
    case_name: str
    method: str
    seed: int
    overrides: Mapping[str, Any]
    point: Mapping[str, Any]
    point_label: str

    def description(self) -> dict[str, Any]:
        """The fields of ``settings.json`` beside the hashed settings."""
        return {
            "case": self.case_name,
            "case_path": self.case_path,
            "method": self.method,
            "seed": self.seed,
            "point": dict(self.point),
            "point_label": self.point_label,
        }


# ----------------------------------------------------------------------------------------------------------
# What a worker does
# ----------------------------------------------------------------------------------------------------------
def apply_overrides(case: Any, overrides: Mapping[str, Any]) -> tuple[Any, dict[str, Any]]:
    """Apply SI overrides (canonical keys, :mod:`taccs.campaign.spec`) to a case.

    Args:
        case: a :class:`taccs.case.Case`.
        overrides: canonical key -> SI value.

    Returns:
        ``(case, planner_kwargs)``: the changed copy (validated again by the case) and the ``planner.<name>``
        keyword arguments for the run function.

    Raises:
        CaseFileError: a value the case refuses (for example a negative epsilon).
    """
    pso: dict[str, dict[str, Any]] = {}
    objective: dict[str, Any] = {}
    fields: dict[str, Any] = {}
    kwargs: dict[str, Any] = {}
    feasible: dict[str, Any] = {}
    bounds = None
    for key, value in overrides.items():
        head, _, rest = key.partition(".")
        if head == "pso":
            layer, name = rest.split(".")
            pso.setdefault(layer, {})[name] = value
        elif head == "objective":
            objective[rest] = value
        elif head in ("distance", "limits"):
            fields[rest] = np.asarray(value, dtype=float) if isinstance(value, list) else value
        elif head == "bounds":
            if bounds is None:
                bounds = np.array(case.bounds, dtype=float)
            bounds[list(case.variable_names).index(rest)] = value
        elif head == "feasible":
            feasible[rest] = value
        elif head == "planner":
            kwargs[rest] = value
        else:
            raise CampaignSpecError(f"unknown override key {key!r}", field=key)
    for name in ("v_max", "a_max", "joint_lower", "joint_upper"):
        if name in fields and np.ndim(fields[name]) == 0:
            fields[name] = np.full(12, float(fields[name]))
    if bounds is not None:
        fields["bounds"] = bounds
    for layer, settings in pso.items():
        case = case.with_pso(layer, **settings)
    if objective:
        case = case.with_objective(**objective)
    if fields:
        case = case.with_settings(**fields)
    if "proportion" in feasible:
        case = case.with_settings(bounds=_feasible_bounds(case, {**FEASIBLE_DEFAULTS, **feasible}))
    return case, kwargs


def _feasible_bounds(case: Any, opts: Mapping[str, Any]) -> np.ndarray:
    """Bounds with (dx, dy, dz) from the feasible-space box holding ``opts["proportion"]`` of the points."""
    from taccs.planning.feasible_space import feasible_bounds

    space = _feasible_space(
        str(case.path),
        str(case.robot_path),
        tuple(np.asarray(case.target).ravel()),
        tuple(case.joint_lower),
        tuple(case.joint_upper),
        int(opts["n_samples"]),
        int(opts["seed"]),
        case,
    )
    out = np.array(case.bounds, dtype=float)
    rule = {} if opts.get("rule") is None else {"rule": str(opts["rule"])}
    out[:3] = feasible_bounds(space, float(opts["proportion"]), **rule)[:3]
    return out


def _feasible_space(path, urdf, target, lower, upper, n, seed, case):  # noqa: ANN001, ANN202
    # Keyed on what the analysis depends on; the case itself (unhashable by value) rides along.
    key = (path, urdf, target, lower, upper, n, seed)
    cache = _FEASIBLE_SPACES
    if key not in cache:
        from taccs.planning.feasible_space import sample_feasible_space

        robot = case.robot if case.robot is not None else _load_case(path, "").robot
        if len(cache) >= _FEASIBLE_CACHE_SIZE:
            cache.pop(next(iter(cache)))
        cache[key] = sample_feasible_space(
            robot, case.target, n, seed=seed, joint_lower=case.joint_lower, joint_upper=case.joint_upper
        )
    return cache[key]


_FEASIBLE_SPACES: dict[tuple, Any] = {}


@lru_cache(maxsize=8)
def _load_case(path: str, sha256: str) -> Any:
    """A case loaded once per worker process (Case is frozen, so sharing it between runs is safe)."""
    from taccs.case import load_case

    del sha256  # part of the cache key only: a changed file is loaded again
    return load_case(path)


def _plan_to_dict(result: Any) -> dict[str, Any]:
    if isinstance(result, Mapping):
        doc = dict(result)
    elif callable(getattr(result, "to_dict", None)):
        doc = result.to_dict()
    else:
        raise TypeError(
            f"the run function returned a {type(result).__name__}; it must return a Plan (with to_dict()) "
            "or a JSON mapping"
        )
    # Round trip now, in the worker: a result JSON cannot hold must fail here as this run's failure.
    return json.loads(json.dumps(doc, allow_nan=True))


def _error_dict(exc: BaseException, reason: str | None = None) -> dict[str, Any]:
    return {
        "type": f"{type(exc).__module__}.{type(exc).__qualname__}",
        "message": str(exc),
        "constraint": getattr(exc, "constraint", None),
        "reason": reason or f"{type(exc).__name__}: {exc}",
        "traceback": "".join(traceback.format_exception(type(exc), exc, exc.__traceback__)),
    }


def _now() -> str:
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


def execute(task: RunTask, run_fn: RunFunction | None = None) -> dict[str, Any]:
    """Run one task (in a worker): load the case, apply the overrides, call the run function.

    Returns:
        ``{"status": "ok", "plan": dict, ...}`` or ``{"status": "failed", "error": dict, ...}``, with
        ``key``, ``host``, ``pid``, ``started``, ``elapsed`` [s]. An exception of the run becomes a failure;
        only a dying process (``os._exit``, a signal) escapes, and the back end records that.
    """
    run_fn = default_run if run_fn is None else run_fn
    meta: dict[str, Any] = {
        "key": task.key,
        "host": socket.gethostname(),
        "pid": os.getpid(),
        "started": _now(),
    }
    t0 = time.perf_counter()
    try:
        case = _load_case(task.case_path, str(task.settings["case_sha256"]))
        case, kwargs = apply_overrides(case, task.overrides)
        plan = _plan_to_dict(run_fn(case, task.method, task.seed, **kwargs))
    except Exception as exc:  # a failing run is data, not the end of the campaign
        return {**meta, "status": "failed", "elapsed": time.perf_counter() - t0, "error": _error_dict(exc)}
    return {**meta, "status": "ok", "elapsed": time.perf_counter() - t0, "plan": plan}


def raised_failure(task: RunTask, exc: BaseException) -> dict[str, Any]:
    """The failure of a run whose exception came from the back end, not from inside :func:`execute`."""
    return {"key": task.key, "status": "failed", "elapsed": math.nan, "error": _error_dict(exc)}


def killed_failure(task: RunTask, kills: int | None, exc: BaseException, backend: str) -> dict[str, Any]:
    times = "too often" if kills is None else f"{kills} time(s)"
    reason = f"the run killed its worker process {times} ({backend}: {type(exc).__name__})"
    err = _error_dict(exc, reason)
    err["message"] = f"{reason}: {exc}" if str(exc) else reason
    err["kills"] = kills
    err["killed_worker"] = True
    return {
        "key": task.key,
        "host": None,
        "pid": None,
        "started": None,
        "elapsed": math.nan,
        "status": "failed",
        "error": err,
        "kills": kills,
    }
