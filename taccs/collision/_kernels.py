"""Private, vectorised distance kernels of the clearance hot path (every argument batched over M pairs).

Each kernel returns the distance [m] and the two closest points, shapes (M,), (M, 3), (M, 3). They are exact
up to floating point (the circle-segment distance through the real roots of its stationarity quartic, polished
by Newton steps), and the tests check them against brute-force sampling and against Coal.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

#: Relative size below which a polynomial's leading coefficient counts as zero (the degree drops).
_DEGREE_TOL = 1e-12
#: Newton steps that polish the best circle-segment root (the closed-form roots are accurate to ~1e-15 except
#: near double roots, which are inflections rather than minima; one step guards against the rest).
_NEWTON_STEPS = 1
#: Squared-length below which a vector counts as zero [m^2].
_TINY = 1e-24


def _dot(a: Array, b: Array) -> Array:
    # Column by column: several times faster than einsum or (a * b).sum(-1) for a trailing axis of 3.
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def _clip(x, lo: float, hi: float):
    # np.clip's dispatch costs more than the arithmetic at these sizes.
    return np.minimum(np.maximum(x, lo), hi)


def _cross(a: Array, b: Array) -> Array:
    """Cross products along the last axis (broadcasting), without ``np.cross``'s axis bookkeeping."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _norm(a: Array) -> Array:
    return np.sqrt(_dot(a, a))


cross, norm = _cross, _norm


def matvec(R: Array, x: Array) -> Array:
    """``R @ x`` row by row for R (..., M, 3, 3), x (M, 3); shape (..., M, 3)."""
    return R[..., 0] * x[:, 0, None] + R[..., 1] * x[:, 1, None] + R[..., 2] * x[:, 2, None]


