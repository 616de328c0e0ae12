"""Private: the batched evaluation of Eq. 6 behind :class:`taccs.collision.clearance.ClearanceModel`.

Phases (each vectorised over every surviving pair of every configuration). The distances are those of
:mod:`taccs.geometry.kernels`, the kernels behind the public ``fun_CP`` / ``fun_DP`` / ``fun_PP``; all
per-case tables (element arrays in frame 1 at home, the checked part x obstacle pairs, face half-planes) are
built once by the :class:`~taccs.collision.clearance.ClearanceModel`, so a call validates nothing.

1. Broad phase: bounding capsules of robot parts x obstacles; an upper bound U of DI per configuration from
   its pair of closest capsules (large batches first cut the pairs with bounding spheres).
2. Containment: element centres inside obstacle polytopes, obstacle vertices inside robot parts. A
   configuration with a containment is in collision (DI = lower bound = 0) and leaves the pipeline.
3. Element x face pairs that can see each other and are not already farther than U: the closest point to a
   face's interior (exact when it projects into the face), robot box faces against faces (``fun_PP``);
   U shrinks.
4. Circles against face edges (the quartic of :func:`~taccs.geometry.kernels.circle_segment`), disc
   interiors against face vertices and edges.

Culling rule (see :mod:`taccs.collision.clearance`): skip only what has ``lower bound - h/2 > U``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from taccs.geometry import kernels as K

#: Added to U before culling, so round-off cannot cull the pair that attains U [m].
CULL_TOL = 1e-9
#: Subtracted from the sphere-capsule lower bounds of the broad phase, for their round-off [m].
BROAD_SLACK = 1e-6
#: Above this many (configuration, part x obstacle) pairs, a call first culls them with bounding spheres
#: (fewer capsule distances); below it, the capsule distances of all pairs cost less than that step.
SPHERE_PREFILTER = 2000
#: Least number of round elements for which the extra tightening of U (:func:`_tighten`) pays for itself;
#: below it the element x face pairs it would cull cost less than the tightening.
TIGHTEN_MIN = 256
#: Corner signs of a box (8, 3).
_CORNERS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)


class Candidates:
    """Collects (config, part, obstacle, distance, h/2, robot point, obstacle point) from the kernels."""

    def __init__(self) -> None:
        self.items: list[tuple[NDArray, ...]] = []

    def add(self, n, p, o, d, half_h, x, y) -> None:
        if len(d):
            self.items.append((n, p, o, d, half_h, x, y))

    def cat(self):
        if not self.items:
            z = np.zeros(0)
            return (z.astype(np.intp),) * 3 + (z, z, np.zeros((0, 3)), np.zeros((0, 3)))
        return tuple(np.concatenate(col) for col in zip(*self.items, strict=True))


def expand(start: NDArray[np.intp], count: NDArray[np.intp]) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """For rows with ``count`` items from ``start``: (row of each item, item index)."""
    rows = np.repeat(np.arange(len(count)), count)
    offs = np.cumsum(count) - count
    return rows, start[rows] + np.arange(rows.size) - offs[rows]


def part_frames(m, R, p, n_idx, p_idx):
    """Rotation (M, 3, 3) and origin (M, 3) of parts ``p_idx`` in configurations ``n_idx``."""
    k = m.p_k[p_idx]
    Rk = R[n_idx, k]
    return Rk @ m.p_R0[p_idx], p[n_idx, k] + np.einsum("mij,mj->mi", Rk, m.p_o0[p_idx])


def plane_heights(m, oi, x, offsets: bool = True):
    """``normals_f . x_i - offset_f`` for the faces of each row's obstacle ``oi`` (M,), points ``x`` (M, 3):
    shape (M, F_max), ``-inf`` past an obstacle's last face. One product against every face of the scene,
    then a gather of each row's own faces."""
    h = x @ m.face_normal_ext.T
    if offsets:
        h -= m.face_offset_ext
    else:
        h[:, -1] = -np.inf
    return np.take_along_axis(h, m.o_face_cols[oi], axis=1)


