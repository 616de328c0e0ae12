"""taccs: collision-free, time- and energy-minimal motion planning for a two-arm cascade combination system.

Implements Xu et al., "Collision-Free Trajectory Planning Optimization Algorithms for Two-Arm Cascade
Combination System", Mathematics 12 (2024) 2245, on Pinocchio and Coal.

Typical use::

    import taccs

    case = taccs.load_case("configs/case1.yaml")       # obstacles, target, limits, PSO settings (SI)
    plan = taccs.plan(case, seed=0)                    # the F optimum, certified collision-free
    print(plan.F, plan.min_clearance, plan.min_clearance_pair)
    plan.to_json("plan.json")

The names below are imported on first use, so ``import taccs`` stays light (no Pinocchio, Coal or
meshcat until they are needed).
"""

from __future__ import annotations

import importlib
from typing import Any

from taccs.errors import (
    CaseFileError,
    GeometryError,
    InvalidTransformError,
    PlanFileError,
    PlanningError,
    RobotDescriptionError,
    TaccsError,
    UnreachableError,
    ViewerError,
)

__version__ = "0.1.0"

_LAZY = {
    # robot description and kinematics
    "load_robot": "taccs.kinematics.robot",
    "Robot": "taccs.kinematics.robot",
    "Arm": "taccs.kinematics.robot",
    "frame2_pose": "taccs.kinematics.pose",
    "frame2_params": "taccs.kinematics.pose",
    "check_transform": "taccs.kinematics.screws",
    # cases
    "load_case": "taccs.case",
    "Case": "taccs.case",
    "BoxObstacle": "taccs.obstacles",
    "CylinderObstacle": "taccs.obstacles",
    # geometry (Section 3)
    "Circle": "taccs.geometry.primitives",
    "Disc": "taccs.geometry.primitives",
    "Polygon": "taccs.geometry.primitives",
    "fun_CP": "taccs.geometry.distance",
    "fun_PP": "taccs.geometry.distance",
    "fun_DP": "taccs.geometry.distance",
    "n_edges": "taccs.geometry.envelope",
    # clearance and reference distances
    "min_distance": "taccs.collision.clearance",
    "min_distance_batch": "taccs.collision.clearance",
    "swept_bound": "taccs.collision.clearance",
    "ClearanceModel": "taccs.collision.clearance",
    "exact_distance": "taccs.collision.reference",
    "exact_distance_batch": "taccs.collision.reference",
    "self_distance": "taccs.collision.reference",
    # trajectories and planning
    "Motion": "taccs.trajectory.motion",
    "Segment": "taccs.trajectory.motion",
    "min_duration": "taccs.trajectory.quintic",
    "register_energy": "taccs.trajectory.energy",
    # problems, settings and planning
    "Problem": "taccs.problem",
    "PlannerConfig": "taccs.settings",
    "PSOSettings": "taccs.settings",
    "ObjectiveSettings": "taccs.settings",
    "SearchSettings": "taccs.settings",
    "RefineSettings": "taccs.settings",
    "CertificationSettings": "taccs.settings",
    "Workspace": "taccs.planning.workspace",
    "pso_minimize": "taccs.planning.pso",
    "plan": "taccs.planning.api",
    "plan_problem": "taccs.planning.api",
    "METHODS": "taccs.planning.api",
    "DEFAULT_METHOD": "taccs.planning.api",
    "Plan": "taccs.planning.result",
    "load_plan": "taccs.planning.result",
    "sample_feasible_space": "taccs.planning.feasible_space",
    "feasible_bounds": "taccs.planning.feasible_space",
    # campaigns
    "run_campaign": "taccs.campaign",
}

__all__ = [
    "CaseFileError",
    "GeometryError",
    "InvalidTransformError",
    "PlanFileError",
    "PlanningError",
    "RobotDescriptionError",
    "TaccsError",
    "UnreachableError",
    "ViewerError",
    "__version__",
    *_LAZY,
]


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'taccs' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
