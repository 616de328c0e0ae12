"""Obstacle shapes of a case: convex polytopes (Table A1's "polygonal obstacles") and cylinders.

All values are SI (m). A :class:`BoxObstacle` is validated on construction: distinct vertices, planar and
convex faces, a closed convex polytope. Its face loops are reordered to run counter-clockwise seen from
outside (the right-hand rule gives the outward normal), and the half-space form ``normals @ x <= offsets``
is precomputed.

Tolerances (absolute, in m; the module constants):

- ``PLANARITY_TOL`` = 0.02 mm. Table A1 rounds coordinates to 0.01 mm, so a face of a tilted box can be off
  its best-fit plane by about sqrt(3) x 0.005 mm ~ 0.009 mm from rounding alone; 0.02 mm accepts that with
  margin. Measured on the tilted case-2 boxes O9 and O10 (corrected): largest deviation 6.5e-14 mm (they
  are extrusions along x, so the rounding cancels); on 20000 randomly rotated boxes rounded to 0.01 mm:
  0.0043 mm. 0.02 mm is far below epsilon (5 mm).
- ``CONVEXITY_TOL`` = 0.02 mm, for the same reason: how far a vertex may lie outside an edge or a face plane.
- ``DUPLICATE_TOL`` = 0.001 mm: two vertices closer than this are one vertex (Table A1's obstacle 10 prints
  vertex 7 identical to vertex 8; READING.md section 4).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from taccs.errors import GeometryError

#: Largest distance [m] of a face vertex from the face's best-fit plane.
PLANARITY_TOL = 2e-5
#: Largest distance [m] a vertex may lie outside a face edge (in the face plane) or outside a face plane.
CONVEXITY_TOL = 2e-5
#: Two vertices closer than this [m] are duplicates.
DUPLICATE_TOL = 1e-6

#: Faces of an 8-vertex box in Table A1's vertex order (0-based): bottom loop 1-2-3-4, top loop 5-6-7-8,
#: sides 1-2-6-5, 2-3-7-6, 3-4-8-7, 4-1-5-8. Orientation is fixed on validation.
TABLE_A1_BOX_FACES: tuple[tuple[int, ...], ...] = (
    (0, 1, 2, 3),
    (4, 5, 6, 7),
    (0, 1, 5, 4),
    (1, 2, 6, 5),
    (2, 3, 7, 6),
    (3, 0, 4, 7),
)

_MM = 1e3  # millimetres per metre, for messages only


class PolytopeDefect(Exception):
    """Internal: what is wrong with a polytope, and which field (``vertices[i]``, ``faces[k]``) is at fault.

    Converted to :class:`~taccs.errors.GeometryError` by :class:`BoxObstacle` and to
    :class:`~taccs.errors.CaseFileError` by the case loader.
    """

    def __init__(self, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.field = field


def _fmt_mm(p: np.ndarray) -> str:
    return "(" + ", ".join(f"{c * _MM:.6g}" for c in p) + ") mm"


def _loop_str(face: np.ndarray) -> str:
    return "-".join(str(i + 1) for i in face)


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=a.dtype, copy=True)
    a.setflags(write=False)
    return a


def _newell_normal(points: np.ndarray) -> np.ndarray:
    """Area vector of a closed loop, shape (3,): twice the loop's area, along the winding's normal."""
    nxt = np.roll(points, -1, axis=0)
    return np.cross(points, nxt).sum(axis=0)


def _plane_distances(points: np.ndarray) -> np.ndarray:
    """Signed distances, shape (n,), of ``points`` (n, 3) from their least-squares plane."""
    centred = points - points.mean(axis=0)
    normal = np.linalg.svd(centred)[2][-1]
    return centred @ normal


def _check_duplicates(vertices: np.ndarray) -> None:
    dist = np.linalg.norm(vertices[:, None, :] - vertices[None, :, :], axis=-1)
    i, j = np.nonzero(np.triu(dist < DUPLICATE_TOL, k=1))
    if i.size:
        a, b = int(i[0]), int(j[0])
        raise PolytopeDefect(
            f"vertices {a + 1} and {b + 1} coincide (vertex {b + 1} duplicates vertex {a + 1}), both at "
            f"{_fmt_mm(vertices[b])} (1-based vertex numbers as in Table A1)",
            field=f"vertices[{a}]",
        )


def _check_faces_indices(faces: tuple[np.ndarray, ...], n_vertices: int) -> None:
    if len(faces) < 4:
        raise PolytopeDefect(f"a polytope needs at least 4 faces, got {len(faces)}", field="faces")
    for k, face in enumerate(faces):
        if face.ndim != 1 or face.size < 3:
            raise PolytopeDefect(
                f"face {k + 1} needs at least 3 vertices, got {face.size}", field=f"faces[{k}]"
            )
        bad = face[(face < 0) | (face >= n_vertices)]
        if bad.size:
            raise PolytopeDefect(
                f"face {k + 1} names vertex {int(bad[0]) + 1}, but there are {n_vertices} vertices",
                field=f"faces[{k}]",
            )
        if np.unique(face).size != face.size:
            raise PolytopeDefect(f"face {k + 1} ({_loop_str(face)}) repeats a vertex", field=f"faces[{k}]")
    used = np.zeros(n_vertices, dtype=bool)
    used[np.concatenate(faces)] = True
    if not used.all():
        v = int(np.flatnonzero(~used)[0])
        raise PolytopeDefect(f"vertex {v + 1} belongs to no face", field=f"vertices[{v}]")


def _check_planarity(vertices: np.ndarray, faces: tuple[np.ndarray, ...]) -> None:
    residual = np.array([np.abs(_plane_distances(vertices[f])).max() for f in faces])
    bad = np.flatnonzero(residual > PLANARITY_TOL)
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
        others = vertices[np.delete(face, pos)]
        centred = others - others.mean(axis=0)
        normal = np.linalg.svd(centred)[2][-1]
        off.append(abs((vertices[v] - others.mean(axis=0)) @ normal))
    order = np.lexsort((-np.asarray(off), -counts[face]))
    pos = int(order[0])
    raise PolytopeDefect(
        f"face {k + 1} ({_loop_str(face)}) is not planar: vertex {int(face[pos]) + 1} is "
        f"{off[pos] * _MM:.4g} mm off the plane of the face's other vertices "
        f"(tolerance {PLANARITY_TOL * _MM:g} mm)",
        field=f"faces[{k}]",
    )


def _check_face_convexity(vertices: np.ndarray, faces: tuple[np.ndarray, ...]) -> list[np.ndarray]:
    """Return the unit normal (3,) of each face loop's own winding, after checking each loop is convex."""
    normals = []
    for k, face in enumerate(faces):
        pts = vertices[face]
        area_vec = _newell_normal(pts)
        extent = np.linalg.norm(pts - pts.mean(axis=0), axis=1).max()
        if np.linalg.norm(area_vec) <= CONVEXITY_TOL * extent:
            raise PolytopeDefect(
                f"face {k + 1} ({_loop_str(face)}) is not a convex loop: it encloses no area "
                f"(its vertices are collinear or the loop crosses itself)",
                field=f"faces[{k}]",
            )
        n = area_vec / np.linalg.norm(area_vec)
        edges = np.roll(pts, -1, axis=0) - pts  # edge e runs from vertex e to e+1
        inward = np.cross(n, edges)
        inward /= np.linalg.norm(inward, axis=1, keepdims=True)
        # a reflex corner: the next vertex lies on the outer side of the incoming edge
        turn = np.einsum("ej,ej->e", np.roll(inward, 1, axis=0), edges)
        if turn.min() < -CONVEXITY_TOL:
            c = int(np.argmin(turn))
            raise PolytopeDefect(
                f"face {k + 1} ({_loop_str(face)}) is not convex: its corner at vertex {int(face[c]) + 1} is "
                f"reflex (vertex {int(face[(c + 1) % face.size]) + 1} lies {-turn[c] * _MM:.4g} mm outside "
                f"edge {int(face[c - 1]) + 1}-{int(face[c]) + 1})",
                field=f"faces[{k}]",
            )
        # signed distance of every face vertex (columns) from every edge line (rows); inside is positive
        dist = np.einsum("ej,evj->ev", inward, pts[None, :, :] - pts[:, None, :])
        e, v = np.unravel_index(np.argmin(dist), dist.shape)
        if dist[e, v] < -CONVEXITY_TOL:
            a, b = face[e], face[(e + 1) % face.size]
            raise PolytopeDefect(
                f"face {k + 1} ({_loop_str(face)}) is not convex: vertex {int(face[v]) + 1} lies "
                f"{-dist[e, v] * _MM:.4g} mm outside its edge {a + 1}-{b + 1}",
                field=f"faces[{k}]",
            )
        normals.append(n)
    return normals


