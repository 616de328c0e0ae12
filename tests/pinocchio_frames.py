"""Pinocchio's frame placements, the oracle of the kinematics tests (shares no code with taccs.kinematics)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def pin_poses(robot, q12: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # noqa: ANN001
    """Pinocchio's T_2_in_1 and T_3_in_1 for rows of q12 (forwardKinematics + updateFramePlacements),
    shapes (N, 4, 4)."""
    model = robot.model
    data = model.createData()
    f1, f2, f3 = (model.getFrameId(n) for n in ("base", "arm1_ee", "arm2_ee"))
    out2, out3 = [], []
    for q in np.atleast_2d(q12):
        pin.forwardKinematics(model, data, robot.to_pinocchio_q(q))
        pin.updateFramePlacements(model, data)
        oM1 = data.oMf[f1]
        out2.append(oM1.actInv(data.oMf[f2]).homogeneous)
        out3.append(oM1.actInv(data.oMf[f3]).homogeneous)
    return np.array(out2), np.array(out3)
