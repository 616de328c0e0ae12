"""Geometric primitives of the distance model of Section 3: circular edges, discs and convex polygons.

Single shapes (:class:`Circle`, :class:`Disc`, :class:`Polygon`) validate their input and raise
:class:`taccs.errors.GeometryError` naming the problem. The batched forms (:class:`CircleBatch`,
:class:`PolygonBatch`) are structure-of-arrays for the hot path; they validate once on construction from
user data and are trusted afterwards (rigid transforms keep them valid).

Polygon batch layout (padding convention): ``vertices`` has shape (M, K, 3) with K the largest vertex count;
polygon ``m`` has ``counts[m]`` real vertices and its remaining rows repeat its LAST real vertex. Edge ``i``
joins ``vertices[m, i]`` to ``vertices[m, (i + 1) % K]``, so with this padding every one of the K edges is
either a real edge or a zero-length edge at the last vertex (a point, harmless for a minimum distance), and
the closing edge ``K-1 -> 0`` is the real closing edge. Kernels therefore need no masks; they may still slice
a group of equal counts to ``[:, :k]`` to save work.

Units: metres. Vertex order defines the polygon normal by the right-hand rule (Newell's method); both windings
are accepted.

Shape checks shared by every caller: :func:`check_duplicate_vertices`, :func:`best_fit_plane` (planarity),
:func:`corner_turns` (convexity of a loop), :func:`newell_normal`, and :func:`validate_convex_polytope` (a
closed convex polytope from face loops, oriented outward; used by :func:`taccs.geometry.envelope.box_faces`
and by the case-file obstacles of :mod:`taccs.obstacles`, each with its own tolerances). A failed check
raises :class:`GeometryDefect`, which carries which vertex, face or edge failed and how far, so that a
caller can word the message in its own terms (1-based numbers and mm for case files).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from taccs.errors import GeometryError

Array = NDArray[np.float64]

#: Two vertices closer than this (relative to the polygon's size, at least 1 m) are duplicates.
DUPLICATE_TOL = 1e-9
#: Default largest distance [m] of a polygon vertex from the polygon's best-fit plane. Table A1's tilted boxes
#: are printed to 0.01 mm, so their faces are planar only to about 1e-5 m.
PLANARITY_TOL = 1e-4
#: Sine of the smallest turning angle at a vertex; below it the vertex is collinear with its neighbours.
COLLINEAR_TOL = 1e-9
#: Norm below which a normal vector counts as zero.
ZERO_NORMAL_TOL = 1e-12


def _as_vec3(value: ArrayLike, name: str) -> Array:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (3,):
        raise GeometryError(f"{name} must have shape (3,), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise GeometryError(f"{name} has a non-finite entry: {arr.tolist()}")
    return arr


def _unit_normal(value: ArrayLike, name: str = "normal") -> Array:
    n = _as_vec3(value, name)
    norm = float(np.linalg.norm(n))
    if norm < ZERO_NORMAL_TOL:
        raise GeometryError(f"{name} is the zero vector ({n.tolist()}); a circle needs a direction")
    return n / norm


def _check_radius(radius: float, name: str = "radius") -> float:
    r = float(radius)
    if not np.isfinite(r) or r <= 0.0:
        raise GeometryError(f"{name} must be positive and finite, got {radius!r}")
    return r


def newell_normal(vertices: Array) -> Array:
    """Unnormalised polygon normal by Newell's method (robust for nearly planar polygons).

    Args:
        vertices: (..., K, 3) vertices in order [m].

    Returns:
        (..., 3) vector of length twice the (projected) polygon area [m^2], right-hand rule to the vertex
        order.
    """
    v = vertices
    w = np.roll(v, -1, axis=-2)
    return np.stack(
        [
            np.sum((v[..., 1] - w[..., 1]) * (v[..., 2] + w[..., 2]), axis=-1),
            np.sum((v[..., 2] - w[..., 2]) * (v[..., 0] + w[..., 0]), axis=-1),
            np.sum((v[..., 0] - w[..., 0]) * (v[..., 1] + w[..., 1]), axis=-1),
        ],
        axis=-1,
    )


def best_fit_plane(points: Array) -> tuple[Array, Array, Array]:
    """Least-squares plane of a point set (SVD; any point order).

    Args:
        points: (n, 3) [m], n >= 3.

    Returns:
        ``(centroid, normal, singular_values)``: the centroid (3,) [m], a unit normal (3,) of arbitrary sign,
        and the singular values (3,) [m] of the centred points, largest first (``singular_values[1]`` near 0:
        the points are collinear).
    """
    centroid = points.mean(axis=0)
    _, sv, vt = np.linalg.svd(points - centroid)
    return centroid, vt[2], sv


class CornerTurns(NamedTuple):
    """How a closed loop turns at each corner about a normal (see :func:`corner_turns`)."""

    #: (n,) sine of the turning angle at vertex i (> 0: a left turn about the normal).
    sine: Array
    #: (n,) cosine of the turning angle at vertex i.
    cosine: Array
    #: (n,) signed distance [m] of vertex i + 1 from the line of the incoming edge i - 1 -> i (> 0: inside).
    lead: Array


def corner_turns(points: Array, normal: Array) -> CornerTurns:
    """Turn of a closed loop at every corner about ``normal``: the shared convexity measure of a face loop.

    Args:
        points: (n, 3) loop vertices in order [m], no two consecutive ones equal.
        normal: (3,) unit normal of the loop's plane.

    Returns:
        :class:`CornerTurns` with (n,) arrays; a convex loop wound counter-clockwise about ``normal`` has
        ``sine >= 0`` and ``lead >= 0`` at every corner.
    """
    e_in = points - np.roll(points, 1, axis=0)
    e_out = np.roll(points, -1, axis=0) - points
    len_in = np.linalg.norm(e_in, axis=1)
    len_out = np.linalg.norm(e_out, axis=1)
    turn = np.cross(e_in, e_out) @ normal
    cosine = np.einsum("ij,ij->i", e_in, e_out) / (len_in * len_out)
    return CornerTurns(turn / (len_in * len_out), cosine, turn / len_in)


class GeometryDefect(GeometryError):
    """A failed polygon or polytope check, with what failed as data so that a caller can word its own message.

    The message is this layer's wording (0-based indices, metres). Every index refers to the arrays that
    were checked: ``vertex``/``other``/``edge``/``loop`` into the vertex array, ``face``/``other_face`` into
    the face list.

    Attributes:
        kind: what failed (one of :data:`DEFECT_KINDS`).
        vertex: the vertex at fault (the later one of a duplicate pair), or ``None``.
        other: the vertex ``vertex`` duplicates (``"duplicate"``), or the vertex lying outside the incoming
            edge of the reflex corner ``vertex`` (``"reflex"``); else ``None``.
        face: the face at fault, or ``None``.
        other_face: the face that runs along ``edge`` in the same direction as ``face`` (``"overlap"``).
        loop: the vertex loop of ``face`` as checked (oriented outward for ``"outside_face"``), or ``None``.
        edge: ``(a, b)`` vertex indices of the edge concerned, or ``None``.
        distance: how far the vertex is off [m], or ``None``.
        count: the count at fault (faces given, loop length, number of vertices), or ``None``.
    """

    def __init__(
        self,
        message: str,
        kind: str,
        *,
        vertex: int | None = None,
        other: int | None = None,
        face: int | None = None,
        other_face: int | None = None,
        loop: tuple[int, ...] | None = None,
        edge: tuple[int, int] | None = None,
        distance: float | None = None,
        count: int | None = None,
    ) -> None:
        super().__init__(message)
        self.kind = kind
        self.vertex = vertex
        self.other = other
        self.face = face
        self.other_face = other_face
        self.loop = loop
        self.edge = edge
        self.distance = distance
        self.count = count


#: The values of :attr:`GeometryDefect.kind`.
DEFECT_KINDS = (
    "duplicate",  # vertex, other, distance
    "few_faces",  # count (a polytope needs 4)
    "short_face",  # face, count (a face needs 3 vertices)
    "bad_index",  # face, vertex (out of range), count (number of vertices)
    "repeated_vertex",  # face, loop
    "unused_vertex",  # vertex
    "off_plane",  # face, loop, vertex, distance (from the plane of the face's other vertices)
    "no_area",  # face, loop
    "reflex",  # face, loop, vertex (the corner), other (the vertex outside), edge (incoming), distance
    "outside_edge",  # face, loop, vertex, edge, distance
    "flat",  # face, loop: the centroid lies on the face plane
    "outside_face",  # face, loop (oriented), vertex, distance
    "overlap",  # face, other_face, edge
    "open",  # face, edge (on no other face)
)


def check_duplicate_vertices(vertices: Array, tol: float, name: str = "polygon") -> None:
    """Raise on the first pair of vertices (row-major over i < j) closer than ``tol``.

    Args:
        vertices: (n, 3) [m].
        tol: absolute distance [m] below which two vertices are one.
        name: how the shape is named in the message.

    Raises:
        GeometryDefect: kind ``"duplicate"``, ``vertex`` the later index j, ``other`` the earlier i.
    """
    gaps = np.linalg.norm(vertices[:, None, :] - vertices[None, :, :], axis=-1)
    close = np.argwhere(np.triu(gaps < tol, k=1))
    if close.size:
        i, j = (int(x) for x in close[0])
        raise GeometryDefect(
            f"{name}: vertex index {j} {vertices[j].tolist()} duplicates vertex index {i}",
            "duplicate",
            vertex=j,
            other=i,
            distance=float(gaps[i, j]),
        )


def validate_polygon_vertices(
    vertices: ArrayLike, planarity_tol: float = PLANARITY_TOL, name: str = "polygon"
) -> Array:
    """Check that ``vertices`` are a planar, strictly convex polygon in order; return them as an array.

    Args:
        vertices: (n, 3) vertices in order (either winding) [m].
        planarity_tol: largest allowed distance of a vertex from the best-fit plane [m].
        name: how the polygon is named in error messages.

    Returns:
        (n, 3) float array (a copy).

    Raises:
        GeometryError: fewer than 3 vertices, a non-finite entry, a duplicated vertex (its index and the
            one it duplicates; a :class:`GeometryDefect`), a vertex off the plane (index and distance), a
            vertex collinear with its neighbours, or a non-convex / wrongly ordered vertex list.
    """
    v = np.array(vertices, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 3:
        raise GeometryError(f"{name}: vertices must have shape (n, 3), got {v.shape}")
    n = v.shape[0]
    if n < 3:
        raise GeometryError(f"{name}: a polygon needs at least 3 vertices, got {n}")
    if not np.all(np.isfinite(v)):
        bad = int(np.argwhere(~np.isfinite(v))[0, 0])
        raise GeometryError(f"{name}: vertex {bad} has a non-finite coordinate: {v[bad].tolist()}")
    scale = max(float(np.max(np.linalg.norm(v - v.mean(axis=0), axis=1))), 1.0)
    check_duplicate_vertices(v, DUPLICATE_TOL * scale, name)
    # Best-fit plane by SVD (works for any order); Newell's normal only orients it along the vertex order.
    centroid, normal, sv = best_fit_plane(v)
    if sv[1] <= ZERO_NORMAL_TOL * scale:
        raise GeometryError(f"{name}: all vertices are collinear; a polygon needs area")
    if newell_normal(v) @ normal < 0.0:
        normal = -normal
    height = (v - centroid) @ normal
    worst = int(np.argmax(np.abs(height)))
    if abs(height[worst]) > planarity_tol:
        raise GeometryError(
            f"{name}: vertex index {worst} {v[worst].tolist()} is {abs(height[worst]):.3e} m from the "
            f"polygon's best-fit plane (tolerance {planarity_tol:.1e} m): the polygon is not planar"
        )
    sine, cosine, _ = corner_turns(v, normal)
    if np.any(np.abs(sine) <= COLLINEAR_TOL):
        k = int(np.argmin(np.abs(sine)))
        raise GeometryError(
            f"{name}: vertex index {k} is collinear with its neighbours {(k - 1) % n} and {(k + 1) % n}; "
            "remove it"
        )
    if np.any(sine < 0.0):
        k = int(np.argmin(sine))
        raise GeometryError(
            f"{name}: the polygon is not convex or its vertices are out of order (the turn at vertex index "
            f"{k} goes the wrong way); give the vertices in boundary order"
        )
    # All turns the same way but winding more than once (a pentagram) is not a convex polygon either.
    total_turn = float(np.sum(np.arctan2(sine, cosine)))
    if abs(total_turn - 2.0 * np.pi) > 1e-6:
        raise GeometryError(
            f"{name}: the vertices wind {total_turn / (2.0 * np.pi):.2f} times around the polygon; "
            "a convex polygon winds once (vertices out of order)"
        )
    return v


def _face_tag(name: str, k: int, loop: NDArray[np.intp]) -> str:
    return f"{name} face {k} (vertices {loop.tolist()})"


def _check_face_indices(faces: tuple[NDArray[np.intp], ...], n_vertices: int, name: str) -> None:
    if len(faces) < 4:
        raise GeometryDefect(
            f"{name}: a polytope needs at least 4 faces, got {len(faces)}", "few_faces", count=len(faces)
        )
    for k, face in enumerate(faces):
        if face.ndim != 1 or face.size < 3:
            raise GeometryDefect(
                f"{name} face {k}: a face needs at least 3 vertices, got {face.size}",
                "short_face",
                face=k,
                count=int(face.size),
            )
        bad = face[(face < 0) | (face >= n_vertices)]
        if bad.size:
            raise GeometryDefect(
                f"{name} face {k}: vertex index {int(bad[0])} is out of range for {n_vertices} vertices",
                "bad_index",
                face=k,
                vertex=int(bad[0]),
                count=n_vertices,
            )
        if np.unique(face).size != face.size:
            raise GeometryDefect(
                f"{_face_tag(name, k, face)}: a vertex repeats",
                "repeated_vertex",
                face=k,
                loop=tuple(face.tolist()),
            )
    used = np.zeros(n_vertices, dtype=bool)
    used[np.concatenate(faces)] = True
    if not used.all():
        v = int(np.flatnonzero(~used)[0])
        raise GeometryDefect(f"{name}: vertex index {v} belongs to no face", "unused_vertex", vertex=v)


def _max_off_plane(points: Array) -> float:
    centre, normal, _ = best_fit_plane(points)
    return float(np.abs((points - centre) @ normal).max())


def _check_face_planarity(
    vertices: Array, faces: tuple[NDArray[np.intp], ...], tol: float, name: str
) -> None:
    residual = np.array([_max_off_plane(vertices[f]) for f in faces])
    bad = np.flatnonzero(residual > tol)
    if not bad.size:
        return
    # A moved vertex bends every face it is on; the culprit is the vertex of the first bent face that lies on
    # the most bent faces, measured from the plane through the face's other vertices.
    counts = np.zeros(len(vertices), dtype=int)
    for k in bad:
        counts[faces[k]] += 1
    k = int(bad[0])
    face = faces[k]
    off = []
    for pos, v in enumerate(face):
        centre, normal, _ = best_fit_plane(vertices[np.delete(face, pos)])
        off.append(abs((vertices[v] - centre) @ normal))
    pos = int(np.lexsort((-np.asarray(off), -counts[face]))[0])
    raise GeometryDefect(
        f"{_face_tag(name, k, face)}: not planar: vertex index {int(face[pos])} is {off[pos]:.3e} m off the "
        f"plane of the face's other vertices (tolerance {tol:.1e} m)",
        "off_plane",
        face=k,
        loop=tuple(face.tolist()),
        vertex=int(face[pos]),
        distance=float(off[pos]),
    )


def _check_face_convexity(
    vertices: Array, faces: tuple[NDArray[np.intp], ...], tol: float, name: str
) -> list[Array]:
    """Return the unit Newell normal (3,) of each face loop's own winding, after checking it is convex."""
    normals = []
    for k, face in enumerate(faces):
        pts = vertices[face]
        loop = tuple(face.tolist())
        area_vec = newell_normal(pts)
        extent = np.linalg.norm(pts - pts.mean(axis=0), axis=1).max()
        if np.linalg.norm(area_vec) <= tol * extent:
            raise GeometryDefect(
                f"{_face_tag(name, k, face)}: not a convex loop: it encloses no area",
                "no_area",
                face=k,
                loop=loop,
            )
        n = area_vec / np.linalg.norm(area_vec)
        lead = corner_turns(pts, n).lead
        if lead.min() < -tol:
            c = int(np.argmin(lead))
            corner, nxt, prev = int(face[c]), int(face[(c + 1) % face.size]), int(face[c - 1])
            raise GeometryDefect(
                f"{_face_tag(name, k, face)}: not convex: the corner at vertex index {corner} is reflex "
                f"(vertex index {nxt} lies {-lead[c]:.3e} m outside edge {prev}-{corner})",
                "reflex",
                face=k,
                loop=loop,
                vertex=corner,
                other=nxt,
                edge=(prev, corner),
                distance=float(-lead[c]),
            )
        edges = np.roll(pts, -1, axis=0) - pts  # edge e runs from loop vertex e to e+1
        inward = np.cross(n, edges)
        inward /= np.linalg.norm(inward, axis=1, keepdims=True)
        # signed distance of every face vertex (columns) from every edge line (rows); inside is positive
        dist = np.einsum("ej,evj->ev", inward, pts[None, :, :] - pts[:, None, :])
        e, v = np.unravel_index(np.argmin(dist), dist.shape)
        if dist[e, v] < -tol:
            a, b = int(face[e]), int(face[(e + 1) % face.size])
            raise GeometryDefect(
                f"{_face_tag(name, k, face)}: not convex: vertex index {int(face[v])} lies "
                f"{-dist[e, v]:.3e} m outside its edge {a}-{b}",
                "outside_edge",
                face=k,
                loop=loop,
                vertex=int(face[v]),
                edge=(a, b),
                distance=float(-dist[e, v]),
            )
        normals.append(n)
    return normals