def evaluate(m, q: NDArray[np.float64], cap: float):
    """Candidates (config, part, obstacle, distance, h/2, points) of configurations ``q`` (N, 12) [rad]; the
    caller reduces them to DI, the lower bound and the pair."""
    env, sc = m.env, m.scene
    n_cfg = q.shape[0]
    R, p = env.transforms(q)
    half_h = m.half_h
    # ---- 1. broad phase: part capsules against obstacle capsules.
    Rg, pg = R[:, m.p_k], p[:, m.p_k]
    A = K.matvec(Rg, env.part_seg_a) + pg
    B = K.matvec(Rg, env.part_seg_b) + pg
    n_pairs = len(m.ap_p)
    U = np.full(n_cfg, cap + CULL_TOL)
    if n_cfg * n_pairs > SPHERE_PREFILTER:
        # Many pairs: first cut them with part bounding spheres against obstacle capsules, at the cap and at a
        # first upper bound U from each configuration's pair of the least sphere bound. Point (sphere centre)
        # to segment by matrix products: |mid - a - t d|^2 = |mid - a|^2 - 2 t (mid - a).d + t^2 |d|^2, with
        # no (N, P, O, 3) intermediate. Round-off is covered by BROAD_SLACK.
        mid = 0.5 * (A + B)
        rel_d = mid @ m.o_seg_d.T - m.o_seg_ad
        rel2 = K.dot(mid, mid)[:, :, None] - 2.0 * (mid @ sc.seg_a.T) + m.o_seg_aa
        t = np.minimum(np.maximum(rel_d * m.o_seg_inv_len2, 0.0), 1.0)
        gap2 = rel2 - t * (2.0 * rel_d - t * m.o_seg_len2)
        lb_s = np.sqrt(np.maximum(gap2, 0.0)) - m.p_sphere_r[None, :, None] - sc.seg_radius - BROAD_SLACK
        lb_s = lb_s.reshape(n_cfg, -1)[:, m.ap_flat]
        rows = np.arange(n_cfg)
        first = np.argmin(lb_s, axis=1)
        pi, oi = m.ap_p[first], m.ap_o[first]
        _, xa, xb = K.segment_segment(A[rows, pi], B[rows, pi], sc.seg_a[oi], sc.seg_b[oi])
        U = np.minimum(_upper_bound(m, R, p, rows, pi, oi, xa, xb, half_h), cap) + CULL_TOL
        n_idx, a_idx = np.nonzero(lb_s - m.ap_half_h <= U[:, None])
    else:
        n_idx = np.repeat(np.arange(n_cfg), n_pairs)
        a_idx = np.tile(np.arange(n_pairs), n_cfg)
    p_idx, o_idx = m.ap_p[a_idx], m.ap_o[a_idx]
    ds, xa, xb = K.segment_segment(A[n_idx, p_idx], B[n_idx, p_idx], sc.seg_a[o_idx], sc.seg_b[o_idx])
    lb = ds - m.ap_radii[a_idx]
    # An upper bound of DI from each configuration's pair with the closest capsules (often much tighter).
    if len(lb):
        dense = np.full((n_cfg, n_pairs), np.inf)
        dense[n_idx, a_idx] = lb
        pos = np.zeros((n_cfg, n_pairs), dtype=np.intp)
        pos[n_idx, a_idx] = np.arange(len(lb))
        best = np.argmin(dense, axis=1)
        rows = np.flatnonzero(np.isfinite(dense[np.arange(n_cfg), best]))
        j = pos[rows, best[rows]]
        ub = _upper_bound(m, R, p, rows, p_idx[j], o_idx[j], xa[j], xb[j], half_h)
        U[rows] = np.minimum(U[rows], ub + CULL_TOL)
    sel = lb - half_h[p_idx] <= U[n_idx]
    n_idx, p_idx, o_idx, lb = n_idx[sel], p_idx[sel], o_idx[sel], lb[sel]
    cands = Candidates()
    # ---- 2. containment
    overlap = lb <= 0.0
    on, op, oo = n_idx[overlap], p_idx[overlap], o_idx[overlap]
    _slice_centres_inside(m, A[on, op], B[on, op], on, op, oo, half_h, cands)
    hit = np.zeros(n_cfg, dtype=bool)
    for item in cands.items:
        hit[item[0]] = True
    # A configuration with a slice centre inside needs no other test: that candidate comes first.
    rest = ~hit[on]
    _obstacle_vertices_in_parts(m, R, p, on[rest], op[rest], oo[rest], cands)
    for item in cands.items:
        hit[item[0]] = True
    live = ~hit[n_idx]
    n_idx, p_idx, o_idx = n_idx[live], p_idx[live], o_idx[live]
    rnd = _round_setup(m, R, p, n_idx, p_idx, o_idx, half_h, cands)
    fce = _face_setup(m, R, p, n_idx, p_idx, o_idx, cands)
    for item in cands.items:
        hit[item[0]] = True
    U[hit] = 0.0
    # ---- 3. interiors (and robot faces), 4. edges and disc interiors
    if rnd is not None:
        _round_faces(m, rnd, U, hit, cands)
    if fce is not None:
        _face_faces(m, fce, U, hit, cands)
    return cands


