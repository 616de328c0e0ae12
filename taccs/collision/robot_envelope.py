"""The robot side of the hybrid envelope (Section 3, Fig. 4), read from the URDF's collision geometry.

Every collision cylinder of the URDF (a Table A1 part R2..R22 except R12) becomes circle slices: the circles
at axial positions ``t_k = -L/2 + k h_act`` (``k = 0..n``, ``n = ceil(L / h)``, ``h_act = L / n <= h``, both
end circles included) plus its two end discs. Every collision box (R1, R12) becomes its six faces. Each
element knows its part name and the link (hence the joints) that moves it.

Link poses come from the URDF joint chain (``T_child = T_parent T_origin Rot(axis, q)``), vectorised over a
batch of configurations; the test suite checks them against Pinocchio. Transforms are named for their frames:
``T_link_in_world`` maps link coordinates to frame 1.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from taccs.errors import RobotDescriptionError

#: Joints of the two arms (arm 1 J1-J6, arm 2 J1-J6), the order of a configuration ``q12``.
N_JOINTS = 12

#: Corners of a unit box face loop, ``(sign_u, sign_v)``, counter-clockwise about the outward normal.
_BOX_FACES = (  # (axis of the normal, sign of the normal)
    (0, 1.0),
    (0, -1.0),
    (1, 1.0),
    (1, -1.0),
    (2, 1.0),
    (2, -1.0),
)


def _rpy_to_matrix(rpy: NDArray[np.float64]) -> NDArray[np.float64]:
    """URDF ``rpy``: ``R = Rz(yaw) Ry(pitch) Rx(roll)``; shape (3, 3)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _origin(elem: ET.Element | None) -> NDArray[np.float64]:
    T = np.eye(4)
    if elem is None:
        return T
    T[:3, 3] = [float(v) for v in elem.get("xyz", "0 0 0").split()]
    T[:3, :3] = _rpy_to_matrix(np.array([float(v) for v in elem.get("rpy", "0 0 0").split()]))
    return T


@dataclass(frozen=True)
class RobotPart:
    """One collision part of the URDF (a Table A1 part).

    Attributes:
        name: the URDF collision name, e.g. ``"R22"``.
        link: index into :attr:`RobotEnvelope.link_names` of the link that carries it.
        n_moving: how many leading joints of ``q12`` move it (0 for R1, 6 for R11 and R12, 12 for R22).
        kind: ``"cylinder"`` or ``"box"``.
        T_part_in_link: pose of the part's own frame (cylinder along local z, centred), shape (4, 4).
        radius: cylinder radius [m] (0 for a box).
        length: cylinder length [m] (0 for a box).
        size: box edge lengths, shape (3,) [m] (zeros for a cylinder).
        spacing: actual slice spacing ``h_act`` [m] of a cylinder (0 for a box: its faces are exact).
    """

    name: str
    link: int
    n_moving: int
    kind: str
    T_part_in_link: NDArray[np.float64]
    radius: float
    length: float
    size: NDArray[np.float64]
    spacing: float