def _orient_outward(
    vertices: Array, faces: tuple[NDArray[np.intp], ...], normals: list[Array], tol: float, name: str
) -> tuple[tuple[NDArray[np.intp], ...], Array, Array]:
    centroid = vertices.mean(axis=0)
    out_faces, out_normals, offsets = [], [], []
    for k, (face, n) in enumerate(zip(faces, normals, strict=True)):
        face_centre = vertices[face].mean(axis=0)
        side = n @ (face_centre - centroid)
        if abs(side) <= tol:
            raise GeometryDefect(
                f"{name}: flat or not convex: the centroid lies on the plane of face {k} "
                f"(vertices {face.tolist()})",
                "flat",
                face=k,
                loop=tuple(face.tolist()),
            )
        if side < 0:  # loop runs clockwise seen from outside
            face, n = face[::-1].copy(), -n
        out_faces.append(face)
        out_normals.append(n)
        offsets.append(n @ face_centre)
    normals_arr = np.array(out_normals)
    offsets_arr = np.array(offsets)
    excess = vertices @ normals_arr.T - offsets_arr  # (n_vertices, n_faces), > 0 is outside
    v, k = (int(i) for i in np.unravel_index(np.argmax(excess), excess.shape))
    if excess[v, k] > tol:
        raise GeometryDefect(
            f"{name}: not convex: vertex index {v} lies {excess[v, k]:.3e} m outside the plane of face {k} "
            f"(vertices {out_faces[k].tolist()})",
            "outside_face",
            face=k,
            loop=tuple(out_faces[k].tolist()),
            vertex=v,
            distance=float(excess[v, k]),
        )
    # Closed surface: every directed edge once, and its reverse once (consistent outward winding).
    directed: dict[tuple[int, int], int] = {}
    for k, face in enumerate(out_faces):
        for a, b in zip(face.tolist(), np.roll(face, -1).tolist(), strict=True):
            if (a, b) in directed:
                raise GeometryDefect(
                    f"{name}: faces {directed[(a, b)]} and {k} both run along edge {a}-{b} in the same "
                    "direction: the faces overlap",
                    "overlap",
                    face=k,
                    other_face=directed[(a, b)],
                    edge=(a, b),
                )
            directed[(a, b)] = k
    for (a, b), k in directed.items():
        if (b, a) not in directed:
            raise GeometryDefect(
                f"{name}: the faces do not close: edge {a}-{b} of face {k} is on no other face",
                "open",
                face=k,
                edge=(a, b),
            )
    return tuple(out_faces), normals_arr, offsets_arr


