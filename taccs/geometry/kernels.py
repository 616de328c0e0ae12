"""Exact, vectorised distance kernels of the distance model (Section 3, ref. [42]): the one implementation
behind both the public shape functions of :mod:`taccs.geometry.distance` (``fun_CP``, ``fun_DP``,
``fun_PP``) and the clearance hot path (:mod:`taccs.collision._pipeline`, Eq. 6).

Every argument is batched over M pairs, batch dimension first, and every kernel returns the distance [m] and
the two closest points, shapes (M,), (M, 3), (M, 3) (unless it says otherwise). They are exact up to floating
point: closed forms, and for a circle against a segment the real roots of the stationarity quartic (Ferrari,
then one Newton step). The tests check them against independent oracles (dense sampling polished by Brent, a
convex QP, Coal).

Polygons are convex, planar, filled, their vertex loops (M, V, 3) counter-clockwise about their unit normal;
a loop may be padded by repeating a vertex (a zero-length edge is harmless). A polygon's plane is
``normal . x = offset``; its in-plane half-planes (:func:`face_half_planes`) are ``edge_n . x >= edge_c``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from taccs._arrays import cross

Array = NDArray[np.float64]

#: Relative size below which a polynomial's leading coefficient counts as zero (the degree drops).
_DEGREE_TOL = 1e-12
#: Newton steps that polish the best circle-segment root (the closed-form roots are accurate to ~1e-15 except
#: near double roots, which are inflections rather than minima; one step guards against the rest).
_NEWTON_STEPS = 1
#: Squared-length below which a vector counts as zero [m^2].
_TINY = 1e-24
#: Cube roots of unity of Cardano's formula.
_OMEGA = np.exp(2j * np.pi / 3.0)
_OMEGA2 = _OMEGA * _OMEGA
#: Seeds of :func:`any_perpendicular`.
_EX, _EY = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
#: |normal_polygon x normal_circle| below which a circle counts as parallel to a polygon's plane.
PARALLEL_TOL = 1e-12
#: Slack of the point-in-polygon tests: ``edge_n . x - edge_c >= -INSIDE_TOL`` (edge normals of edge length,
#: so about INSIDE_TOL / edge length [m] at the edge).
INSIDE_TOL = 1e-12


def dot(a: Array, b: Array) -> Array:
    """Dot products along the last axis (broadcasting), shape ``a.shape[:-1]``."""
    # Column by column: several times faster than einsum or (a * b).sum(-1) for a trailing axis of 3.
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def _clip(x, lo: float, hi: float):
    # np.clip's dispatch costs more than the arithmetic at these sizes.
    return np.minimum(np.maximum(x, lo), hi)


def norm(a: Array) -> Array:
    """Euclidean norms along the last axis."""
    return np.sqrt(dot(a, a))


def matvec(R: Array, x: Array) -> Array:
    """``R @ x`` row by row for R (..., M, 3, 3), x (M, 3); shape (..., M, 3)."""
    return R[..., 0] * x[:, 0, None] + R[..., 1] * x[:, 1, None] + R[..., 2] * x[:, 2, None]


def any_perpendicular(n: Array) -> Array:
    """A unit vector perpendicular to each unit ``n`` (M, 3)."""
    helper = np.where((np.abs(n[:, 0]) < 0.9)[:, None], _EX, _EY)
    u = cross(n, helper)
    return u / np.linalg.norm(u, axis=-1, keepdims=True)


def segment_segment(p1: Array, q1: Array, p2: Array, q2: Array) -> tuple[Array, Array, Array]:
    """Closest points of segments ``p1 q1`` and ``p2 q2`` (M, 3) (Ericson, Real-Time Collision Detection,
    5.1.9; zero-length segments are points)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = dot(d1, d1), dot(d2, d2), dot(d2, r)
    c, b = dot(d1, r), dot(d1, d2)
    a_ok, e_ok = a > _TINY, e > _TINY
    a_s, e_s = np.where(a_ok, a, 1.0), np.where(e_ok, e, 1.0)
    denom = a * e - b * b
    denom_ok = denom > 1e-12 * a_s * e_s
    s = np.where(denom_ok, _clip((b * f - c * e) / np.where(denom_ok, denom, 1.0), 0.0, 1.0), 0.0)
    t = (b * s + f) / e_s
    s = np.where(t < 0.0, _clip(-c / a_s, 0.0, 1.0), np.where(t > 1.0, _clip((b - c) / a_s, 0.0, 1.0), s))
    t = _clip(t, 0.0, 1.0)
    # Degenerate segments (points).
    s = np.where(a_ok, s, 0.0)
    t = np.where(a_ok, t, _clip(f / e_s, 0.0, 1.0))
    t = np.where(e_ok, t, 0.0)
    s = np.where(e_ok | ~a_ok, s, _clip(-c / a_s, 0.0, 1.0))
    x, y = p1 + s[:, None] * d1, p2 + t[:, None] * d2
    return norm(x - y), x, y


