"""Public planning API: ``taccs.plan(case, method="bilayer" | "single", seed=..., progress=...)``."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from taccs.planning.bilayer import plan_bilayer
from taccs.planning.plan import Plan, PlannerSettings, load_plan
from taccs.planning.prechecks import run_prechecks
from taccs.planning.single import plan_single

__all__ = ["METHODS", "Plan", "PlannerSettings", "load_plan", "plan"]

#: Planner methods: Algorithm A2 (Eq. 14) and Algorithm A1 (Eq. 10).
METHODS = ("bilayer", "single")

_CASES: dict[tuple[str, float], object] = {}


def _load(case):  # noqa: ANN001, ANN202
    """A Case from a Case or a path; loaded cases are cached per file (and modification time)."""
    if not isinstance(case, str | Path):
        if getattr(case, "robot", None) is None:
            raise ValueError(f"case {getattr(case, 'name', case)!r} has no robot loaded (load_robot=False?)")
        return case
    from taccs.case import load_case

    p = Path(case).resolve()
    key = (str(p), p.stat().st_mtime if p.is_file() else 0.0)
    if key not in _CASES:
        _CASES[key] = load_case(p)
    return _CASES[key]


def plan(
    case,  # noqa: ANN001 - taccs.case.Case | str | Path
    method: str = "bilayer",
    seed: int | None = None,
    progress: Callable[[str, int, float], None] | None = None,
    settings: PlannerSettings | None = None,
) -> Plan:
    """Plan a collision-free, time- and energy-minimal TACCS motion from the case's start to its target.

    Args:
        case: a :class:`taccs.case.Case` or the path of a case file (e.g. ``"configs/case1.yaml"``).
        method: ``"bilayer"`` (Algorithm A2, Eq. 14; the paper's faster method) or ``"single"`` (Algorithm A1,
            Eq. 10).
        seed: seed of every random choice (None: fresh entropy, not reproducible).
        progress: optional callback ``progress(layer, iteration, best_value)`` after every PSO iteration;
            layer is ``"single"``, ``"layer1"``, ``"layer2_arm1"`` or ``"layer2_arm2"``.
        settings: planner settings (polish, pruning, restarts, certification); defaults if None.

    Returns:
        A :class:`Plan` meeting every constraint, with a clearance certified over the whole motion and
        re-checked with Coal's exact distances.

    Raises:
        ValueError: an unknown method; CaseFileError for a bad case file.
        PlanningError: no motion meets the constraints (``.constraint`` names the one that failed), or a
            pre-check refused the task before the search (:mod:`taccs.planning.prechecks`).
    """
    if method not in METHODS:
        raise ValueError(f"unknown planning method {method!r}; known: {', '.join(METHODS)}")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise ValueError(f"seed must be a non-negative integer or None, got {seed!r}")
    c = _load(case)
    run_prechecks(c)  # impossible tasks fail here, in milliseconds, with the reason (issue 10)
    runner = plan_bilayer if method == "bilayer" else plan_single
    return runner(c, seed=seed, progress=progress, settings=settings)
