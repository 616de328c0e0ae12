"""Private: Eq. 6 compiled with numba, one configuration at a time (the fast path of ``ClearanceModel``).

The numpy pipeline (:mod:`taccs.collision._pipeline`) is the reference: it evaluates every surviving pair of
every configuration in a few large array operations, and the tests compare this path with it to 1e-12. On
this problem (about 200 part x obstacle pairs, of which a handful matter per configuration) that costs more in
array traffic and numpy dispatch than in arithmetic, so here each configuration runs as a branch and bound in
scalar code: the forward kinematics, the capsule lower bound of every pair, then the pairs in increasing order
of ``lower bound - h/2`` until that exceeds ``U``, the least distance found so far (the culling rule of
:mod:`taccs.collision.clearance`: a pair, element or face is skipped only when a lower bound of its distance,
minus the part's h/2, exceeds a distance already attained). The distances are the same closed forms as
:mod:`taccs.geometry.kernels`, written out for one pair.

Containment comes first and in the reference's order (slice centres, obstacle vertices in parts, element
centres, box-face centres; pairs in table order), so a colliding configuration reports the same pair.
"""

from __future__ import annotations

import cmath
import math

import numpy as np
from numba import njit

_TINY = 1e-24
_DEGREE_TOL = 1e-12
PARALLEL_TOL = 1e-12
INSIDE_TOL = 1e-12
CULL_TOL = 1e-9
_OMEGA = complex(math.cos(2 * math.pi / 3), math.sin(2 * math.pi / 3))
_OMEGA2 = _OMEGA * _OMEGA

_JIT = dict(cache=True, nogil=True, error_model="numpy")


@njit(**_JIT)
def _clip(x, lo, hi):
    return min(max(x, lo), hi)


@njit(**_JIT)
def _set3(dst, x0, x1, x2):
    dst[0] = x0
    dst[1] = x1
    dst[2] = x2


@njit(**_JIT)
def _copy3(dst, src):
    dst[0] = src[0]
    dst[1] = src[1]
    dst[2] = src[2]


@njit(**_JIT)
def _any_perp(n0, n1, n2):
    """``kernels.any_perpendicular`` of one unit vector, as three scalars."""
    if abs(n0) < 0.9:
        h0, h1, h2 = 1.0, 0.0, 0.0
    else:
        h0, h1, h2 = 0.0, 1.0, 0.0
    u0 = n1 * h2 - n2 * h1
    u1 = n2 * h0 - n0 * h2
    u2 = n0 * h1 - n1 * h0
    ln = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
    return u0 / ln, u1 / ln, u2 / ln


@njit(**_JIT)
def fk(q, W, W2, wxv, wwv, R, p, E):
    """Cumulative products of exponentials T_k, k = 0..12 (``Robot.joint_transforms``): R (13, 3, 3), p (13,
    3), written in place; E (3, 3) is work space."""
    for i in range(3):
        for j in range(3):
            R[0, i, j] = 1.0 if i == j else 0.0
        p[0, i] = 0.0
    for k in range(12):
        s, c = math.sin(q[k]), math.cos(q[k])
        for i in range(3):
            for j in range(3):
                E[i, j] = (1.0 if i == j else 0.0) + s * W[k, i, j] + (1.0 - c) * W2[k, i, j]
        t0 = wxv[k, 0] - (E[0, 0] * wxv[k, 0] + E[0, 1] * wxv[k, 1] + E[0, 2] * wxv[k, 2]) + q[k] * wwv[k, 0]
        t1 = wxv[k, 1] - (E[1, 0] * wxv[k, 0] + E[1, 1] * wxv[k, 1] + E[1, 2] * wxv[k, 2]) + q[k] * wwv[k, 1]
        t2 = wxv[k, 2] - (E[2, 0] * wxv[k, 0] + E[2, 1] * wxv[k, 1] + E[2, 2] * wxv[k, 2]) + q[k] * wwv[k, 2]
        for i in range(3):
            for j in range(3):
                R[k + 1, i, j] = R[k, i, 0] * E[0, j] + R[k, i, 1] * E[1, j] + R[k, i, 2] * E[2, j]
            p[k + 1, i] = R[k, i, 0] * t0 + R[k, i, 1] * t1 + R[k, i, 2] * t2 + p[k, i]


@njit(**_JIT)
def _xform(R, p, k, x, out):
    for i in range(3):
        out[i] = R[k, i, 0] * x[0] + R[k, i, 1] * x[1] + R[k, i, 2] * x[2] + p[k, i]


@njit(**_JIT)
def _xform_row(R, p, k, X, i, out):
    """out = R_k X[i] + p_k (no array view: views cost reference counting in hot loops)."""
    out[0] = R[k, 0, 0] * X[i, 0] + R[k, 0, 1] * X[i, 1] + R[k, 0, 2] * X[i, 2] + p[k, 0]
    out[1] = R[k, 1, 0] * X[i, 0] + R[k, 1, 1] * X[i, 1] + R[k, 1, 2] * X[i, 2] + p[k, 1]
    out[2] = R[k, 2, 0] * X[i, 0] + R[k, 2, 1] * X[i, 1] + R[k, 2, 2] * X[i, 2] + p[k, 2]


@njit(**_JIT)
def _rot_row(R, k, X, i, out):
    out[0] = R[k, 0, 0] * X[i, 0] + R[k, 0, 1] * X[i, 1] + R[k, 0, 2] * X[i, 2]
    out[1] = R[k, 1, 0] * X[i, 0] + R[k, 1, 1] * X[i, 1] + R[k, 1, 2] * X[i, 2]
    out[2] = R[k, 2, 0] * X[i, 0] + R[k, 2, 1] * X[i, 1] + R[k, 2, 2] * X[i, 2]