def _upper_bound(m, R, p, rows, pi, oi, xa, xb, half_h):
    """Distance between an envelope point and an obstacle-surface point of the part ``pi`` x obstacle ``oi``
    pair of each configuration (a valid upper bound of DI), shape (N,); ``xa``, ``xb`` are the closest points
    of their bounding-capsule segments."""
    Rp, pp = part_frames(m, R, p, rows, pi)
    is_box = m.p_is_box[pi]
    # Robot point: on the slice circle nearest xa, towards xb (a cylinder); the corner nearest xb (a box).
    axis = Rp[:, :, 2]
    t = np.einsum("mi,mi->m", xa - pp, axis)
    h = np.where(is_box, 1.0, 2.0 * half_h[pi])
    half_len = m.p_half[pi, 2]
    t = np.clip(np.round((t + half_len) / h) * h - half_len, -half_len, half_len)
    c = pp + t[:, None] * axis
    w = xb - c
    w -= np.einsum("mi,mi->m", w, axis)[:, None] * axis
    lw = K.norm(w)
    dirs = np.where((lw > 1e-12)[:, None], w / np.maximum(lw, 1e-12)[:, None], Rp[:, :, 0])
    x = c + m.p_half[pi, 0][:, None] * dirs
    if is_box.any():
        b = np.flatnonzero(is_box)
        pts = pp[b, None] + np.einsum("mij,mkj->mki", Rp[b], _CORNERS[None] * m.p_half[pi[b]][:, None, :])
        x[b] = pts[np.arange(len(b)), np.argmin(np.linalg.norm(pts - xb[b, None], axis=2), axis=1)]
    # Obstacle point: where the ray from an interior point towards x leaves the polytope.
    origin = np.where(m.o_axis_inside[oi][:, None], xb, m.o_centre[oi])
    d = x - origin
    nrm, off = m.scene.obs_normals[oi], m.scene.obs_offsets[oi]
    nd = np.einsum("mfi,mi->mf", nrm, d)
    gap = off - np.einsum("mfi,mi->mf", nrm, origin)
    t_exit = np.min(np.where(nd > 1e-15, gap / np.where(nd > 1e-15, nd, 1.0), np.inf), axis=1)
    y = origin + np.minimum(t_exit, 1.0)[:, None] * d
    return K.norm(x - y)


def _slice_centres_inside(m, A, B, n_idx, p_idx, o_idx, half_h, cands) -> None:
    """Containment found without expanding elements: clip each cylinder's axis segment ``A B`` (M, 3) against
    the obstacle's half-spaces; a slice position inside the clipped interval has its centre inside."""
    cyl = ~m.p_is_box[p_idx]
    A, B, n_idx, p_idx, o_idx = A[cyl], B[cyl], n_idx[cyl], p_idx[cyl], o_idx[cyl]
    if not len(n_idx):
        return
    ha = plane_heights(m, o_idx, A)
    hb = plane_heights(m, o_idx, B)
    ha[~np.isfinite(ha)] = hb[~np.isfinite(hb)] = -1.0  # padding: a half-space holding everything
    dh = hb - ha
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -ha / dh
    t_in = np.max(np.where(dh < 0, t, np.where((dh == 0) & (ha > 0), np.inf, -np.inf)), axis=1)
    t_out = np.min(np.where(dh > 0, t, np.inf), axis=1)
    t_in, t_out = np.maximum(t_in, 0.0), np.minimum(t_out, 1.0)
    n_int = m.p_n_int[p_idx]
    k = np.ceil(t_in * n_int)
    ok = (t_in <= t_out) & (k <= t_out * n_int)
    j = np.flatnonzero(ok)
    if len(j):
        x = A[j] + (k[j] / n_int[j])[:, None] * (B[j] - A[j])
        cands.add(n_idx[j], p_idx[j], o_idx[j], np.zeros(len(j)), half_h[p_idx[j]], x, x)