def validate_convex_polytope(
    vertices: ArrayLike,
    faces: Sequence[ArrayLike],
    *,
    duplicate_tol: float,
    planarity_tol: float,
    convexity_tol: float,
    name: str = "polytope",
) -> tuple[tuple[NDArray[np.intp], ...], Array, Array]:
    """Check a closed convex polytope given as face loops and orient its faces outward.

    Checks, in this order: distinct vertices; face lists (at least 4 faces of at least 3 distinct, in-range
    vertices, every vertex on a face); planar faces (largest distance from the best-fit plane); convex face
    loops (enclosing area, no reflex corner, no vertex outside an edge line); each loop's Newell normal
    oriented away from the centroid; every vertex inside every face plane; a closed surface (every directed
    edge once and its reverse once).

    Args:
        vertices: (n, 3) finite [m].
        faces: one 0-based vertex index loop per face, either winding.
        duplicate_tol: two vertices closer than this [m] are one.
        planarity_tol: largest distance [m] of a face vertex from the face's best-fit plane.
        convexity_tol: largest distance [m] a vertex may lie outside a face edge (in the face plane) or
            outside a face plane, and the least distance of the centroid from a face plane.
        name: how the polytope is named in messages.

    Returns:
        ``(faces, normals, offsets)``: the loops counter-clockwise seen from outside, the outward unit normals
        (n_faces, 3) and offsets (n_faces,) [m], with ``normals @ x <= offsets`` inside.

    Raises:
        GeometryError: vertices not of shape (n, 3) or not finite.
        GeometryDefect: the first failed check, its data in the attributes (indices 0-based).
    """
    v = np.asarray(vertices, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 3 or not np.all(np.isfinite(v)):
        raise GeometryError(f"{name}: vertices must be finite with shape (n, 3), got shape {v.shape}")
    loops = tuple(np.array(f, dtype=np.intp) for f in faces)
    check_duplicate_vertices(v, duplicate_tol, name)
    _check_face_indices(loops, v.shape[0], name)
    _check_face_planarity(v, loops, planarity_tol, name)
    normals = _check_face_convexity(v, loops, convexity_tol, name)
    return _orient_outward(v, loops, normals, convexity_tol, name)


@dataclass(frozen=True)
class Circle:
    """A circular EDGE (a curve, not a filled disc): the paper's circular slice rho.

    Attributes:
        center: (3,) centre [m].
        normal: (3,) unit normal of the circle's plane (a nonzero input is normalised).
        radius: radius [m], > 0.
    """

    center: Array
    normal: Array
    radius: float

    def __init__(self, center: ArrayLike, normal: ArrayLike, radius: float) -> None:
        object.__setattr__(self, "center", _as_vec3(center, "circle center"))
        object.__setattr__(self, "normal", _unit_normal(normal, "circle normal"))
        object.__setattr__(self, "radius", _check_radius(radius, "circle radius"))


@dataclass(frozen=True)
class Disc:
    """A filled circle (a cylinder's end cap): the paper's circular plane.

    Attributes:
        center: (3,) centre [m].
        normal: (3,) unit normal (a nonzero input is normalised).
        radius: radius [m], > 0.
    """

    center: Array
    normal: Array
    radius: float

    def __init__(self, center: ArrayLike, normal: ArrayLike, radius: float) -> None:
        object.__setattr__(self, "center", _as_vec3(center, "disc center"))
        object.__setattr__(self, "normal", _unit_normal(normal, "disc normal"))
        object.__setattr__(self, "radius", _check_radius(radius, "disc radius"))

    @property
    def rim(self) -> Circle:
        """The disc's boundary circle."""
        return Circle(self.center, self.normal, self.radius)


@dataclass(frozen=True)
class Polygon:
    """A planar, strictly convex, filled polygon: the paper's convex polygonal plane zeta.

    Attributes:
        vertices: (n, 3) vertices in boundary order [m], n >= 3.
        normal: (3,) unit normal, right-hand rule to the vertex order.
    """

    vertices: Array
    normal: Array = field(init=False)

    def __init__(
        self, vertices: ArrayLike, planarity_tol: float = PLANARITY_TOL, name: str = "polygon"
    ) -> None:
        v = validate_polygon_vertices(vertices, planarity_tol=planarity_tol, name=name)
        v.setflags(write=False)
        nrm = newell_normal(v)
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "normal", nrm / np.linalg.norm(nrm))

    @property
    def n_vertices(self) -> int:
        return int(self.vertices.shape[0])


