"""Basic minimum-distance functions of the distance model (Section 3, ref. [42]): fun_CP, fun_PP and
disc-polygon.

All functions are exact up to floating point (about 1e-12 m at metre scale): closed forms where they exist,
and for a circle against a segment the real roots of the stationarity quartic, isolated by the roots of its
derivatives and refined by safeguarded Newton steps. No sampling. Touching or intersecting shapes give
distance 0.

Shapes (see :mod:`taccs.geometry.primitives`):

* circle (edge, a curve) / disc (filled): centre (3,), unit normal (3,), radius [m];
* convex polygon (filled, planar): vertices (K, 3) in boundary order, padded batches repeat the last vertex.

Batch API (pair-aligned, batch dimension first; the hot path of the clearance DI of Eq. 6):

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
face; detecting that is the clearance module's job (READING.md section 7).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from taccs.geometry.primitives import Array, Circle, CircleBatch, Disc, Polygon, PolygonBatch, newell_normal

#: Below this |n_polygon x n_circle| the circle counts as parallel to the polygon's plane (closed form used).
#: The error of either branch near the switch is at most 2 * radius * PARALLEL_TOL.
PARALLEL_TOL = 1e-10
#: Slack [m] of the point-in-polygon test (a point this far outside an edge still counts as inside; the
#: reported distance then errs by at most this much).
INSIDE_TOL = 1e-13
#: Iteration cap of the safeguarded Newton root refinement (it stops early once every root has converged).
_MAX_ITER = 60
#: Convergence of a root parameter u in [0, 1] (an error du moves a distance by at most |segment| du).
_ROOT_TOL = 1e-14
_TINY = 1e-300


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
# small vector helpers


def _dot(a: Array, b: Array) -> Array:
    return np.einsum("...i,...i->...", a, b)


def _unit(v: Array) -> Array:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), _TINY)


def _perpendicular(n: Array) -> Array:
    """A unit vector perpendicular to each unit vector ``n`` (..., 3)."""
    helper = np.where(
        (np.abs(n[..., 0]) < 0.6)[..., None], np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    )
    return _unit(np.cross(n, helper))


def _take(values: Array, index: NDArray[np.intp], axis: int) -> Array:
    """``values`` picked at ``index`` (one entry per leading position) along ``axis`` (keeps trailing
    dims)."""
    idx = index
    while idx.ndim < values.ndim:
        idx = idx[..., None]
    return np.take_along_axis(values, idx, axis=axis).squeeze(axis)


# ------------------------------------------------------------------------------------------------------------
# real roots in [0, 1] of polynomials of degree <= 4 (rows of coefficients, lowest degree first)


def _poly_eval(coef: Array, x: Array) -> Array:
    """Evaluate rows of ``coef`` (P, k+1) at ``x`` (P, m)."""
    out = np.broadcast_to(coef[:, -1:], x.shape).copy()
    for j in range(coef.shape[1] - 2, -1, -1):
        out = out * x + coef[:, j : j + 1]
    return out


def _poly_deriv(coef: Array) -> Array:
    return coef[:, 1:] * np.arange(1, coef.shape[1], dtype=np.float64)


def _roots_unit(coef: Array, crit: Array | None = None) -> Array:
    """Every real root in [0, 1] where the polynomial changes sign, (P, k) with NaN where there is none.

    Roots of the derivative (``crit``, computed recursively if not given) split [0, 1] into monotone pieces,
    each bracketing at most one root, which safeguarded Newton refines (only the unconverged brackets are
    iterated). Roots of even multiplicity (no sign change) are not returned: callers add the critical points
    as candidates.
    """
    P, k = coef.shape[0], coef.shape[1] - 1
    if k == 1:
        c0, c1 = coef[:, 0], coef[:, 1]
        ok = np.abs(c1) > 0.0
        r = np.where(ok, -c0 / np.where(ok, c1, 1.0), np.nan)
        return np.where((r >= 0.0) & (r <= 1.0), r, np.nan)[:, None]
    dcoef = _poly_deriv(coef)
    if crit is None:
        crit = _roots_unit(dcoef)
    bp = np.sort(
        np.concatenate([np.zeros((P, 1)), np.nan_to_num(crit, nan=1.0), np.ones((P, 1))], axis=1), axis=1
    )
    a, b = bp[:, :-1], bp[:, 1:]
    fa, fb = _poly_eval(coef, a), _poly_eval(coef, b)
    out = np.full((P, k), np.nan)
    out = np.where(fa == 0.0, a, np.where(fb == 0.0, b, out))
    # Active brackets, flattened: a sign change strictly inside.
    act = np.flatnonzero(((fa * fb) < 0.0).ravel())
    rows = act // k
    a, b, fa = a.ravel()[act], b.ravel()[act], fa.ravel()[act]
    x = 0.5 * (a + b)
    flat = out.ravel()
    for _ in range(_MAX_ITER):
        if act.size == 0:
            break
        cf, cd = coef[rows], dcoef[rows]
        fx = _poly_eval(cf, x[:, None])[:, 0]
        dfx = _poly_eval(cd, x[:, None])[:, 0]
        same = np.sign(fx) == np.sign(fa)
        a = np.where(same, x, a)
        fa = np.where(same, fx, fa)
        b = np.where(same, b, x)
        with np.errstate(divide="ignore", invalid="ignore"):
            newton = x - fx / dfx
        ok = np.isfinite(newton) & (newton > a) & (newton < b)
        xn = np.where(ok, newton, 0.5 * (a + b))
        conv = (fx == 0.0) | (np.abs(xn - x) <= _ROOT_TOL) | (b - a <= _ROOT_TOL)
        xn = np.where(fx == 0.0, x, xn)
        flat[act[conv]] = xn[conv]
        keep = ~conv
        act, rows, a, b, fa, x = act[keep], rows[keep], a[keep], b[keep], fa[keep], xn[keep]
    flat[act] = x
    return out


def _critical_and_roots(coef: Array) -> Array:
    """Roots in [0, 1] of ``coef`` together with its critical points there (NaN-padded), (P, 2k - 1)."""
    crit = _roots_unit(_poly_deriv(coef))
    return np.concatenate([_roots_unit(coef, crit), crit], axis=1)


# ------------------------------------------------------------------------------------------------------------
# kernels (every argument aligned over leading dimensions)


def _point_segment(x: Array, a: Array, b: Array) -> tuple[Array, Array]:
    """Distance from points ``x`` to segments ``a b`` (..., 3) and the closest segment points."""
    d = b - a
    dd = _dot(d, d)
    t = np.clip(_dot(x - a, d) / np.where(dd > 0.0, dd, 1.0), 0.0, 1.0)
    y = a + t[..., None] * d
    return np.linalg.norm(x - y, axis=-1), y


def _segment_segment(p1: Array, q1: Array, p2: Array, q2: Array) -> tuple[Array, Array, Array]:
    """Closest points of segments ``p1 q1`` and ``p2 q2`` (..., 3); Ericson, Real-Time Collision Detection
    5.1.9."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = _dot(d1, d1), _dot(d2, d2), _dot(d2, r)
    c, b = _dot(d1, r), _dot(d1, d2)
    a_ok, e_ok = a > 0.0, e > 0.0
    a_s, e_s = np.where(a_ok, a, 1.0), np.where(e_ok, e, 1.0)
    denom = a * e - b * b
    par = denom <= 1e-14 * a_s * e_s
    s = np.where(par, 0.0, np.clip((b * f - c * e) / np.where(par, 1.0, denom), 0.0, 1.0))
    t = (b * s + f) / e_s
    s = np.where(t < 0.0, np.clip(-c / a_s, 0.0, 1.0), np.where(t > 1.0, np.clip((b - c) / a_s, 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    # Zero-length segments are points.
    s = np.where(a_ok, s, 0.0)
    t = np.where(e_ok, np.where(a_ok, t, np.clip(f / e_s, 0.0, 1.0)), 0.0)
    s = np.where(e_ok | ~a_ok, s, np.clip(-c / a_s, 0.0, 1.0))
    x, y = p1 + s[..., None] * d1, p2 + t[..., None] * d2
    dist = np.linalg.norm(x - y, axis=-1)
    # Parallel segments: Ericson's s = 0 choice is exact only after clamping; check the other ends too.
    if np.any(par & a_ok & e_ok):
        cands = [(dist, x, y)]
        for pt, seg_a, seg_b, first in ((q1, p2, q2, True), (p2, p1, q1, False), (q2, p1, q1, False)):
            dd, yy = _point_segment(pt, seg_a, seg_b)
            cands.append((dd, pt, yy) if first else (dd, yy, pt))
        for dd, xx, yy in cands[1:]:
            better = dd < dist
            dist = np.where(better, dd, dist)
            x = np.where(better[..., None], xx, x)
            y = np.where(better[..., None], yy, y)
    return dist, x, y


def _inside(xp: Array, V: Array, nrm: Array) -> NDArray[np.bool_]:
    """Whether in-plane points ``xp`` (..., 3) lie in convex polygons ``V`` (..., K, 3) of normal ``nrm``
    (..., 3)."""
    E = np.roll(V, -1, axis=-2) - V
    cr = _dot(np.cross(E, xp[..., None, :] - V), nrm[..., None, :])
    return np.all(cr >= -INSIDE_TOL * np.linalg.norm(E, axis=-1), axis=-1)


def _point_polygon(x: Array, V: Array, nrm: Array) -> tuple[Array, Array]:
    """Distance from points ``x`` (..., 3) to filled convex polygons ``V`` (..., K, 3), normals (..., 3)."""
    h = _dot(x - V[..., 0, :], nrm)
    xp = x - h[..., None] * nrm
    inside = _inside(xp, V, nrm)
    d_e, y_e = _point_segment(x[..., None, :], V, np.roll(V, -1, axis=-2))
    k = np.argmin(d_e, axis=-1)
    d_edge = _take(d_e, k, -1)
    y_edge = _take(y_e, k, -2)
    return np.where(inside, np.abs(h), d_edge), np.where(inside[..., None], xp, y_edge)


def _point_disc(x: Array, c: Array, n: Array, R: Array) -> tuple[Array, Array]:
    """Distance from points ``x`` to filled discs (c, n, R) and the closest disc points (closed form)."""
    w = x - c
    h = _dot(w, n)
    perp = w - h[..., None] * n
    rho = np.linalg.norm(perp, axis=-1)
    scale = np.where(rho > R, R / np.maximum(rho, _TINY), 1.0)
    y = c + scale[..., None] * perp
    return np.linalg.norm(x - y, axis=-1), y


def _point_circle(p: Array, c: Array, n: Array, R: Array) -> tuple[Array, Array]:
    """Distance from points ``p`` to circle EDGES (c, n, R) and the closest circle points (closed form)."""
    w = p - c
    h = _dot(w, n)
    perp = w - h[..., None] * n
    rho = np.linalg.norm(perp, axis=-1)
    direction = np.where((rho > 0.0)[..., None], perp / np.maximum(rho, _TINY)[..., None], _perpendicular(n))
    y = c + R[..., None] * direction
    return np.sqrt(h * h + (rho - R) ** 2), y


def _circle_segment(c: Array, n: Array, R: Array, a: Array, b: Array) -> tuple[Array, Array, Array]:
    """Distance between circle edges (c, n, R) and segments ``a b`` (P, ...); returns (d, p_circle, p_seg).

    Along the segment p(u) = a + u (b - a) the distance to the circle is g(u)^2 = q(u) - 2 R sqrt(s(u)) + R^2,
    with q = |p - c|^2 and s = its part perpendicular to n (both quadratic in u). g' = 0 means q' sqrt(s) =
    R s', squared q'^2 s - R^2 s'^2 = 0: a quartic in u. The minimum lies at one of its roots, its critical
    points (multiple roots), the ends u = 0, 1, the plane crossing or the foot of the centre; g is evaluated
    exactly at each.
    """
    shape = R.shape
    c, n, a, b = (np.reshape(v, (-1, 3)) for v in (c, n, a, b))
    R = np.reshape(R, -1)
    w0 = a - c
    D = b - a
    h0, h1 = _dot(n, w0), _dot(n, D)
    q0, q1, q2 = _dot(w0, w0), 2.0 * _dot(w0, D), _dot(D, D)
    s0, s1, s2 = q0 - h0 * h0, q1 - 2.0 * h0 * h1, q2 - h1 * h1
    R2 = R * R
    coef = np.stack(
        [
            q1 * q1 * s0 - R2 * s1 * s1,
            q1 * q1 * s1 + 4.0 * q1 * q2 * s0 - 4.0 * R2 * s1 * s2,
            q1 * q1 * s2 + 4.0 * q1 * q2 * s1 + 4.0 * q2 * q2 * s0 - 4.0 * R2 * s2 * s2,
            4.0 * q1 * q2 * s2 + 4.0 * q2 * q2 * s1,
            4.0 * q2 * q2 * s2,
        ],
        axis=1,
    )
    scale = np.max(np.abs(coef), axis=1, keepdims=True)
    coef = coef / np.where(scale > 0.0, scale, 1.0)
    ok_h, ok_q = np.abs(h1) > 0.0, q2 > 0.0
    extra = np.stack(
        [
            np.zeros_like(R),
            np.ones_like(R),
            np.where(ok_h, np.clip(-h0 / np.where(ok_h, h1, 1.0), 0.0, 1.0), 0.0),
            np.where(ok_q, np.clip(-q1 / (2.0 * np.where(ok_q, q2, 1.0)), 0.0, 1.0), 0.0),
        ],
        axis=1,
    )
    u = np.concatenate([extra, _critical_and_roots(coef)], axis=1)
    u = np.where(np.isnan(u), 0.0, u)
    # Rank the candidates on the scalar quadratics; only the winner's points are built in 3D.
    h = h0[:, None] + h1[:, None] * u
    rho = np.sqrt(np.maximum(q0[:, None] + u * (q1[:, None] + u * q2[:, None]) - h * h, 0.0))
    g2 = h * h + (rho - R[:, None]) ** 2
    rows = np.arange(R.shape[0])
    best = u[rows, np.argmin(g2, axis=1)]
    pts = a + best[:, None] * D
    d, yc = _point_circle(pts, c, n, R)
    return d.reshape(shape), yc.reshape(shape + (3,)), pts.reshape(shape + (3,))


def _segment_plane_crossing(a: Array, b: Array, V: Array, nrm: Array) -> tuple[NDArray[np.bool_], Array]:
    """Segments ``a b`` (..., 3) that cross the filled polygons' interiors, and the crossing points."""
    ha = _dot(a - V[..., 0, :], nrm)
    hb = _dot(b - V[..., 0, :], nrm)
    cross = (ha * hb <= 0.0) & (ha != hb)
    t = np.where(cross, ha / np.where(cross, ha - hb, 1.0), 0.0)
    x = a + t[..., None] * (b - a)
    xp = x - _dot(x - V[..., 0, :], nrm)[..., None] * nrm
    return cross & _inside(xp, V, nrm), x


def _circle_polygon(c: Array, n: Array, R: Array, V: Array) -> tuple[Array, Array, Array]:
    """fun_CP kernel: circle edges (P,3),(P,3),(P,) vs filled convex polygons (P,K,3)."""
    nrm = _unit(newell_normal(V))
    V0 = V[:, 0, :]
    d0 = _dot(c - V0, nrm)
    # Direction in the circle's plane that rises fastest along the polygon normal.
    g = nrm - _dot(nrm, n)[:, None] * n
    amp = np.linalg.norm(g, axis=1)
    parallel = amp < PARALLEL_TOL
    udir = np.where(parallel[:, None], _perpendicular(n), g / np.maximum(amp, _TINY)[:, None])
    wdir = np.cross(n, udir)
    Ramp = R * amp

    # Circle vs the edges (closest polygon point on the boundary); a vertex bounds the result for pruning.
    rows = np.arange(R.shape[0])
    d_v, _ = _point_circle(V, c[:, None, :], n[:, None, :], R[:, None])
    best_d, best_x, best_y = _edges_min(_circle_segment, c, n, R, V, d_v.min(axis=1))

    def consider(mask: NDArray[np.bool_], dist: Array, x: Array, y: Array) -> None:
        nonlocal best_d, best_x, best_y
        better = mask & (dist < best_d)
        best_d = np.where(better, dist, best_d)
        best_x = np.where(better[:, None], x, best_x)
        best_y = np.where(better[:, None], y, best_y)

    # Closest polygon point interior: the circle point is a stationary point of its height (c -+ R udir) ...
    for sgn in (-1.0, 1.0):
        x = c + sgn * R[:, None] * udir
        h = d0 + sgn * Ramp
        y = x - h[:, None] * nrm
        consider(~parallel & _inside(y, V, nrm), np.abs(h), x, y)
    # ... or the circle pierces the polygon (distance 0).
    pierce = ~parallel & (np.abs(d0) <= Ramp)
    cos_psi = np.clip(-d0 / np.maximum(Ramp, _TINY), -1.0, 1.0)
    sin_psi = np.sqrt(1.0 - cos_psi * cos_psi)
    for sgn in (-1.0, 1.0):
        x = c + R[:, None] * (cos_psi[:, None] * udir + sgn * sin_psi[:, None] * wdir)
        y = x - _dot(x - V0, nrm)[:, None] * nrm
        consider(pierce & _inside(y, V, nrm), np.zeros_like(R), x, y)

    # Parallel planes: |x - cp| over the polygon fills [dmin, dmax], so the in-plane gap is closed form.
    if np.any(parallel):
        cp = c - d0[:, None] * nrm
        dmin, y0 = _point_polygon(cp, V, nrm)
        far = np.linalg.norm(V - cp[:, None, :], axis=2)
        kf = np.argmax(far, axis=1)
        dmax, vfar = far[rows, kf], V[rows, kf]
        dir_near = np.where((dmin > 0.0)[:, None], (y0 - cp) / np.maximum(dmin, _TINY)[:, None], udir)
        dir_far = np.where((dmax > 0.0)[:, None], (vfar - cp) / np.maximum(dmax, _TINY)[:, None], udir)
        e = vfar - y0
        A, B, C = _dot(e, e), 2.0 * _dot(y0 - cp, e), dmin * dmin - R * R
        tau = np.where(
            A > 0.0, (-B + np.sqrt(np.maximum(B * B - 4.0 * A * C, 0.0))) / (2.0 * np.maximum(A, _TINY)), 0.0
        )
        y_mid = y0 + np.clip(tau, 0.0, 1.0)[:, None] * e
        below, above = R < dmin, R > dmax
        gap = np.where(below, dmin - R, np.where(above, R - dmax, 0.0))
        y = np.where(below[:, None], y0, np.where(above[:, None], vfar, y_mid))
        x = np.where(
            below[:, None],
            c + R[:, None] * dir_near,
            np.where(above[:, None], c + R[:, None] * dir_far, y_mid + d0[:, None] * nrm),
        )
        dist = np.sqrt(d0 * d0 + gap * gap)
        best_d = np.where(parallel, dist, best_d)
        best_x = np.where(parallel[:, None], x, best_x)
        best_y = np.where(parallel[:, None], y, best_y)
    return best_d, best_x, best_y


def _segment_disc(a: Array, b: Array, c: Array, n: Array, R: Array) -> tuple[Array, Array, Array]:
    """Segments ``a b`` vs filled discs, all (..., 3)/(...,); returns (d, p_seg, p_disc)."""
    cands = []
    for end in (a, b):
        d, y = _point_disc(end, c, n, R)
        cands.append((d, end, y))
    d, yc, ys = _circle_segment(c, n, R, a, b)
    cands.append((d, ys, yc))
    ha, hb = _dot(a - c, n), _dot(b - c, n)
    cross = (ha * hb <= 0.0) & (ha != hb)
    t = np.where(cross, ha / np.where(cross, ha - hb, 1.0), 0.0)
    x = a + t[..., None] * (b - a)
    dx, _ = _point_disc(x, c, n, R)
    cands.append((np.where(cross & (dx <= INSIDE_TOL), 0.0, np.inf), x, x))
    return _best(cands)


def _best(cands: list[tuple[Array, Array, Array]]) -> tuple[Array, Array, Array]:
    d, x, y = cands[0]
    for dd, xx, yy in cands[1:]:
        better = dd < d
        d = np.where(better, dd, d)
        x = np.where(better[..., None], xx, x)
        y = np.where(better[..., None], yy, y)
    return d, x, y


def _disc_polygon(c: Array, n: Array, R: Array, V: Array) -> tuple[Array, Array, Array]:
    """Disc vs polygon: the closest pair has a point on the rim or on a polygon edge (both shapes convex,
    planar)."""
    rim = _circle_polygon(c, n, R, V)

    def kernel(c_, n_, R_, a_, b_):
        d, ys, yd = _segment_disc(a_, b_, c_, n_, R_)
        return d, yd, ys

    return _best([rim, _edges_min(kernel, c, n, R, V, rim[0])])


def _edges_min(kernel, c: Array, n: Array, R: Array, V: Array, upper: Array) -> tuple[Array, Array, Array]:
    """Minimum of ``kernel(c, n, R, a, b) -> (d, p_round, p_edge)`` over the polygon edges of ``V`` (P, K, 3).

    Edges whose lower bound (the ball of radius R about c, and the gap to the circle's plane when both ends
    lie on one side) is not below ``upper`` (P,), a distance known to be achieved, cannot be closest and are
    skipped. Returns inf where every edge is skipped.
    """
    P, K = V.shape[0], V.shape[1]
    Vn = np.roll(V, -1, axis=1)
    cb, nb = c[:, None, :], n[:, None, :]
    d_c, _ = _point_segment(cb, V, Vn)
    ha, hb = _dot(V - cb, nb), _dot(Vn - cb, nb)
    gap = np.where(ha * hb > 0.0, np.minimum(np.abs(ha), np.abs(hb)), 0.0)
    lower = np.maximum(d_c - R[:, None], gap)
    pr, pk = np.nonzero(lower <= upper[:, None] * (1.0 + 1e-12) + 1e-15)
    d = np.full((P, K), np.inf)
    x = np.zeros((P, K, 3))
    y = np.zeros((P, K, 3))
    if pr.size:
        d[pr, pk], x[pr, pk], y[pr, pk] = kernel(c[pr], n[pr], R[pr], V[pr, pk], Vn[pr, pk])
    k = np.argmin(d, axis=1)
    rows = np.arange(P)
    return d[rows, k], x[rows, k], y[rows, k]


def _polygon_polygon(Va: Array, Vb: Array) -> tuple[Array, Array, Array]:
    """fun_PP kernel: filled convex polygons (P, Ka, 3) vs (P, Kb, 3)."""
    P, Ka, Kb = Va.shape[0], Va.shape[1], Vb.shape[1]
    na, nb = _unit(newell_normal(Va)), _unit(newell_normal(Vb))
    rows = np.arange(P)
    cands = []
    # Vertices of one against the other's face.
    d, y = _point_polygon(Va, np.repeat(Vb[:, None], Ka, axis=1), np.repeat(nb[:, None], Ka, axis=1))
    k = np.argmin(d, axis=1)
    cands.append((d[rows, k], Va[rows, k], y[rows, k]))
    d, y = _point_polygon(Vb, np.repeat(Va[:, None], Kb, axis=1), np.repeat(na[:, None], Kb, axis=1))
    k = np.argmin(d, axis=1)
    cands.append((d[rows, k], y[rows, k], Vb[rows, k]))
    # Edge against edge.
    a0, a1 = Va[:, :, None, :], np.roll(Va, -1, axis=1)[:, :, None, :]
    b0, b1 = Vb[:, None, :, :], np.roll(Vb, -1, axis=1)[:, None, :, :]
    full = (P, Ka, Kb, 3)
    d, x, y = _segment_segment(*(np.broadcast_to(v, full) for v in (a0, a1, b0, b1)))
    flat = np.argmin(d.reshape(P, -1), axis=1)
    cands.append(
        (d.reshape(P, -1)[rows, flat], x.reshape(P, -1, 3)[rows, flat], y.reshape(P, -1, 3)[rows, flat])
    )
    # An edge of one piercing the other's interior.
    for Vs, Vt, nt in ((Va, Vb, nb), (Vb, Va, na)):
        Ks = Vs.shape[1]
        hit, x = _segment_plane_crossing(
            Vs,
            np.roll(Vs, -1, axis=1),
            np.repeat(Vt[:, None], Ks, axis=1),
            np.repeat(nt[:, None], Ks, axis=1),
        )
        k = np.argmax(hit, axis=1)
        any_hit = hit[rows, k]
        cands.append((np.where(any_hit, 0.0, np.inf), x[rows, k], x[rows, k]))
    return _best(cands)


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
    d, pc, ps = _circle_segment(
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