def _obstacle_vertices_in_parts(m, R, p, n_idx, p_idx, o_idx, cands) -> None:
    """Containment: an obstacle vertex inside a robot part."""
    if not len(n_idx):
        return
    Rp, pp = part_frames(m, R, p, n_idx, p_idx)
    rows, vid = expand(m.o_vstart[o_idx], m.o_vcount[o_idx])
    x = m.scene.vertices[vid]
    rel = x - pp[rows]
    # Only vertices in the part's bounding sphere (with a margin for round-off) can be inside.
    near = np.flatnonzero(K.dot(rel, rel) <= m.p_rad2[p_idx[rows]])
    rows, x = rows[near], x[near]
    loc = np.einsum("mji,mj->mi", Rp[rows], rel[near])
    half = m.p_half[p_idx[rows]]
    inside = np.where(
        m.p_is_box[p_idx[rows]],
        np.all(np.abs(loc) <= half, axis=1),
        (np.abs(loc[:, 2]) <= half[:, 2]) & (np.hypot(loc[:, 0], loc[:, 1]) <= half[:, 0]),
    )
    k = np.flatnonzero(inside)
    r = rows[k]
    cands.add(n_idx[r], p_idx[r], o_idx[r], np.zeros(len(k)), np.zeros(len(k)), x[k], x[k])


def _round_setup(m, R, p, n_idx, p_idx, o_idx, half_h, cands):
    """World coordinates of the circles and discs of the surviving pairs; their containment."""
    rows, eid = expand(m.r_start[p_idx], m.r_count[p_idx])
    if not len(rows):
        return None
    ni, pi, oi = n_idx[rows], p_idx[rows], o_idx[rows]
    link = m.r_k[eid]
    Rl = R[ni, link]
    c = K.matvec(Rl, m.r_centre[eid]) + p[ni, link]
    nrm = K.matvec(Rl, m.r_normal[eid])
    sd = plane_heights(m, oi, c)  # (M, F_max)
    inside = sd.max(axis=1) <= 0.0
    k = np.flatnonzero(inside)
    hh = half_h[pi]
    cands.add(ni[k], pi[k], oi[k], np.zeros(len(k)), hh[k], c[k], c[k])
    return dict(ni=ni, pi=pi, oi=oi, eid=eid, c=c, n=nrm, r=m.r_radius[eid], hh=hh, sd=sd, inside=inside)