@njit(**_JIT)
def _put_row(X, t, x):
    X[t, 0] = x[0]
    X[t, 1] = x[1]
    X[t, 2] = x[2]


@njit(**_JIT)
def _rot(R, k, x, out):
    for i in range(3):
        out[i] = R[k, i, 0] * x[0] + R[k, i, 1] * x[1] + R[k, i, 2] * x[2]


@njit(**_JIT)
def _dist(x, y):
    return math.sqrt((x[0] - y[0]) ** 2 + (x[1] - y[1]) ** 2 + (x[2] - y[2]) ** 2)


@njit(**_JIT)
def segment_segment(p1, q1, p2, q2, x, y):
    """Closest points x, y of segments p1 q1 and p2 q2 (``kernels.segment_segment``); returns the distance."""
    d, s, t = _segseg(p1[0], p1[1], p1[2], q1[0], q1[1], q1[2], p2[0], p2[1], p2[2], q2[0], q2[1], q2[2])
    _set3(x, p1[0] + s * (q1[0] - p1[0]), p1[1] + s * (q1[1] - p1[1]), p1[2] + s * (q1[2] - p1[2]))
    _set3(y, p2[0] + t * (q2[0] - p2[0]), p2[1] + t * (q2[1] - p2[1]), p2[2] + t * (q2[2] - p2[2]))
    return d


@njit(**_JIT)
def _segseg(p10, p11, p12, q10, q11, q12, p20, p21, p22, q20, q21, q22):
    """Distance of segments p1 q1, p2 q2 given by scalars, and the parameters s, t of its closest points."""
    d10, d11, d12 = q10 - p10, q11 - p11, q12 - p12
    d20, d21, d22 = q20 - p20, q21 - p21, q22 - p22
    r0, r1, r2 = p10 - p20, p11 - p21, p12 - p22
    a = d10 * d10 + d11 * d11 + d12 * d12
    e = d20 * d20 + d21 * d21 + d22 * d22
    f = d20 * r0 + d21 * r1 + d22 * r2
    c = d10 * r0 + d11 * r1 + d12 * r2
    b = d10 * d20 + d11 * d21 + d12 * d22
    a_ok, e_ok = a > _TINY, e > _TINY
    a_s = a if a_ok else 1.0
    e_s = e if e_ok else 1.0
    denom = a * e - b * b
    if denom > 1e-12 * a_s * e_s:
        s = _clip((b * f - c * e) / denom, 0.0, 1.0)
    else:
        s = 0.0
    t = (b * s + f) / e_s
    if t < 0.0:
        s = _clip(-c / a_s, 0.0, 1.0)
    elif t > 1.0:
        s = _clip((b - c) / a_s, 0.0, 1.0)
    t = _clip(t, 0.0, 1.0)
    if not a_ok:
        s = 0.0
        t = _clip(f / e_s, 0.0, 1.0)
    if not e_ok:
        t = 0.0
        if a_ok:
            s = _clip(-c / a_s, 0.0, 1.0)
    x0, x1, x2 = p10 + s * d10, p11 + s * d11, p12 + s * d12
    y0, y1, y2 = p20 + t * d20, p21 + t * d21, p22 + t * d22
    return math.sqrt((x0 - y0) ** 2 + (x1 - y1) ** 2 + (x2 - y2) ** 2), s, t


@njit(**_JIT)
def point_segment(x, a, b, y):
    """Distance from x to segment a b (``kernels.point_segment``); y the closest segment point."""
    d0, d1, d2 = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    dd = d0 * d0 + d1 * d1 + d2 * d2
    t = ((x[0] - a[0]) * d0 + (x[1] - a[1]) * d1 + (x[2] - a[2]) * d2) / (dd if dd > _TINY else 1.0)
    t = _clip(t, 0.0, 1.0)
    _set3(y, a[0] + t * d0, a[1] + t * d1, a[2] + t * d2)
    return _dist(x, y)


@njit(**_JIT)
def _inside_face(x, en, ec, f, nv):
    for k in range(nv):
        if en[f, k, 0] * x[0] + en[f, k, 1] * x[1] + en[f, k, 2] * x[2] - ec[f, k] < -INSIDE_TOL:
            return False
    return True


@njit(**_JIT)
def _inside_polygon(x, verts, nv, normal):
    """``kernels.inside_polygon`` for the first nv vertices of ``verts`` (V, 3)."""
    for k in range(nv):
        k1 = k + 1 if k + 1 < nv else 0
        e0 = verts[k1, 0] - verts[k, 0]
        e1 = verts[k1, 1] - verts[k, 1]
        e2 = verts[k1, 2] - verts[k, 2]
        w0, w1, w2 = x[0] - verts[k, 0], x[1] - verts[k, 1], x[2] - verts[k, 2]
        side = (
            (e1 * w2 - e2 * w1) * normal[0]
            + (e2 * w0 - e0 * w2) * normal[1]
            + (e0 * w1 - e1 * w0) * normal[2]
        )
        if side < -INSIDE_TOL:
            return False
    return True


@njit(**_JIT)
def point_polygon(x, verts, nv, normal, offset, y, wk):
    """``kernels.point_polygon``: distance from x to the polygon of the first nv vertices of ``verts``; y its
    closest point; wk (3,) work space."""
    h = normal[0] * x[0] + normal[1] * x[1] + normal[2] * x[2] - offset
    _set3(wk, x[0] - h * normal[0], x[1] - h * normal[1], x[2] - h * normal[2])
    if _inside_polygon(wk, verts, nv, normal):
        _copy3(y, wk)
        return abs(h)
    best = np.inf
    for k in range(nv):
        k1 = k + 1 if k + 1 < nv else 0
        d = point_segment(x, verts[k], verts[k1], wk)
        if d < best:
            best = d
            _copy3(y, wk)
    return best


