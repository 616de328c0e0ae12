"""Tests of the batched distance kernels of the clearance hot path (:mod:`taccs.geometry.kernels`) at batch
scale, with parallel and padded cases mixed in.

Oracles, all independent of the kernels: dense sampling of the circle (or segment) parameter against closed
forms for a point (point-circle, point-disc) and an independent 2D point-polygon distance; the polynomial
built from known roots (quartic). Every reported distance must also be achieved by its two reported points,
which must lie on their shapes, so it can never be below the true distance. The exact agreement with polished
oracles, pair by pair, is in ``tests/test_distance.py``.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from taccs.geometry import kernels as K
from taccs.geometry.distance import fun_CP_batch, fun_DP_batch, fun_PP_batch

#: Agreement of two exact computations, and of reported points with their shapes [m].
EXACT_TOL = 1e-9
#: Pairs per hypothesis example.
BATCH = 64
#: Samples of the circle's angle; a sampled point lies within R pi / N_ANGLES of any circle point.
N_ANGLES = 2048


def _circles(rng: np.random.Generator, m: int):
    c = rng.normal(size=(m, 3)) * 0.5
    n = rng.normal(size=(m, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    n[: m // 8] = [0.0, 0.0, 1.0]  # parallel to the polygon planes below, and axis-parallel edges
    r = rng.uniform(0.05, 0.5, m)
    return c, n, r


def _polygons(rng: np.random.Generator, m: int, k: int):
    """Convex k-gons, counter-clockwise about their normals; (m, k, 3) and normals (m, 3)."""
    centre = rng.normal(size=(m, 3)) * 0.5
    nrm = rng.normal(size=(m, 3))
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    nrm[: m // 4] = [0.0, 0.0, 1.0]
    u = np.cross(nrm, [0.3, 0.5, 0.7])
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    w = np.cross(nrm, u)
    ang = np.sort(rng.uniform(0, 2 * np.pi, (m, k)), axis=1)
    ang[:, 0] = np.minimum(ang[:, 0], ang[:, 1] - 1e-3)
    rad = rng.uniform(0.05, 0.8, (m, 1))
    verts = centre[:, None] + rad[:, :, None] * (
        np.cos(ang)[:, :, None] * u[:, None] + np.sin(ang)[:, :, None] * w[:, None]
    )
    return verts, nrm


def _circle_samples(c, n, r):
    """(m, N_ANGLES, 3) points on each circle."""
    u = np.cross(n, [0.3, 0.5, 0.7])
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    w = np.cross(n, u)
    t = np.linspace(0, 2 * np.pi, N_ANGLES, endpoint=False)
    return c[:, None] + r[:, None, None] * (np.cos(t)[:, None] * u[:, None] + np.sin(t)[:, None] * w[:, None])


def _point_polygon_oracle(x, verts, nrm):
    """Distance of points x (m, S, 3) to polygons (m, k, 3) of normal nrm: in-plane 2D edge distances."""
    h = np.einsum("msi,mi->ms", x - verts[:, None, 0], nrm)
    xp = x - h[..., None] * nrm[:, None]
    best = np.full(h.shape, np.inf)
    inside = np.ones(h.shape, bool)
    k = verts.shape[1]
    for i in range(k):
        a, b = verts[:, i][:, None], verts[:, (i + 1) % k][:, None]
        e = b - a
        inside &= np.einsum("msi,mi->ms", np.cross(e, xp - a), nrm) >= 0
        s = np.clip(np.einsum("msi,msi->ms", xp - a, np.broadcast_to(e, xp.shape)) / np.sum(e * e, -1), 0, 1)
        best = np.minimum(best, np.linalg.norm(xp - a - s[..., None] * e, axis=-1))
    return np.hypot(h, np.where(inside, 0.0, best))


def _on_polygon(y, verts, nrm):
    return _point_polygon_oracle(y[:, None], verts, nrm)[:, 0]


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(3, 9))
def test_fun_cp_batch_is_bracketed_by_sampling(seed, k):
    rng = np.random.default_rng(seed)
    c, n, r = _circles(rng, BATCH)
    verts, nrm = _polygons(rng, BATCH, k)
    d, x, y = fun_CP_batch(c, n, r, verts)
    np.testing.assert_allclose(np.linalg.norm(x - y, axis=1), d, atol=EXACT_TOL)
    np.testing.assert_allclose(np.linalg.norm(x - c, axis=1), r, atol=EXACT_TOL)
    np.testing.assert_allclose(np.einsum("mi,mi->m", x - c, n), 0.0, atol=EXACT_TOL)
    assert (_on_polygon(y, verts, nrm) <= EXACT_TOL).all()
    sampled = _point_polygon_oracle(_circle_samples(c, n, r), verts, nrm).min(axis=1)
    assert (d <= sampled + EXACT_TOL).all()
    assert (sampled - d <= r * np.pi / N_ANGLES + EXACT_TOL).all()


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_circle_segment_is_exact(seed):
    rng = np.random.default_rng(seed)
    c, n, r = _circles(rng, BATCH)
    a = rng.normal(size=(BATCH, 3)) * 0.5
    b = a + rng.normal(size=(BATCH, 3)) * rng.uniform(0.01, 3.0, (BATCH, 1))
    b[:4] = a[:4] + n[:4] * rng.uniform(0.1, 1.0, (4, 1))  # along the axis direction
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


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(3, 8))
def test_disc_and_polygon_pairs_are_bracketed(seed, k):
    rng = np.random.default_rng(seed)
    c, n, r = _circles(rng, BATCH)
    verts, nrm = _polygons(rng, BATCH, k)
    # Disc: at most the rim's distance, at least the sampled disc (rim rings and centre) minus the grid.
    d, x, y = fun_DP_batch(c, n, r, verts)
    rim, _, _ = fun_CP_batch(c, n, r, verts)
    assert (d <= rim + 1e-15).all()
    np.testing.assert_allclose(np.linalg.norm(x - y, axis=1), d, atol=EXACT_TOL)
    wx = x - c
    hx = np.einsum("mi,mi->m", wx, n)
    assert (np.abs(hx) <= EXACT_TOL).all() and (np.linalg.norm(wx, axis=1) <= r + EXACT_TOL).all()
    assert (_on_polygon(y, verts, nrm) <= EXACT_TOL).all()
    # A closest pair has a point on the rim or on a polygon edge (both shapes convex and planar).
    t = np.linspace(0, 1, 400)
    edge_pts = verts[:, :, None] + t[None, None, :, None] * (np.roll(verts, -1, 1) - verts)[:, :, None]
    edge_pts = edge_pts.reshape(BATCH, -1, 3)
    w = edge_pts - c[:, None]
    h = np.einsum("msi,mi->ms", w, n)
    rho = np.linalg.norm(w - h[..., None] * n[:, None], axis=2)
    to_disc = np.hypot(h, np.maximum(rho - r[:, None], 0.0)).min(axis=1)
    sampled = np.minimum(_point_polygon_oracle(_circle_samples(c, n, r), verts, nrm).min(axis=1), to_disc)
    assert (d <= sampled + EXACT_TOL).all()
    assert (sampled - d <= r * np.pi / N_ANGLES + 2e-3).all()  # edge grid <= 4 mm
    # Polygon against polygon: achieved by points on both; no vertex or sampled edge point is nearer.
    v2, n2 = _polygons(rng, BATCH, 4)
    d, x, y = fun_PP_batch(v2, None, verts, None)
    np.testing.assert_allclose(np.linalg.norm(x - y, axis=1), d, atol=EXACT_TOL)
    assert (_on_polygon(x, v2, n2) <= EXACT_TOL).all() and (_on_polygon(y, verts, nrm) <= EXACT_TOL).all()
    edge_pts = (v2[:, :, None] + t[None, None, :, None] * (np.roll(v2, -1, 1) - v2)[:, :, None]).reshape(
        BATCH, -1, 3
    )
    sampled = _point_polygon_oracle(edge_pts, verts, nrm).min(axis=1)
    assert (d <= sampled + EXACT_TOL).all()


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


# ------------------------------------------------------------------- the compiled clearance kernel's plumbing
def _case1_model():
    from taccs.case import load_case

    return load_case("case1").clearance_model


def test_clearance_signature_matches_the_tables():
    """The explicit signature the child process compiles is that of the model's real arguments."""
    import numba

    from taccs.collision import _kernel_choice

    model = _case1_model()
    n = 3
    out = (np.empty(n), np.empty(n), np.empty(n, np.intp), np.empty(n, np.intp), np.empty((n, 3)))
    args = (np.zeros((n, 12)), 1.0, *model._tables, *out, np.empty((n, 3)))
    names = [name for name, _ in _kernel_choice.ARG_TYPES]
    sig_types = numba.core.sigutils.normalize_signature(_kernel_choice.SIGNATURE)[0]
    assert len(args) == len(sig_types)
    for name, arg, expected in zip(names, args, sig_types, strict=True):
        assert numba.typeof(arg) == expected, name