def point_segment(x: Array, a: Array, b: Array) -> tuple[Array, Array]:
    """Distance from points ``x`` (M, 3) to segments ``a b`` and the closest segment points."""
    d = b - a
    dd = dot(d, d)
    t = _clip(dot(x - a, d) / np.where(dd > _TINY, dd, 1.0), 0.0, 1.0)
    y = a + t[:, None] * d
    return norm(x - y), y


def inside_polygon(x: Array, verts: Array, normal: Array, tol: float = INSIDE_TOL) -> NDArray[np.bool_]:
    """Whether points ``x`` (M, 3), taken in the polygon's plane, lie in convex polygons ``verts`` (M, V, 3)
    of unit ``normal`` (M, 3)."""
    edges = np.roll(verts, -1, axis=1) - verts
    side = dot(cross(edges, x[:, None, :] - verts), normal[:, None, :])
    return np.all(side >= -tol, axis=1)


def face_half_planes(
    verts: Array, normal: Array, counts: NDArray[np.intp] | None = None
) -> tuple[Array, Array]:
    """In-plane inward edge normals (M, V, 3) (of the edge's length) and offsets (M, V) of polygons ``verts``
    (M, V, 3) with unit ``normal`` (M, 3): a point of the plane is in the polygon iff ``edge_n . x >=
    edge_c`` for every edge.

    With ``counts`` (M,) (loops padded by repeating their last vertex), edge k < count joins vertices k and
    (k + 1) mod count, so the closing edge sits at ``count - 1`` and a slice ``[:, :count]`` holds every edge;
    padding edges are zero (``0 >= 0``). Without, edge k joins vertices k and (k + 1) mod V.
    """
    if counts is None:
        nxt = np.roll(verts, -1, axis=1)
    else:
        idx = np.arange(verts.shape[1])
        last = np.asarray(counts)[:, None] - 1
        j = np.where(idx < last, idx + 1, np.where(idx == last, 0, idx))
        nxt = np.take_along_axis(verts, j[:, :, None], axis=1)
    edge_n = cross(normal[:, None, :], nxt - verts)
    return edge_n, dot(edge_n, verts)


def inside_face(x: Array, edge_n: Array, edge_c: Array, tol: float = INSIDE_TOL) -> NDArray[np.bool_]:
    """Whether points ``x`` (M, 3) in a face's plane lie in it; edge normals (M, V, 3), offsets (M, V) from
    :func:`face_half_planes`."""
    return np.all(dot(edge_n, x[:, None, :]) - edge_c >= -tol, axis=1)


def point_polygon(x: Array, verts: Array, normal: Array, offset: Array) -> tuple[Array, Array]:
    """Distance from points ``x`` (M, 3) to convex polygons (M, V, 3) with plane ``normal . y = offset``,
    and the closest polygon points."""
    h = dot(normal, x) - offset
    proj = x - h[:, None] * normal
    inside = inside_polygon(proj, verts, normal)
    m, v = verts.shape[:2]
    a = verts.reshape(-1, 3)
    b = np.roll(verts, -1, axis=1).reshape(-1, 3)
    de, ye = point_segment(np.repeat(x, v, axis=0), a, b)
    de, ye = de.reshape(m, v), ye.reshape(m, v, 3)
    k = np.argmin(de, axis=1)
    rows = np.arange(m)
    d = np.where(inside, np.abs(h), de[rows, k])
    y = np.where(inside[:, None], proj, ye[rows, k])
    return d, y


def point_disc(x: Array, c: Array, n: Array, r: Array) -> tuple[Array, Array]:
    """Distance from points ``x`` (M, 3) to filled discs (centre ``c``, unit normal ``n``, radius ``r``) and
    the closest disc points."""
    w = x - c
    wn = dot(w, n)
    wp = w - wn[:, None] * n
    lp = norm(wp)
    scale = np.where(lp > r, r / np.where(lp > 0, lp, 1.0), 1.0)
    y = c + scale[:, None] * wp
    return norm(x - y), y