@njit(**_JIT)
def _quartic_roots(a, b, c, d, out):
    """Real parts of the roots of the monic quartic x^4 + a x^3 + b x^2 + c x + d (``kernels.quartic_roots``),
    into out[5:9]."""
    a = complex(a)
    b = complex(b)
    c = complex(c)
    d = complex(d)
    a2 = a * a
    p = b - 0.375 * a2
    q = c - 0.5 * a * b + 0.125 * a2 * a
    r = d - 0.25 * a * c + 0.0625 * a2 * b - 0.01171875 * a2 * a2
    p2 = p * p
    B, C = 0.25 * p2 - r, -0.125 * q * q
    P = B - p2 / 3.0
    Qc = (2.0 / 27.0) * p2 * p - p * B / 3.0 + C
    disc = cmath.sqrt(0.25 * Qc * Qc + P * P * P / 27.0)
    z1, z2 = -0.5 * Qc + disc, -0.5 * Qc - disc
    u1 = z1 ** (1.0 / 3.0) if z1 != 0 else 0j
    u2 = z2 ** (1.0 / 3.0) if z2 != 0 else 0j
    u = u1 if abs(u1) >= abs(u2) else u2
    v = -P / (3.0 * u) if abs(u) > 1e-300 else 0j
    m0 = u + v - p / 3.0
    m1 = _OMEGA * u + v / _OMEGA - p / 3.0
    m2 = _OMEGA2 * u + v * _OMEGA - p / 3.0
    mm = m0
    if abs(m1) > abs(mm):
        mm = m1
    if abs(m2) > abs(mm):
        mm = m2
    sm = cmath.sqrt(2.0 * mm)
    qs = q / sm if abs(sm) > 1e-300 else 0j
    base = -(2.0 * p + 2.0 * mm)
    t = cmath.sqrt(base - 2.0 * qs)
    out[5] = ((sm + t) / 2.0 - a / 4.0).real
    out[6] = ((sm - t) / 2.0 - a / 4.0).real
    t = cmath.sqrt(base + 2.0 * qs)
    out[7] = ((-sm + t) / 2.0 - a / 4.0).real
    out[8] = ((-sm - t) / 2.0 - a / 4.0).real


@njit(**_JIT)
def _f_of(s, q0, q1, q2, g0, g1, g2, r, r2):
    Q = max(q0 + q1 * s + q2 * s * s, 0.0)
    G = g0 + g1 * s + g2 * s * s
    return max(G - 2.0 * r * math.sqrt(Q) + r2, 0.0)


@njit(**_JIT)
def circle_segment(c, n, r, a, b, x, y, cand):
    """Exact distance between a circle and a segment (``kernels.circle_segment``); x, y its closest points;
    cand (9,) work space."""
    D0, D1, D2 = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    w0, w1, w2 = a[0] - c[0], a[1] - c[1], a[2] - c[2]
    a0 = w0 * n[0] + w1 * n[1] + w2 * n[2]
    a1 = D0 * n[0] + D1 * n[1] + D2 * n[2]
    g0 = w0 * w0 + w1 * w1 + w2 * w2
    g1 = 2.0 * (w0 * D0 + w1 * D1 + w2 * D2)
    g2 = D0 * D0 + D1 * D1 + D2 * D2
    q0, q1, q2 = g0 - a0 * a0, g1 - 2.0 * a0 * a1, g2 - a1 * a1
    q2 = max(q2, 0.0)
    al, be, ga, de = g1, 2.0 * g2, q1, 2.0 * q2
    r2 = r * r
    c0 = be * be * q2
    c1 = 2.0 * al * be * q2 + be * be * q1
    c2 = al * al * q2 + 2.0 * al * be * q1 + be * be * q0 - r2 * de * de
    c3 = al * al * q1 + 2.0 * al * be * q0 - 2.0 * r2 * ga * de
    c4 = al * al * q0 - r2 * ga * ga
    cand[0] = 0.0
    cand[1] = 1.0
    cand[2] = -g1 / (2.0 * g2 if g2 > _TINY else 1.0)
    cand[3] = -a0 / (a1 if abs(a1) > 1e-12 else 1.0)
    cand[4] = -q1 / (2.0 * q2 if q2 > _TINY else 1.0)
    scale = max(abs(c0), abs(c1), abs(c2), abs(c3), abs(c4))
    if abs(c0) > _DEGREE_TOL * (scale if scale > 0 else 1.0):
        _quartic_roots(c1 / c0, c2 / c0, c3 / c0, c4 / c0, cand)
    else:
        cand[5] = cand[6] = cand[7] = cand[8] = 0.0
    s = 0.0
    best = np.inf
    for i in range(9):
        si = _clip(cand[i], 0.0, 1.0)
        v = _f_of(si, q0, q1, q2, g0, g1, g2, r, r2)
        if v < best:
            best, s = v, si
    Q = q0 + q1 * s + q2 * s * s
    sq = math.sqrt(max(Q, _TINY))
    dQ = q1 + 2.0 * q2 * s
    f1 = g1 + 2.0 * g2 * s - r * dQ / sq
    f2 = 2.0 * g2 - r * (2.0 * q2 / sq - dQ * dQ / (2.0 * sq**3))
    step = f1 / f2 if f2 > 0 else 0.0
    s_new = _clip(s - step, 0.0, 1.0)
    if _f_of(s_new, q0, q1, q2, g0, g1, g2, r, r2) < best:
        s = s_new
    _set3(y, a[0] + s * D0, a[1] + s * D1, a[2] + s * D2)
    v0, v1, v2 = y[0] - c[0], y[1] - c[1], y[2] - c[2]
    wn = v0 * n[0] + v1 * n[1] + v2 * n[2]
    v0, v1, v2 = v0 - wn * n[0], v1 - wn * n[1], v2 - wn * n[2]
    lp = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    if lp > 1e-12:
        u0, u1, u2 = v0 / lp, v1 / lp, v2 / lp
    else:
        u0, u1, u2 = _any_perp(n[0], n[1], n[2])
    _set3(x, c[0] + r * u0, c[1] + r * u1, c[2] + r * u2)
    return _dist(x, y)


