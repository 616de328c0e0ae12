"""taccs: collision-free, time- and energy-minimal motion planning for a two-arm cascade combination system.

Implements Xu et al., "Collision-Free Trajectory Planning Optimization Algorithms for Two-Arm Cascade
Combination System", Mathematics 12 (2024) 2245, on Pinocchio and Coal.
"""

from taccs.errors import (
    CaseFileError,
    GeometryError,
    InvalidTransformError,
    PlanningError,
    RobotDescriptionError,
    TaccsError,
    UnreachableError,
    ViewerError,
)

__version__ = "0.1.0"

__all__ = [
    "CaseFileError",
    "GeometryError",
    "InvalidTransformError",
    "PlanningError",
    "RobotDescriptionError",
    "TaccsError",
    "UnreachableError",
    "ViewerError",
    "__version__",
]