def segment_crosses_plane(a: Array, b: Array, c: Array, n: Array) -> tuple[NDArray[np.bool_], Array]:
    """Whether segments ``a b`` (M, 3) cross the planes through ``c`` with normal ``n``, and where (M, 3)."""
    ha, hb = dot(a - c, n), dot(b - c, n)
    crosses = (ha * hb <= 0.0) & (ha != hb)
    t = np.where(crosses, ha / np.where(ha != hb, ha - hb, 1.0), 0.0)
    return crosses, a + t[:, None] * (b - a)


def quartic_roots(coef: Array) -> NDArray[np.complex128]:
    """Roots (M, 4) of monic quartics ``x^4 + a x^3 + b x^2 + c x + d`` (Ferrari), ``coef`` = (M, 4) rows
    ``a, b, c, d``.

    Closed form in complex arithmetic (about ten times faster than batched companion-matrix eigenvalues for
    4 x 4); multiple roots come out to ~sqrt(machine epsilon), which the callers' Newton steps polish.
    """
    cc = coef.astype(complex)
    a, b, c, d = cc[:, 0], cc[:, 1], cc[:, 2], cc[:, 3]
    a2 = a * a
    p = b - 0.375 * a2
    q = c - 0.5 * a * b + 0.125 * a2 * a
    r = d - 0.25 * a * c + 0.0625 * a2 * b - 0.01171875 * a2 * a2
    # Resolvent cubic m^3 + p m^2 + (p^2/4 - r) m - q^2/8 = 0, depressed by m = t - p/3 (Cardano).
    p2 = p * p
    B, C = 0.25 * p2 - r, -0.125 * q * q
    P = B - p2 / 3.0
    Qc = (2.0 / 27.0) * p2 * p - p * B / 3.0 + C
    disc = np.sqrt(0.25 * Qc * Qc + P * P * P / 27.0)
    u1, u2 = (-0.5 * Qc + disc) ** (1.0 / 3.0), (-0.5 * Qc - disc) ** (1.0 / 3.0)
    u = np.where(np.abs(u1) >= np.abs(u2), u1, u2)
    safe = np.abs(u) > 1e-300
    v = np.where(safe, -P / (3.0 * np.where(safe, u, 1.0)), 0.0)
    ms = np.stack([u + v, _OMEGA * u + v / _OMEGA, _OMEGA2 * u + v * _OMEGA], axis=1) - p[:, None] / 3.0
    mm = ms[np.arange(coef.shape[0]), np.argmax(np.abs(ms), axis=1)]  # the best-conditioned resolvent root
    sm = np.sqrt(2.0 * mm)
    safe = np.abs(sm) > 1e-300
    qs = np.where(safe, q / np.where(safe, sm, 1.0), 0.0)
    base = -(2.0 * p + 2.0 * mm)
    out = []
    for s1 in (1.0, -1.0):
        t = np.sqrt(base - s1 * 2.0 * qs)
        out.extend(((s1 * sm + t) / 2.0 - a / 4.0, (s1 * sm - t) / 2.0 - a / 4.0))
    return np.stack(out, axis=1)


