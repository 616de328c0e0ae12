"""How a pre-check refuses a task: a :class:`~taccs.errors.PlanningError` naming the check."""

from __future__ import annotations

from typing import Any

from taccs.errors import PlanningError


def _fail(message: str, constraint: str) -> None:
    raise PlanningError(f"pre-check {constraint}: {message}", constraint=constraint)


def _name(problem: Any) -> str:
    return f"case {getattr(problem, 'name', '?')}"