def _orient_and_check_polytope(
    vertices: np.ndarray, faces: tuple[np.ndarray, ...], normals: list[np.ndarray]
) -> tuple[tuple[np.ndarray, ...], np.ndarray, np.ndarray]:
    centroid = vertices.mean(axis=0)
    out_faces, out_normals, offsets = [], [], []
    for k, (face, n) in enumerate(zip(faces, normals, strict=True)):
        face_centre = vertices[face].mean(axis=0)
        side = n @ (face_centre - centroid)
        if abs(side) <= CONVEXITY_TOL:
            raise PolytopeDefect(
                f"the polytope is flat or not convex: its centroid lies on the plane of face {k + 1} "
                f"({_loop_str(face)})",
                field=f"faces[{k}]",
            )
        if side < 0:  # loop runs clockwise seen from outside
            face, n = face[::-1].copy(), -n
        out_faces.append(face)
        out_normals.append(n)
        offsets.append(n @ face_centre)
    normals_arr = np.array(out_normals)
    offsets_arr = np.array(offsets)
    excess = vertices @ normals_arr.T - offsets_arr  # (n_vertices, n_faces), > 0 is outside
    v, k = np.unravel_index(np.argmax(excess), excess.shape)
    if excess[v, k] > CONVEXITY_TOL:
        raise PolytopeDefect(
            f"the polytope is not convex: vertex {v + 1} lies {excess[v, k] * _MM:.4g} mm outside the plane "
            f"of face {k + 1} ({_loop_str(out_faces[k])})",
            field=f"faces[{k}]",
        )
    # Closed surface: every directed edge once, and its reverse once (consistent outward winding).
    directed: dict[tuple[int, int], int] = {}
    for k, face in enumerate(out_faces):
        for a, b in zip(face, np.roll(face, -1), strict=True):
            key = (int(a), int(b))
            if key in directed:
                raise PolytopeDefect(
                    f"faces {directed[key] + 1} and {k + 1} both run along edge {a + 1}-{b + 1} in the same "
                    f"direction: the faces overlap",
                    field=f"faces[{k}]",
                )
            directed[key] = k
    for (a, b), k in directed.items():
        if (b, a) not in directed:
            raise PolytopeDefect(
                f"the faces do not close: edge {a + 1}-{b + 1} of face {k + 1} is on no other face",
                field=f"faces[{k}]",
            )
    return tuple(out_faces), normals_arr, offsets_arr


