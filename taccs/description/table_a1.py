"""The TACCS robot as the paper gives it: Table A1's parts and Table 2 / docs/decisions.md, Kinematic
reading's joint axes.

This module is the single source of truth of the robot description. The URDFs in ``urdf/`` are generated
from it (``scripts/generate_urdf.py``); everything else reads the URDFs, never this table.
Numbers are the paper's, in mm, exactly as published, except R22's end (6680.5 mm, docs/decisions.md,
Collision geometry).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MM = 1e-3  # metres per millimetre


@dataclass(frozen=True)
class JointSpec:
    """One revolute joint at home: its axis direction and a point on it, in frame 1 (mm)."""

    name: str
    axis: tuple[float, float, float]
    point_mm: tuple[float, float, float]
    child: str


@dataclass(frozen=True)
class CylinderPart:
    """A cylinder of Table A1: the centres of its two end circles (mm, frame 1, home) and its radius (mm)."""

    name: str
    link: str
    p1_mm: tuple[float, float, float]
    p2_mm: tuple[float, float, float]
    radius_mm: float


@dataclass(frozen=True)
class BoxPart:
    """A box of Table A1 given by its axis-aligned corners at home (mm, frame 1)."""

    name: str
    link: str
    lower_mm: tuple[float, float, float]
    upper_mm: tuple[float, float, float]

    def vertices_mm(self) -> np.ndarray:
        """Return the 8 vertices in Table A1's order (bottom loop 1-4, top loop 5-8), shape (8, 3), mm."""
        (x0, y0, z0), (x1, y1, z1) = self.lower_mm, self.upper_mm
        loop = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
        return np.array([(x, y, z0) for x, y in loop] + [(x, y, z1) for x, y in loop], dtype=float)


Z = (0.0, 0.0, 1.0)
Y = (0.0, 1.0, 0.0)

#: Joints of arm 1 and arm 2 in chain order (docs/decisions.md, Kinematic reading).
ARM1_JOINTS = (
    JointSpec("arm1_joint1", Z, (0, 0, 470), "arm1_link1"),
    JointSpec("arm1_joint2", Y, (0, 0, 1010), "arm1_link2"),
    JointSpec("arm1_joint3", Y, (0, 0, 2504), "arm1_link3"),
    JointSpec("arm1_joint4", Z, (0, 0, 2504), "arm1_link4"),
    JointSpec("arm1_joint5", Y, (0, 0, 3764), "arm1_link5"),
    JointSpec("arm1_joint6", Z, (0, 0, 3764), "arm1_link6"),
)
ARM2_JOINTS = (
    JointSpec("arm2_joint1", Z, (0, 0, 4516), "arm2_link1"),
    JointSpec("arm2_joint2", Y, (0, 0, 4816), "arm2_link2"),
    JointSpec("arm2_joint3", Y, (0, 0, 5646), "arm2_link3"),
    JointSpec("arm2_joint4", Z, (0, 0, 5646), "arm2_link4"),
    JointSpec("arm2_joint5", Y, (0, 0, 6346), "arm2_link5"),
    JointSpec("arm2_joint6", Z, (0, 0, 6346), "arm2_link6"),
)

#: Frame 2 (end effector of arm 1, base of arm 2) and frame 3 (end effector of arm 2) origins at home, mm.
FRAME2_MM = (0.0, 0.0, 4366.0)
FRAME3_MM = (0.0, 0.0, 6680.5)

#: Table A1's robot parts R1..R22 on the links that move them (docs/decisions.md, Collision geometry).
PARTS = (
    BoxPart("R1", "base", (-200, -200, 400), (200, 200, 470)),
    CylinderPart("R2", "arm1_link1", (0, 0, 470), (0, 0, 1010), 180),
    CylinderPart("R3", "arm1_link1", (0, 0, 1010), (0, 405, 1010), 180),
    CylinderPart("R4", "arm1_link2", (0, 405, 1010), (0, 740, 1010), 198),
    CylinderPart("R5", "arm1_link2", (0, 540, 1010), (0, 540, 2504), 198),
    CylinderPart("R6", "arm1_link2", (0, 405, 2504), (0, 740, 2504), 198),
    CylinderPart("R7", "arm1_link3", (0, 405, 2504), (0, 0, 2504), 180),
    CylinderPart("R8", "arm1_link3", (0, 0, 2504), (0, 0, 3764), 180),
    CylinderPart("R9", "arm1_link4", (0, -270, 3764), (0, 270, 3764), 180),
    CylinderPart("R10", "arm1_link5", (0, 0, 3764), (0, 0, 4034), 153),
    CylinderPart("R11", "arm1_link6", (0, 0, 4034), (0, 0, 4366), 153),
    BoxPart("R12", "docking_link", (-200, -200, 4366), (200, 200, 4516)),
    CylinderPart("R13", "arm2_link1", (0, 0, 4516), (0, 0, 4816), 100),
    CylinderPart("R14", "arm2_link1", (0, 0, 4816), (0, 225, 4816), 100),
    CylinderPart("R15", "arm2_link2", (0, 415, 4816), (0, 225, 4816), 110),
    CylinderPart("R16", "arm2_link2", (0, 300, 4816), (0, 300, 5646), 110),
    CylinderPart("R17", "arm2_link2", (0, 415, 5646), (0, 225, 5646), 110),
    CylinderPart("R18", "arm2_link3", (0, 0, 5646), (0, 225, 5646), 100),
    CylinderPart("R19", "arm2_link3", (0, 0, 5646), (0, 0, 6346), 100),
    CylinderPart("R20", "arm2_link4", (0, -150, 6346), (0, 150, 6346), 100),
    CylinderPart("R21", "arm2_link5", (0, 0, 6346), (0, 0, 6496), 85),
    CylinderPart("R22", "arm2_link6", (0, 0, 6496), (0, 0, 6680.5), 85),
)

#: Joint limits and rates (docs/decisions.md, Joint ranges and limits); the paper gives no joint ranges,
#: +-180 deg is the default.
JOINT_LIMIT_DEG = 180.0
VELOCITY_LIMIT_DEG_S = 120.0
EFFORT_LIMIT_NM = 1000.0  # assumed: the paper gives no torque limits; URDF requires a value

#: Assumed material density for the inertias (the paper gives no masses): hollow-ish aluminium links.
ASSUMED_DENSITY_KG_M3 = 800.0