class RobotEnvelope:
    """Circle slices, end discs and box faces of every robot part, in link coordinates, plus batched FK.

    Element arrays (``K`` circles, ``D`` discs, ``J`` faces; all in link coordinates):
        ``circle_centre`` (K, 3), ``circle_normal`` (K, 3), ``circle_radius`` (K,), ``circle_part`` (K,),
        ``circle_is_end`` (K,) bool; the same for discs (``disc_*``, D = 2 per cylinder); ``face_vertices``
        (J, 4, 3) counter-clockwise about the outward normal, ``face_part`` (J,).
    Per part (P parts): ``part_link`` (P,), ``part_spacing`` (P,), and a bounding capsule (segment
    ``part_seg_a``, ``part_seg_b`` (P, 3) in link coordinates, radius ``part_seg_radius`` (P,)) that contains
    the part.

    Args:
        urdf_path: the robot URDF (``urdf/taccs.urdf``).
        slice_spacing: the largest allowed spacing ``h`` [m] between circle slices.

    Raises:
        RobotDescriptionError: unreadable URDF, a branched chain, a joint type other than revolute/fixed, a
            collision geometry other than cylinder/box, a collision element without a name, or not 12 joints.
    """

    def __init__(self, urdf_path: str | Path, slice_spacing: float) -> None:
        if not (math.isfinite(slice_spacing) and slice_spacing > 0):
            raise RobotDescriptionError(f"slice_spacing must be > 0, got {slice_spacing!r} m")
        self.urdf_path = Path(urdf_path)
        self.slice_spacing = float(slice_spacing)
        self._parse()
        self._build_elements()

    # ----------------------------------------------------------------------------------------------- parsing
    def _parse(self) -> None:
        path = self.urdf_path
        try:
            root = ET.parse(path).getroot()
        except (OSError, ET.ParseError) as exc:
            raise RobotDescriptionError(f"cannot read URDF {path}: {exc}") from exc
        links = {lk.get("name"): lk for lk in root.findall("link")}
        joints = root.findall("joint")
        children = {j.find("parent").get("link"): j for j in joints}
        if len(children) != len(joints):
            raise RobotDescriptionError(
                f"URDF {path}: the kinematic tree branches; a serial chain is expected"
            )
        child_links = {j.find("child").get("link") for j in joints}
        roots = [name for name in links if name not in child_links]
        if len(roots) != 1:
            raise RobotDescriptionError(f"URDF {path}: expected one root link, found {roots}")
        # Walk the chain: link_names[i], its fixed transform from the parent link and its joint (or None).
        self.link_names: list[str] = [roots[0]]
        self.joint_names: list[str] = []
        self._link_parent: list[int] = [-1]
        self._link_origin: list[NDArray[np.float64]] = [np.eye(4)]
        self._link_axis: list[NDArray[np.float64] | None] = [None]
        self._link_q: list[int] = [-1]  # index into q12, -1 for a fixed joint / the root
        current = roots[0]
        while current in children:
            j = children[current]
            kind = j.get("type")
            if kind not in ("revolute", "continuous", "fixed"):
                raise RobotDescriptionError(
                    f"URDF {path}: joint {j.get('name')} has type {kind!r}; "
                    "only revolute and fixed joints are supported"
                )
            child = j.find("child").get("link")
            self._link_parent.append(len(self.link_names) - 1)
            self.link_names.append(child)
            self._link_origin.append(_origin(j.find("origin")))
            if kind == "fixed":
                self._link_axis.append(None)
                self._link_q.append(-1)
            else:
                ax = np.array([float(v) for v in j.find("axis").get("xyz").split()])
                self._link_axis.append(ax / np.linalg.norm(ax))
                self._link_q.append(len(self.joint_names))
                self.joint_names.append(j.get("name"))
            current = child
        if len(self.joint_names) != N_JOINTS:
            raise RobotDescriptionError(
                f"URDF {path}: expected {N_JOINTS} revolute joints, found {len(self.joint_names)}"
            )
        # Joints that move each link: the number of revolute joints up to it along the chain.
        n_moving = []
        count = 0
        for q_index in self._link_q:
            if q_index >= 0:
                count = q_index + 1
            n_moving.append(count)
        self._link_n_moving = np.array(n_moving)
        # Skew matrices of the joint axes (in their link frames), in q12 order, for Rodrigues' formula.
        self._K = np.array([_skew(a) for a, qi in zip(self._link_axis, self._link_q, strict=True) if qi >= 0])
        self._K2 = self._K @ self._K
        self._origin_is_translation = [bool(np.array_equal(T[:3, :3], np.eye(3))) for T in self._link_origin]

        parts: list[RobotPart] = []
        for li, lname in enumerate(self.link_names):
            for col in links[lname].findall("collision"):
                name = col.get("name")
                if not name:
                    raise RobotDescriptionError(
                        f"URDF {path}: a collision element of link {lname} has no name; "
                        "name it after its part (e.g. R5)"
                    )
                geom = col.find("geometry")
                T = _origin(col.find("origin"))
                cyl, box = geom.find("cylinder"), geom.find("box")
                if cyl is not None:
                    radius, length = float(cyl.get("radius")), float(cyl.get("length"))
                    n_int = max(1, math.ceil(length / self.slice_spacing - 1e-12))
                    parts.append(
                        RobotPart(
                            name,
                            li,
                            int(n_moving[li]),
                            "cylinder",
                            T,
                            radius,
                            length,
                            np.zeros(3),
                            length / n_int,
                        )
                    )
                elif box is not None:
                    size = np.array([float(v) for v in box.get("size").split()])
                    parts.append(RobotPart(name, li, int(n_moving[li]), "box", T, 0.0, 0.0, size, 0.0))
                else:
                    raise RobotDescriptionError(
                        f"URDF {path}: collision {name} of link {lname} is neither a cylinder nor a box"
                    )
        self.parts: tuple[RobotPart, ...] = tuple(parts)
        self.part_names: tuple[str, ...] = tuple(p.name for p in parts)

    # ---------------------------------------------------------------------------------------------- elements
    def _build_elements(self) -> None:
        cc, cn, cr, cp, ce = [], [], [], [], []
        dc, dn, dr, dp = [], [], [], []
        fv, fp = [], []
        seg_a, seg_b, seg_r = [], [], []
        for pi, part in enumerate(self.parts):
            R, p = part.T_part_in_link[:3, :3], part.T_part_in_link[:3, 3]
            if part.kind == "cylinder":
                axis = R[:, 2]
                n_int = round(part.length / part.spacing)
                ts = -part.length / 2 + part.spacing * np.arange(n_int + 1)
                ts[-1] = part.length / 2
                for k, t in enumerate(ts):
                    cc.append(p + t * axis)
                    cn.append(axis)
                    cr.append(part.radius)
                    cp.append(pi)
                    ce.append(k in (0, n_int))
                for t in (ts[0], ts[-1]):
                    dc.append(p + t * axis)
                    dn.append(axis)
                    dr.append(part.radius)
                    dp.append(pi)
                seg_a.append(p + ts[0] * axis)
                seg_b.append(p + ts[-1] * axis)
                seg_r.append(part.radius)
            else:
                half = part.size / 2
                for ax, sign in _BOX_FACES:
                    u, v = (ax + 1) % 3, (ax + 2) % 3
                    loop = []
                    for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                        corner = np.zeros(3)
                        corner[ax] = sign * half[ax]
                        corner[u] = su * half[u] * sign  # flipping u reverses the loop for the -normal face
                        corner[v] = sv * half[v]
                        loop.append(R @ corner + p)
                    fv.append(loop)
                    fp.append(pi)
                # Capsule about the longest box axis: radius = half-diagonal of the cross section.
                ax = int(np.argmax(part.size))
                others = [i for i in range(3) if i != ax]
                r_cap = float(np.hypot(half[others[0]], half[others[1]]))
                off = np.zeros(3)
                off[ax] = half[ax]
                seg_a.append(p - R @ off)
                seg_b.append(p + R @ off)
                seg_r.append(r_cap)
        self.circle_centre = np.array(cc)
        self.circle_normal = np.array(cn)
        self.circle_radius = np.array(cr)
        self.circle_part = np.array(cp, dtype=np.intp)
        self.circle_is_end = np.array(ce, dtype=bool)
        self.disc_centre = np.array(dc)
        self.disc_normal = np.array(dn)
        self.disc_radius = np.array(dr)
        self.disc_part = np.array(dp, dtype=np.intp)
        self.face_vertices = np.array(fv).reshape(-1, 4, 3)
        self.face_part = np.array(fp, dtype=np.intp)
        self.part_link = np.array([p.link for p in self.parts], dtype=np.intp)
        self.part_n_moving = np.array([p.n_moving for p in self.parts], dtype=np.intp)
        self.part_spacing = np.array([p.spacing for p in self.parts])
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
    def link_poses(self, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Poses of every link in frame 1 for a batch of configurations (Eq. 7 through the URDF chain).

        Args:
            q: joint angles [rad], shape (N, 12) or (12,).

        Returns:
            ``(R, p)``: rotations ``R_link_in_world`` of shape (N, L, 3, 3) and origins (N, L, 3) [m],
            ``L = len(link_names)``.
        """
        qb = np.atleast_2d(np.asarray(q, dtype=float))
        if qb.ndim != 2 or qb.shape[1] != N_JOINTS:
            raise ValueError(f"q must have shape (N, {N_JOINTS}) or ({N_JOINTS},), got {np.shape(q)}")
        n = qb.shape[0]
        n_links = len(self.link_names)
        s, c = np.sin(qb), np.cos(qb)
        # Rodrigues for all 12 joints at once: I + sin q K + (1 - cos q) K^2, shape (N, 12, 3, 3).
        rot = np.eye(3) + s[:, :, None, None] * self._K + (1.0 - c)[:, :, None, None] * self._K2
        R = np.empty((n, n_links, 3, 3))
        p = np.empty((n, n_links, 3))
        R[:, 0] = np.eye(3)
        p[:, 0] = 0.0
        for li in range(1, n_links):
            par = self._link_parent[li]
            To = self._link_origin[li]
            Rp = R[:, par]
            p[:, li] = p[:, par] + _apply(Rp, To[:3, 3])
            Rw = Rp if self._origin_is_translation[li] else Rp @ To[:3, :3]
            qi = self._link_q[li]
            R[:, li] = Rw if qi < 0 else Rw @ rot[:, qi]
        return R, p


def _apply(R: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
    """``R @ v`` for rotations R (N, 3, 3) and one vector v (3,); shape (N, 3)."""
    return R[:, :, 0] * v[0] + R[:, :, 1] * v[1] + R[:, :, 2] * v[2]


def _skew(axis: NDArray[np.float64]) -> NDArray[np.float64]:
    """``K`` with ``K v = axis x v``; shape (3, 3)."""
    x, y, z = axis
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def transform_points(
    R: NDArray[np.float64], p: NDArray[np.float64], link: NDArray[np.intp], points: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Points fixed in links, moved to frame 1.

    Args:
        R, p: link poses from :meth:`RobotEnvelope.link_poses`, shapes (N, L, 3, 3), (N, L, 3).
        link: the link of each point, shape (K,).
        points: link coordinates, shape (K, 3) [m].

    Returns:
        shape (N, K, 3) [m].
    """
    return np.einsum("nkij,kj->nki", R[:, link], points) + p[:, link]


def transform_vectors(
    R: NDArray[np.float64], link: NDArray[np.intp], vectors: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Direction vectors fixed in links, rotated to frame 1; shapes as :func:`transform_points`."""
    return np.einsum("nkij,kj->nki", R[:, link], vectors)