def _round_faces(m, e, U, hit, cands) -> None:
    sc = m.scene
    # The elements still in play, alone (fewer rows through every step below).
    e = _rows(e, ~e["inside"] & ~hit[e["ni"]] & (e["sd"].max(axis=1) - e["r"] - e["hh"] <= U[e["ni"]]))
    cosang = np.nan_to_num(plane_heights(m, e["oi"], e["n"], offsets=False), neginf=0.0)
    if len(cosang) > TIGHTEN_MIN:
        _tighten(m, e, np.ones(len(cosang), dtype=bool), cosang, U)
        keep = e["sd"].max(axis=1) - e["r"] - e["hh"] <= U[e["ni"]]
        e, cosang = _rows(e, keep), cosang[keep]
    ni, oi, r, hh, sd = e["ni"], e["oi"], e["r"], e["hh"], e["sd"]
    # Element x face: the circle's height above the face plane spans sd +- s, s = r sin(angle of the normals).
    s = r[:, None] * np.sqrt(np.maximum(1.0 - cosang * cosang, 0.0))
    plane_lb = np.maximum(np.abs(sd) - s, 0.0)
    visible = sd + s >= 0.0
    fmask = visible & (plane_lb - hh[:, None] <= U[ni][:, None])
    j, fl = np.nonzero(fmask)
    if not len(j):
        return
    f = m.o_fstart[oi[j]] + fl
    # Distance from the centre to the face polygon >= sqrt(h^2 + (outside distance to an edge line)^2).
    out = np.max(sc.face_edge_cu[f] - K.dot(sc.face_edge_nu[f], e["c"][j][:, None, :]), axis=1)
    face_lb = np.sqrt(sd[j, fl] ** 2 + np.maximum(out, 0.0) ** 2) - r[j]
    sel = face_lb - hh[j] <= U[ni[j]]
    j, f, fl = j[sel], f[sel], fl[sel]
    # Face status per element: 0 unseen, 1 closest point on its boundary, 2 interior exact, 3 farther than U.
    status = np.where(visible, np.int8(3), np.int8(0))
    status[j, fl] = 1
    c, n, rr, h2 = e["c"][j], e["n"][j], r[j], hh[j]
    nj, pj, oj = ni[j], e["pi"][j], oi[j]
    nv = sc.face_nverts[f]
    d_int = np.empty(len(j))
    x_int, y_int = np.empty((len(j), 3)), np.empty((len(j), 3))
    for sel, width in _size_groups(nv):
        fs = f[sel]
        d_int[sel], x_int[sel], y_int[sel] = K.circle_face_interior(
            c[sel],
            n[sel],
            rr[sel],
            sc.face_normal[fs],
            sc.face_offset[fs],
            sc.face_edge_n[fs, :width],
            sc.face_edge_c[fs, :width],
        )
    ok = np.isfinite(d_int)
    cands.add(nj[ok], pj[ok], oj[ok], d_int[ok], h2[ok], x_int[ok], y_int[ok])
    np.minimum.at(U, nj[ok], d_int[ok] + CULL_TOL)
    status[j[ok], fl[ok]] = 2
    # Edges of the faces whose interior does not hold the closest point. An edge is also part of its other
    # face: if that face's distance is exact (2) or beyond U (3), the edge cannot be closer; if that face is
    # also waiting for its edges (1), one of the two copies is enough.
    w = np.flatnonzero(~ok)
    er, ek = expand(np.zeros(len(w), np.intp), nv[w])
    pr = w[er]
    fa = f[pr]
    nbr = sc.face_edge_nbr[fa, ek]
    st = status[j[pr], nbr]
    need = (st == 0) | ((st == 1) & (nbr > fl[pr]))
    pr, ek, fa = pr[need], ek[need], fa[need]
    a = sc.face_verts[fa, ek]
    b = sc.face_verts[fa, (ek + 1) % nv[pr]]
    de, _ = K.point_segment(c[pr], a, b)
    far_end = np.maximum(K.norm(a - c[pr]), K.norm(b - c[pr]))
    edge_lb = np.maximum(de - rr[pr], rr[pr] - far_end)
    sel = edge_lb - h2[pr] <= U[nj[pr]]
    pr, a, b = pr[sel], a[sel], b[sel]
    if len(pr):
        d, x, y = K.circle_segment(c[pr], n[pr], rr[pr], a, b)
        cands.add(nj[pr], pj[pr], oj[pr], d, h2[pr], x, y)
    # Discs: their interior against face vertices and against face edges that pierce them.
    disc = np.flatnonzero(m.r_is_disc[e["eid"][j]])
    if len(disc):
        vr, vk = expand(np.zeros(len(disc), np.intp), nv[disc])
        pr = disc[vr]
        xv = sc.face_verts[f[pr], vk]
        d, y = K.point_disc(xv, c[pr], n[pr], rr[pr])
        cands.add(nj[pr], pj[pr], oj[pr], d, h2[pr], y, xv)
        xw = sc.face_verts[f[pr], (vk + 1) % nv[pr]]
        cross, xc = K.segment_crosses_plane(xv, xw, c[pr], n[pr])
        cross &= K.norm(xc - c[pr]) <= rr[pr]
        k = np.flatnonzero(cross)
        cands.add(nj[pr[k]], pj[pr[k]], oj[pr[k]], np.zeros(len(k)), h2[pr[k]], xc[k], xc[k])


