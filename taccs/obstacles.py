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
  vertex 7 identical to vertex 8; docs/decisions.md, Obstacle 10's vertex).

The checks themselves (and the box face table) are the geometry layer's
(:func:`taccs.geometry.primitives.validate_convex_polytope`, :data:`taccs.geometry.envelope.BOX_FACES`);
this module passes them these tolerances and words their defects for a case file.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from taccs.errors import GeometryError
from taccs.geometry.envelope import BOX_FACES
from taccs.geometry.primitives import GeometryDefect, validate_convex_polytope

#: Largest distance [m] of a face vertex from the face's best-fit plane.
PLANARITY_TOL = 2e-5
#: Largest distance [m] a vertex may lie outside a face edge (in the face plane) or outside a face plane.
CONVEXITY_TOL = 2e-5
#: Two vertices closer than this [m] are duplicates.
DUPLICATE_TOL = 1e-6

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


def _loop_str(loop: tuple[int, ...] | None) -> str:
    return "-".join(str(i + 1) for i in loop or ())


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=a.dtype, copy=True)
    a.setflags(write=False)
    return a


def _case_wording(d: GeometryDefect, vertices: np.ndarray) -> PolytopeDefect:
    """The case-file wording of a geometry defect: 1-based vertex and face numbers as in Table A1, mm."""
    k = None if d.face is None else d.face + 1
    face = f"face {k} ({_loop_str(d.loop)})"
    mm = None if d.distance is None else f"{d.distance * _MM:.4g} mm"
    a, b = (None, None) if d.edge is None else (d.edge[0] + 1, d.edge[1] + 1)
    v = None if d.vertex is None else d.vertex + 1
    field = f"faces[{d.face}]" if d.face is not None else None
    match d.kind:
        case "duplicate":
            o = d.other + 1
            message = (
                f"vertices {o} and {v} coincide (vertex {v} duplicates vertex {o}), both at "
                f"{_fmt_mm(vertices[d.vertex])} (1-based vertex numbers as in Table A1)"
            )
            field = f"vertices[{d.other}]"
        case "few_faces":
            message, field = f"a polytope needs at least 4 faces, got {d.count}", "faces"
        case "short_face":
            message = f"face {k} needs at least 3 vertices, got {d.count}"
        case "bad_index":
            message = f"face {k} names vertex {v}, but there are {d.count} vertices"
        case "repeated_vertex":
            message = f"{face} repeats a vertex"
        case "unused_vertex":
            message, field = f"vertex {v} belongs to no face", f"vertices[{d.vertex}]"
        case "off_plane":
            message = (
                f"{face} is not planar: vertex {v} is {mm} off the plane of the face's other vertices "
                f"(tolerance {PLANARITY_TOL * _MM:g} mm)"
            )
        case "no_area":
            message = (
                f"{face} is not a convex loop: it encloses no area "
                "(its vertices are collinear or the loop crosses itself)"
            )
        case "reflex":
            message = (
                f"{face} is not convex: its corner at vertex {v} is reflex "
                f"(vertex {d.other + 1} lies {mm} outside edge {a}-{b})"
            )
        case "outside_edge":
            message = f"{face} is not convex: vertex {v} lies {mm} outside its edge {a}-{b}"
        case "flat":
            message = f"the polytope is flat or not convex: its centroid lies on the plane of {face}"
        case "outside_face":
            message = f"the polytope is not convex: vertex {v} lies {mm} outside the plane of {face}"
        case "overlap":
            message = (
                f"faces {d.other_face + 1} and {k} both run along edge {a}-{b} in the same direction: "
                "the faces overlap"
            )
        case "open":
            message = f"the faces do not close: edge {a}-{b} of face {k} is on no other face"
        case _:  # a check added to geometry without a case-file wording yet
            message = str(d)
    return PolytopeDefect(message, field=field)


