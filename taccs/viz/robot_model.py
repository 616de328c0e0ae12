"""The robot as the viewers draw it: the URDF's collision primitives (Table A1's R1-R22) and their poses.

Pinocchio builds the kinematic and collision models from ``urdf/taccs.urdf``; the part names (``R1`` ...
``R22``) and colours are read from the URDF itself, because Pinocchio renames geometries ``<link>_<k>``.
Both the meshcat scene and the matplotlib pictures use :class:`RobotDrawing`, so they show the same shapes.
"""

from __future__ import annotations

import hashlib
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from taccs.data import urdf_path
from taccs.errors import RobotDescriptionError

#: Repository root (of a clone; after a plain install, the folder holding the package).
REPO_ROOT = Path(__file__).resolve().parents[2]
#: The TACCS URDF the viewers draw unless told otherwise (shipped inside the package).
DEFAULT_URDF = urdf_path("taccs.urdf")
#: Frame 2 (end effector of arm 1) and frame 3 (end effector of arm 2) in the URDF.
FRAME2 = "arm1_ee"
FRAME3 = "arm2_ee"
#: Colour of a part whose URDF visual names no material, RGBA in [0, 1].
_DEFAULT_RGBA = (0.7, 0.7, 0.7, 1.0)


@dataclass(frozen=True)
class Part:
    """One collision primitive of the robot.

    Attributes:
        name: the URDF collision name (Table A1's part, e.g. ``"R5"``).
        link: the URDF link it belongs to.
        kind: ``"cylinder"`` (axis along the local z axis, centred) or ``"box"`` (centred).
        size: cylinder ``(radius, length)`` or box ``(sx, sy, sz)`` [m].
        rgba: colour from the URDF material, shape (4,) in [0, 1].
    """

    name: str
    link: str
    kind: str
    size: tuple[float, ...]
    rgba: tuple[float, float, float, float]