@dataclass(frozen=True)
class CircleBatch:
    """N circles (edges) or discs as structure-of-arrays.

    Attributes:
        centers: (N, 3) [m].
        normals: (N, 3) unit normals.
        radii: (N,) [m].
    """

    centers: Array
    normals: Array
    radii: Array

    @staticmethod
    def from_arrays(
        centers: ArrayLike, normals: ArrayLike, radii: ArrayLike, validate: bool = True
    ) -> CircleBatch:
        """Build a batch; with ``validate`` check shapes, positive radii and nonzero normals (normalised)."""
        c = np.asarray(centers, dtype=np.float64)
        n = np.asarray(normals, dtype=np.float64)
        r = np.asarray(radii, dtype=np.float64)
        if validate:
            if c.ndim != 2 or c.shape[1] != 3 or n.shape != c.shape or r.shape != (c.shape[0],):
                raise GeometryError(
                    f"circle batch: centers (N,3), normals (N,3), radii (N,) expected, got {c.shape}, "
                    f"{n.shape}, {r.shape}"
                )
            bad = np.flatnonzero(~(np.isfinite(r) & (r > 0.0)))
            if bad.size:
                raise GeometryError(
                    f"circle batch: radius index {bad[0]} is {r[bad[0]]!r}; radii must be positive"
                )
            norms = np.linalg.norm(n, axis=1)
            bad = np.flatnonzero(~(norms >= ZERO_NORMAL_TOL))
            if bad.size:
                raise GeometryError(f"circle batch: normal index {bad[0]} is the zero vector")
            if not np.all(np.isfinite(c)):
                raise GeometryError("circle batch: a center has a non-finite coordinate")
            n = n / norms[:, None]
        return CircleBatch(c, n, r)

    @staticmethod
    def from_circles(circles: list[Circle] | list[Disc]) -> CircleBatch:
        """Stack validated :class:`Circle` or :class:`Disc` objects."""
        if not circles:
            return CircleBatch(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0))
        return CircleBatch(
            np.array([c.center for c in circles]),
            np.array([c.normal for c in circles]),
            np.array([c.radius for c in circles], dtype=np.float64),
        )

    def __len__(self) -> int:
        return int(self.radii.shape[0])

    def __getitem__(self, index) -> CircleBatch:
        return CircleBatch(self.centers[index], self.normals[index], self.radii[index])

    def transformed(self, rotation: ArrayLike, translation: ArrayLike) -> CircleBatch:
        """Rigidly moved copy: ``x -> R x + p``, rotation (3, 3), translation (3,) [m]."""
        R = np.asarray(rotation, dtype=np.float64)
        p = np.asarray(translation, dtype=np.float64)
        return CircleBatch(self.centers @ R.T + p, self.normals @ R.T, self.radii)