def validate_polytope(
    vertices: np.ndarray, faces: tuple[np.ndarray, ...] | None = None
) -> tuple[tuple[np.ndarray, ...], np.ndarray, np.ndarray]:
    """Check a convex polytope and orient its faces outward.

    Args:
        vertices: shape (n, 3) [m].
        faces: 0-based vertex index loops, one per face; ``None`` for an 8-vertex box in Table A1's order
            (:data:`TABLE_A1_BOX_FACES`).

    Returns:
        ``(faces, normals, offsets)``: the face loops counter-clockwise seen from outside, the outward unit
        normals (n_faces, 3) and offsets (n_faces,) [m] with ``normals @ x <= offsets`` inside.

    Raises:
        PolytopeDefect: naming the vertex or face at fault (1-based numbers in the message).
    """
    vertices = np.asarray(vertices, dtype=float)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or vertices.shape[0] < 4:
        raise PolytopeDefect(f"vertices must have shape (n >= 4, 3), got {vertices.shape}", field="vertices")
    if not np.isfinite(vertices).all():
        raise PolytopeDefect("vertices must be finite", field="vertices")
    if faces is None:
        if vertices.shape[0] != 8:
            raise PolytopeDefect(
                f"without an explicit faces list a box needs exactly 8 vertices (Table A1's order), "
                f"got {vertices.shape[0]}",
                field="vertices",
            )
        faces = TABLE_A1_BOX_FACES
    faces = tuple(np.asarray(f, dtype=np.int64) for f in faces)
    _check_duplicates(vertices)
    _check_faces_indices(faces, vertices.shape[0])
    _check_planarity(vertices, faces)
    normals = _check_face_convexity(vertices, faces)
    return _orient_and_check_polytope(vertices, faces, normals)


