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
"""

from __future__ import annotations

from dataclasses import dataclass, field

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
            one it duplicates), a vertex off the plane (index and distance), a vertex collinear with its
            neighbours, or a non-convex / wrongly ordered vertex list.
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
    gaps = np.linalg.norm(v[:, None, :] - v[None, :, :], axis=-1)
    close = np.argwhere(np.triu(gaps <= DUPLICATE_TOL * scale, k=1))
    if close.size:
        i, j = (int(x) for x in close[0])
        raise GeometryError(f"{name}: vertex index {j} {v[j].tolist()} duplicates vertex index {i}")
    # Best-fit plane by SVD (works for any order); Newell's normal only orients it along the vertex order.
    _, sv, vt = np.linalg.svd(v - v.mean(axis=0))
    if sv[1] <= ZERO_NORMAL_TOL * scale:
        raise GeometryError(f"{name}: all vertices are collinear; a polygon needs area")
    normal = vt[2]
    if newell_normal(v) @ normal < 0.0:
        normal = -normal
    height = (v - v.mean(axis=0)) @ normal
    worst = int(np.argmax(np.abs(height)))
    if abs(height[worst]) > planarity_tol:
        raise GeometryError(
            f"{name}: vertex index {worst} {v[worst].tolist()} is {abs(height[worst]):.3e} m from the "
            f"polygon's best-fit plane (tolerance {planarity_tol:.1e} m): the polygon is not planar"
        )
    e_in = v - np.roll(v, 1, axis=0)
    e_out = np.roll(v, -1, axis=0) - v
    turn = np.cross(e_in, e_out) @ normal
    sine = turn / (np.linalg.norm(e_in, axis=1) * np.linalg.norm(e_out, axis=1))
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
    cosine = np.einsum("ij,ij->i", e_in, e_out) / (
        np.linalg.norm(e_in, axis=1) * np.linalg.norm(e_out, axis=1)
    )
    total_turn = float(np.sum(np.arctan2(sine, cosine)))
    if abs(total_turn - 2.0 * np.pi) > 1e-6:
        raise GeometryError(
            f"{name}: the vertices wind {total_turn / (2.0 * np.pi):.2f} times around the polygon; "
            "a convex polygon winds once (vertices out of order)"
        )
    return v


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