@dataclass(frozen=True)
class PolygonBatch:
    """M convex polygons, padded to K vertices by repeating each polygon's last vertex (see module doc).

    Attributes:
        vertices: (M, K, 3) [m].
        counts: (M,) number of real vertices of each polygon (3 <= counts <= K).
    """

    vertices: Array
    counts: NDArray[np.intp]

    @staticmethod
    def from_polygons(polygons: list[Polygon], n_max: int | None = None) -> PolygonBatch:
        """Stack validated polygons, padding to ``n_max`` (default: the largest count)."""
        counts = np.array([p.n_vertices for p in polygons], dtype=np.intp)
        k = int(counts.max()) if n_max is None else int(n_max)
        if counts.size and k < counts.max():
            raise GeometryError(
                f"polygon batch: n_max={k} is smaller than the largest vertex count {counts.max()}"
            )
        out = np.empty((len(polygons), k, 3))
        for m, p in enumerate(polygons):
            out[m, : p.n_vertices] = p.vertices
            out[m, p.n_vertices :] = p.vertices[-1]
        return PolygonBatch(out, counts)

    @staticmethod
    def from_arrays(
        vertices: ArrayLike,
        counts: ArrayLike | None = None,
        validate: bool = True,
        planarity_tol: float = PLANARITY_TOL,
    ) -> PolygonBatch:
        """Build from (M, K, 3) vertices; ``counts`` default all K. With ``validate`` each polygon is checked
        (and its padding must repeat its last vertex)."""
        v = np.asarray(vertices, dtype=np.float64)
        if v.ndim != 3 or v.shape[2] != 3:
            raise GeometryError(f"polygon batch: vertices must have shape (M, K, 3), got {v.shape}")
        c = (
            np.full(v.shape[0], v.shape[1], dtype=np.intp)
            if counts is None
            else np.asarray(counts, dtype=np.intp)
        )
        if c.shape != (v.shape[0],):
            raise GeometryError(f"polygon batch: counts must have shape ({v.shape[0]},), got {c.shape}")
        if validate:
            for m in range(v.shape[0]):
                k = int(c[m])
                if not 3 <= k <= v.shape[1]:
                    raise GeometryError(
                        f"polygon batch: polygon {m} has count {k}, outside [3, {v.shape[1]}]"
                    )
                validate_polygon_vertices(v[m, :k], planarity_tol=planarity_tol, name=f"polygon {m}")
                if not np.array_equal(v[m, k:], np.broadcast_to(v[m, k - 1], v[m, k:].shape)):
                    raise GeometryError(
                        f"polygon batch: polygon {m}'s padding rows must repeat its last vertex"
                    )
        return PolygonBatch(v, c)

    def __len__(self) -> int:
        return int(self.counts.shape[0])

    def __getitem__(self, index) -> PolygonBatch:
        return PolygonBatch(self.vertices[index], self.counts[index])

    def polygon(self, m: int) -> Polygon:
        """Polygon ``m`` as a validated :class:`Polygon`."""
        return Polygon(self.vertices[m, : self.counts[m]])

    def normals(self) -> Array:
        """(M, 3) unit normals (Newell; padding rows contribute nothing)."""
        n = newell_normal(self.vertices)
        return n / np.linalg.norm(n, axis=-1, keepdims=True)

    def transformed(self, rotation: ArrayLike, translation: ArrayLike) -> PolygonBatch:
        """Rigidly moved copy: ``x -> R x + p``, rotation (3, 3), translation (3,) [m]."""
        R = np.asarray(rotation, dtype=np.float64)
        p = np.asarray(translation, dtype=np.float64)
        return PolygonBatch(self.vertices @ R.T + p, self.counts)

    @staticmethod
    def concatenate(batches: list[PolygonBatch]) -> PolygonBatch:
        """Join batches, re-padding to the largest K."""
        k = max(b.vertices.shape[1] for b in batches)
        parts = []
        for b in batches:
            pad = k - b.vertices.shape[1]
            v = b.vertices
            if pad:
                v = np.concatenate([v, np.repeat(v[:, -1:, :], pad, axis=1)], axis=1)
            parts.append(v)
        return PolygonBatch(np.concatenate(parts), np.concatenate([b.counts for b in batches]))
