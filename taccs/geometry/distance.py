"""Basic minimum-distance functions of the distance model (Section 3, ref. [42]): fun_CP, fun_PP and
disc-polygon.

They are thin shape-level wrappers over the exact kernels of :mod:`taccs.geometry.kernels`, the same kernels
the clearance DI of Eq. 6 runs on its hot path (:mod:`taccs.collision._pipeline`): closed forms where they
exist, and for a circle against a segment the real roots of the stationarity quartic. No sampling. Touching or
intersecting shapes give distance 0.

Shapes (see :mod:`taccs.geometry.primitives`):

* circle (edge, a curve) / disc (filled): centre (3,), unit normal (3,), radius [m];
* convex polygon (filled, planar): vertices (K, 3) in boundary order (either winding), padded batches repeat
  the last vertex.

Batch API (pair-aligned, batch dimension first):

* ``fun_CP_batch(centers (N,3), normals (N,3), radii (N,), poly_vertices (N,K,3), poly_counts (N,))``
* ``fun_DP_batch(...)`` same arguments, the circle read as a filled disc;
* ``fun_PP_batch(vertices_a (N,Ka,3), counts_a, vertices_b (N,Kb,3), counts_b)``;

each returning ``(d (N,), p_a (N,3), p_b (N,3))``: the distance and the closest point on the first and on the
second shape. ``fun_CP_pairs`` / ``fun_DP_pairs`` / ``fun_PP_pairs`` take a :class:`CircleBatch` /
:class:`PolygonBatch` and two index arrays (many robot elements x many obstacle faces, pairs given as
``(i, j)``) and gather for you. Broad phase: :func:`circle_bounding_spheres`,
:func:`polygon_bounding_spheres`, :func:`sphere_lower_bounds`, :func:`candidate_pairs` (conservative: a culled
pair is certainly farther than the cutoff).

Note: containment is not collision here. A circle inside a closed polyhedron has a positive distance to every
face; detecting that is the clearance module's job (docs/decisions.md, The guarantee).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from taccs.geometry import kernels as K
from taccs.geometry.primitives import Array, Circle, CircleBatch, Disc, Polygon, PolygonBatch, newell_normal


@dataclass(frozen=True)
class DistanceResult:
    """Minimum distance between two shapes and a closest pair of points.

    Attributes:
        distance: [m], 0 when the shapes touch or intersect.
        point_a: (3,) closest point on the first shape [m].
        point_b: (3,) closest point on the second shape [m].
    """

    distance: float
    point_a: Array
    point_b: Array


# ------------------------------------------------------------------------------------------------------------
# shape-level compositions of the kernels (every argument aligned over P pairs)


def _planes(V: Array) -> tuple[Array, Array, Array]:
    """Polygons (P, K, 3) with their unit normals (Newell's, so each loop runs counter-clockwise about its own
    normal whatever the winding) and plane offsets: (V, normal (P, 3), offset (P,))."""
    nrm = newell_normal(V)
    nrm = nrm / np.linalg.norm(nrm, axis=-1, keepdims=True)
    return V, nrm, K.dot(nrm, V[:, 0])


def _circle_polygon(c: Array, n: Array, R: Array, V: Array) -> tuple[Array, Array, Array]:
    """fun_CP kernel: circle edges (P,3),(P,3),(P,) vs filled convex polygons (P,K,3): the face interior,
    else the nearest edge."""
    P, k = V.shape[:2]
    V, nrm, off = _planes(V)
    edge_n, edge_c = K.face_half_planes(V, nrm)
    d, x, y = K.circle_face_interior(c, n, R, nrm, off, edge_n, edge_c)
    de, xe, ye = K.circle_segment(
        np.repeat(c, k, 0),
        np.repeat(n, k, 0),
        np.repeat(R, k),
        V.reshape(-1, 3),
        np.roll(V, -1, 1).reshape(-1, 3),
    )
    j = np.argmin(de.reshape(P, k), axis=1) + k * np.arange(P)
    edge = de[j] < d
    return (
        np.where(edge, de[j], d),
        np.where(edge[:, None], xe[j], x),
        np.where(edge[:, None], ye[j], y),
    )


def _disc_polygon(c: Array, n: Array, R: Array, V: Array) -> tuple[Array, Array, Array]:
    """Disc vs polygon: the rim against the polygon, the polygon's vertices against the disc, and its edges
    piercing the disc (both shapes convex and planar, so one of these holds a closest pair)."""
    P, k = V.shape[:2]
    d, x, y = _circle_polygon(c, n, R, V)
    a, b = V.reshape(-1, 3), np.roll(V, -1, 1).reshape(-1, 3)
    cr, nr, rr = np.repeat(c, k, 0), np.repeat(n, k, 0), np.repeat(R, k)
    dv, yv = K.point_disc(a, cr, nr, rr)
    hit, xc = K.segment_crosses_plane(a, b, cr, nr)
    hit &= K.norm(xc - cr) <= rr
    dv = np.where(hit, 0.0, dv).reshape(P, k)
    yv = np.where(hit[:, None], xc, yv)
    pv = np.where(hit[:, None], xc, a)
    j = np.argmin(dv, axis=1)
    jj = j + k * np.arange(P)
    better = dv[np.arange(P), j] < d
    return (
        np.where(better, dv[np.arange(P), j], d),
        np.where(better[:, None], yv[jj], x),
        np.where(better[:, None], pv[jj], y),
    )


def _polygon_polygon(Va: Array, Vb: Array) -> tuple[Array, Array, Array]:
    """fun_PP kernel: filled convex polygons (P, Ka, 3) vs (P, Kb, 3)."""
    return K.polygon_polygon(*_planes(Va), *_planes(Vb))


# ------------------------------------------------------------------------------------------------------------
# public batch API


def _by_count(kernel, counts: NDArray[np.intp] | None, vertices: Array, *args: Array):
    """Run ``kernel(*args, vertices)`` on groups of equal vertex count, each sliced to its count."""
    N = vertices.shape[0]
    if counts is None or N == 0:
        return kernel(*args, vertices)
    counts = np.asarray(counts)
    kinds = np.unique(counts)
    if kinds.size == 1:
        return kernel(*args, vertices[:, : int(kinds[0])])
    d, pa, pb = np.empty(N), np.empty((N, 3)), np.empty((N, 3))
    for kk in kinds:
        idx = np.flatnonzero(counts == kk)
        d[idx], pa[idx], pb[idx] = kernel(*(arg[idx] for arg in args), vertices[idx, : int(kk)])
    return d, pa, pb


def _as(arr: ArrayLike) -> Array:
    return np.asarray(arr, dtype=np.float64)


def fun_CP_batch(
    centers: ArrayLike,
    normals: ArrayLike,
    radii: ArrayLike,
    poly_vertices: ArrayLike,
    poly_counts: ArrayLike | None = None,
) -> tuple[Array, Array, Array]:
    """Minimum distance between circular EDGES and filled convex polygons, pair by pair (fun_CP, Eq. 6).

    Args:
        centers: (N, 3) circle centres [m].
        normals: (N, 3) unit circle normals.
        radii: (N,) circle radii [m].
        poly_vertices: (N, K, 3) polygon vertices [m], padded by repeating the last vertex.
        poly_counts: (N,) real vertex counts, or None for all K.

    Returns:
        d (N,) [m], closest points on the circles (N, 3) and on the polygons (N, 3).
    """
    return _by_count(_circle_polygon, poly_counts, _as(poly_vertices), _as(centers), _as(normals), _as(radii))


def fun_DP_batch(
    centers: ArrayLike,
    normals: ArrayLike,
    radii: ArrayLike,
    poly_vertices: ArrayLike,
    poly_counts: ArrayLike | None = None,
) -> tuple[Array, Array, Array]:
    """Minimum distance between filled DISCS (cylinder end caps) and filled convex polygons, pair by pair.

    Same arguments and returns as :func:`fun_CP_batch`, the circle read as a filled disc.
    """
    return _by_count(_disc_polygon, poly_counts, _as(poly_vertices), _as(centers), _as(normals), _as(radii))


def fun_PP_batch(
    vertices_a: ArrayLike, counts_a: ArrayLike | None, vertices_b: ArrayLike, counts_b: ArrayLike | None
) -> tuple[Array, Array, Array]:
    """Minimum distance between two filled convex polygons, pair by pair (fun_PP, Eq. 6).

    Args:
        vertices_a: (N, Ka, 3) [m], padded by repeating the last vertex; counts_a (N,) or None.
        vertices_b: (N, Kb, 3) [m]; counts_b (N,) or None.

    Returns:
        d (N,) [m], closest points on polygon a (N, 3) and on polygon b (N, 3).
    """
    Va, Vb = _as(vertices_a), _as(vertices_b)
    N = Va.shape[0]
    ca = np.full(N, Va.shape[1]) if counts_a is None else np.asarray(counts_a)
    cb = np.full(N, Vb.shape[1]) if counts_b is None else np.asarray(counts_b)
    key = ca * (Vb.shape[1] + 1) + cb
    kinds = np.unique(key)
    if kinds.size <= 1:
        ka, kb = (int(ca[0]), int(cb[0])) if N else (Va.shape[1], Vb.shape[1])
        return _polygon_polygon(Va[:, :ka], Vb[:, :kb])
    d, pa, pb = np.empty(N), np.empty((N, 3)), np.empty((N, 3))
    for kk in kinds:
        idx = np.flatnonzero(key == kk)
        ka, kb = int(ca[idx[0]]), int(cb[idx[0]])
        d[idx], pa[idx], pb[idx] = _polygon_polygon(Va[idx, :ka], Vb[idx, :kb])
    return d, pa, pb


def fun_CP_pairs(
    circles: CircleBatch, polygons: PolygonBatch, i_circle: ArrayLike, i_polygon: ArrayLike
) -> tuple[Array, Array, Array]:
    """:func:`fun_CP_batch` on the pairs ``(circles[i_circle[p]], polygons[i_polygon[p]])``, index arrays
    (P,)."""
    ic, ip = np.asarray(i_circle, dtype=np.intp), np.asarray(i_polygon, dtype=np.intp)
    return fun_CP_batch(
        circles.centers[ic],
        circles.normals[ic],
        circles.radii[ic],
        polygons.vertices[ip],
        polygons.counts[ip],
    )


def fun_DP_pairs(
    discs: CircleBatch, polygons: PolygonBatch, i_disc: ArrayLike, i_polygon: ArrayLike
) -> tuple[Array, Array, Array]:
    """:func:`fun_DP_batch` on the pairs ``(discs[i_disc[p]], polygons[i_polygon[p]])``, index arrays (P,)."""
    ic, ip = np.asarray(i_disc, dtype=np.intp), np.asarray(i_polygon, dtype=np.intp)
    return fun_DP_batch(
        discs.centers[ic], discs.normals[ic], discs.radii[ic], polygons.vertices[ip], polygons.counts[ip]
    )


def fun_PP_pairs(
    polygons_a: PolygonBatch, polygons_b: PolygonBatch, i_a: ArrayLike, i_b: ArrayLike
) -> tuple[Array, Array, Array]:
    """:func:`fun_PP_batch` on the pairs ``(polygons_a[i_a[p]], polygons_b[i_b[p]])``, index arrays (P,)."""
    ia, ib = np.asarray(i_a, dtype=np.intp), np.asarray(i_b, dtype=np.intp)
    return fun_PP_batch(
        polygons_a.vertices[ia], polygons_a.counts[ia], polygons_b.vertices[ib], polygons_b.counts[ib]
    )


# ------------------------------------------------------------------------------------------------------------
# single-shape wrappers


def _result(out: tuple[Array, Array, Array]) -> DistanceResult:
    d, pa, pb = out
    return DistanceResult(float(d[0]), pa[0], pb[0])


def fun_CP(circle: Circle, polygon: Polygon) -> DistanceResult:
    """Minimum distance between a circular edge and a filled convex polygon (fun_CP of ref. [42], Eq. 6)
    [m]."""
    return _result(
        fun_CP_batch(
            circle.center[None], circle.normal[None], np.array([circle.radius]), polygon.vertices[None]
        )
    )


def fun_DP(disc: Disc, polygon: Polygon) -> DistanceResult:
    """Minimum distance between a filled disc (cylinder end cap) and a filled convex polygon [m]."""
    return _result(
        fun_DP_batch(disc.center[None], disc.normal[None], np.array([disc.radius]), polygon.vertices[None])
    )


def fun_PP(polygon_a: Polygon, polygon_b: Polygon) -> DistanceResult:
    """Minimum distance between two filled convex polygons (fun_PP of ref. [42], Eq. 6) [m]."""
    return _result(fun_PP_batch(polygon_a.vertices[None], None, polygon_b.vertices[None], None))


def circle_segment_distance(circle: Circle, a: ArrayLike, b: ArrayLike) -> DistanceResult:
    """Minimum distance between a circular edge and the segment ``a b`` (3,) [m]; point_a on the circle."""
    d, pc, ps = K.circle_segment(
        circle.center[None], circle.normal[None], np.array([circle.radius]), _as(a)[None], _as(b)[None]
    )
    return DistanceResult(float(d[0]), pc[0], ps[0])


# ------------------------------------------------------------------------------------------------------------
# broad phase


def circle_bounding_spheres(circles: CircleBatch) -> tuple[Array, Array]:
    """Smallest enclosing spheres of circles or discs: centres (N, 3) [m], radii (N,) [m]."""
    return circles.centers, circles.radii


def polygon_bounding_spheres(polygons: PolygonBatch) -> tuple[Array, Array]:
    """Enclosing spheres (not minimal) of polygons: vertex centroid (M, 3) [m] and farthest-vertex radius
    (M,)."""
    V, cnt = polygons.vertices, polygons.counts
    real = np.arange(V.shape[1])[None, :] < cnt[:, None]
    centroid = np.sum(V * real[..., None], axis=1) / cnt[:, None]
    radius = np.max(np.linalg.norm(V - centroid[:, None, :], axis=2), axis=1)
    return centroid, radius


def sphere_lower_bounds(
    centers_a: ArrayLike, radii_a: ArrayLike, centers_b: ArrayLike, radii_b: ArrayLike
) -> Array:
    """Lower bounds on the distance of shapes inside spheres a and b: max(0, |ca - cb| - ra - rb) [m].

    Arguments broadcast; e.g. (N, 1, 3), (N, 1) against (1, M, 3), (1, M) gives an (N, M) table.
    """
    ca, cb = _as(centers_a), _as(centers_b)
    return np.maximum(np.linalg.norm(ca - cb, axis=-1) - _as(radii_a) - _as(radii_b), 0.0)


def candidate_pairs(
    centers_a: ArrayLike, radii_a: ArrayLike, centers_b: ArrayLike, radii_b: ArrayLike, cutoff: float
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Index arrays ``(i_a, i_b)`` of the sphere pairs (N x M table) whose lower bound is below ``cutoff``
    [m].

    Every culled pair is certainly farther apart than ``cutoff``.
    """
    lb = sphere_lower_bounds(
        _as(centers_a)[:, None, :], _as(radii_a)[:, None], _as(centers_b)[None, :, :], _as(radii_b)[None, :]
    )
    i_a, i_b = np.nonzero(lb < cutoff)
    return i_a.astype(np.intp), i_b.astype(np.intp)
