"""One planning problem as typed, immutable data (SI units): scene, task, start, limits, distance settings.

A :class:`Problem` holds no robot and no solver settings: the robot (:class:`taccs.kinematics.robot.Robot`)
and the collision models are built once and passed next to it (:class:`taccs.planning.workspace.Workspace`),
and the solver settings are a :class:`taccs.settings.PlannerConfig`. A case file is read into both at the
edge (``taccs.load_case(path).problem`` / ``.planner_config``); code can also build one directly.

The attribute names are those of the case file's sections (``target``, ``q_start``, ``bounds``, ...), so
functions that only read them work for either.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from taccs._arrays import frozen_array
from taccs.description.joints import N_JOINTS
from taccs.obstacles import BoxObstacle, CylinderObstacle, Obstacle

__all__ = ["FRAME2_VARIABLES", "Problem"]

#: The six layer-1 variables of Eq. 2 (rows of :attr:`Problem.bounds`): three lengths [m], three angles [rad].
FRAME2_VARIABLES = ("dx", "dy", "dz", "alpha", "beta", "gamma")


@dataclass(frozen=True, eq=False)
class Problem:
    """A TACCS planning problem (Section 5's cases are two of them).

    Attributes:
        name: a name for reports.
        obstacles: the obstacles (the capsule excluded).
        capsule: the hull the robot is mounted on (checked against every part but R1, R2), or None.
        target: T_3_in_1, the task pose of frame 3 in frame 1, shape (4, 4) [m].
        q_start: start configuration, shape (12,) [rad].
        bounds: [min, max] of the frame-2 variables (dx, dy, dz, alpha, beta, gamma), shape (6, 2)
            [m, m, m, rad, rad, rad].
        joint_lower, joint_upper: joint ranges D, shape (12,) [rad].
        v_max, a_max: joint speed and acceleration limits, shape (12,) [rad/s, rad/s^2].
        T_max: limit on T_A1 + T_A2 [s].
        clearance_threshold: DI_thred, the least allowed robot-obstacle distance [m].
        epsilon: largest envelope error of a cylindrical obstacle (Section 3) [m].
        slice_spacing: largest spacing of the circle slices of a robot cylinder [m].
    """

    name: str
    obstacles: tuple[Obstacle, ...]
    capsule: CylinderObstacle | None
    target: NDArray[np.float64]
    q_start: NDArray[np.float64]
    bounds: NDArray[np.float64]
    joint_lower: NDArray[np.float64]
    joint_upper: NDArray[np.float64]
    v_max: NDArray[np.float64]
    a_max: NDArray[np.float64]
    T_max: float
    clearance_threshold: float
    epsilon: float
    slice_spacing: float

    def __post_init__(self) -> None:
        shapes = {
            "target": (4, 4),
            "q_start": (N_JOINTS,),
            "bounds": (len(FRAME2_VARIABLES), 2),
            "joint_lower": (N_JOINTS,),
            "joint_upper": (N_JOINTS,),
            "v_max": (N_JOINTS,),
            "a_max": (N_JOINTS,),
        }
        for name, shape in shapes.items():
            object.__setattr__(self, name, frozen_array(getattr(self, name), shape, f"Problem.{name}"))
        obstacles = tuple(self.obstacles)
        for obs in obstacles:
            if not isinstance(obs, BoxObstacle | CylinderObstacle):
                raise ValueError(
                    f"Problem.obstacles: {obs!r} is neither a BoxObstacle nor a CylinderObstacle"
                )
        object.__setattr__(self, "obstacles", obstacles)
        if np.any(self.bounds[:, 0] > self.bounds[:, 1]):
            i = int(np.flatnonzero(self.bounds[:, 0] > self.bounds[:, 1])[0])
            raise ValueError(f"Problem.bounds: {FRAME2_VARIABLES[i]} has min > max: {self.bounds[i]}")
        if np.any(self.joint_lower >= self.joint_upper):
            raise ValueError("Problem.joint_lower must be < joint_upper for every joint")
        if np.any((self.q_start < self.joint_lower) | (self.q_start > self.joint_upper)):
            j = int(np.flatnonzero((self.q_start < self.joint_lower) | (self.q_start > self.joint_upper))[0])
            raise ValueError(f"Problem.q_start: joint {j + 1} is outside its range ({self.q_start[j]:g} rad)")
        if np.any(self.v_max <= 0) or np.any(self.a_max <= 0):
            raise ValueError("Problem.v_max and a_max must be > 0 for every joint")
        for name in ("T_max", "clearance_threshold", "epsilon", "slice_spacing"):
            value = float(getattr(self, name))
            if not math.isfinite(value) or value < 0 or (value == 0 and name != "clearance_threshold"):
                raise ValueError(f"Problem.{name} must be finite and > 0, got {value!r}")
            object.__setattr__(self, name, value)

    @property
    def variable_names(self) -> tuple[str, ...]:
        """Names of the rows of :attr:`bounds`."""
        return FRAME2_VARIABLES

    def replace(self, **changes: Any) -> Problem:
        """A copy with some fields replaced and validated again, e.g. ``problem.replace(T_max=10.0)``."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The numeric settings as plain data (SI), for the plan JSON (obstacles by name only)."""
        return {
            "name": self.name,
            "obstacles": [o.name for o in self.obstacles],
            "target_T_3_in_1": self.target.tolist(),
            "q_start": self.q_start.tolist(),
            "bounds": self.bounds.tolist(),
            "joint_lower": self.joint_lower.tolist(),
            "joint_upper": self.joint_upper.tolist(),
            "v_max": self.v_max.tolist(),
            "a_max": self.a_max.tolist(),
            "T_max": self.T_max,
            "clearance_threshold": self.clearance_threshold,
            "epsilon": self.epsilon,
            "slice_spacing": self.slice_spacing,
        }
