"""Arm 2 re-solved onto the task pose for arm 1's frame-2 pose: the end of every joint-space solve.

A solve of :mod:`taccs.planning.joint_space` meets the FK equality only to SLSQP's tolerance; re-solving arm 2
by the analytic IK (or, at its singular wrist, by Newton steps from the solve's own arm 2) makes it hold to
machine precision.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from taccs.description.joints import ARM1, ARM2
from taccs.kinematics.ik import nearest_turn
from taccs.kinematics.newton import newton_to_pose
from taccs.planning.workspace import Workspace

__all__ = ["project_arm2"]

#: The projection keeps the solve's own arm 2 (moved onto the pose) where the IK's nearest solution is farther
#: than this from it (largest joint) [rad], if the Newton steps bring its FK within ``_SPLIT_FK_TOL`` [m].
#: At the singular wrist the steps converge slowly (the pose error is second order along the tied joints):
#: 2e-11 from a solve's 3e-11; the targets are checked against 1e-9.
_SPLIT_JUMP = 1e-3
_SPLIT_FK_TOL = 1e-10


def project_arm2(ws: Workspace, q: NDArray[np.float64]) -> NDArray[np.float64] | None:
    """q with arm 2 re-solved by the analytic IK for arm 1's frame-2 pose (nearest solution), or None.

    The solutions are taken at their turns nearest q (:func:`taccs.kinematics.ik.nearest_turn`): a joint that
    the solve left at -pi would otherwise come back at +pi, a motion the other way round (on scene C such
    steps were refused one after another). Where the nearest solution is still more than ``_SPLIT_JUMP``
    from q's arm 2 (its wrist at or near J5 = 0, where the IK's split between J4 and J6 is its own choice, or
    arbitrary), q's arm 2 itself is moved onto the pose by Newton steps
    (:func:`taccs.kinematics.newton.newton_to_pose`) and kept if that reaches ``_SPLIT_FK_TOL`` and is nearer:
    on a random scene the IK's split moved arm-2 J4 and J6 by 1.5 rad in opposite directions at every step,
    and every step was refused as dearer.
    """
    robot, p = ws.robot, ws.problem
    T2 = robot.arm1.fk(q[ARM1])
    goal = robot.arm2_target(T2, p.target)
    sols = robot.arm2.ik(goal)
    if len(sols) == 0:
        return None
    lo, hi = p.joint_lower[ARM2], p.joint_upper[ARM2]
    sols = nearest_turn(sols, q[ARM2], lo, hi)
    gap = np.abs(sols - q[ARM2]).sum(axis=1)
    best = sols[np.argmin(gap)]
    if np.abs(best - q[ARM2]).max() > _SPLIT_JUMP:
        own, error = newton_to_pose(robot.arm2.screws, robot.arm2.home, goal, q[ARM2])
        inside = np.all(own >= lo) and np.all(own <= hi)
        if error < _SPLIT_FK_TOL and inside and np.abs(own - q[ARM2]).sum() < gap.min():
            best = own
    out = q.copy()
    out[ARM2] = best
    return out