def circle_segment(c: Array, n: Array, r: Array, a: Array, b: Array) -> tuple[Array, Array, Array]:
    """Exact distance between circles (EDGES: centre ``c``, unit normal ``n``, radius ``r``) and segments
    ``a b``; returns distance (M,), circle points (M, 3), segment points (M, 3).

    Along the segment ``y(s) = a + s D``, the squared distance to the circle is ``f(s) = G(s) - 2 r sqrt(Q(s))
    + r^2`` with ``G = |y - c|^2`` and ``Q`` the squared distance of ``y`` from the circle's axis. Its
    stationary points satisfy ``G'^2 Q = r^2 Q'^2``, a quartic in ``s``; the minimum over ``[0, 1]`` is among
    its real roots, the end points, the plane crossing and (when the quartic degenerates because the segment
    is parallel to the axis) the minimisers of ``G`` and ``Q``.
    """
    m = c.shape[0]
    D = b - a
    w0 = a - c
    a0, a1 = dot(w0, n), dot(D, n)
    g0, g1, g2 = dot(w0, w0), 2.0 * dot(w0, D), dot(D, D)
    q0, q1, q2 = g0 - a0 * a0, g1 - 2.0 * a0 * a1, g2 - a1 * a1
    q2 = np.maximum(q2, 0.0)
    al, be, ga, de = g1, 2.0 * g2, q1, 2.0 * q2
    r2 = r * r
    coef = np.stack(
        [
            be * be * q2,
            2.0 * al * be * q2 + be * be * q1,
            al * al * q2 + 2.0 * al * be * q1 + be * be * q0 - r2 * de * de,
            al * al * q1 + 2.0 * al * be * q0 - 2.0 * r2 * ga * de,
            al * al * q0 - r2 * ga * ga,
        ],
        axis=1,
    )
    cand = [
        np.zeros(m),
        np.ones(m),
        -g1 / np.where(g2 > _TINY, 2.0 * g2, 1.0),
        -a0 / np.where(np.abs(a1) > 1e-12, a1, 1.0),
        -q1 / np.where(q2 > _TINY, 2.0 * q2, 1.0),
    ]
    scale = np.abs(coef).max(axis=1)
    quartic = np.abs(coef[:, 0]) > _DEGREE_TOL * np.where(scale > 0, scale, 1.0)
    roots = np.zeros((m, 4))
    if quartic.any():
        cq = coef[quartic]
        roots[quartic] = quartic_roots(cq[:, 1:] / cq[:, :1]).real
    s_all = _clip(np.concatenate([np.stack(cand, axis=1), roots], axis=1), 0.0, 1.0)

    def f_of(s: Array) -> Array:
        Q = np.maximum(q0[:, None] + q1[:, None] * s + q2[:, None] * s * s, 0.0)
        G = g0[:, None] + g1[:, None] * s + g2[:, None] * s * s
        return np.maximum(G - 2.0 * r[:, None] * np.sqrt(Q) + r2[:, None], 0.0)

    vals = f_of(s_all)
    k = np.argmin(vals, axis=1)
    rows = np.arange(m)
    s = s_all[rows, k]
    best = vals[rows, k]
    for _ in range(_NEWTON_STEPS):  # polish a root the closed form gave only roughly
        Q = q0 + q1 * s + q2 * s * s
        sq = np.sqrt(np.maximum(Q, _TINY))
        dQ = q1 + 2.0 * q2 * s
        f1 = g1 + 2.0 * g2 * s - r * dQ / sq
        f2 = 2.0 * g2 - r * (2.0 * q2 / sq - dQ * dQ / (2.0 * sq**3))
        step = np.where(f2 > 0, f1 / np.where(f2 > 0, f2, 1.0), 0.0)
        s_new = _clip(s - step, 0.0, 1.0)
        v_new = f_of(s_new[:, None])[:, 0]
        better = v_new < best
        s = np.where(better, s_new, s)
        best = np.where(better, v_new, best)
    y = a + s[:, None] * D
    w = y - c
    wp = w - dot(w, n)[:, None] * n
    lp = norm(wp)
    dirs = np.where((lp > 1e-12)[:, None], wp / np.where(lp > 1e-12, lp, 1.0)[:, None], any_perpendicular(n))
    x = c + r[:, None] * dirs
    return norm(x - y), x, y


def circle_face_interior(
    c: Array, n: Array, r: Array, normal: Array, offset: Array, edge_n: Array, edge_c: Array
) -> tuple[Array, Array, Array]:
    """Distance from circles (EDGES) to the interiors of convex faces, ``inf`` where the closest pair is not
    interior to the face (then it lies on the face's boundary and :func:`circle_segment` finds it).

    The circle point lowest over the face's plane (or a point where circle and plane cross) is a candidate
    only if it projects into the face. Faces: unit ``normal`` (M, 3), ``offset`` (M,), half-planes ``edge_n``
    (M, V, 3), ``edge_c`` (M, V) from :func:`face_half_planes`. A circle parallel to the plane (any point is
    lowest) may report ``inf`` although some point projects inside: then its projection crosses the face's
    boundary and an edge attains the same distance.
    """
    hc = dot(normal, c) - offset
    mp = normal - dot(normal, n)[:, None] * n
    lmp = norm(mp)
    parallel = lmp < PARALLEL_TOL
    u = np.where(parallel[:, None], any_perpendicular(n), mp / np.where(parallel, 1.0, lmp)[:, None])
    s = r * lmp
    crosses = np.abs(hc) <= s
    sign = np.where(hc >= 0, 1.0, -1.0)
    x_low = c - (sign * r)[:, None] * u
    ca = _clip(-hc / np.where(s > 0, s, 1.0), -1.0, 1.0)
    sa = np.sqrt(1.0 - ca * ca)
    v = cross(n, u)
    base = c + (r * ca)[:, None] * u
    x1 = base + (r * sa)[:, None] * v
    x2 = base - (r * sa)[:, None] * v
    y_low = x_low - (dot(normal, x_low) - offset)[:, None] * normal
    in_low = inside_face(y_low, edge_n, edge_c)
    in1 = inside_face(x1, edge_n, edge_c)
    in2 = inside_face(x2, edge_n, edge_c)
    d = np.where(crosses, np.where(in1 | in2, 0.0, np.inf), np.where(in_low, np.abs(hc) - s, np.inf))
    x = np.where(crosses[:, None], np.where(in1[:, None], x1, x2), x_low)
    y = np.where(crosses[:, None], x, y_low)
    return d, x, y


