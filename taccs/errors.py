"""Exception tree of taccs.

Every error a user can trigger derives from :class:`TaccsError`, and the input errors also from
:class:`ValueError`, so ``except ValueError`` keeps working for callers who do not know this module.
Each exception carries the offending data as attributes, and its message names the file, field or value.
"""

from __future__ import annotations


class TaccsError(Exception):
    """Base class of every taccs error."""


class InvalidTransformError(TaccsError, ValueError):
    """A 4x4 matrix that is not a rigid transform (not in SE(3))."""


class RobotDescriptionError(TaccsError, ValueError):
    """A URDF that is missing, unreadable, or not of the TACCS arm family."""


class CaseFileError(TaccsError, ValueError):
    """A case file with a missing field, a bad unit, or invalid geometry.

    Attributes:
        path: the case file.
        obstacle: the obstacle at fault (for example ``"O10"``), or ``None``.
        field: the field at fault (for example ``"vertices[6]"``), or ``None``.
    """

    def __init__(
        self, message: str, path: str | None = None, obstacle: str | None = None, field: str | None = None
    ) -> None:
        where = ", ".join(
            part
            for part in (
                f"file {path}" if path else "",
                f"obstacle {obstacle}" if obstacle else "",
                f"field {field}" if field else "",
            )
            if part
        )
        super().__init__(f"{where}: {message}" if where else message)
        self.path = path
        self.obstacle = obstacle
        self.field = field


class GeometryError(TaccsError, ValueError):
    """Invalid geometry: a degenerate circle, a non-planar or non-convex polygon, a duplicated vertex."""


class UnreachableError(TaccsError, ValueError):
    """A target pose for which no inverse-kinematics solution exists within the joint limits."""


class PlanningError(TaccsError, RuntimeError):
    """A planner that could not find a motion meeting every constraint.

    Attributes:
        constraint: the constraint that could not be met (for example ``"clearance"``).
    """

    def __init__(self, message: str, constraint: str | None = None) -> None:
        super().__init__(message)
        self.constraint = constraint


class ViewerError(TaccsError, RuntimeError):
    """The meshcat viewer cannot show what it was asked to (no server, a plan of another robot or case)."""


class PlanFileError(TaccsError, ValueError):
    """A plan file that cannot be trusted: unreadable, malformed, or failing a check when it is loaded.

    Attributes:
        path: the plan file (or ``"<dict>"``).
        check: the check that failed (``"file"``, ``"format"``, ``"finite"``, ``"limits"``, ``"target"``,
            ``"case"``, ``"clearance"``; see :mod:`taccs.planning.verify`).
    """

    def __init__(self, message: str, path: str | None = None, check: str | None = None) -> None:
        super().__init__(message)
        self.path = path
        self.check = check
