"""Pre-checks: refuse, before any search, a task that cannot have a solution (docs/decisions.md, Pre-checks).

Each check takes milliseconds and names the cause with numbers; a failed check raises
:class:`taccs.errors.PlanningError` whose ``.constraint`` names the check:

================  ==========================================================================================
``reach``         the target's distance from arm 1's shoulder exceeds the robot's reach (a sound bound: the
                  sum of the link lengths between successive joint axes)
``target_clearance``  the end link (R22), whose pose the target fixes alone, is inside an obstacle or closer
                  to one than the clearance threshold (Coal's exact distance, penetration depth inside)
``wrist_clearance``  at every arm-2 J6 angle, a part that J6 alone still moves once the target is fixed
                  (R21 on link 5; R20, J5's housing, which J5 turns about its own axis) is closer than the
                  threshold to an obstacle (sampled angles, with what a part can move between them: sound)
``start_joint_range``  a start joint outside its range
``start_clearance``  the start configuration is closer to an obstacle than the threshold (Coal)
``frame2_ik``     no frame-2 pose in the bounds box has an IK solution for both arms within the joint ranges:
                  first a sound test (the box is out of arm 1's reach, or too far from the target for arm 2),
                  then a seeded batch of sampled poses
``T_max``         T_max is below a lower bound of the time any target configuration needs: the end effector
                  must travel the distance (and turn the angle) between its start and target poses, and the
                  joints' speed and acceleration limits bound how far they can move it within T_max
================  ==========================================================================================

Only ``frame2_ik``'s sampled stage can refuse a task that has a solution (a feasible region too small for
:data:`FRAME2_SAMPLES` uniform samples to hit); the planners' own swarms would then almost surely miss it too.

The checks read only the attributes shared by :class:`taccs.case.Case` and the planner's problem type
(``target, q_start, bounds, joint_lower, joint_upper, v_max, a_max, T_max, clearance_threshold, obstacles,
capsule``) plus an explicit robot, so they work for either.

Modules: :mod:`~taccs.planning.prechecks.reach` (``reach``, ``frame2_ik``),
:mod:`~taccs.planning.prechecks.time_bound` (``T_max``), :mod:`~taccs.planning.prechecks.clearance` (the
end link at the target, the start), :mod:`~taccs.planning.prechecks.wrist` (the wrist at the target),
:mod:`~taccs.planning.prechecks.refusal` (the error they raise).
"""

from __future__ import annotations

from typing import Any

from taccs.planning.prechecks.clearance import (
    check_start,
    check_target_clearance,
    end_link_parts,
    home_parts,
    obstacle_boxes,
    posed_parts,
)
from taccs.planning.prechecks.reach import (
    FRAME2_SAMPLES,
    FRAME2_SEED,
    RobotReach,
    check_frame2_ik,
    check_reach,
    robot_reach,
)
from taccs.planning.prechecks.refusal import _name
from taccs.planning.prechecks.time_bound import check_t_max, min_time_bound
from taccs.planning.prechecks.wrist import check_wrist_clearance, wrist_parts

__all__ = [
    "FRAME2_SAMPLES",
    "FRAME2_SEED",
    "RobotReach",
    "check_frame2_ik",
    "check_reach",
    "check_start",
    "check_t_max",
    "check_target_clearance",
    "check_wrist_clearance",
    "end_link_parts",
    "home_parts",
    "min_time_bound",
    "obstacle_boxes",
    "posed_parts",
    "robot_reach",
    "run_prechecks",
    "wrist_parts",
]


def run_prechecks(problem: Any, robot: Any = None, models: Any = None) -> None:
    """Run every pre-check, cheapest first; return None or raise the first failure.

    Args:
        problem: a :class:`taccs.case.Case` or any object with the attributes named in the module docstring.
        robot: the :class:`taccs.kinematics.robot.Robot`; default ``problem.robot``.
        models: optional; ``models.reference`` (or ``models`` itself, if it has ``distance``) is used for the
            start clearance, else ``problem.reference_model`` if present, else the convenience function.

    Raises:
        PlanningError: ``.constraint`` one of ``reach``, ``target_clearance``, ``wrist_clearance``,
            ``start_joint_range``,
            ``start_clearance``, ``frame2_ik``, ``T_max``.
    """
    robot = robot if robot is not None else getattr(problem, "robot", None)
    if robot is None:
        raise ValueError(f"{_name(problem)}: the pre-checks need a robot (load the case with its robot)")
    reach = robot_reach(robot)
    check_reach(problem, robot, reach)
    check_t_max(problem, robot, reach)
    check_frame2_ik(problem, robot, reach)
    boxes = obstacle_boxes(problem)  # shared by the clearance checks, and the parts at home by two
    home = home_parts(robot)
    check_target_clearance(problem, robot, end_link_parts(robot, home), boxes)
    check_wrist_clearance(problem, robot, wrist_parts(robot, home), boxes)
    reference = getattr(models, "reference", None) if models is not None else None
    if reference is None and models is not None and hasattr(models, "distance"):
        reference = models
    check_start(problem, robot, reference, boxes=boxes)
