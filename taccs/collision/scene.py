"""The obstacle side of the hybrid envelope (Section 3): every obstacle as a convex polytope with named faces.

Box obstacles keep their faces. Cylindrical obstacles and the capsule become circumscribed regular prisms with
``N_e = ceil(pi / acos(R / (epsilon + R)))`` side faces (Section 3, Fig. 5), built by the one prism builder
:func:`taccs.geometry.envelope.prism`, so every point of the true cylinder lies inside the prism and every
prism point lies within ``epsilon_actual = R / cos(pi / N_e) - R <= epsilon`` of the cylinder. Distances to a
prism therefore never exceed distances to the true cylinder. The faces' in-plane half-planes come from
:func:`taccs.geometry.kernels.face_half_planes`, the form the clearance kernels take.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from taccs.errors import GeometryError
from taccs.geometry.envelope import prism
from taccs.geometry.kernels import face_half_planes
from taccs.obstacles import BoxObstacle, CylinderObstacle

#: Name of the case's hull in results (``case.capsule.name``).
CAPSULE = "capsule"


@dataclass(frozen=True, eq=False)
class Polytope:
    """One obstacle of the scene as a convex polytope.

    Attributes:
        name: the obstacle's name (``"O5"``, ``"capsule"``).
        kind: ``"box"`` or ``"prism"`` (an enveloped cylinder).
        vertices: shape (V, 3) [m], frame 1.
        faces: vertex loops, counter-clockwise seen from outside.
        normals, offsets: outward unit normals (F, 3) and offsets (F,) [m]: inside is ``normals @ x <=
        offsets``.
        seg_a, seg_b, seg_radius: a capsule (segment (3,), (3,) and radius [m]) that contains the polytope.
        epsilon_actual: largest distance of a prism point from the true cylinder [m] (0 for a box).
        n_edges: N_e of a prism (0 for a box).
    """

    name: str
    kind: str
    vertices: NDArray[np.float64]
    faces: tuple[NDArray[np.intp], ...]
    normals: NDArray[np.float64]
    offsets: NDArray[np.float64]
    seg_a: NDArray[np.float64]
    seg_b: NDArray[np.float64]
    seg_radius: float
    epsilon_actual: float
    n_edges: int


def box_polytope(box: BoxObstacle) -> Polytope:
    """A :class:`~taccs.obstacles.BoxObstacle` (already validated and oriented) as a :class:`Polytope`."""
    v = np.asarray(box.vertices, dtype=float)
    centre = v.mean(axis=0)
    # Bounding capsule along the principal axis of the vertex cloud.
    axis = np.linalg.svd(v - centre)[2][0]
    t = (v - centre) @ axis
    radial = np.linalg.norm((v - centre) - t[:, None] * axis, axis=1)
    return Polytope(
        box.name,
        "box",
        v,
        tuple(np.asarray(f, dtype=np.intp) for f in box.faces),
        np.asarray(box.normals, dtype=float),
        np.asarray(box.offsets, dtype=float),
        centre + t.min() * axis,
        centre + t.max() * axis,
        float(radial.max()),
        0.0,
        0,
    )


def cylinder_polytope(cyl: CylinderObstacle, epsilon: float) -> Polytope:
    """The circumscribed regular prism of a cylindrical obstacle (Section 3, Fig. 5) with error <= epsilon
    [m] (:func:`taccs.geometry.envelope.prism`)."""
    p1, p2 = np.asarray(cyl.p1, dtype=float), np.asarray(cyl.p2, dtype=float)
    pr = prism(p1, p2, cyl.radius, epsilon=epsilon)
    return Polytope(
        cyl.name,
        "prism",
        pr.vertices,
        pr.faces,
        pr.normals,
        pr.offsets,
        p1,
        p2,
        pr.circumradius,
        pr.epsilon_actual,
        pr.n_edges,
    )


class Scene:
    """Every obstacle of a case (the capsule included) as polytopes, with flat face arrays for the kernels.

    Attributes:
        polytopes: the obstacles, the capsule last.
        names: their names.
        is_capsule: shape (O,) bool.
        face_obstacle: obstacle index of each face, shape (F,).
        face_normal, face_offset: shapes (F, 3), (F,).
        face_nverts: vertex count of each face, shape (F,).
        face_verts: vertex loops padded (by repeating the last vertex) to the largest face, (F, V_max, 3).
        face_edge_n, face_edge_c: in-plane inward edge normals (F, V_max, 3) and offsets (F, V_max): a point
            of the face's plane is in the face iff ``face_edge_n @ x >= face_edge_c`` (padding edges are 0 >=
            0).
        face_edge_nbr: for edge k of each face, the obstacle-local index of the other face on it, (F, V_max).
        obs_normals, obs_offsets: half-spaces padded to the obstacle with most faces, (O, F_max, 3), (O,
        F_max)
            (padding rows are ``0 . x <= 1e30``: always satisfied).
        vertex_obstacle, vertices: every polytope vertex with its obstacle index, (W,), (W, 3).
        seg_a, seg_b, seg_radius: bounding capsules, (O, 3), (O, 3), (O,).

    Args:
        obstacles: the case's obstacles (boxes and cylinders).
        capsule: the hull (a cylinder), or ``None``.
        epsilon: the envelope error of cylinders [m] (Section 3).
    """

    def __init__(self, obstacles: tuple, capsule: CylinderObstacle | None, epsilon: float) -> None:
        polys = []
        for obs in (*obstacles, *(() if capsule is None else (capsule,))):
            if isinstance(obs, BoxObstacle):
                polys.append(box_polytope(obs))
            elif isinstance(obs, CylinderObstacle):
                polys.append(cylinder_polytope(obs, epsilon))
            else:
                raise GeometryError(f"obstacle {getattr(obs, 'name', obs)!r} is neither a box nor a cylinder")
        self.polytopes: tuple[Polytope, ...] = tuple(polys)
        self.names: tuple[str, ...] = tuple(p.name for p in polys)
        self.is_capsule = np.array([capsule is not None and i == len(polys) - 1 for i in range(len(polys))])
        self.epsilon = float(epsilon)
        faces = [(oi, f) for oi, p in enumerate(polys) for f in range(len(p.faces))]
        v_max = max(len(polys[oi].faces[f]) for oi, f in faces)
        self.face_obstacle = np.array([oi for oi, _ in faces], dtype=np.intp)
        self.face_normal = np.array([polys[oi].normals[f] for oi, f in faces])
        self.face_offset = np.array([polys[oi].offsets[f] for oi, f in faces])
        self.face_nverts = np.array([len(polys[oi].faces[f]) for oi, f in faces], dtype=np.intp)
        fv = np.empty((len(faces), v_max, 3))
        for k, (oi, f) in enumerate(faces):
            loop = polys[oi].vertices[polys[oi].faces[f]]
            fv[k, : len(loop)] = loop
            fv[k, len(loop) :] = loop[-1]
        self.face_verts = fv
        # In-plane inward edge normals of each loop: x (in the face plane) is inside iff edge_n . x >= edge_c.
        # The closing edge is at nv - 1 (padding repeats the last vertex, so padding edges have length 0).
        self.face_edge_n, self.face_edge_c = face_half_planes(fv, self.face_normal, self.face_nverts)
        length = np.linalg.norm(self.face_edge_n, axis=2)
        unit = np.where(length > 0, 1.0 / np.where(length > 0, length, 1.0), 0.0)
        self.face_edge_nu = self.face_edge_n * unit[:, :, None]  # unit inward edge normals (0 for padding)
        self.face_edge_cu = self.face_edge_c * unit
        # Edge k of each face (vertices k, k + 1) is shared with one other face of the same obstacle: its
        # local index there (-1 for padding edges).
        self.face_edge_nbr = np.full((len(faces), v_max), -1, dtype=np.intp)
        for oi, poly in enumerate(polys):
            owner: dict[tuple[int, int], list[tuple[int, int]]] = {}
            for f, loop in enumerate(poly.faces):
                for k in range(len(loop)):
                    key = tuple(sorted((int(loop[k]), int(loop[(k + 1) % len(loop)]))))
                    owner.setdefault(key, []).append((f, k))
            base = int(np.flatnonzero(self.face_obstacle == oi)[0])
            for key, users in owner.items():
                if len(users) != 2:
                    raise GeometryError(
                        f"obstacle {poly.name}: edge {key} belongs to {len(users)} faces, not 2"
                    )
                (f1, k1), (f2, k2) = users
                self.face_edge_nbr[base + f1, k1] = f2
                self.face_edge_nbr[base + f2, k2] = f1
        f_max = max(len(p.faces) for p in polys)
        self.obs_normals = np.zeros((len(polys), f_max, 3))
        self.obs_offsets = np.full((len(polys), f_max), 1e30)
        for oi, p in enumerate(polys):
            self.obs_normals[oi, : len(p.faces)] = p.normals
            self.obs_offsets[oi, : len(p.faces)] = p.offsets
        self.vertex_obstacle = np.concatenate([np.full(len(p.vertices), oi) for oi, p in enumerate(polys)])
        self.vertices = np.concatenate([p.vertices for p in polys])
        self.seg_a = np.array([p.seg_a for p in polys])
        self.seg_b = np.array([p.seg_b for p in polys])
        self.seg_radius = np.array([p.seg_radius for p in polys])

    def index(self, name: str) -> int:
        """Index of the obstacle called ``name``."""
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"the scene has no obstacle {name!r}; it has {', '.join(self.names)}") from None

    @classmethod
    def for_problem(cls, problem) -> Scene:
        """The scene of anything with ``obstacles``, ``capsule`` and ``epsilon`` (a :class:`~taccs.case.Case`
        or a ``taccs.problem.Problem``)."""
        return cls(tuple(problem.obstacles), problem.capsule, problem.epsilon)

    #: The same, under its older name.
    from_case = for_problem