def polygon_polygon(
    va: Array, na: Array, oa: Array, vb: Array, nb: Array, ob: Array
) -> tuple[Array, Array, Array]:
    """Distance between convex polygons ``va`` (M, A, 3) and ``vb`` (M, B, 3) (``fun_PP``), unit normals
    ``na``, ``nb`` (M, 3), plane offsets ``oa``, ``ob`` (M,); closest points on a and on b.

    The closest pair of two convex polygons is a vertex of one against the other, or an edge against an edge;
    an edge of one piercing the other means contact (distance 0).
    """
    m, na_, nb_ = va.shape[0], va.shape[1], vb.shape[1]
    ea, eb = np.roll(va, -1, axis=1), np.roll(vb, -1, axis=1)
    # Vertices of a against polygon b, and of b against a.
    d1, y1 = point_polygon(
        va.reshape(-1, 3), np.repeat(vb, na_, axis=0), np.repeat(nb, na_, axis=0), np.repeat(ob, na_)
    )
    d2, y2 = point_polygon(
        vb.reshape(-1, 3), np.repeat(va, nb_, axis=0), np.repeat(na, nb_, axis=0), np.repeat(oa, nb_)
    )
    # Edge against edge.
    pa = np.repeat(va, nb_, axis=1).reshape(-1, 3)
    qa = np.repeat(ea, nb_, axis=1).reshape(-1, 3)
    pb = np.tile(vb, (1, na_, 1)).reshape(-1, 3)
    qb = np.tile(eb, (1, na_, 1)).reshape(-1, 3)
    d3, x3, y3 = segment_segment(pa, qa, pb, qb)
    # Edges piercing the other polygon.
    ca, xa = segment_crosses_plane(
        va.reshape(-1, 3), ea.reshape(-1, 3), np.repeat(vb[:, 0], na_, axis=0), np.repeat(nb, na_, axis=0)
    )
    ca &= inside_polygon(xa, np.repeat(vb, na_, axis=0), np.repeat(nb, na_, axis=0))
    cb, xb = segment_crosses_plane(
        vb.reshape(-1, 3), eb.reshape(-1, 3), np.repeat(va[:, 0], nb_, axis=0), np.repeat(na, nb_, axis=0)
    )
    cb &= inside_polygon(xb, np.repeat(va, nb_, axis=0), np.repeat(na, nb_, axis=0))
    dist = np.concatenate(
        [
            d1.reshape(m, na_),
            d2.reshape(m, nb_),
            d3.reshape(m, na_ * nb_),
            np.where(ca, 0.0, np.inf).reshape(m, na_),
            np.where(cb, 0.0, np.inf).reshape(m, nb_),
        ],
        axis=1,
    )
    xs = np.concatenate(
        [va, y2.reshape(m, nb_, 3), x3.reshape(m, -1, 3), xa.reshape(m, na_, 3), xb.reshape(m, nb_, 3)],
        axis=1,
    )
    ys = np.concatenate(
        [y1.reshape(m, na_, 3), vb, y3.reshape(m, -1, 3), xa.reshape(m, na_, 3), xb.reshape(m, nb_, 3)],
        axis=1,
    )
    k = np.argmin(dist, axis=1)
    rows = np.arange(m)
    return dist[rows, k], xs[rows, k], ys[rows, k]
