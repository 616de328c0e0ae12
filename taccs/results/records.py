"""What one planner run contributes to the tables: a :class:`RunRecord`, built from a plan."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class RunRecord:
    """The numbers one planner run contributes to Tables 3 and 4.

    Attributes:
        case: case name (``"case1"``).
        method: ``"bilayer"`` or ``"single"``.
        seed: the run's seed.
        wall_time: convergence (wall) time [s].
        iterations: PSO iterations summed over the layers.
        F: T + Path (Table 4) [-].
        T: T_A1 + T_A2 [s].
        path: joint path length [rad].
        v_max: largest joint speed [rad/s].
        a_max: largest joint acceleration [rad/s^2].
        frame2_pose: (dx, dy, dz, alpha, beta, gamma), shape (6,) [m, m, m, rad, rad, rad].
        min_clearance: least robot-obstacle distance over the motion [m].
        history: layer -> best objective value per iteration.
    """

    case: str
    method: str
    seed: int
    wall_time: float
    iterations: int
    F: float
    T: float
    path: float
    v_max: float
    a_max: float
    frame2_pose: NDArray[np.float64]
    min_clearance: float = math.nan
    history: Mapping[str, Sequence[float]] = field(default_factory=dict)

    def table4_values(self) -> dict[str, float]:
        """This run's Table 4 column, in the paper's units (:data:`TABLE4_PARAMETERS`)."""
        p = np.asarray(self.frame2_pose, dtype=float)
        return {
            "dx": 1e3 * p[0],
            "dy": 1e3 * p[1],
            "dz": 1e3 * p[2],
            "alpha": math.degrees(p[3]),
            "beta": math.degrees(p[4]),
            "gamma": math.degrees(p[5]),
            "V_max": math.degrees(self.v_max),
            "A_max": math.degrees(self.a_max),
            "T": self.T,
            "Path": self.path,
            "F": self.F,
        }

    def to_dict(self) -> dict[str, Any]:
        """Flat dict for a CSV row (frame-2 pose in the paper's mm / deg)."""
        row: dict[str, Any] = {
            "case": self.case,
            "method": self.method,
            "seed": self.seed,
            "wall_time_s": self.wall_time,
            "iterations": self.iterations,
            "min_clearance_mm": 1e3 * self.min_clearance,
        }
        row.update(self.table4_values())
        return row


def record_from_plan(plan: Any, case: str, method: str, seed: int) -> RunRecord:
    """A :class:`RunRecord` from a :class:`taccs.planning.api.Plan` (or any object with its attributes)."""
    iterations = plan.iterations
    n_iter = int(sum(iterations.values())) if isinstance(iterations, Mapping) else int(iterations)
    return RunRecord(
        case=case,
        method=method,
        seed=int(seed),
        wall_time=float(plan.wall_time),
        iterations=n_iter,
        F=float(plan.F),
        T=float(plan.T),
        path=float(plan.path_length),
        v_max=float(plan.v_max),
        a_max=float(plan.a_max),
        frame2_pose=np.asarray(plan.frame2_pose, dtype=float),
        min_clearance=float(getattr(plan, "min_clearance", math.nan)),
        history={k: list(v) for k, v in dict(getattr(plan, "history", {}) or {}).items()},
    )
