"""Tests of the private hot-path kernels of the clearance DI against the geometry helper's independent ones.

Oracles: ``taccs.geometry.distance`` (``fun_CP_batch``, ``fun_DP_batch``, ``fun_PP_batch``), written apart
from ``taccs.collision._kernels``, and dense sampling for the circle-segment distance.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from taccs.collision import _kernels as K
from taccs.geometry.distance import fun_CP_batch, fun_DP_batch, fun_PP_batch

#: Agreement of two exact computations [m].
EXACT_TOL = 1e-9
#: Pairs per hypothesis example.
BATCH = 64


def _circles(rng: np.random.Generator, m: int):
    c = rng.normal(size=(m, 3)) * 0.5
    n = rng.normal(size=(m, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    n[: m // 8] = [0.0, 0.0, 1.0]  # parallel to the polygon planes below, and axis-parallel edges
    r = rng.uniform(0.05, 0.5, m)
    return c, n, r


def _polygons(rng: np.random.Generator, m: int, k: int):
    """Regular-ish convex k-gons, counter-clockwise about their normals; (m, k, 3), normals, offsets."""
    centre = rng.normal(size=(m, 3)) * 0.5
    nrm = rng.normal(size=(m, 3))
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    nrm[: m // 4] = [0.0, 0.0, 1.0]
    u = K.cross(nrm, np.tile([0.3, 0.5, 0.7], (m, 1)))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    w = K.cross(nrm, u)
    ang = np.sort(rng.uniform(0, 2 * np.pi, (m, k)), axis=1)
    rad = rng.uniform(0.05, 0.8, (m, 1))
    verts = centre[:, None] + rad[:, :, None] * (
        np.cos(ang)[:, :, None] * u[:, None] + np.sin(ang)[:, :, None] * w[:, None]
    )
    return verts, nrm, np.einsum("mi,mi->m", nrm, centre)


def _fun_cp(c, n, r, verts, nrm, off):
    """fun_CP from the private kernels: the face interior, else the edges."""
    m, k = verts.shape[:2]
    d, _, _ = K.circle_polygon_interior(c, n, r, verts, nrm, off)
    a = verts.reshape(-1, 3)
    b = np.roll(verts, -1, axis=1).reshape(-1, 3)
    de, _, _ = K.circle_segment(np.repeat(c, k, 0), np.repeat(n, k, 0), np.repeat(r, k), a, b)
    return np.minimum(d, de.reshape(m, k).min(axis=1))


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(3, 9))
def test_circle_polygon_matches_fun_cp(seed, k):
    rng = np.random.default_rng(seed)
    c, n, r = _circles(rng, BATCH)
    verts, nrm, off = _polygons(rng, BATCH, k)
    ref, _, _ = fun_CP_batch(c, n, r, verts)
    np.testing.assert_allclose(_fun_cp(c, n, r, verts, nrm, off), ref, atol=EXACT_TOL)
    # The half-plane variant used on the hot path gives the same interior distances.
    en = K.cross(nrm[:, None, :], np.roll(verts, -1, axis=1) - verts)
    ec = np.einsum("mvi,mvi->mv", en, verts)
    d1, _, _ = K.circle_polygon_interior(c, n, r, verts, nrm, off)
    d2, _, _ = K.circle_face_interior(c, n, r, nrm, off, en, ec)
    np.testing.assert_allclose(d1, d2, atol=EXACT_TOL)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_circle_segment_is_exact(seed):
    rng = np.random.default_rng(seed)
    c, n, r = _circles(rng, BATCH)
    a = rng.normal(size=(BATCH, 3)) * 0.5
    b = a + rng.normal(size=(BATCH, 3)) * rng.uniform(0.01, 3.0, (BATCH, 1))
    d, x, y = K.circle_segment(c, n, r, a, b)
    np.testing.assert_allclose(np.linalg.norm(x - y, axis=1), d, atol=EXACT_TOL)
    np.testing.assert_allclose(np.linalg.norm(x - c, axis=1), r, atol=EXACT_TOL)
    # Never above the distance of any sampled segment point to the circle (closed form for a point).
    s = np.linspace(0.0, 1.0, 4001)
    pts = a[:, None] + s[None, :, None] * (b - a)[:, None]
    w = pts - c[:, None]
    wn = np.einsum("msi,mi->ms", w, n)
    wp = np.linalg.norm(w - wn[..., None] * n[:, None], axis=2)
    sampled = np.sqrt(wn**2 + (wp - r[:, None]) ** 2).min(axis=1)
    assert (d <= sampled + EXACT_TOL).all()
    assert (sampled - d <= 2e-3).all()  # and sampling (grid <= 2.3 mm along the segment) comes close


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(3, 8))
def test_disc_and_polygon_terms_match(seed, k):
    rng = np.random.default_rng(seed)
    c, n, r = _circles(rng, BATCH)
    verts, nrm, off = _polygons(rng, BATCH, k)
    # Disc = rim circle, face vertices against the disc, face edges piercing it.
    rim = _fun_cp(c, n, r, verts, nrm, off)
    dv, _ = K.point_disc(verts.reshape(-1, 3), np.repeat(c, k, 0), np.repeat(n, k, 0), np.repeat(r, k))
    cross, xc = K.segment_crosses_plane(
        verts.reshape(-1, 3),
        np.roll(verts, -1, axis=1).reshape(-1, 3),
        np.repeat(c, k, 0),
        np.repeat(n, k, 0),
    )
    pierce = cross & (np.linalg.norm(xc - np.repeat(c, k, 0), axis=1) <= np.repeat(r, k))
    disc = np.minimum(
        rim, np.minimum(dv.reshape(-1, k).min(1), np.where(pierce, 0.0, np.inf).reshape(-1, k).min(1))
    )
    ref, _, _ = fun_DP_batch(c, n, r, verts)
    np.testing.assert_allclose(disc, ref, atol=EXACT_TOL)
    # Polygon against polygon.
    v2, n2, o2 = _polygons(rng, BATCH, 4)
    d, x, y = K.polygon_polygon(v2, n2, o2, verts, nrm, off)
    ref, _, _ = fun_PP_batch(v2, None, verts, None)
    np.testing.assert_allclose(d, ref, atol=EXACT_TOL)
    np.testing.assert_allclose(np.linalg.norm(x - y, axis=1), d, atol=EXACT_TOL)


def test_quartic_roots():
    rng = np.random.default_rng(0)
    roots = rng.normal(size=(500, 4))
    coef = np.stack(
        [
            -roots.sum(1),
            sum(roots[:, i] * roots[:, j] for i in range(4) for j in range(i + 1, 4)),
            -sum(
                roots[:, i] * roots[:, j] * roots[:, k]
                for i in range(4)
                for j in range(i + 1, 4)
                for k in range(j + 1, 4)
            ),
            roots.prod(1),
        ],
        axis=1,
    )
    got = K.quartic_roots(coef)
    err = np.abs(got[:, :, None] - roots[:, None, :]).min(axis=1).max(axis=1)
    assert np.percentile(err, 99) < 1e-9