@njit(**_JIT)
def circle_face_interior(c, n, r, fn, fo, en, ec, f, nv, x, y):
    """``kernels.circle_face_interior`` for face ``f`` (plane ``fn[f] . x = fo[f]``, half-planes in ``en``,
    ``ec``); inf when the closest pair is not interior to the face."""
    n0_, n1_, n2_ = fn[f, 0], fn[f, 1], fn[f, 2]
    hc = n0_ * c[0] + n1_ * c[1] + n2_ * c[2] - fo[f]
    nn = n0_ * n[0] + n1_ * n[1] + n2_ * n[2]
    m0, m1, m2 = n0_ - nn * n[0], n1_ - nn * n[1], n2_ - nn * n[2]
    lmp = math.sqrt(m0 * m0 + m1 * m1 + m2 * m2)
    if lmp < PARALLEL_TOL:
        u0, u1, u2 = _any_perp(n[0], n[1], n[2])
    else:
        u0, u1, u2 = m0 / lmp, m1 / lmp, m2 / lmp
    s = r * lmp
    if abs(hc) <= s:  # the circle crosses the plane: the crossing points
        ca = _clip(-hc / (s if s > 0 else 1.0), -1.0, 1.0)
        sa = math.sqrt(1.0 - ca * ca)
        v0 = n[1] * u2 - n[2] * u1
        v1 = n[2] * u0 - n[0] * u2
        v2 = n[0] * u1 - n[1] * u0
        b0, b1, b2 = c[0] + (r * ca) * u0, c[1] + (r * ca) * u1, c[2] + (r * ca) * u2
        rs = r * sa
        _set3(x, b0 + rs * v0, b1 + rs * v1, b2 + rs * v2)
        if _inside_face(x, en, ec, f, nv):
            _copy3(y, x)
            return 0.0
        _set3(x, b0 - rs * v0, b1 - rs * v1, b2 - rs * v2)
        if _inside_face(x, en, ec, f, nv):
            _copy3(y, x)
            return 0.0
        return np.inf
    sr = r if hc >= 0 else -r
    _set3(x, c[0] - sr * u0, c[1] - sr * u1, c[2] - sr * u2)
    hl = n0_ * x[0] + n1_ * x[1] + n2_ * x[2] - fo[f]
    _set3(y, x[0] - hl * n0_, x[1] - hl * n1_, x[2] - hl * n2_)
    if _inside_face(y, en, ec, f, nv):
        return abs(hc) - s
    return np.inf


@njit(**_JIT)
def point_disc(x, c, n, r, y):
    """Distance from x to a filled disc (``kernels.point_disc``); y its closest disc point."""
    w0, w1, w2 = x[0] - c[0], x[1] - c[1], x[2] - c[2]
    wn = w0 * n[0] + w1 * n[1] + w2 * n[2]
    w0, w1, w2 = w0 - wn * n[0], w1 - wn * n[1], w2 - wn * n[2]
    lp = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    scale = r / (lp if lp > 0 else 1.0) if lp > r else 1.0
    _set3(y, c[0] + scale * w0, c[1] + scale * w1, c[2] + scale * w2)
    return _dist(x, y)


@njit(**_JIT)
def segment_crosses_plane(a, b, c, n, out):
    """Whether segment a b crosses the plane through c with normal n, and where (``out``)."""
    ha = (a[0] - c[0]) * n[0] + (a[1] - c[1]) * n[1] + (a[2] - c[2]) * n[2]
    hb = (b[0] - c[0]) * n[0] + (b[1] - c[1]) * n[1] + (b[2] - c[2]) * n[2]
    crosses = (ha * hb <= 0.0) and (ha != hb)
    t = ha / (ha - hb) if crosses else 0.0
    _set3(out, a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2]))
    return crosses


@njit(**_JIT)
def polygon_polygon(va, na, oa, vb, nvb, nb, ob, x, y, wk):
    """``kernels.polygon_polygon`` of a robot face ``va`` (4, 3) and the first nvb vertices of ``vb``; wk
    (3, 3) work space."""
    best = np.inf
    t1, t2, t3 = wk[0], wk[1], wk[2]
    nva = va.shape[0]
    for k in range(nva):
        d = point_polygon(va[k], vb, nvb, nb, ob, t1, t3)
        if d < best:
            best = d
            _copy3(x, va[k])
            _copy3(y, t1)
    for k in range(nvb):
        d = point_polygon(vb[k], va, nva, na, oa, t1, t3)
        if d < best:
            best = d
            _copy3(x, t1)
            _copy3(y, vb[k])
    for i in range(nva):
        i1 = i + 1 if i + 1 < nva else 0
        for k in range(nvb):
            k1 = k + 1 if k + 1 < nvb else 0
            d = segment_segment(va[i], va[i1], vb[k], vb[k1], t1, t2)
            if d < best:
                best = d
                _copy3(x, t1)
                _copy3(y, t2)
    if best > 0.0:
        for i in range(nva):
            i1 = i + 1 if i + 1 < nva else 0
            if segment_crosses_plane(va[i], va[i1], vb[0], nb, t1) and _inside_polygon(t1, vb, nvb, nb):
                _copy3(x, t1)
                _copy3(y, t1)
                return 0.0
        for k in range(nvb):
            k1 = k + 1 if k + 1 < nvb else 0
            if segment_crosses_plane(vb[k], vb[k1], va[0], na, t1) and _inside_polygon(t1, va, nva, na):
                _copy3(x, t1)
                _copy3(y, t1)
                return 0.0
    return best


