"""The :class:`Case`: one planning problem in SI units, frozen and validated.

It builds what the planner takes (:class:`~taccs.problem.Problem`, :class:`~taccs.settings.PlannerConfig`)
and the collision models, each once.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from taccs.case.fields import _check_limit, _check_limits, _Context
from taccs.case.schema import N_JOINTS, PSO_LAYERS
from taccs.case.sections import (
    _check_bounds_order,
    _check_joint_limits,
    _parse_objective,
    _parse_pso_layer,
)
from taccs.obstacles import BoxObstacle, CylinderObstacle, Obstacle
from taccs.problem import Problem
from taccs.settings import ObjectiveSettings, PlannerConfig, PSOSettings


@dataclass(frozen=True, eq=False)
class Case:
    """One planning problem, in SI units. Build it with :func:`load_case`; vary it with :meth:`with_settings`.

    Attributes:
        name: the case's name (``"case1"``).
        path: the case file it was loaded from (``None`` if built in code).
        robot: the robot model from ``taccs.kinematics.robot.load_robot`` (``None`` if not loaded).
        robot_path: the URDF, absolute.
        obstacles: the obstacles (the capsule excluded).
        capsule: the hull the robot is mounted on (docs/decisions.md, The capsule), a cylinder named
        ``"capsule"``.
        target: T_frame3_in_frame1, shape (4, 4) [m].
        q_start: start configuration, shape (12,) [rad].
        bounds: [min, max] of the layer-1 variables, shape (6, 2) [m, m, m, rad, rad, rad].
        variable_names: names of the rows of ``bounds`` (``dx, dy, dz, alpha, beta, gamma``).
        joint_lower, joint_upper: joint ranges D, shape (12,) [rad].
        v_max: joint speed limits, shape (12,) [rad/s].
        a_max: joint acceleration limits, shape (12,) [rad/s^2].
        T_max: limit on T_A1 + T_A2 [s].
        clearance_threshold: DI_thred, the least allowed robot-obstacle distance [m].
        epsilon: largest envelope error of a cylindrical obstacle (Section 3) [m].
        slice_spacing: distance between the circle slices of a robot cylinder [m].
        pso: layer (``layer1``, ``layer2``, ``single``) -> settings dict (keys of :data:`PSO_KEYS`).
        objective: ``energy`` (name of the energy term) and the weights ``w1``, ``w2``, ``w_prime``.
        description: free text from the file.
    """

    name: str
    path: Path | None
    robot: Any
    robot_path: Path
    obstacles: tuple[Obstacle, ...]
    capsule: CylinderObstacle
    target: np.ndarray
    q_start: np.ndarray
    bounds: np.ndarray
    variable_names: tuple[str, ...]
    joint_lower: np.ndarray
    joint_upper: np.ndarray
    v_max: np.ndarray
    a_max: np.ndarray
    T_max: float
    clearance_threshold: float
    epsilon: float
    slice_spacing: float
    pso: dict[str, dict[str, float | int]]
    objective: dict[str, Any]
    description: str = ""

    def __post_init__(self) -> None:
        ctx = _Context(self.path)
        shapes = {
            "target": (4, 4),
            "q_start": (N_JOINTS,),
            "bounds": (len(self.variable_names), 2),
            "joint_lower": (N_JOINTS,),
            "joint_upper": (N_JOINTS,),
            "v_max": (N_JOINTS,),
            "a_max": (N_JOINTS,),
        }
        for name, shape in shapes.items():
            arr = np.array(getattr(self, name), dtype=float)
            if arr.shape != shape or not np.isfinite(arr).all():
                ctx.fail(f"must be finite with shape {shape}, got shape {arr.shape}", field=name)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        _check_bounds_order(ctx, self.bounds, self.variable_names)
        _check_joint_limits(ctx, self.q_start, self.joint_lower, self.joint_upper)
        units = {"T_max": "s"}
        for name in ("T_max", "clearance_threshold", "epsilon", "slice_spacing"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
                ctx.fail(f"must be a number, got {value!r}", field=name)
            value = float(value)
            if not (math.isfinite(value) and (value > 0 or (name == "clearance_threshold" and value == 0))):
                ctx.fail(f"must be {'>= 0' if name == 'clearance_threshold' else '> 0'}, got {value!r}", name)
            _check_limit(ctx, value, name, name, 1.0, units.get(name, "m"))
            object.__setattr__(self, name, value)
        for name in ("v_max", "a_max"):
            _check_limits(ctx, getattr(self, name), "rate", name, 1.0, "per s")
        for name in ("q_start", "joint_lower", "joint_upper"):
            _check_limits(ctx, getattr(self, name), "angle", name, 1.0, "rad")
        _check_limits(ctx, self.target[:3, 3], "coordinate", "target", 1.0, "m")
        obstacles = tuple(self.obstacles)
        _check_limit(ctx, len(obstacles), "n_obstacles", "obstacles", 1.0, "obstacles")
        for i, obs in enumerate(obstacles):
            if not isinstance(obs, BoxObstacle | CylinderObstacle):
                ctx.fail(
                    f"must be a BoxObstacle or CylinderObstacle, got {type(obs).__name__}", f"obstacles[{i}]"
                )
        if not isinstance(self.capsule, CylinderObstacle):
            ctx.fail(f"must be a CylinderObstacle, got {type(self.capsule).__name__}", field="capsule")
        if not isinstance(self.pso, Mapping) or set(self.pso) != set(PSO_LAYERS):
            ctx.fail(f"must map each of {', '.join(PSO_LAYERS)} to its settings", field="pso")
        object.__setattr__(
            self, "pso", {layer: _parse_pso_layer(ctx, self.pso[layer], layer) for layer in PSO_LAYERS}
        )
        object.__setattr__(self, "objective", _parse_objective(ctx, self.objective))
        object.__setattr__(self, "obstacles", obstacles)
        object.__setattr__(self, "variable_names", tuple(self.variable_names))

    @functools.cached_property
    def clearance_model(self) -> Any:
        """The case's :class:`~taccs.collision.clearance.ClearanceModel`, built on first use and kept."""
        from taccs.collision.clearance import ClearanceModel  # lazy: collision is a layer above cases

        return ClearanceModel.for_problem(self.robot if self.robot is not None else self.robot_path, self)

    @functools.cached_property
    def reference_model(self) -> Any:
        """The case's :class:`~taccs.collision.reference.ReferenceModel` (Coal), built on first use."""
        from taccs.collision.reference import ReferenceModel  # lazy: collision is a layer above cases

        return ReferenceModel.for_problem(self.robot if self.robot is not None else self.robot_path, self)

    def with_settings(self, **overrides: Any) -> Case:
        """A copy with the given fields replaced (``dataclasses.replace``), validated again.

        Example: ``case.with_settings(epsilon=0.002, T_max=15.0)``.
        """
        return dataclasses.replace(self, **overrides)

    def with_pso(self, layer: str, **settings: float | int) -> Case:
        """A copy with some PSO settings of one layer replaced, e.g. ``case.with_pso("layer1", w=0.6)``."""
        ctx = _Context(self.path)
        if layer not in self.pso:
            ctx.fail(f"unknown PSO layer {layer!r}; known: {', '.join(self.pso)}", field="pso")
        merged = {**self.pso[layer], **settings}
        pso = {**{k: dict(v) for k, v in self.pso.items()}, layer: _parse_pso_layer(ctx, merged, layer)}
        return dataclasses.replace(self, pso=pso)

    def with_objective(self, **settings: Any) -> Case:
        """A copy with some objective settings replaced, e.g. ``case.with_objective(w1=0.3, w2=0.7)``."""
        return dataclasses.replace(
            self, objective=_parse_objective(_Context(self.path), {**self.objective, **settings})
        )

    @cached_property
    def problem(self) -> Problem:
        """The planning problem of this case (typed, immutable, SI), built once."""
        return Problem(
            name=self.name,
            obstacles=self.obstacles,
            capsule=self.capsule,
            target=self.target,
            q_start=self.q_start,
            bounds=self.bounds,
            joint_lower=self.joint_lower,
            joint_upper=self.joint_upper,
            v_max=self.v_max,
            a_max=self.a_max,
            T_max=self.T_max,
            clearance_threshold=self.clearance_threshold,
            epsilon=self.epsilon,
            slice_spacing=self.slice_spacing,
        )

    @cached_property
    def planner_config(self) -> PlannerConfig:
        """The planner configuration of this case: its PSO layers and objective, defaults for the rest."""
        return PlannerConfig(
            pso={layer: PSOSettings(**values) for layer, values in self.pso.items()},
            objective=ObjectiveSettings(**self.objective),
        )

    def obstacle(self, name: str) -> Obstacle:
        """The obstacle called ``name`` (``"capsule"`` included)."""
        for obs in (*self.obstacles, self.capsule):
            if obs.name == name:
                return obs
        raise KeyError(
            f"case {self.name} has no obstacle {name!r}; it has "
            f"{', '.join(o.name for o in self.obstacles)}, capsule"
        )