@dataclass(frozen=True, eq=False)
class BoxObstacle:
    """A convex polytope obstacle (Table A1's "polygonal obstacle"), validated on construction.

    Attributes:
        name: for example ``"O5"``.
        vertices: shape (n, 3) [m], frame 1.
        faces: one 0-based index array per face, each a convex loop counter-clockwise seen from outside.
            Pass ``None`` for an 8-vertex box in Table A1's order (bottom loop 1-4, top loop 5-8).
        normals: outward unit normals, shape (n_faces, 3) (computed).
        offsets: plane offsets, shape (n_faces,) [m]; a point x is inside when ``normals @ x <= offsets``
            (computed).

    Raises:
        GeometryError: duplicated vertex, non-planar or non-convex face, non-convex or open polytope.
    """

    name: str
    vertices: np.ndarray
    faces: tuple[np.ndarray, ...] | None = None
    normals: np.ndarray = field(init=False, repr=False)
    offsets: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        try:
            faces, normals, offsets = validate_polytope(self.vertices, self.faces)
        except PolytopeDefect as exc:
            where = f", field {exc.field}" if exc.field else ""
            raise GeometryError(f"obstacle {self.name}{where}: {exc.message}") from None
        object.__setattr__(self, "vertices", _readonly(np.asarray(self.vertices, dtype=float)))
        object.__setattr__(self, "faces", tuple(_readonly(f) for f in faces))
        object.__setattr__(self, "normals", _readonly(normals))
        object.__setattr__(self, "offsets", _readonly(offsets))

    @property
    def n_faces(self) -> int:
        """Number of faces."""
        return len(self.faces)

    def contains(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Whether points lie inside the polytope grown by ``margin`` [m] along every face normal.

        Args:
            points: shape (N, 3) or (3,) [m].
            margin: [m].

        Returns:
            bool array of shape (N,) (or a scalar bool for one point).
        """
        points = np.asarray(points, dtype=float)
        return np.all(points @ self.normals.T <= self.offsets + margin, axis=-1)


@dataclass(frozen=True, eq=False)
class CylinderObstacle:
    """A solid circular cylinder between the centres ``p1`` and ``p2`` of its end discs.

    Attributes:
        name: for example ``"O3"`` or ``"capsule"``.
        p1, p2: shape (3,) [m], frame 1.
        radius: [m], > 0.
        n_edges: the number of prism edges the paper lists for it (Table A1's N_e = 12), for reference only;
            the envelope's edge count follows from epsilon (Section 3). ``None`` if not given.

    Raises:
        GeometryError: non-positive radius, zero-length axis, malformed end points.
    """

    name: str
    p1: np.ndarray
    p2: np.ndarray
    radius: float
    n_edges: int | None = None

    def __post_init__(self) -> None:
        p1 = np.asarray(self.p1, dtype=float)
        p2 = np.asarray(self.p2, dtype=float)
        for label, p in (("p1", p1), ("p2", p2)):
            if p.shape != (3,) or not np.isfinite(p).all():
                raise GeometryError(
                    f"obstacle {self.name}, field {label}: must be 3 finite numbers, got {p!r}"
                )
        if not (np.isfinite(self.radius) and self.radius > 0):
            raise GeometryError(f"obstacle {self.name}, field radius: must be > 0, got {self.radius!r} m")
        if np.linalg.norm(p2 - p1) < DUPLICATE_TOL:
            raise GeometryError(f"obstacle {self.name}, field p2: coincides with p1 (zero-length axis)")
        if self.n_edges is not None and (
            isinstance(self.n_edges, bool) or int(self.n_edges) != self.n_edges or self.n_edges < 3
        ):
            raise GeometryError(
                f"obstacle {self.name}, field n_edges: must be an integer >= 3, got {self.n_edges!r}"
            )
        object.__setattr__(self, "p1", _readonly(p1))
        object.__setattr__(self, "p2", _readonly(p2))
        object.__setattr__(self, "radius", float(self.radius))

    @property
    def length(self) -> float:
        """Axis length |p2 - p1| [m]."""
        return float(np.linalg.norm(self.p2 - self.p1))

    @property
    def axis(self) -> np.ndarray:
        """Unit axis direction from p1 to p2, shape (3,)."""
        return (self.p2 - self.p1) / self.length


Obstacle = BoxObstacle | CylinderObstacle