@njit(**_JIT)
def _heights(x, fn, fo, fs, fc, out):
    """Plane heights ``normal . x - offset`` of faces fs .. fs + fc - 1 into out; returns their maximum."""
    hmax = -np.inf
    for f in range(fc):
        h = fn[fs + f, 0] * x[0] + fn[fs + f, 1] * x[1] + fn[fs + f, 2] * x[2] - fo[fs + f]
        out[f] = h
        if h > hmax:
            hmax = h
    return hmax


@njit(**_JIT)
def _broad(
    qt,
    W,
    W2,
    wxv,
    wwv,
    p_k,
    p_seg_a,
    p_seg_b,
    half_h,
    ap_p,
    ap_o,
    ap_radii,
    o_seg_a,
    o_seg_b,
    R,
    p,
    E,
    A,
    B,
    lb,
    key,
    x,
):
    """Forward kinematics of one configuration into R, p; part axis segments A, B; the capsule lower bound
    ``lb`` of every pair and its ``key = lb - h/2``. Returns the least key."""
    fk(qt, W, W2, wxv, wwv, R, p, E)
    for pi in range(p_k.shape[0]):
        _xform_row(R, p, p_k[pi], p_seg_a, pi, x)
        _put_row(A, pi, x)
        _xform_row(R, p, p_k[pi], p_seg_b, pi, x)
        _put_row(B, pi, x)
    kmin = np.inf
    for a in range(ap_p.shape[0]):
        pi, oi = ap_p[a], ap_o[a]
        ds = _segseg(
            A[pi, 0], A[pi, 1], A[pi, 2], B[pi, 0], B[pi, 1], B[pi, 2],
            o_seg_a[oi, 0], o_seg_a[oi, 1], o_seg_a[oi, 2], o_seg_b[oi, 0], o_seg_b[oi, 1], o_seg_b[oi, 2],
        )[0]  # fmt: skip
        lb[a] = ds - ap_radii[a]
        key[a] = lb[a] - half_h[pi]
        kmin = min(kmin, key[a])
    return kmin


@njit(**_JIT)
def _contained(
    t,
    R,
    p,
    A,
    B,
    lb,
    p_k,
    p_R0,
    p_o0,
    p_is_box,
    p_n_int,
    p_half,
    p_rad2,
    ap_p,
    ap_o,
    o_fstart,
    o_fcount,
    o_vstart,
    o_vcount,
    vertices,
    fn,
    fo,
    r_start,
    r_count,
    r_centre,
    r_k,
    e_start,
    e_count,
    e_verts,
    e_k,
    xr,
    yo,
    c,
    ev,
    Rp,
    sd,
):
    """Containment in configuration t, in the reference's order (slice centres inside obstacles, obstacle
    vertices inside robot parts, element centres inside obstacles: round elements, then box faces; pairs in
    table order): the (part, obstacle) of the first one found, its point written to xr[t] and yo[t]; (-1, -1)
    if none. Only pairs whose capsules overlap (lb <= 0) can have one."""
    n_pairs = ap_p.shape[0]
    for a in range(n_pairs):
        if lb[a] > 0.0 or p_is_box[ap_p[a]]:
            continue
        pi, oi = ap_p[a], ap_o[a]
        t_in, t_out = -np.inf, np.inf
        for f in range(o_fstart[oi], o_fstart[oi] + o_fcount[oi]):
            ha = fn[f, 0] * A[pi, 0] + fn[f, 1] * A[pi, 1] + fn[f, 2] * A[pi, 2] - fo[f]
            hb = fn[f, 0] * B[pi, 0] + fn[f, 1] * B[pi, 1] + fn[f, 2] * B[pi, 2] - fo[f]
            dh = hb - ha
            if dh < 0:
                t_in = max(t_in, -ha / dh)
            elif dh == 0 and ha > 0:
                t_in = np.inf
            elif dh > 0:
                t_out = min(t_out, -ha / dh)
        t_in, t_out = max(t_in, 0.0), min(t_out, 1.0)
        ni = p_n_int[pi]
        if t_in > t_out:
            continue
        kk = np.ceil(t_in * ni)
        if kk <= t_out * ni:
            for i in range(3):
                c[i] = A[pi, i] + (kk / ni) * (B[pi, i] - A[pi, i])
            _put_row(xr, t, c)
            _put_row(yo, t, c)
            return pi, oi
    for a in range(n_pairs):
        if lb[a] > 0.0:
            continue
        pi, oi = ap_p[a], ap_o[a]
        k = p_k[pi]
        # The part's frame: Rp = R_k R0, pp = R_k o0 + p_k; loc = Rp^T (x - pp).
        _xform(R, p, k, p_o0[pi], c)
        for i in range(3):
            for j in range(3):
                Rp[j, i] = (
                    R[k, j, 0] * p_R0[pi, 0, i] + R[k, j, 1] * p_R0[pi, 1, i] + R[k, j, 2] * p_R0[pi, 2, i]
                )
        hf0, hf1, hf2 = p_half[pi, 0], p_half[pi, 1], p_half[pi, 2]
        for vi in range(o_vstart[oi], o_vstart[oi] + o_vcount[oi]):
            n0, n1, n2 = vertices[vi, 0] - c[0], vertices[vi, 1] - c[1], vertices[vi, 2] - c[2]
            if n0 * n0 + n1 * n1 + n2 * n2 > p_rad2[pi]:
                continue  # outside the part's bounding sphere (p_rad2 has a margin for round-off)
            l0 = (Rp[0, 0] * n0 + Rp[1, 0] * n1) + Rp[2, 0] * n2
            l1 = (Rp[0, 1] * n0 + Rp[1, 1] * n1) + Rp[2, 1] * n2
            l2 = (Rp[0, 2] * n0 + Rp[1, 2] * n1) + Rp[2, 2] * n2
            if p_is_box[pi]:
                inside = abs(l0) <= hf0 and abs(l1) <= hf1 and abs(l2) <= hf2
            else:
                inside = abs(l2) <= hf2 and math.hypot(l0, l1) <= hf0
            if inside:
                _put_row(xr, t, vertices[vi])
                _put_row(yo, t, vertices[vi])
                return pi, oi
    for a in range(n_pairs):
        if lb[a] > 0.0:
            continue
        pi, oi = ap_p[a], ap_o[a]
        for e in range(r_start[pi], r_start[pi] + r_count[pi]):
            _xform_row(R, p, r_k[e], r_centre, e, c)
            if _heights(c, fn, fo, o_fstart[oi], o_fcount[oi], sd) <= 0.0:
                _put_row(xr, t, c)
                _put_row(yo, t, c)
                return pi, oi
    for a in range(n_pairs):
        if lb[a] > 0.0:
            continue
        pi, oi = ap_p[a], ap_o[a]
        for e in range(e_start[pi], e_start[pi] + e_count[pi]):
            for v in range(4):
                _xform(R, p, e_k[e], e_verts[e, v], ev[v])
            for i in range(3):
                c[i] = (ev[0, i] + ev[1, i] + ev[2, i] + ev[3, i]) / 4.0
            if _heights(c, fn, fo, o_fstart[oi], o_fcount[oi], sd) <= 0.0:
                _put_row(xr, t, c)
                _put_row(yo, t, c)
                return pi, oi
    return -1, -1


