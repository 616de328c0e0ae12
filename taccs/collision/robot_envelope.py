"""The robot side of the hybrid envelope (Section 3, Fig. 4), built from the URDF's collision geometry.

The collision geometry is read once, by Pinocchio (:func:`robot_geometry`, also the geometry of the Coal
reference in :mod:`taccs.collision.reference`); the part names (``R22``) come from the URDF's ``<collision
name=...>``. Every collision cylinder (a Table A1 part R2..R22 except R12) becomes circle slices and its two
end discs (:func:`taccs.geometry.envelope.cylinder_slices`: ``n + 1`` circles ``h_act = L / n <= h`` apart,
both end circles included); every collision box (R1, R12) becomes its six faces
(:func:`taccs.geometry.envelope.box_faces_from_pose`).

Element coordinates are stored in frame 1 AT HOME (q = 0), with the number k of leading joints of ``q12`` that
move the element's part. Poses come from the kinematics module's product of exponentials
(:meth:`taccs.kinematics.robot.Robot.joint_transforms`, Eq. 7): an element point ``x0`` is at ``R_k x0 + p_k``
at configuration q, so no per-link chain is walked here.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from taccs.errors import RobotDescriptionError
from taccs.geometry.envelope import box_faces_from_pose, cylinder_slices
from taccs.kinematics.robot import Robot, load_robot

#: Joints of the two arms (arm 1 J1-J6, arm 2 J1-J6), the order of a configuration ``q12``.
N_JOINTS = 12


def collision_names(urdf_path: str | Path) -> dict[str, str]:
    """Pinocchio geometry name ``<link>_<i>`` -> the URDF collision name (the part, e.g. ``R5``).

    Raises:
        RobotDescriptionError: a collision element without a name, or an unreadable URDF.
    """
    try:
        root = ET.parse(urdf_path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise RobotDescriptionError(f"cannot read URDF {urdf_path}: {exc}") from exc
    out = {}
    for link in root.findall("link"):
        for i, col in enumerate(link.findall("collision")):
            name = col.get("name")
            if not name:
                raise RobotDescriptionError(
                    f"URDF {urdf_path}: collision {i} of link {link.get('name')} has no name; "
                    "name it after its part (e.g. R5)"
                )
            out[f"{link.get('name')}_{i}"] = name
    return out


def robot_geometry(robot: Robot) -> tuple[pin.GeometryModel, tuple[str, ...], NDArray[np.intp]]:
    """The robot's collision geometry as Pinocchio reads it from ``robot.urdf_path``.

    Returns:
        the GeometryModel (robot parts only), the part name of each object, and for each object the number
        of leading joints of ``q12`` that move it (0 for a part fixed to frame 1), shape (P,).

    Raises:
        RobotDescriptionError: an unnamed collision element, or joints that are not a serial chain in
            ``q12`` order (arm 1 J1-J6, then arm 2 J1-J6).
    """
    model, path = robot.model, robot.urdf_path
    geom = pin.buildGeomFromUrdf(model, str(path), pin.COLLISION)
    names = collision_names(path)
    jids = [model.getJointId(name) for name in robot.joint_names]
    for k, jid in enumerate(jids):
        parent = jids[k - 1] if k else 0
        if model.parents[jid] != parent:
            raise RobotDescriptionError(
                f"URDF {path}: joint {robot.joint_names[k]} does not follow "
                f"{robot.joint_names[k - 1] if k else 'the root'}; a serial chain in q12 order is expected"
            )
    moved_by = {0: 0, **{jid: k + 1 for k, jid in enumerate(jids)}}
    objs = geom.geometryObjects
    try:
        part_names = tuple(names[g.name] for g in objs)
        n_moving = np.array([moved_by[g.parentJoint] for g in objs], dtype=np.intp)
    except KeyError as exc:
        raise RobotDescriptionError(
            f"URDF {path}: collision geometry {exc} is not on the 12-joint chain"
        ) from exc
    return geom, part_names, n_moving


@dataclass(frozen=True)
class RobotPart:
    """One collision part of the URDF (a Table A1 part).

    Attributes:
        name: the URDF collision name, e.g. ``"R22"``.
        n_moving: how many leading joints of ``q12`` move it (0 for R1, 6 for R11 and R12, 12 for R22).
        kind: ``"cylinder"`` or ``"box"``.
        T_part_home: pose of the part's own frame (cylinder along local z, centred) in frame 1 at home,
            shape (4, 4) [m].
        radius: cylinder radius [m] (0 for a box).
        length: cylinder length [m] (0 for a box).
        size: box edge lengths, shape (3,) [m] (zeros for a cylinder).
        spacing: actual slice spacing ``h_act`` [m] of a cylinder (0 for a box: its faces are exact).
    """

    name: str
    n_moving: int
    kind: str
    T_part_home: NDArray[np.float64]
    radius: float
    length: float
    size: NDArray[np.float64]
    spacing: float


class RobotEnvelope:
    """Circle slices, end discs and box faces of every robot part in frame 1 at home, and batched poses.

    Element arrays (``K`` circles, ``D`` discs, ``J`` faces; all in frame 1 at home):
        ``circle_centre`` (K, 3), ``circle_normal`` (K, 3), ``circle_radius`` (K,), ``circle_part`` (K,),
        ``circle_is_end`` (K,) bool; the same for discs (``disc_*``, D = 2 per cylinder); ``face_vertices``
        (J, 4, 3) counter-clockwise about the outward normal, ``face_part`` (J,).
    Per part (P parts): ``part_n_moving`` (P,), ``part_spacing`` (P,), the home pose ``part_R0`` (P, 3, 3),
    ``part_o0`` (P, 3), and a bounding capsule (segment ``part_seg_a``, ``part_seg_b`` (P, 3), radius
    ``part_seg_radius`` (P,)) that contains the part. Per joint: ``joint_origin0`` (12, 3), a point on each
    joint axis at home (its frame origin), and ``joint_axis0`` (12, 3), the unit axis at home.

    Args:
        robot: a :class:`~taccs.kinematics.robot.Robot`, or the path of its URDF (``urdf/taccs.urdf``).
        slice_spacing: the largest allowed spacing ``h`` [m] between circle slices.

    Raises:
        RobotDescriptionError: unreadable URDF, joints not a 12-joint serial chain, a collision geometry other
            than cylinder/box, a collision element without a name.
    """

    def __init__(self, robot: Robot | str | Path, slice_spacing: float) -> None:
        if not (math.isfinite(slice_spacing) and slice_spacing > 0):
            raise RobotDescriptionError(f"slice_spacing must be > 0, got {slice_spacing!r} m")
        self.robot = robot if isinstance(robot, Robot) else load_robot(robot)
        self.urdf_path = Path(self.robot.urdf_path)
        self.slice_spacing = float(slice_spacing)
        self._read_parts()
        self._build_elements()

    # ----------------------------------------------------------------------------------------------- parsing
    def _read_parts(self) -> None:
        robot = self.robot
        model = robot.model
        geom, names, n_moving = robot_geometry(robot)
        data, gdata = model.createData(), pin.GeometryData(geom)
        pin.updateGeometryPlacements(model, data, geom, gdata, pin.neutral(model))
        parts: list[RobotPart] = []
        for g, name, k, M in zip(geom.geometryObjects, names, n_moving, gdata.oMg, strict=True):
            shape = g.geometry
            T = np.array(M.homogeneous)
            if isinstance(shape, coal.Cylinder):
                length = 2.0 * float(shape.halfLength)
                # The actual spacing is set by _build_elements.
                parts.append(
                    RobotPart(name, int(k), "cylinder", T, float(shape.radius), length, np.zeros(3), 0.0)
                )
            elif isinstance(shape, coal.Box):
                size = 2.0 * np.asarray(shape.halfSide, dtype=float)
                parts.append(RobotPart(name, int(k), "box", T, 0.0, 0.0, size, 0.0))
            else:
                raise RobotDescriptionError(
                    f"URDF {self.urdf_path}: collision {name} is a {type(shape).__name__}, not a cylinder "
                    "or a box"
                )
        self.parts: tuple[RobotPart, ...] = tuple(parts)
        self.part_names: tuple[str, ...] = tuple(p.name for p in parts)
        jids = [model.getJointId(name) for name in robot.joint_names]
        self.joint_origin0 = np.array([np.asarray(data.oMi[j].translation) for j in jids])
        self.joint_axis0 = robot.space_screws[:, :3].copy()

    # ---------------------------------------------------------------------------------------------- elements
    def _build_elements(self) -> None:
        cc, cn, cr, cp, ce = [], [], [], [], []
        dc, dn, dr, dp = [], [], [], []
        fv, fp = [], []
        seg_a, seg_b, seg_r, spacing = [], [], [], []
        for pi, part in enumerate(self.parts):
            R, p = part.T_part_home[:3, :3], part.T_part_home[:3, 3]
            if part.kind == "cylinder":
                half = 0.5 * part.length * R[:, 2]
                env = cylinder_slices(p - half, p + half, part.radius, self.slice_spacing)
                n = len(env.slices)
                cc.append(env.slices.centers)
                cn.append(env.slices.normals)
                cr.append(env.slices.radii)
                cp.append(np.full(n, pi))
                ce.append(np.isin(np.arange(n), (0, n - 1)))
                dc.append(env.end_discs.centers)
                dn.append(env.end_discs.normals)
                dr.append(env.end_discs.radii)
                dp.append(np.full(2, pi))
                seg_a.append(p - half)
                seg_b.append(p + half)
                seg_r.append(part.radius)
                spacing.append(env.spacing)
            else:
                fv.append(box_faces_from_pose(p, part.size, R).vertices)
                fp.append(np.full(6, pi))
                # Capsule about the longest box axis: radius = half-diagonal of the cross section.
                half = part.size / 2
                ax = int(np.argmax(part.size))
                others = [i for i in range(3) if i != ax]
                seg_a.append(p - R[:, ax] * half[ax])
                seg_b.append(p + R[:, ax] * half[ax])
                seg_r.append(float(np.hypot(half[others[0]], half[others[1]])))
                spacing.append(0.0)
        self.parts = tuple(
            RobotPart(pt.name, pt.n_moving, pt.kind, pt.T_part_home, pt.radius, pt.length, pt.size, h)
            for pt, h in zip(self.parts, spacing, strict=True)
        )
        self.circle_centre = np.concatenate(cc)
        self.circle_normal = np.concatenate(cn)
        self.circle_radius = np.concatenate(cr)
        self.circle_part = np.concatenate(cp).astype(np.intp)
        self.circle_is_end = np.concatenate(ce)
        self.disc_centre = np.concatenate(dc)
        self.disc_normal = np.concatenate(dn)
        self.disc_radius = np.concatenate(dr)
        self.disc_part = np.concatenate(dp).astype(np.intp)
        self.face_vertices = np.concatenate(fv).reshape(-1, 4, 3) if fv else np.zeros((0, 4, 3))
        self.face_part = np.concatenate(fp).astype(np.intp) if fp else np.zeros(0, np.intp)
        self.part_n_moving = np.array([p.n_moving for p in self.parts], dtype=np.intp)
        self.part_spacing = np.array(spacing)
        self.part_R0 = np.array([p.T_part_home[:3, :3] for p in self.parts])
        self.part_o0 = np.array([p.T_part_home[:3, 3] for p in self.parts])
        self.part_seg_a = np.array(seg_a)
        self.part_seg_b = np.array(seg_b)
        self.part_seg_radius = np.array(seg_r)

    def part_index(self, name: str) -> int:
        """Index of the part called ``name`` (e.g. ``"R22"``) in :attr:`parts`."""
        try:
            return self.part_names.index(name)
        except ValueError:
            raise KeyError(
                f"{self.urdf_path} has no collision part {name!r}; it has {', '.join(self.part_names)}"
            ) from None

    # ------------------------------------------------------------------------------------------- kinematics
    def transforms(self, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Products of exponentials ``T_k(q)``, k = 0..12, for a batch of configurations (Eq. 7): element
        points of a part with ``n_moving = k`` move from home ``x0`` to ``R[:, k] x0 + p[:, k]``.

        Args:
            q: joint angles [rad], shape (N, 12) or (12,).

        Returns:
            ``(R, p)`` of shapes (N, 13, 3, 3) and (N, 13, 3) [m]
            (:meth:`taccs.kinematics.robot.Robot.joint_transforms`).
        """
        return self.robot.joint_transforms(q)

    def part_poses(self, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Pose of every part's own frame in frame 1: rotations (N, P, 3, 3) and origins (N, P, 3) [m]."""
        R, p = self.transforms(q)
        Rk, pk = R[:, self.part_n_moving], p[:, self.part_n_moving]
        return Rk @ self.part_R0, np.einsum("npij,pj->npi", Rk, self.part_o0) + pk