def validate_polytope(
    vertices: np.ndarray, faces: tuple[np.ndarray, ...] | None = None
) -> tuple[tuple[np.ndarray, ...], np.ndarray, np.ndarray]:
    """Check a convex polytope and orient its faces outward, with the case-file tolerances.

    The checks are :func:`taccs.geometry.primitives.validate_convex_polytope`'s; this adds the input shape
    checks and words the defect for a case file.

    Args:
        vertices: shape (n, 3) [m].
        faces: 0-based vertex index loops, one per face; ``None`` for an 8-vertex box in Table A1's order
            (:data:`taccs.geometry.envelope.BOX_FACES`).

    Returns:
        ``(faces, normals, offsets)``: the face loops counter-clockwise seen from outside, the outward unit
        normals (n_faces, 3) and offsets (n_faces,) [m] with ``normals @ x <= offsets`` inside.

    Raises:
        PolytopeDefect: naming the vertex or face at fault (1-based numbers in the message, mm).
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
        faces = tuple(BOX_FACES)
    try:
        return validate_convex_polytope(
            vertices,
            faces,
            duplicate_tol=DUPLICATE_TOL,
            planarity_tol=PLANARITY_TOL,
            convexity_tol=CONVEXITY_TOL,
        )
    except GeometryDefect as defect:
        raise _case_wording(defect, vertices) from None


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

    @classmethod
    def axis_aligned(cls, name: str, lower: ArrayLike, upper: ArrayLike) -> BoxObstacle:
        """A box with faces parallel to frame 1's planes, from its lowest and highest corners (3,) [m].

        The vertices follow Table A1's order (bottom loop 1-4, top loop 5-8), so the default faces apply.
        """
        (x0, y0, z0), (x1, y1, z1) = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
        loop = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
        return cls(name, np.array([(x, y, z0) for x, y in loop] + [(x, y, z1) for x, y in loop]))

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


def _closed_flip_patterns() -> frozenset[int]:
    """Bit patterns of face flips (bit k: face k of BOX_FACES reversed) that leave the box surface closed."""
    ok = set()
    for bits in range(1 << len(BOX_FACES)):
        directed = set()
        closed = True
        for k, face in enumerate(BOX_FACES):
            loop = face[::-1] if bits >> k & 1 else face
            for a, b in zip(loop.tolist(), np.roll(loop, -1).tolist(), strict=True):
                if (a, b) in directed:
                    closed = False
                directed.add((a, b))
        if closed and all((b, a) in directed for a, b in directed):
            ok.add(bits)
    return frozenset(ok)


_CLOSED_FLIPS = _closed_flip_patterns()
_FLIPPED_FACES = tuple(np.ascontiguousarray(f[::-1]) for f in BOX_FACES)


def validate_boxes_fast(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Batched :func:`validate_polytope` for 8-vertex boxes in Table A1's order (the common case).

    It computes what the per-box validator computes (Newell normals, orientation from the centroid, the
    same tolerances), vectorised over the boxes, and accepts a box only when every check passes with
    margin; a box it does not accept must go through :func:`validate_polytope`, which words the defect.
    10,000 boxes take about 20 ms instead of 12 s.

    Args:
        vertices: shape (N, 8, 3) [m], finite.

    Returns:
        ``(ok, flips, normals, offsets)``: ``ok`` (N,) bool; for accepted boxes, ``flips`` (N, 6) bool (face k
        of BOX_FACES runs reversed), the outward unit normals (N, 6, 3) and the offsets (N, 6) [m].
    """
    v = np.asarray(vertices, dtype=float)
    n_box = v.shape[0]
    pts = v[:, BOX_FACES]  # (N, 6, 4, 3)
    gaps = np.linalg.norm(v[:, :, None, :] - v[:, None, :, :], axis=-1)
    gaps[:, np.arange(8), np.arange(8)] = np.inf
    ok = gaps.min(axis=(1, 2)) > 2.0 * DUPLICATE_TOL
    # Newell normals of each face's own winding (as taccs.geometry.primitives.newell_normal)
    w = np.roll(pts, -1, axis=-2)
    area = np.stack(
        [
            np.sum((pts[..., 1] - w[..., 1]) * (pts[..., 2] + w[..., 2]), axis=-1),
            np.sum((pts[..., 2] - w[..., 2]) * (pts[..., 0] + w[..., 0]), axis=-1),
            np.sum((pts[..., 0] - w[..., 0]) * (pts[..., 1] + w[..., 1]), axis=-1),
        ],
        axis=-1,
    )  # (N, 6, 3)
    centre = pts.mean(axis=-2)  # (N, 6, 3)
    extent = np.linalg.norm(pts - centre[..., None, :], axis=-1).max(axis=-1)
    area_norm = np.linalg.norm(area, axis=-1)
    ok &= np.all(area_norm > 2.0 * CONVEXITY_TOL * extent, axis=1)
    n = area / np.where(area_norm > 0, area_norm, 1.0)[..., None]
    # planarity: the least-squares plane's largest deviation is at most twice this one's (4 points)
    dev = np.abs(np.einsum("bfkj,bfj->bfk", pts - centre[..., None, :], n)).max(axis=-1)
    ok &= np.all(dev <= 0.5 * PLANARITY_TOL, axis=1)
    # convex loops: the lead of every corner and every vertex's side of every edge line
    e_in = pts - np.roll(pts, 1, axis=-2)
    e_out = w - pts
    len_in = np.linalg.norm(e_in, axis=-1)
    lead = np.einsum("bfkj,bfj->bfk", np.cross(e_in, e_out), n) / np.where(len_in > 0, len_in, 1.0)
    ok &= np.all(lead >= CONVEXITY_TOL, axis=(1, 2))
    inward = np.cross(n[..., None, :], e_out)
    inward /= np.maximum(np.linalg.norm(inward, axis=-1, keepdims=True), 1e-300)
    dist = np.einsum("bfej,bfevj->bfev", inward, pts[:, :, None, :, :] - pts[:, :, :, None, :])
    ok &= np.all(dist >= -0.5 * CONVEXITY_TOL, axis=(1, 2, 3))
    # outward orientation and convexity of the solid
    side = np.einsum("bfj,bfj->bf", n, centre - v.mean(axis=1)[:, None, :])
    ok &= np.all(np.abs(side) > 2.0 * CONVEXITY_TOL, axis=1)
    flips = side < 0
    n = np.where(flips[..., None], -n, n)
    offsets = np.einsum("bfj,bfj->bf", n, centre)
    excess = np.einsum("bvj,bfj->bvf", v, n) - offsets[:, None, :]
    ok &= excess.max(axis=(1, 2)) <= 0.5 * CONVEXITY_TOL
    bits = (flips * (1 << np.arange(len(BOX_FACES)))).sum(axis=1)
    ok &= np.isin(bits, list(_CLOSED_FLIPS))
    return ok.reshape(n_box), flips, n, offsets


def box_from_validated(
    name: str, vertices: np.ndarray, flips: np.ndarray, normals: np.ndarray, offsets: np.ndarray
) -> BoxObstacle:
    """A :class:`BoxObstacle` from :func:`validate_boxes_fast`'s result for one accepted box (no re-check)."""
    box = object.__new__(BoxObstacle)
    faces = tuple(_FLIPPED_FACES[k] if flips[k] else BOX_FACES[k] for k in range(len(BOX_FACES)))
    object.__setattr__(box, "name", name)
    object.__setattr__(box, "vertices", _readonly(np.asarray(vertices, dtype=float)))
    object.__setattr__(box, "faces", tuple(_readonly(np.asarray(f, dtype=np.intp)) for f in faces))
    object.__setattr__(box, "normals", _readonly(normals))
    object.__setattr__(box, "offsets", _readonly(offsets))
    return box