@njit(**_JIT)
def evaluate_batch(
    q,
    cap,
    W,
    W2,
    wxv,
    wwv,
    p_k,
    p_seg_a,
    p_seg_b,
    half_h,
    p_R0,
    p_o0,
    p_is_box,
    p_n_int,
    p_half,
    p_rad2,
    ap_p,
    ap_o,
    ap_radii,
    o_seg_a,
    o_seg_b,
    o_fstart,
    o_fcount,
    o_vstart,
    o_vcount,
    vertices,
    fn,
    fo,
    f_nv,
    f_verts,
    f_en,
    f_ec,
    f_enu,
    f_ecu,
    f_nbr,
    r_start,
    r_count,
    r_centre,
    r_normal,
    r_radius,
    r_is_disc,
    r_k,
    e_start,
    e_count,
    e_verts,
    e_k,
    dist,
    lower,
    part,
    obst,
    xr,
    yo,
):
    """DI, lower bound, pair and closest points of each configuration of q (N, 12), into the outputs."""
    n_cfg = q.shape[0]
    n_parts = p_k.shape[0]
    n_pairs = ap_p.shape[0]
    f_max = 1
    for o in range(o_fcount.shape[0]):
        f_max = max(f_max, o_fcount[o])
    R = np.empty((13, 3, 3))
    p = np.empty((13, 3))
    E = np.empty((3, 3))
    wk = np.empty((3, 3))
    cand = np.empty(9)
    done = np.zeros(n_pairs, dtype=np.bool_)
    A = np.empty((n_parts, 3))
    B = np.empty((n_parts, 3))
    lb = np.empty(n_pairs)
    key = np.empty(n_pairs)
    sd = np.empty(f_max)
    status = np.zeros(f_max, dtype=np.int8)
    x, y = np.empty(3), np.empty(3)
    c, nr = np.empty(3), np.empty(3)
    ev = np.empty((4, 3))
    Rp = np.empty((3, 3))
    ne_max = 1
    for pi in range(n_parts):
        ne_max = max(ne_max, r_count[pi])
    elb = np.empty(ne_max)
    edone = np.zeros(ne_max, dtype=np.bool_)
    va, vb = np.empty(3), np.empty(3)
    na = np.empty(3)
    nan = np.nan
    for t in range(n_cfg):
        _broad(
            q[t], W, W2, wxv, wwv, p_k, p_seg_a, p_seg_b, half_h, ap_p, ap_o, ap_radii, o_seg_a, o_seg_b, R,
            p, E, A, B, lb, key, x
        )  # fmt: skip
        best = np.inf
        low = np.inf
        for i in range(3):
            xr[t, i] = nan
            yo[t, i] = nan
        bp, bo = _contained(
            t, R, p, A, B, lb, p_k, p_R0, p_o0, p_is_box, p_n_int, p_half, p_rad2, ap_p, ap_o, o_fstart,
            o_fcount, o_vstart, o_vcount, vertices, fn, fo, r_start, r_count, r_centre, r_k, e_start,
            e_count, e_verts, e_k, xr, yo, c, ev, Rp, sd
        )  # fmt: skip
        if bp >= 0:
            dist[t], lower[t], part[t], obst[t] = 0.0, 0.0, bp, bo
            continue
        # ---- branch and bound over the pairs in increasing order of lb - h/2.
        U = cap + CULL_TOL
        for i in range(n_pairs):
            done[i] = False
        while best > 0.0:
            # The next pair in increasing order of lb - h/2 (a handful are visited: no full sort).
            a = -1
            kmin = np.inf
            for i in range(n_pairs):
                if not done[i] and key[i] < kmin:
                    kmin, a = key[i], i
            if a < 0 or kmin > U:
                break
            done[a] = True
            pi, oi = ap_p[a], ap_o[a]
            hh = half_h[pi]
            fs, fc = o_fstart[oi], o_fcount[oi]
            # Round elements (slice circles, end discs), in increasing order of a plane lower bound: over
            # the face plane the centre is highest above (height h), the circle's lowest point is at
            # h - r sin(angle of the normals). The nearest first makes U tight at once, and the rest are
            # culled together as soon as that bound exceeds U.
            e0, ne = r_start[pi], r_count[pi]
            for i in range(ne):
                e = e0 + i
                _xform_row(R, p, r_k[e], r_centre, e, c)
                hmax = -np.inf
                fm = fs
                for f in range(fs, fs + fc):
                    h = fn[f, 0] * c[0] + fn[f, 1] * c[1] + fn[f, 2] * c[2] - fo[f]
                    if h > hmax:
                        hmax, fm = h, f
                _rot_row(R, r_k[e], r_normal, e, nr)
                cosang = fn[fm, 0] * nr[0] + fn[fm, 1] * nr[1] + fn[fm, 2] * nr[2]
                elb[i] = hmax - r_radius[e] * math.sqrt(max(1.0 - cosang * cosang, 0.0))
                edone[i] = False
            for _ in range(ne):
                i = -1
                lmin = np.inf
                for j in range(ne):
                    if not edone[j] and elb[j] < lmin:
                        lmin, i = elb[j], j
                if i < 0 or lmin - hh > U:
                    break
                edone[i] = True
                e = e0 + i
                r = r_radius[e]
                _xform_row(R, p, r_k[e], r_centre, e, c)
                _rot_row(R, r_k[e], r_normal, e, nr)
                _heights(c, fn, fo, fs, fc, sd)
                # Interiors of the faces that can see the element.
                for fl in range(fc):
                    f = fs + fl
                    cosang = fn[f, 0] * nr[0] + fn[f, 1] * nr[1] + fn[f, 2] * nr[2]
                    s = r * math.sqrt(max(1.0 - cosang * cosang, 0.0))
                    if sd[fl] + s < 0.0:
                        status[fl] = 0
                        continue
                    status[fl] = 3
                    if max(abs(sd[fl]) - s, 0.0) - hh > U:
                        continue
                    out = -np.inf
                    for k in range(f_nv[f]):
                        o_ = f_ecu[f, k] - (
                            f_enu[f, k, 0] * c[0] + f_enu[f, k, 1] * c[1] + f_enu[f, k, 2] * c[2]
                        )
                        if o_ > out:
                            out = o_
                    face_lb = math.sqrt(sd[fl] ** 2 + max(out, 0.0) ** 2) - r
                    if face_lb - hh > U:
                        continue
                    d = circle_face_interior(c, nr, r, fn, fo, f_en, f_ec, f, f_nv[f], x, y)
                    if math.isfinite(d):
                        status[fl] = 2
                        low = min(low, max(d - hh, 0.0))
                        if d < best:
                            best, bp, bo = d, pi, oi
                            _put_row(xr, t, x)
                            _put_row(yo, t, y)
                        U = min(U, d + CULL_TOL)
                    else:
                        status[fl] = 1
                # Edges of the faces whose interior does not hold the closest point (each shared edge once).
                for fl in range(fc):
                    if status[fl] != 1 and not (r_is_disc[e] and status[fl] == 2):
                        continue
                    f = fs + fl
                    nv = f_nv[f]
                    if status[fl] == 1:
                        for k in range(nv):
                            nb_ = f_nbr[f, k]
                            st = status[nb_]
                            if not (st == 0 or (st == 1 and nb_ > fl)):
                                continue
                            k1 = k + 1 if k + 1 < nv else 0
                            _set3(va, f_verts[f, k, 0], f_verts[f, k, 1], f_verts[f, k, 2])
                            _set3(vb, f_verts[f, k1, 0], f_verts[f, k1, 1], f_verts[f, k1, 2])
                            de = point_segment(c, va, vb, x)
                            far_end = max(
                                math.sqrt((va[0] - c[0]) ** 2 + (va[1] - c[1]) ** 2 + (va[2] - c[2]) ** 2),
                                math.sqrt((vb[0] - c[0]) ** 2 + (vb[1] - c[1]) ** 2 + (vb[2] - c[2]) ** 2),
                            )
                            if max(de - r, r - far_end) - hh > U:
                                continue
                            d = circle_segment(c, nr, r, va, vb, x, y, cand)
                            low = min(low, max(d - hh, 0.0))
                            if d < best:
                                best, bp, bo = d, pi, oi
                                _put_row(xr, t, x)
                                _put_row(yo, t, y)
                            U = min(U, d + CULL_TOL)
                    if r_is_disc[e]:
                        # The disc's interior against the face's vertices, and edges piercing it.
                        for k in range(nv):
                            k1 = k + 1 if k + 1 < nv else 0
                            _set3(va, f_verts[f, k, 0], f_verts[f, k, 1], f_verts[f, k, 2])
                            _set3(vb, f_verts[f, k1, 0], f_verts[f, k1, 1], f_verts[f, k1, 2])
                            d = point_disc(va, c, nr, r, x)
                            low = min(low, max(d - hh, 0.0))
                            if d < best:
                                best, bp, bo = d, pi, oi
                                _put_row(xr, t, x)
                                _put_row(yo, t, va)
                            U = min(U, d + CULL_TOL)
                            if segment_crosses_plane(va, vb, c, nr, y):
                                if (
                                    math.sqrt((y[0] - c[0]) ** 2 + (y[1] - c[1]) ** 2 + (y[2] - c[2]) ** 2)
                                    <= r
                                ):
                                    low = 0.0
                                    if best > 0.0:
                                        best, bp, bo = 0.0, pi, oi
                                        _put_row(xr, t, y)
                                        _put_row(yo, t, y)
                                    U = min(U, CULL_TOL)
            # Faces of robot boxes against obstacle faces (fun_PP).
            for e in range(e_start[pi], e_start[pi] + e_count[pi]):
                for v in range(4):
                    _xform(R, p, e_k[e], e_verts[e, v], ev[v])
                for i in range(3):
                    c[i] = (ev[0, i] + ev[1, i] + ev[2, i] + ev[3, i]) / 4.0
                rad = 0.0
                for v in range(4):
                    rad = max(
                        rad,
                        math.sqrt((ev[v, 0] - c[0]) ** 2 + (ev[v, 1] - c[1]) ** 2 + (ev[v, 2] - c[2]) ** 2),
                    )
                hmax = _heights(c, fn, fo, fs, fc, sd)
                if hmax - rad > U:
                    continue
                a0, a1, a2 = ev[1, 0] - ev[0, 0], ev[1, 1] - ev[0, 1], ev[1, 2] - ev[0, 2]
                b0, b1, b2 = ev[2, 0] - ev[0, 0], ev[2, 1] - ev[0, 1], ev[2, 2] - ev[0, 2]
                n0, n1, n2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
                ln = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
                _set3(na, n0 / ln, n1 / ln, n2 / ln)
                oa = na[0] * ev[0, 0] + na[1] * ev[0, 1] + na[2] * ev[0, 2]
                for fl in range(fc):
                    if not (sd[fl] > -rad and sd[fl] - rad <= U):
                        continue
                    f = fs + fl
                    d = polygon_polygon(ev, na, oa, f_verts[f], f_nv[f], fn[f], fo[f], x, y, wk)
                    low = min(low, max(d, 0.0))
                    if d < best:
                        best, bp, bo = d, pi, oi
                        _put_row(xr, t, x)
                        _put_row(yo, t, y)
                    U = min(U, d + CULL_TOL)
        dist[t] = min(best, cap)
        lower[t] = min(low, cap)
        part[t], obst[t] = bp, bo


