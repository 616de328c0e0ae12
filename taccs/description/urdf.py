"""Generate the TACCS URDFs from :mod:`taccs.description.table_a1`.

Every link frame sits at its joint's axis point at home with the orientation of frame 1, so each joint origin
is a pure translation and each axis is the paper's axis. Collision and visual geometry are Table A1's parts
as URDF cylinders and boxes named after their part numbers. Masses and inertias are ASSUMED (uniform density,
see ``ASSUMED_DENSITY_KG_M3``): the paper gives none.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from taccs.description.table_a1 import (
    ARM1_JOINTS,
    ARM2_JOINTS,
    ASSUMED_DENSITY_KG_M3,
    EFFORT_LIMIT_NM,
    FRAME2_MM,
    FRAME3_MM,
    JOINT_LIMIT_DEG,
    PARTS,
    VELOCITY_LIMIT_DEG_S,
    BoxPart,
    CylinderPart,
    JointSpec,
)

#: URDF files written by :func:`write_urdfs`, relative to the repository's ``urdf/`` folder.
URDF_FILES = ("taccs.urdf", "arm1.urdf", "arm2.urdf", "docking_link.urdf")

_COLOURS = {
    "base": "0.45 0.45 0.50 1",
    "arm1": "0.85 0.85 0.88 1",
    "docking": "0.90 0.60 0.15 1",
    "arm2": "0.25 0.45 0.80 1",
}


def _m(values_mm: Sequence[float], offset_mm: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    # Division (not multiplication by 1e-3) keeps 470 mm as exactly the double nearest 0.47 m.
    return (np.asarray(values_mm, dtype=float) - np.asarray(offset_mm, dtype=float)) / 1000.0


#: Decimals of the generated inertial values (see :func:`_rounded`).
_INERTIAL_DECIMALS = 12


def _rounded(value):  # noqa: ANN001, ANN202 - a float or an array of them
    """Rounded to 1e-12 (m, kg, kg m^2): the sums of the inertial block differ in their last bits between
    CPUs (the SIMD paths of numpy's products), which would make the generated files machine-dependent."""
    out = np.round(np.asarray(value, dtype=float), _INERTIAL_DECIMALS) + 0.0
    return float(out) if out.ndim == 0 else out


def _fmt(values: Sequence[float]) -> str:
    return " ".join(repr(float(v) + 0.0) for v in values)


def _part_geometry(part: CylinderPart | BoxPart, link_origin_mm: Sequence[float]):
    """Return (xyz, rpy, geometry xml, mass, centre, inertia about centre in link axes) of one part."""
    # Arithmetic in mm (exact for the table's numbers), one division to metres at the end.
    origin = np.asarray(link_origin_mm, dtype=float)
    if isinstance(part, CylinderPart):
        p1, p2 = np.asarray(part.p1_mm, dtype=float), np.asarray(part.p2_mm, dtype=float)
        axis = p2 - p1
        length = float(np.linalg.norm(axis)) / 1000.0
        radius = part.radius_mm / 1000.0
        direction = np.abs(axis) / np.linalg.norm(axis)
        if np.allclose(direction, (0, 0, 1)):
            rpy = (0.0, 0.0, 0.0)
            principal = 2
        elif np.allclose(direction, (0, 1, 0)):
            rpy = (-math.pi / 2, 0.0, 0.0)  # Rx(-pi/2) takes the URDF cylinder's z axis onto +y
            principal = 1
        elif np.allclose(direction, (1, 0, 0)):
            rpy = (0.0, math.pi / 2, 0.0)
            principal = 0
        else:
            raise ValueError(f"part {part.name}: cylinder axis {axis} is not along a frame-1 axis")
        centre = ((p1 + p2) / 2 - origin) / 1000.0
        mass = ASSUMED_DENSITY_KG_M3 * math.pi * radius**2 * length
        inertia = np.full(3, mass * (3 * radius**2 + length**2) / 12.0)
        inertia[principal] = mass * radius**2 / 2.0
        geometry = f'<cylinder radius="{radius!r}" length="{length!r}"/>'
    else:
        lower, upper = np.asarray(part.lower_mm, dtype=float), np.asarray(part.upper_mm, dtype=float)
        size = (upper - lower) / 1000.0
        centre = ((lower + upper) / 2 - origin) / 1000.0
        rpy = (0.0, 0.0, 0.0)
        mass = ASSUMED_DENSITY_KG_M3 * float(np.prod(size))
        sx, sy, sz = size
        inertia = mass / 12.0 * np.array([sy**2 + sz**2, sx**2 + sz**2, sx**2 + sy**2])
        geometry = f'<box size="{_fmt(size)}"/>'
    return centre, rpy, geometry, mass, np.diag(inertia)


def _link_xml(name: str, origin_mm: Sequence[float], colour: str) -> str:
    parts = [p for p in PARTS if p.link == name]
    if not parts:
        return f'  <link name="{name}"/>\n'
    lines = [f'  <link name="{name}">']
    masses, centres, inertias = [], [], []
    shapes = []
    for part in parts:
        centre, rpy, geometry, mass, inertia = _part_geometry(part, origin_mm)
        masses.append(mass)
        centres.append(centre)
        inertias.append(inertia)
        shapes.append((part.name, centre, rpy, geometry))
    total = float(sum(masses))
    com = sum(m * c for m, c in zip(masses, centres, strict=True)) / total
    inertia = np.zeros((3, 3))
    for mass, centre, local in zip(masses, centres, inertias, strict=True):
        r = centre - com
        inertia += local + mass * (np.dot(r, r) * np.eye(3) - np.outer(r, r))
    lines.append("    <!-- Mass and inertia are ASSUMED (uniform density); the paper gives none. -->")
    lines.append("    <inertial>")
    lines.append(f'      <origin xyz="{_fmt(_rounded(com))}" rpy="0.0 0.0 0.0"/>')
    lines.append(f'      <mass value="{_rounded(total)!r}"/>')
    lines.append(
        "      <inertia "
        + " ".join(
            f'{key}="{_rounded(inertia[i, j])!r}"'
            for key, (i, j) in (
                ("ixx", (0, 0)),
                ("ixy", (0, 1)),
                ("ixz", (0, 2)),
                ("iyy", (1, 1)),
                ("iyz", (1, 2)),
                ("izz", (2, 2)),
            )
        )
        + "/>"
    )
    lines.append("    </inertial>")
    for part_name, centre, rpy, geometry in shapes:
        origin = f'<origin xyz="{_fmt(centre)}" rpy="{_fmt(rpy)}"/>'
        lines.append(f'    <visual name="{part_name}">')
        lines.append(f"      {origin}")
        lines.append(f"      <geometry>{geometry}</geometry>")
        lines.append(f'      <material name="{_colour_name(colour)}"/>')
        lines.append("    </visual>")
        lines.append(f'    <collision name="{part_name}">')
        lines.append(f"      {origin}")
        lines.append(f"      <geometry>{geometry}</geometry>")
        lines.append("    </collision>")
    lines.append("  </link>")
    return "\n".join(lines) + "\n"


def _colour_name(colour: str) -> str:
    """Name of the URDF material of an RGBA colour of this robot."""
    return next(key for key, value in _COLOURS.items() if value == colour)


def _revolute_xml(joint: JointSpec, parent: str, parent_origin_mm: Sequence[float]) -> str:
    limit = math.radians(JOINT_LIMIT_DEG)
    return (
        f'  <joint name="{joint.name}" type="revolute">\n'
        f'    <parent link="{parent}"/>\n'
        f'    <child link="{joint.child}"/>\n'
        f'    <origin xyz="{_fmt(_m(joint.point_mm, parent_origin_mm))}" rpy="0.0 0.0 0.0"/>\n'
        f'    <axis xyz="{_fmt(joint.axis)}"/>\n'
        f'    <limit lower="{-limit!r}" upper="{limit!r}" effort="{EFFORT_LIMIT_NM!r}" '
        f'velocity="{math.radians(VELOCITY_LIMIT_DEG_S)!r}"/>\n'
        f"  </joint>\n"
    )


def _fixed_xml(name: str, parent: str, child: str, xyz: Sequence[float]) -> str:
    return (
        f'  <joint name="{name}" type="fixed">\n'
        f'    <parent link="{parent}"/>\n'
        f'    <child link="{child}"/>\n'
        f'    <origin xyz="{_fmt(xyz)}" rpy="0.0 0.0 0.0"/>\n'
        f"  </joint>\n"
    )


def _arm_xml(joints: Sequence[JointSpec], root: str, root_origin_mm: Sequence[float], colour: str) -> str:
    out = []
    parent, parent_origin = root, root_origin_mm
    for joint in joints:
        out.append(_link_xml(joint.child, joint.point_mm, colour))
        out.append(_revolute_xml(joint, parent, parent_origin))
        parent, parent_origin = joint.child, joint.point_mm
    return "".join(out)


def _document(name: str, body: str) -> str:
    materials = "".join(
        f'  <material name="{key}"><color rgba="{value}"/></material>\n' for key, value in _COLOURS.items()
    )
    return (
        '<?xml version="1.0"?>\n'
        "<!-- GENERATED by scripts/generate_urdf.py from taccs/description/table_a1.py: do not edit.\n"
        "     TACCS of Xu et al., Mathematics 12 (2024) 2245, Table A1 / Table 2, in metres.\n"
        "     Masses and inertias are assumed (uniform density), not from the paper. -->\n"
        f'<robot name="{name}">\n{materials}{body}</robot>\n'
    )


def _arm1_body() -> str:
    last = ARM1_JOINTS[-1]
    return (
        _link_xml("base", (0, 0, 0), _COLOURS["base"])
        + _arm_xml(ARM1_JOINTS, "base", (0, 0, 0), _COLOURS["arm1"])
        + '  <link name="arm1_ee"/>\n'
        + _fixed_xml("arm1_ee_joint", last.child, "arm1_ee", _m(FRAME2_MM, last.point_mm))
    )


def _arm2_body(root: str) -> str:
    last = ARM2_JOINTS[-1]
    return (
        _arm_xml(ARM2_JOINTS, root, FRAME2_MM, _COLOURS["arm2"])
        + '  <link name="arm2_ee"/>\n'
        + _fixed_xml("arm2_ee_joint", last.child, "arm2_ee", _m(FRAME3_MM, last.point_mm))
    )


def _docking_body() -> str:
    return _link_xml("docking_link", FRAME2_MM, _COLOURS["docking"])


def generate_urdfs() -> dict[str, str]:
    """Return the text of every URDF, keyed by file name (see :data:`URDF_FILES`)."""
    taccs = (
        _arm1_body()
        + _docking_body()
        + _fixed_xml("docking_joint", "arm1_ee", "docking_link", (0.0, 0.0, 0.0))
        + _arm2_body("docking_link")
    )
    return {
        "taccs.urdf": _document("taccs", taccs),
        "arm1.urdf": _document("taccs_arm1", _arm1_body()),
        "arm2.urdf": _document("taccs_arm2", '  <link name="arm2_base"/>\n' + _arm2_body("arm2_base")),
        "docking_link.urdf": _document("taccs_docking_link", _docking_body()),
    }


def write_urdfs(folder: str | Path) -> list[Path]:
    """Write every URDF of :func:`generate_urdfs` into ``folder``; return the paths written."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name, text in generate_urdfs().items():
        path = folder / name
        path.write_text(text)
        written.append(path)
    return written