def file_sha256(path: str | Path) -> str:
    """SHA-256 (hex) of a file's bytes, the hash a Plan records for its robot and case files."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _rgba(text: str, where: str) -> tuple[float, float, float, float]:
    values = tuple(float(v) for v in text.split())
    if len(values) != 4:
        raise RobotDescriptionError(f"{where}: rgba must have 4 numbers, got {text!r}")
    return values  # type: ignore[return-value]


def _parse_parts(urdf: Path) -> tuple[str, list[Part]]:
    """Robot name and the collision primitives, in URDF order (the order of Pinocchio's geometry model)."""
    try:
        root = ET.parse(urdf).getroot()
    except (OSError, ET.ParseError) as exc:
        raise RobotDescriptionError(f"cannot read the URDF {urdf}: {exc}") from None
    materials = {
        m.get("name"): _rgba(c.get("rgba", ""), f"URDF {urdf}, material {m.get('name')}")
        for m in root.findall("material")
        if (c := m.find("color")) is not None
    }
    parts: list[Part] = []
    for link in root.findall("link"):
        lname = link.get("name", "")
        visual_mat = link.find("visual/material")
        rgba = materials.get(visual_mat.get("name") if visual_mat is not None else None, _DEFAULT_RGBA)
        for k, col in enumerate(link.findall("collision")):
            name = col.get("name") or f"{lname}_{k}"
            geom = col.find("geometry")
            cyl = geom.find("cylinder") if geom is not None else None
            box = geom.find("box") if geom is not None else None
            if cyl is not None:
                parts.append(
                    Part(name, lname, "cylinder", (float(cyl.get("radius")), float(cyl.get("length"))), rgba)
                )
            elif box is not None:
                size = tuple(float(v) for v in box.get("size", "").split())
                parts.append(Part(name, lname, "box", size, rgba))
            else:
                raise RobotDescriptionError(
                    f"URDF {urdf}, link {lname}, collision {name}: only cylinder and box primitives are drawn"
                )
    return root.get("name", ""), parts


def frame_z_along(p1: np.ndarray, p2: np.ndarray) -> np.ndarray:
    """T_axis_in_frame1 (4, 4): origin at the midpoint of p1 (3,) and p2 (3,) [m], z axis along p2 - p1."""
    z = (p2 - p1) / np.linalg.norm(p2 - p1)
    helper = np.array([1.0, 0, 0]) if abs(z[0]) < 0.9 else np.array([0, 1.0, 0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    T[:3, 3] = 0.5 * (p1 + p2)
    return T


class RobotDrawing:
    """Kinematics and collision primitives of the TACCS robot for drawing.

    Args:
        urdf: the URDF file (default ``urdf/taccs.urdf``).

    Raises:
        RobotDescriptionError: a missing or unreadable URDF, a geometry other than cylinder or box,
            or no frames ``arm1_ee`` / ``arm2_ee``.
    """

    def __init__(self, urdf: str | Path = DEFAULT_URDF) -> None:
        import pinocchio as pin  # lazy: heavy

        self.urdf = Path(urdf).resolve()
        if not self.urdf.is_file():
            raise RobotDescriptionError(f"no URDF at {self.urdf}")
        self.name, self.parts = _parse_parts(self.urdf)
        self.sha256 = file_sha256(self.urdf)
        self._pin = pin
        self.model = pin.buildModelFromUrdf(str(self.urdf))
        self.geom_model = pin.buildGeomFromUrdf(self.model, str(self.urdf), pin.GeometryType.COLLISION)
        if self.geom_model.ngeoms != len(self.parts):
            raise RobotDescriptionError(
                f"URDF {self.urdf}: Pinocchio found {self.geom_model.ngeoms} collision geometries, "
                f"the URDF lists {len(self.parts)}"
            )
        for frame in (FRAME2, FRAME3):
            if not self.model.existFrame(frame):
                raise RobotDescriptionError(f"URDF {self.urdf} has no frame {frame!r} (frame 2 / frame 3)")
        self._frame_ids = {f: self.model.getFrameId(f) for f in (FRAME2, FRAME3)}
        self._data = self.model.createData()
        self._geom_data = self.geom_model.createData()

    @property
    def nq(self) -> int:
        """Number of joints (12)."""
        return int(self.model.nq)

    def _check_q(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.ndim == 1:
            q = q[None]
        if q.ndim != 2 or q.shape[1] != self.nq or not np.isfinite(q).all():
            raise ValueError(f"q must be finite with shape (n, {self.nq}) or ({self.nq},), got {q.shape}")
        return q

    def placements(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World poses of every part and of frames 2 and 3.

        Args:
            q: joint angles, shape (n, 12) or (12,) [rad] (arm 1 J1-J6, then arm 2 J1-J6).

        Returns:
            ``(parts, frames)``: ``parts`` shape (n, n_parts, 4, 4), T_part_in_frame1 with the part's
            primitive centred at the origin (cylinder axis = local z); ``frames`` shape (n, 2, 4, 4),
            T_frame2_in_frame1 and T_frame3_in_frame1 [m].
        """
        pin = self._pin
        q = self._check_q(q)
        n = q.shape[0]
        parts = np.empty((n, len(self.parts), 4, 4))
        frames = np.empty((n, 2, 4, 4))
        # One forward-kinematics call per sample: a few hundred samples per replay, not a hot path.
        for i in range(n):
            pin.forwardKinematics(self.model, self._data, q[i])
            pin.updateFramePlacements(self.model, self._data)
            pin.updateGeometryPlacements(self.model, self._data, self.geom_model, self._geom_data)
            for k, omg in enumerate(self._geom_data.oMg):
                parts[i, k] = omg.homogeneous
            for k, fid in enumerate(self._frame_ids.values()):
                frames[i, k] = self._data.oMf[fid].homogeneous
        return parts, frames

    def coal_geometries(self) -> list:
        """The parts' Coal shapes (Pinocchio's collision geometries), in :attr:`parts` order."""
        return [g.geometry for g in self.geom_model.geometryObjects]