def test_kernel_arriving_during_a_batch_changes_nothing(monkeypatch):
    """On a cold cache the numpy pipeline serves chunk by chunk until the kernel is ready; a batch served
    partly by each equals the reference."""
    from taccs.collision import _kernel_choice, clearance

    model = _case1_model()
    compiled = _kernel_choice.wait_compiled()
    assert compiled is not None
    calls = []

    def arrives_late():
        calls.append(1)
        return compiled if len(calls) > 2 else None

    monkeypatch.setattr(_kernel_choice, "kernel", arrives_late)
    monkeypatch.setattr(_kernel_choice, "screen_kernel", lambda: None)
    rng = np.random.default_rng(5)
    q = rng.uniform(-np.pi, np.pi, (3 * clearance._CHUNK + 7, 12))
    mixed, ref = model.distance_batch(q), model.reference_batch(q)
    assert len(calls) == 3
    np.testing.assert_allclose(mixed.distance, ref.distance, rtol=0, atol=1e-12)
    np.testing.assert_allclose(mixed.lower_bound, ref.lower_bound, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(mixed.capped, ref.capped)


def test_screen_kernel_with_numpy_for_the_rest_equals_the_reference(monkeypatch):
    """While the full kernel compiles, the screen kernel decides the configurations in collision or beyond
    the cap and the numpy pipeline the rest: the same results as the reference."""
    from taccs.collision import _kernel_choice

    model = _case1_model()
    screen = _kernel_choice._SCREEN.wait()
    assert screen is not None
    monkeypatch.setattr(_kernel_choice, "kernel", lambda: None)
    monkeypatch.setattr(_kernel_choice, "screen_kernel", lambda: screen)
    rng = np.random.default_rng(6)
    q = rng.uniform(-np.pi, np.pi, (500, 12))
    for cap in (None, 0.05):
        mixed, ref = model.distance_batch(q, cap), model.reference_batch(q, cap)
        _, decided = model._screened_batch(screen, q, np.inf if cap is None else cap)
        assert 0.2 < decided.mean() < 1.0  # both paths are exercised
        np.testing.assert_allclose(mixed.distance, ref.distance, rtol=0, atol=1e-12)
        np.testing.assert_allclose(mixed.lower_bound, ref.lower_bound, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(mixed.capped, ref.capped)
        np.testing.assert_array_equal(mixed.part[decided], ref.part[decided])


def test_single_configuration_path_equals_the_batch():
    """ClearanceModel.distance calls the compiled kernel directly: the same result as a batch of one."""
    from taccs.collision import _kernel_choice

    model = _case1_model()
    assert _kernel_choice.wait_compiled() is not None
    rng = np.random.default_rng(8)
    for q in rng.uniform(-np.pi, np.pi, (60, 12)):
        for cap in (None, 0.05):
            one, batch = model.distance(q, cap), model.distance_batch(q[None], cap)[0]
            assert (one.distance, one.lower_bound, one.pair, one.capped) == (
                batch.distance,
                batch.lower_bound,
                batch.pair,
                batch.capped,
            )
            np.testing.assert_array_equal(one.point_robot, batch.point_robot)
            np.testing.assert_array_equal(one.point_obstacle, batch.point_obstacle)
