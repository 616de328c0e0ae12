"""The problem with the robot and the collision models built for it, passed to every planner.

Building the envelope model (Eq. 6) and the Coal reference takes a moment; a :class:`Workspace` builds them
once for a (problem, robot) pair and hands them down explicitly, so nothing below keeps a cache.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from taccs.collision.clearance import ClearanceModel
from taccs.collision.pair_gradients import PairDistances
from taccs.collision.reference import ReferenceModel
from taccs.kinematics.robot import Robot
from taccs.problem import Problem

__all__ = ["Workspace"]


@dataclass(frozen=True, eq=False)
class Workspace:
    """A problem, its robot and its collision models.

    Attributes:
        problem: the planning problem.
        robot: the robot (kinematics).
        clearance: the envelope clearance model of Eq. 6 (certified lower bounds, batched).
        reference: Coal's exact distances (robot-obstacle and self).
        pairs: exact robot-obstacle pair distances with joint-space gradients (for the refinement).
    """

    problem: Problem
    robot: Robot
    clearance: ClearanceModel
    reference: ReferenceModel
    pairs: PairDistances

    @classmethod
    def build(
        cls, problem: Problem, robot: Robot, *, clearance: Any = None, reference: Any = None
    ) -> Workspace:
        """Build the models of ``problem`` for ``robot`` (or reuse the given ones)."""
        clearance = ClearanceModel.for_problem(robot, problem) if clearance is None else clearance
        reference = ReferenceModel.for_problem(robot, problem) if reference is None else reference
        return cls(problem, robot, clearance, reference, PairDistances(reference, robot))
