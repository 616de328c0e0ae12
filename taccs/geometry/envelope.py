"""Hybrid geometric envelopes of Section 3 (Fig. 4, Fig. 5): slices of robot cylinders, box faces, and the
circumscribed prisms that replace cylindrical obstacles.

* Robot cylinder (p1, p2, r, spacing h) -> ``n + 1`` evenly spaced circular edges, ``n`` =
  :func:`slice_intervals` ``= max(1, ceil(L / h - SLICE_ROUND_TOL))`` intervals, both end circles included.
  The actual spacing ``h_act = L / n`` is at most h: a ratio L / h within SLICE_ROUND_TOL above an integer
  (round-off, as in 0.3 / 0.05 = 6.000000000000001) counts as that integer, so strictly
  ``h_act <= h (1 + SLICE_ROUND_TOL)``. The certified clearance bound uses h_act. Plus the two end discs.
* Box (8 vertices, or centre + size + rotation) -> 6 quadrilateral faces, outward normals.
* Cylindrical obstacle (p1, p2, R, epsilon) -> circumscribed regular N_e-gon prism: N_e rectangular side
  faces and 2 caps, outward normals, N_e = ceil(pi / acos(R / (epsilon + R))) (:func:`n_edges`), so the
  largest gap between circle and polygon, R (1 / cos(pi / N_e) - 1) (:func:`max_envelope_error`), is at
  most epsilon.

Circle frame (deterministic): for a unit axis a, the frame's x is the normalised projection of world x onto
the plane normal to a, or of world y when a is parallel to world x (|a x e_x| < FRAME_PARALLEL_TOL);
y = a x x. The first polygon vertex lies on this +x axis.

Box vertex order (Table A1): vertices 0-3 are one face in boundary order, vertices 4-7 the opposite face in
the same order, vertex 4 + i above vertex i.

Units: metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from taccs.errors import GeometryError
from taccs.geometry.primitives import (
    DUPLICATE_TOL,
    PLANARITY_TOL,
    Array,
    CircleBatch,
    PolygonBatch,
    _as_vec3,
    _check_radius,
    validate_convex_polytope,
    validate_polygon_vertices,
)

#: |a x e_x| below which the axis counts as parallel to world x and world y seeds the circle frame instead.
FRAME_PARALLEL_TOL = 1e-6
#: Shortest cylinder axis [m] accepted.
MIN_AXIS_LENGTH = 1e-9
#: Tolerance of the rotation check of box_faces_from_pose.
ROTATION_TOL = 1e-9
#: A length-to-spacing ratio this close above an integer counts as that integer (round-off, not length).
SLICE_ROUND_TOL = 1e-9

#: Faces (6, 4) of an 8-vertex box in the Table A1 vertex order (0-based; 0-3 bottom, 4-7 top, 4 + i above
#: i): the one face table of the package (the case-file obstacles use it too). Each loop is wound
#: counter-clockwise seen from outside when 0-3 run counter-clockwise seen from the top; the validators
#: re-orient either way. Read-only.
BOX_FACES = np.array(
    [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]], dtype=np.intp
)
BOX_FACES.setflags(write=False)


def circle_frame(axis: ArrayLike) -> Array:
    """Deterministic orthonormal frame of a circle with normal ``axis``: rows x, y, z = axis, shape (3, 3).

    x is world x projected onto the circle's plane and normalised, or world y if the axis is parallel to x.
    """
    a = _as_vec3(axis, "axis")
    norm = float(np.linalg.norm(a))
    if norm < 1e-12:
        raise GeometryError("axis is the zero vector")
    a = a / norm
    seed = np.array([1.0, 0.0, 0.0])
    if np.linalg.norm(np.cross(a, seed)) < FRAME_PARALLEL_TOL:
        seed = np.array([0.0, 1.0, 0.0])
    x = seed - (seed @ a) * a
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(a, x), a])


def n_edges(radius: float, epsilon: float) -> int:
    """Number of edges of the circumscribed regular polygon whose largest gap to the circle is <= epsilon
    (Sec. 3).

    N_e = ceil(pi / acos(R / (epsilon + R))); e.g. R = 50 mm, epsilon = 5 mm gives 7.3 -> 8.

    Args:
        radius: circle radius R [m] (> 0).
        epsilon: allowed largest envelope error [m] (> 0).
    """
    R = _check_radius(radius, "radius")
    eps = float(epsilon)
    if not np.isfinite(eps) or eps <= 0.0:
        raise GeometryError(f"epsilon must be positive and finite, got {epsilon!r}")
    return max(3, math.ceil(math.pi / math.acos(R / (eps + R))))


def max_envelope_error(radius: float, n: int) -> float:
    """Largest gap between a circle and its circumscribed regular n-gon, epsilon = R (1 / cos(pi / n) - 1)
    [m]."""
    if int(n) < 3:
        raise GeometryError(f"a regular polygon needs at least 3 edges, got {n}")
    return float(radius) * (1.0 / math.cos(math.pi / int(n)) - 1.0)


def circumscribed_polygon(center: ArrayLike, axis: ArrayLike, radius: float, n: int) -> Array:
    """Vertices (n, 3) [m] of the regular n-gon circumscribed about a circle (its edges touch the circle).

    The first vertex lies on the +x axis of :func:`circle_frame`; the vertices run counter-clockwise about
    ``axis`` at radius R / cos(pi / n).
    """
    c = _as_vec3(center, "center")
    R = _check_radius(radius)
    if int(n) < 3:
        raise GeometryError(f"a regular polygon needs at least 3 edges, got {n}")
    frame = circle_frame(axis)
    ang = 2.0 * np.pi * np.arange(int(n)) / int(n)
    rv = R / math.cos(math.pi / int(n))
    return c + rv * (np.cos(ang)[:, None] * frame[0] + np.sin(ang)[:, None] * frame[1])


def _axis(p1: ArrayLike, p2: ArrayLike, what: str) -> tuple[Array, Array, float]:
    a, b = _as_vec3(p1, f"{what} p1"), _as_vec3(p2, f"{what} p2")
    length = float(np.linalg.norm(b - a))
    if length < MIN_AXIS_LENGTH:
        raise GeometryError(f"{what}: p1 and p2 coincide ({a.tolist()}); the axis has zero length")
    return a, b, length


def slice_intervals(length: float, spacing: float) -> int:
    """Number n of slice intervals of a robot cylinder of ``length`` L [m] for the largest spacing h [m]:
    ``max(1, ceil(L / h - SLICE_ROUND_TOL))``; the n + 1 circles are ``h_act = L / n <= h`` apart (Fig. 4).

    Raises:
        GeometryError: a length or spacing that is not positive and finite.
    """
    L, h = float(length), float(spacing)
    if not (np.isfinite(L) and L > 0.0):
        raise GeometryError(f"cylinder length must be positive, got {length!r}")
    if not (np.isfinite(h) and h > 0.0):
        raise GeometryError(f"slice spacing must be positive, got {spacing!r}")
    return max(1, math.ceil(L / h - SLICE_ROUND_TOL))


@dataclass(frozen=True)
class CylinderEnvelope:
    """Envelope of one robot cylinder (Fig. 4): circular slices and end discs.

    Attributes:
        slices: n + 1 circular edges from p1 to p2 (both ends included), n = :func:`slice_intervals`.
        end_discs: the discs at p1 and at p2 (in that order).
        spacing: actual slice spacing h_act = L / n [m].
    """

    slices: CircleBatch
    end_discs: CircleBatch
    spacing: float


def cylinder_slices(p1: ArrayLike, p2: ArrayLike, radius: float, spacing: float) -> CylinderEnvelope:
    """Slice a robot cylinder into n + 1 evenly spaced circles (n = :func:`slice_intervals`) plus its 2 end
    discs.

    Args:
        p1, p2: (3,) axis end points [m].
        radius: cylinder radius [m].
        spacing: largest allowed slice spacing h [m].
    """
    a, b, length = _axis(p1, p2, "cylinder")
    r = _check_radius(radius, "cylinder radius")
    n = slice_intervals(length, spacing)
    t = np.arange(n + 1) / n
    axis = (b - a) / length
    centers = a + t[:, None] * (b - a)
    centers[-1] = b
    normals = np.broadcast_to(axis, (n + 1, 3)).copy()
    slices = CircleBatch(centers, normals, np.full(n + 1, r))
    discs = CircleBatch(np.stack([a, b]), np.stack([axis, axis]), np.full(2, r))
    return CylinderEnvelope(slices, discs, length / n)


def box_faces(vertices: ArrayLike, planarity_tol: float = PLANARITY_TOL, name: str = "box") -> PolygonBatch:
    """The 6 quadrilateral faces of a box given by 8 vertices in Table A1 order, outward normals.

    The box is checked by :func:`~taccs.geometry.primitives.validate_convex_polytope` on :data:`BOX_FACES`
    (``planarity_tol`` serves as its convexity tolerance too), then each face as a strictly convex polygon
    (:func:`~taccs.geometry.primitives.validate_polygon_vertices`), as the distance kernels need.

    Args:
        vertices: (8, 3) [m]; 0-3 one face in boundary order, 4-7 the opposite face, 4 + i opposite i.
        planarity_tol: largest distance of a face vertex from the face plane [m].
        name: how the box is named in error messages (for example the obstacle ``"O10"``).

    Raises:
        GeometryError: wrong shape, a duplicated vertex (both indices), a non-planar or non-convex face, a
            non-convex box; a :class:`~taccs.geometry.primitives.GeometryDefect` carries the data.
    """
    v = np.array(vertices, dtype=np.float64)
    if v.shape != (8, 3):
        raise GeometryError(f"{name}: a box needs vertices of shape (8, 3), got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise GeometryError(f"{name}: a vertex has a non-finite coordinate")
    # DUPLICATE_TOL is relative to the box's diameter, at least 1 m.
    scale = max(float(np.linalg.norm(v[:, None] - v[None], axis=-1).max()), 1.0)
    loops, _, _ = validate_convex_polytope(
        v,
        BOX_FACES,
        duplicate_tol=DUPLICATE_TOL * scale,
        planarity_tol=planarity_tol,
        convexity_tol=planarity_tol,
        name=name,
    )
    for f, idx in enumerate(loops):
        validate_polygon_vertices(v[idx], planarity_tol, name=f"{name} face {f} (vertices {idx.tolist()})")
    return PolygonBatch(np.ascontiguousarray(v[np.array(loops)]), np.full(6, 4, dtype=np.intp))


def box_faces_from_pose(
    center: ArrayLike, size: ArrayLike, rotation: ArrayLike | None = None
) -> PolygonBatch:
    """The 6 faces of a box of edge lengths ``size`` (3,) [m], centred at ``center`` (3,), axes the columns of
    ``rotation`` (3, 3) (identity by default)."""
    c = _as_vec3(center, "box center")
    s = _as_vec3(size, "box size")
    if np.any(s <= 0.0):
        raise GeometryError(f"box size must be positive, got {s.tolist()}")
    R = np.eye(3) if rotation is None else np.asarray(rotation, dtype=np.float64)
    if R.shape != (3, 3) or not np.allclose(R.T @ R, np.eye(3), atol=ROTATION_TOL) or np.linalg.det(R) < 0.0:
        raise GeometryError("box rotation must be a proper 3x3 rotation matrix")
    sx, sy, sz = 0.5 * s
    local = np.array(
        [
            [-sx, -sy, -sz],
            [sx, -sy, -sz],
            [sx, sy, -sz],
            [-sx, sy, -sz],
            [-sx, -sy, sz],
            [sx, -sy, sz],
            [sx, sy, sz],
            [-sx, sy, sz],
        ]
    )
    return box_faces(c + local @ R.T)


@dataclass(frozen=True)
class Prism:
    """Circumscribed regular N_e-gon prism of a cylinder (Sec. 3, Fig. 5), as a convex polytope.

    Attributes:
        vertices: (2 N_e, 3) [m]: the ring about p1 (counter-clockwise about p2 - p1, the first vertex on the
            +x axis of :func:`circle_frame`), then the same ring moved to p2.
        faces: N_e + 2 vertex-index loops, counter-clockwise seen from outside: side face i between ring
            vertices i and i + 1 first, then the cap at p1 and the cap at p2.
        normals: (N_e + 2, 3) outward unit normals; offsets: (N_e + 2,) [m]: inside is ``normals @ x <=
            offsets``.
        n_edges: N_e.
        circumradius: distance of the vertices from the axis, R / cos(pi / N_e) [m].
        epsilon_actual: largest distance of a prism point from the cylinder, R / cos(pi / N_e) - R [m].
    """

    vertices: Array
    faces: tuple[NDArray[np.intp], ...]
    normals: Array
    offsets: Array
    n_edges: int
    circumradius: float
    epsilon_actual: float

    def face_batch(self) -> PolygonBatch:
        """The faces as a :class:`PolygonBatch` padded to max(N_e, 4) vertices (same order as ``faces``)."""
        ne = self.n_edges
        k = max(ne, 4)
        out = np.empty((ne + 2, k, 3))
        for f, loop in enumerate(self.faces):
            out[f, : len(loop)] = self.vertices[loop]
            out[f, len(loop) :] = self.vertices[loop[-1]]
        counts = np.array([len(loop) for loop in self.faces], dtype=np.intp)
        return PolygonBatch(out, counts)


def prism(
    p1: ArrayLike, p2: ArrayLike, radius: float, epsilon: float | None = None, n: int | None = None
) -> Prism:
    """Circumscribed regular-prism envelope of a cylindrical obstacle (Sec. 3, Fig. 5): the one builder of
    obstacle prisms (the clearance scene and the viewer use it too).

    Give either ``epsilon`` [m] (N_e from :func:`n_edges`) or ``n`` (N_e directly, e.g. Table A1's 12).
    Every point of the cylinder lies inside, every prism point within ``epsilon_actual <= epsilon`` of it.
    """
    a, b, _ = _axis(p1, p2, "cylindrical obstacle")
    R = _check_radius(radius, "cylinder radius")
    if (epsilon is None) == (n is None):
        raise GeometryError("give exactly one of epsilon and n for the prism envelope")
    ne = n_edges(R, epsilon) if n is None else int(n)
    if ne < 3:
        raise GeometryError(f"a prism needs at least 3 edges, got {ne}")
    axis = b - a
    frame = circle_frame(axis)
    bottom = circumscribed_polygon(a, axis, R, ne)
    idx = np.arange(ne)
    nxt = np.roll(idx, -1)
    # Counter-clockwise about the axis, so (v_i, v_i+1, top_i+1, top_i) winds outward.
    faces = tuple(np.array([i, j, j + ne, i + ne], dtype=np.intp) for i, j in zip(idx, nxt, strict=True))
    faces += (idx[::-1].copy(), idx + ne)
    mid = 2.0 * np.pi * (idx + 0.5) / ne
    side_n = np.cos(mid)[:, None] * frame[0] + np.sin(mid)[:, None] * frame[1]
    normals = np.concatenate([side_n, -frame[2][None], frame[2][None]])
    offsets = np.concatenate([side_n @ a + R, [-frame[2] @ a, frame[2] @ b]])
    rv = R / math.cos(math.pi / ne)
    return Prism(np.concatenate([bottom, bottom + axis]), faces, normals, offsets, ne, rv, rv - R)


def prism_faces(
    p1: ArrayLike, p2: ArrayLike, radius: float, epsilon: float | None = None, n: int | None = None
) -> PolygonBatch:
    """The faces of :func:`prism` as a :class:`PolygonBatch`: N_e sides + 2 caps, padded to max(N_e, 4)
    vertices, side faces first (face i between polygon vertices i and i + 1), then the cap at p1 and the cap
    at p2; all normals point outward."""
    return prism(p1, p2, radius, epsilon, n).face_batch()