def _rows(e: dict, sel: NDArray) -> dict:
    """The rows ``sel`` (a mask or indices) of every array of an element table."""
    return {k: v[sel] for k, v in e.items()}


def _tighten(m, e, keep, cosang, U) -> None:
    """Lower U with each element's distance between its circle point lowest over its most separating face
    plane and that point's closest point on the face (a circle point and a face point: an upper bound)."""
    sc = m.scene
    j = np.flatnonzero(keep)
    if not len(j):
        return
    fl = np.argmax(e["sd"][j], axis=1)
    f = m.o_fstart[e["oi"][j]] + fl
    c, n, r = e["c"][j], e["n"][j], e["r"][j]
    normal = sc.face_normal[f]
    mp = normal - cosang[j, fl][:, None] * n
    lmp = K.norm(mp)
    u = np.where((lmp > 1e-12)[:, None], mp / np.maximum(lmp, 1e-12)[:, None], K.any_perpendicular(n))
    x = c - r[:, None] * u  # sd > 0 on the most separating face of an element whose centre is outside
    d = np.empty(len(j))
    for sel, width in _size_groups(sc.face_nverts[f]):
        fs = f[sel]
        d[sel], _ = K.point_polygon(x[sel], sc.face_verts[fs, :width], normal[sel], sc.face_offset[fs])
    np.minimum.at(U, e["ni"][j], d + CULL_TOL)


def _size_groups(nv):
    """Index groups of faces with 4 vertices and with more, and the padded width each needs."""
    quad = nv == 4
    out = []
    q = np.flatnonzero(quad)
    if len(q):
        out.append((q, 4))
    o = np.flatnonzero(~quad)
    if len(o):
        out.append((o, int(nv[o].max())))
    return out


def _face_setup(m, R, p, n_idx, p_idx, o_idx, cands):
    """World coordinates of the robot box faces of the surviving pairs; their containment."""
    rows, eid = expand(m.f_start[p_idx], m.f_count[p_idx])
    if not len(rows):
        return None
    ni, pi, oi = n_idx[rows], p_idx[rows], o_idx[rows]
    link = m.f_k[eid]
    v = np.einsum("mij,mkj->mki", R[ni, link], m.f_verts[eid]) + p[ni, link][:, None]
    cen = v.mean(axis=1)
    rad = np.linalg.norm(v - cen[:, None], axis=2).max(axis=1)
    sd = plane_heights(m, oi, cen)
    inside = sd.max(axis=1) <= 0.0
    k = np.flatnonzero(inside)
    cands.add(ni[k], pi[k], oi[k], np.zeros(len(k)), np.zeros(len(k)), cen[k], cen[k])
    return dict(ni=ni, pi=pi, oi=oi, v=v, rad=rad, sd=sd, inside=inside)


def _face_faces(m, e, U, hit, cands) -> None:
    """Robot box faces (R1, R12) against obstacle faces (``fun_PP``)."""
    sc = m.scene
    ni, oi, rad, sd = e["ni"], e["oi"], e["rad"], e["sd"]
    keep = ~e["inside"] & ~hit[ni] & (sd.max(axis=1) - rad <= U[ni])
    fmask = keep[:, None] & (sd > -rad[:, None]) & (sd - rad[:, None] <= U[ni][:, None])
    j, fl = np.nonzero(fmask)
    if not len(j):
        return
    f = m.o_fstart[oi[j]] + fl
    va = e["v"][j]
    na = K.cross(va[:, 1] - va[:, 0], va[:, 2] - va[:, 0])
    na /= np.linalg.norm(na, axis=1, keepdims=True)
    oa = np.einsum("mi,mi->m", na, va[:, 0])
    nv = sc.face_nverts[f]
    d, x, y = np.empty(len(j)), np.empty((len(j), 3)), np.empty((len(j), 3))
    for sel, width in _size_groups(nv):
        fs = f[sel]
        d[sel], x[sel], y[sel] = K.polygon_polygon(
            va[sel], na[sel], oa[sel], sc.face_verts[fs, :width], sc.face_normal[fs], sc.face_offset[fs]
        )
    cands.add(ni[j], e["pi"][j], oi[j], d, np.zeros(len(j)), x, y)
