"""Pre-checks ``reach`` and ``frame2_ik``: the robot's reach, and IK of frame-2 poses in the bounds box.

:func:`robot_reach` bounds how far each arm reaches from its shoulder; ``reach`` compares the target with
the whole robot's reach, ``frame2_ik`` the bounds box with each arm's, then samples poses in the box.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from taccs.planning.prechecks.refusal import _fail, _name

#: Frame-2 poses sampled by :func:`check_frame2_ik` (batched IK in chunks of 512, about 30 ms in all).
FRAME2_SAMPLES = 2048
#: Seed of that sample: the check is deterministic.
FRAME2_SEED = 12345


@dataclass(frozen=True)
class RobotReach:
    """Distances of the robot that bound what it can reach (from its joint axes at home).

    Attributes:
        shoulder: arm 1's shoulder point (J1 meets J2) in frame 1, shape (3,) [m].
        reach1: largest distance from arm 1's shoulder to frame 2's origin [m].
        base2_to_shoulder2: distance from frame 2's origin to arm 2's shoulder [m].
        reach2: largest distance from arm 2's shoulder to frame 3's origin [m].
        lever: for each of the 12 joints, a bound of the distance from its axis to frame 3's origin in any
            configuration, shape (12,) [m].
    """

    shoulder: NDArray[np.float64]
    reach1: float
    base2_to_shoulder2: float
    reach2: float
    lever: NDArray[np.float64]

    @property
    def total(self) -> float:
        """Largest distance from arm 1's shoulder to frame 3's origin [m]."""
        return self.reach1 + self.base2_to_shoulder2 + self.reach2


def _arm_reach(geometry: Any) -> float:
    """Largest |end - shoulder| of one arm: J3 alone sets |wrist - shoulder| (a rotation about J3's axis)."""
    axis3, point3 = geometry.axes[2], geometry.points[2]

    def radial_axial(p: NDArray[np.float64]) -> tuple[float, float]:
        d = p - point3
        axial = float(d @ axis3)
        return float(np.linalg.norm(d - axial * axis3)), axial

    rho_r, h_r = radial_axial(geometry.shoulder)
    rho_w, h_w = radial_axial(geometry.wrist)
    wrist_reach = math.hypot(rho_r + rho_w, h_w - h_r)
    return wrist_reach + float(np.linalg.norm(geometry.home[:3, 3] - geometry.wrist))


def robot_reach(robot: Any) -> RobotReach:
    """The reach bounds of a :class:`taccs.kinematics.robot.Robot` (a few microseconds)."""
    g1, g2 = robot.arm1.geometry, robot.arm2.geometry
    reach1, reach2 = _arm_reach(g1), _arm_reach(g2)
    base2 = float(np.linalg.norm(g2.shoulder))  # arm 2's geometry is in frame 2
    # Lever of joint j: a point on its axis and frame 3's origin are at most the chain's length apart
    # (points on successive axes are fixed in one link, so their distances never change). The joints'
    # frame origins at home lie on their axes.
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    base = data.oMf[model.getFrameId("base")]
    jids = [model.getJointId(name) for name in robot.joint_names]
    axis_pts = [np.asarray(base.actInv(data.oMi[j]).translation) for j in jids]
    _, T3_home = robot.fk(np.zeros(12))
    pts = np.array([*axis_pts, np.asarray(T3_home)[:3, 3]])  # 12 axis points, then frame 3 at home
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)  # (12,)
    lever = np.array([seg[j:].sum() for j in range(12)])
    return RobotReach(np.asarray(g1.shoulder, dtype=float), reach1, base2, reach2, lever)


# ----------------------------------------------------------------------------------------------------- reach
def check_reach(problem: Any, robot: Any, reach: RobotReach | None = None) -> None:
    """Refuse a target farther from arm 1's shoulder than the robot can reach.

    Raises:
        PlanningError: ``constraint="reach"``, with the distance and the reach in mm.
    """
    reach = reach or robot_reach(robot)
    p3 = np.asarray(problem.target, dtype=float)[:3, 3]
    d = float(np.linalg.norm(p3 - reach.shoulder))
    if d > reach.total:
        _fail(
            f"{_name(problem)}: the target is {d * 1e3:.1f} mm from arm 1's shoulder, beyond the robot's "
            f"reach of {reach.total * 1e3:.1f} mm (arm 1 {reach.reach1 * 1e3:.1f} mm + "
            f"{reach.base2_to_shoulder2 * 1e3:.1f} mm + arm 2 {reach.reach2 * 1e3:.1f} mm)",
            "reach",
        )


# ------------------------------------------------------------------------------------------------ frame 2
def check_frame2_ik(
    problem: Any, robot: Any, reach: RobotReach | None = None, n_samples: int = FRAME2_SAMPLES
) -> None:
    """Refuse a bounds box in which no frame-2 pose has an IK solution for both arms in the joint ranges.

    Sound stage: the box's nearest point to arm 1's shoulder is beyond arm 1's reach, or its nearest point
    to the target is farther than arm 2 can reach. Sampled stage: ``n_samples`` seeded uniform poses in the
    box, one batched IK.

    Raises:
        PlanningError: ``constraint="frame2_ik"``, with the distances or the sample size.
    """
    reach = reach or robot_reach(robot)
    bounds = np.asarray(problem.bounds, dtype=float)
    lo, hi = bounds[:3, 0], bounds[:3, 1]
    p3 = np.asarray(problem.target, dtype=float)[:3, 3]
    near_shoulder = float(np.linalg.norm(reach.shoulder - np.clip(reach.shoulder, lo, hi)))
    if near_shoulder > reach.reach1:
        _fail(
            f"{_name(problem)}: the bounds box of (dx, dy, dz) is {near_shoulder * 1e3:.1f} mm from arm 1's "
            f"shoulder at its nearest, beyond arm 1's reach of {reach.reach1 * 1e3:.1f} mm",
            "frame2_ik",
        )
    arm2 = reach.base2_to_shoulder2 + reach.reach2
    near_target = float(np.linalg.norm(p3 - np.clip(p3, lo, hi)))
    if near_target > arm2:
        _fail(
            f"{_name(problem)}: the bounds box of (dx, dy, dz) is {near_target * 1e3:.1f} mm from the "
            f"target at its nearest, beyond arm 2's reach of {arm2 * 1e3:.1f} mm",
            "frame2_ik",
        )
    from taccs.kinematics.pose import frame2_pose

    rng = np.random.default_rng(FRAME2_SEED)
    lower, upper = np.asarray(problem.joint_lower, float), np.asarray(problem.joint_upper, float)
    target = np.asarray(problem.target, dtype=float)
    n_any = 0
    chunk = 512  # a feasible box is usually confirmed by the first chunk
    for start in range(0, n_samples, chunk):
        x = bounds[:, 0] + rng.random((min(chunk, n_samples - start), 6)) * (bounds[:, 1] - bounds[:, 0])
        q, valid = robot.ik_batch(frame2_pose(x), target)
        with np.errstate(invalid="ignore"):
            inside = valid & np.all((q >= lower) & (q <= upper), axis=-1)
        if inside.any():
            return
        n_any += int(valid.any(axis=1).sum())
    _fail(
        f"{_name(problem)}: none of {n_samples} frame-2 poses sampled uniformly in the bounds box has an "
        f"IK solution for both arms within the joint ranges ({n_any} have one within the URDF's limits); "
        "widen the bounds (scripts/feasible_space.py proposes a box) or the joint ranges",
        "frame2_ik",
    )