def _any_perpendicular(n: Array) -> Array:
    """A unit vector perpendicular to each unit ``n`` (M, 3)."""
    helper = np.where((np.abs(n[:, 0]) < 0.9)[:, None], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    u = _cross(n, helper)
    return u / np.linalg.norm(u, axis=-1, keepdims=True)


def segment_segment(p1: Array, q1: Array, p2: Array, q2: Array) -> tuple[Array, Array, Array]:
    """Closest points of segments ``p1 q1`` and ``p2 q2`` (Ericson, Real-Time Collision Detection, 5.1.9)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = _dot(d1, d1), _dot(d2, d2), _dot(d2, r)
    c, b = _dot(d1, r), _dot(d1, d2)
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
    return _norm(x - y), x, y


def point_segment(x: Array, a: Array, b: Array) -> tuple[Array, Array]:
    """Distance from points ``x`` to segments ``a b`` and the closest segment points."""
    d = b - a
    dd = _dot(d, d)
    t = _clip(_dot(x - a, d) / np.where(dd > _TINY, dd, 1.0), 0.0, 1.0)
    y = a + t[:, None] * d
    return _norm(x - y), y


def inside_polygon(x: Array, verts: Array, normal: Array, tol: float = 1e-12) -> NDArray[np.bool_]:
    """Whether points ``x`` (M, 3), taken in the polygon's plane, lie in convex polygons ``verts`` (M, V, 3).

    Loops run counter-clockwise about ``normal`` (M, 3); a repeated (padding) vertex is harmless.
    """
    edges = np.roll(verts, -1, axis=1) - verts
    side = _dot(_cross(edges, x[:, None, :] - verts), normal[:, None, :])
    return np.all(side >= -tol, axis=1)


def point_polygon(x: Array, verts: Array, normal: Array, offset: Array) -> tuple[Array, Array]:
    """Distance from points ``x`` (M, 3) to convex polygons (M, V, 3) with plane ``normal . y = offset``."""
    h = _dot(normal, x) - offset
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
    """Distance from points ``x`` to filled discs (centre ``c``, unit normal ``n``, radius ``r``)."""
    w = x - c
    wn = _dot(w, n)
    wp = w - wn[:, None] * n
    lp = _norm(wp)
    scale = np.where(lp > r, r / np.where(lp > 0, lp, 1.0), 1.0)
    y = c + scale[:, None] * wp
    return _norm(x - y), y


def segment_crosses_plane(a: Array, b: Array, c: Array, n: Array) -> tuple[NDArray[np.bool_], Array]:
    """Whether segments ``a b`` cross the planes through ``c`` with normal ``n``, and where."""
    ha, hb = _dot(a - c, n), _dot(b - c, n)
    cross = (ha * hb <= 0.0) & (ha != hb)
    t = np.where(cross, ha / np.where(ha != hb, ha - hb, 1.0), 0.0)
    return cross, a + t[:, None] * (b - a)


def quartic_roots(coef: Array) -> NDArray[np.complex128]:
    """Roots of monic quartics ``x^4 + a x^3 + b x^2 + c x + d`` (Ferrari), ``coef`` = (M, 4) rows ``a, b, c,
    d``.

    Closed form in complex arithmetic (about ten times faster than batched companion-matrix eigenvalues for
    4 x 4); multiple roots come out to ~sqrt(machine epsilon), which the callers' Newton steps polish.
    """
    a, b, c, d = (coef[:, i].astype(complex) for i in range(4))
    p = b - 3.0 * a * a / 8.0
    q = c - a * b / 2.0 + a**3 / 8.0
    r = d - a * c / 4.0 + a * a * b / 16.0 - 3.0 * a**4 / 256.0
    # Resolvent cubic m^3 + p m^2 + (p^2/4 - r) m - q^2/8 = 0, depressed by m = t - p/3 (Cardano).
    B, C = p * p / 4.0 - r, -q * q / 8.0
    P = B - p * p / 3.0
    Qc = 2.0 * p**3 / 27.0 - p * B / 3.0 + C
    disc = np.sqrt(Qc * Qc / 4.0 + P**3 / 27.0)
    u1, u2 = (-Qc / 2.0 + disc) ** (1.0 / 3.0), (-Qc / 2.0 - disc) ** (1.0 / 3.0)
    u = np.where(np.abs(u1) >= np.abs(u2), u1, u2)
    safe = np.abs(u) > 1e-300
    v = np.where(safe, -P / (3.0 * np.where(safe, u, 1.0)), 0.0)
    omega = np.exp(2j * np.pi / 3.0)
    ms = np.stack([u + v, omega * u + v / omega, omega * omega * u + v * omega], axis=1) - p[:, None] / 3.0
    mm = ms[np.arange(coef.shape[0]), np.argmax(np.abs(ms), axis=1)]  # the best-conditioned resolvent root
    sm = np.sqrt(2.0 * mm)
    safe = np.abs(sm) > 1e-300
    qs = np.where(safe, q / np.where(safe, sm, 1.0), 0.0)
    out = []
    for s1 in (1.0, -1.0):
        t = np.sqrt(-(2.0 * p + 2.0 * mm + s1 * 2.0 * qs))
        out.extend(((s1 * sm + t) / 2.0 - a / 4.0, (s1 * sm - t) / 2.0 - a / 4.0))
    return np.stack(out, axis=1)


def circle_segment(c: Array, n: Array, r: Array, a: Array, b: Array) -> tuple[Array, Array, Array]:
    """Exact distance between circles (curves: centre ``c``, unit normal ``n``, radius ``r``) and segments ``a
    b``.

    Along the segment ``y(s) = a + s D``, the squared distance to the circle is ``f(s) = G(s) - 2 r sqrt(Q(s))
    + r^2`` with ``G = |y - c|^2`` and ``Q`` the squared distance of ``y`` from the circle's axis. Its
    stationary points satisfy ``G'^2 Q = r^2 Q'^2``, a quartic in ``s``; the minimum over ``[0, 1]`` is among
    its real roots, the end points, and (when the quartic degenerates because the segment is parallel to the
    axis) the minimiser of ``G``.

    Returns:
        distance (M,), circle points (M, 3), segment points (M, 3).
    """
    m = c.shape[0]
    D = b - a
    w0 = a - c
    a0, a1 = _dot(w0, n), _dot(D, n)
    g0, g1, g2 = _dot(w0, w0), 2.0 * _dot(w0, D), _dot(D, D)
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
    for _ in range(_NEWTON_STEPS):  # polish a root the eigenvalues gave only roughly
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
    wp = w - _dot(w, n)[:, None] * n
    lp = _norm(wp)
    dirs = np.where((lp > 1e-12)[:, None], wp / np.where(lp > 1e-12, lp, 1.0)[:, None], _any_perpendicular(n))
    x = c + r[:, None] * dirs
    return _norm(x - y), x, y


def circle_polygon_interior(
    c: Array, n: Array, r: Array, verts: Array, normal: Array, offset: Array
) -> tuple[Array, Array, Array]:
    """Distance from circles to the interiors of convex polygons, ``inf`` where the closest pair is on an
    edge.

    The closest circle point to the polygon's plane (or a crossing point of circle and plane) is a candidate
    only if it projects into the polygon; otherwise the minimum lies on the polygon's boundary and
    :func:`circle_segment` finds it.
    """
    hc = _dot(normal, c) - offset
    mp = normal - _dot(normal, n)[:, None] * n
    lmp = _norm(mp)
    parallel = lmp < 1e-12
    u = np.where(parallel[:, None], _any_perpendicular(n), mp / np.where(parallel, 1.0, lmp)[:, None])
    v = _cross(n, u)
    s = r * lmp
    crosses = np.abs(hc) <= s
    # Lowest point (no crossing): x = c - sign(hc) r u, height |hc| - s.
    sign = np.where(hc >= 0, 1.0, -1.0)
    x_low = c - (sign * r)[:, None] * u
    d_low = np.abs(hc) - s
    # Crossing points: hc + s cos(alpha) = 0.
    ca = _clip(-hc / np.where(s > 0, s, 1.0), -1.0, 1.0)
    sa = np.sqrt(1.0 - ca * ca)
    x1 = c + r[:, None] * (ca[:, None] * u + sa[:, None] * v)
    x2 = c + r[:, None] * (ca[:, None] * u - sa[:, None] * v)
    in_low = inside_polygon(x_low - (_dot(normal, x_low) - offset)[:, None] * normal, verts, normal)
    in1 = inside_polygon(x1, verts, normal)
    in2 = inside_polygon(x2, verts, normal)
    x_cross = np.where(in1[:, None], x1, x2)
    d = np.where(crosses, np.where(in1 | in2, 0.0, np.inf), np.where(in_low, d_low, np.inf))
    x = np.where(crosses[:, None], x_cross, x_low)
    y = x - (_dot(normal, x) - offset)[:, None] * normal
    return d, x, y


def polygon_polygon(
    va: Array, na: Array, oa: Array, vb: Array, nb: Array, ob: Array
) -> tuple[Array, Array, Array]:
    """Distance between convex polygons ``va`` (M, A, 3) and ``vb`` (M, B, 3) (``fun_PP``), with closest
    points.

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


def inside_face(x: Array, edge_n: Array, edge_c: Array, tol: float = 1e-12) -> NDArray[np.bool_]:
    """Whether points ``x`` (M, 3) in a face's plane lie in it; edge normals (M, V, 3), offsets (M, V)."""
    return np.all(_dot(edge_n, x[:, None, :]) - edge_c >= -tol, axis=1)


def circle_face_interior(
    c: Array, n: Array, r: Array, normal: Array, offset: Array, edge_n: Array, edge_c: Array
) -> tuple[Array, Array, Array]:
    """:func:`circle_polygon_interior` with the faces given by half-planes (see :func:`inside_face`)."""
    hc = _dot(normal, c) - offset
    mp = normal - _dot(normal, n)[:, None] * n
    lmp = _norm(mp)
    parallel = lmp < 1e-12
    u = np.where(parallel[:, None], _any_perpendicular(n), mp / np.where(parallel, 1.0, lmp)[:, None])
    s = r * lmp
    crosses = np.abs(hc) <= s
    sign = np.where(hc >= 0, 1.0, -1.0)
    x_low = c - (sign * r)[:, None] * u
    ca = _clip(-hc / np.where(s > 0, s, 1.0), -1.0, 1.0)
    sa = np.sqrt(1.0 - ca * ca)
    v = _cross(n, u)
    base = c + (r * ca)[:, None] * u
    x1 = base + (r * sa)[:, None] * v
    x2 = base - (r * sa)[:, None] * v
    y_low = x_low - (_dot(normal, x_low) - offset)[:, None] * normal
    in_low = inside_face(y_low, edge_n, edge_c)
    in1 = inside_face(x1, edge_n, edge_c)
    in2 = inside_face(x2, edge_n, edge_c)
    d = np.where(crosses, np.where(in1 | in2, 0.0, np.inf), np.where(in_low, np.abs(hc) - s, np.inf))
    x = np.where(crosses[:, None], np.where(in1[:, None], x1, x2), x_low)
    y = np.where(crosses[:, None], x, y_low)
    return d, x, y