@njit(**_JIT)
def screen_batch(
    q,
    cap,
    W,
    W2,
    wxv,
    wwv,
    p_k,
    p_seg_a,
    p_seg_b,
    half_h,
    p_R0,
    p_o0,
    p_is_box,
    p_n_int,
    p_half,
    p_rad2,
    ap_p,
    ap_o,
    ap_radii,
    o_seg_a,
    o_seg_b,
    o_fstart,
    o_fcount,
    o_vstart,
    o_vcount,
    vertices,
    fn,
    fo,
    f_nv,
    f_verts,
    f_en,
    f_ec,
    f_enu,
    f_ecu,
    f_nbr,
    r_start,
    r_count,
    r_centre,
    r_normal,
    r_radius,
    r_is_disc,
    r_k,
    e_start,
    e_count,
    e_verts,
    e_k,
    dist,
    lower,
    part,
    obst,
    xr,
    yo,
    decided,
):
    """The first stages of :func:`evaluate_batch` alone (it compiles in a fraction of the time, so that a
    cold cache gets it first): the results of the configurations decided by containment or by every pair's
    capsule bound exceeding the cap, into the outputs, and ``decided[t]``; the others are left to a full
    evaluation."""
    n_parts = p_k.shape[0]
    n_pairs = ap_p.shape[0]
    f_max = 1
    for o in range(o_fcount.shape[0]):
        f_max = max(f_max, o_fcount[o])
    R = np.empty((13, 3, 3))
    p = np.empty((13, 3))
    E = np.empty((3, 3))
    A = np.empty((n_parts, 3))
    B = np.empty((n_parts, 3))
    lb = np.empty(n_pairs)
    key = np.empty(n_pairs)
    sd = np.empty(f_max)
    x, c = np.empty(3), np.empty(3)
    ev = np.empty((4, 3))
    Rp = np.empty((3, 3))
    for t in range(q.shape[0]):
        kmin = _broad(
            q[t], W, W2, wxv, wwv, p_k, p_seg_a, p_seg_b, half_h, ap_p, ap_o, ap_radii, o_seg_a, o_seg_b, R,
            p, E, A, B, lb, key, x
        )  # fmt: skip
        for i in range(3):
            xr[t, i] = np.nan
            yo[t, i] = np.nan
        bp, bo = _contained(
            t, R, p, A, B, lb, p_k, p_R0, p_o0, p_is_box, p_n_int, p_half, p_rad2, ap_p, ap_o, o_fstart,
            o_fcount, o_vstart, o_vcount, vertices, fn, fo, r_start, r_count, r_centre, r_k, e_start,
            e_count, e_verts, e_k, xr, yo, c, ev, Rp, sd
        )  # fmt: skip
        decided[t] = True
        if bp >= 0:
            dist[t], lower[t], part[t], obst[t] = 0.0, 0.0, bp, bo
        elif kmin > cap + CULL_TOL:  # every pair culled, as evaluate_batch would
            dist[t], lower[t], part[t], obst[t] = cap, cap, -1, -1
        else:
            decided[t] = False
