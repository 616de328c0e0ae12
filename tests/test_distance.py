"""Tests of taccs.geometry.distance (fun_CP, fun_PP, disc-polygon) and of the primitives' validation.

Oracles are independent of the implementation: dense sampling of the circle parameter with an independent
point-to-polygon distance, polished by bounded Brent minimisation (scipy), and for polygon pairs a convex QP
over the vertex weights (scipy SLSQP). A reported distance must also be achieved by its two reported points,
which must lie on the shapes, so it can never be below the true distance.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize, minimize_scalar

from taccs.errors import GeometryError
from taccs.geometry.distance import (
    candidate_pairs,
    circle_bounding_spheres,
    circle_segment_distance,
    fun_CP,
    fun_CP_batch,
    fun_CP_pairs,
    fun_DP,
    fun_DP_batch,
    fun_PP,
    fun_PP_batch,
    fun_PP_pairs,
    polygon_bounding_spheres,
    sphere_lower_bounds,
)
from taccs.geometry.primitives import Circle, CircleBatch, Disc, Polygon, PolygonBatch

#: Agreement of the exact functions with the polished sampling oracle [m] (shapes of size ~1 m).
EXACT_TOL = 1e-9
#: How far the QP oracle of fun_PP may sit above the true distance [m] (SLSQP optimality).
QP_TOL = 1e-6
#: Reported points must reproduce the reported distance and lie on their shapes to this [m].
POINT_TOL = 1e-9
#: The same for a nearly degenerate segment (length below 1e-6 m): its stationary-point quartic is
#: ill-conditioned and the closest pair is found to a few 1e-9 m (hypothesis found 2.6e-9 at length 1e-7).
DEGENERATE_TOL = 1e-8
N_SAMPLES = 4000
N_POLISH = 6


# ------------------------------------------------------------------------------------------------------------
# independent oracles


def _frame(n):
    n = n / np.linalg.norm(n)
    a = np.array([0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    u = np.cross(n, a)
    u /= np.linalg.norm(u)
    return u, np.cross(n, u), n


def _circle_points(c, n, R, t):
    u, v, _ = _frame(np.asarray(n, float))
    t = np.atleast_1d(t)
    return c + R * (np.cos(t)[:, None] * u + np.sin(t)[:, None] * v)


def _oracle_point_polygon(x, V):
    """Distance of points x (M, 3) to a filled convex polygon V (K, 3): 2D parametrisation, written anew."""
    o = V.mean(axis=0)
    nrm = np.cross(V[1] - V[0], V[2] - V[0])
    u, v, n = _frame(nrm)
    P2 = np.c_[(V - o) @ u, (V - o) @ v]
    area = 0.5 * np.sum(P2[:, 0] * np.roll(P2[:, 1], -1) - np.roll(P2[:, 0], -1) * P2[:, 1])
    if area < 0:
        P2 = P2[::-1]
    X2 = np.c_[(x - o) @ u, (x - o) @ v]
    z = (x - o) @ n
    best = np.full(len(x), np.inf)
    inside = np.ones(len(x), bool)
    for i in range(len(P2)):
        a, b = P2[i], P2[(i + 1) % len(P2)]
        e = b - a
        inside &= e[0] * (X2[:, 1] - a[1]) - e[1] * (X2[:, 0] - a[0]) >= 0
        s = np.clip((X2 - a) @ e / (e @ e), 0, 1)
        best = np.minimum(best, np.linalg.norm(X2 - a - s[:, None] * e, axis=1))
    plane = np.where(inside, 0.0, best)
    return np.sqrt(plane**2 + z**2)


def _oracle_point_disc(x, c, n, R):
    n = n / np.linalg.norm(n)
    w = x - c
    h = w @ n
    rho = np.linalg.norm(w - h[:, None] * n, axis=1)
    return np.sqrt(h**2 + np.maximum(rho - R, 0.0) ** 2)


def _polish_1d(f, lo, hi, n=N_SAMPLES):
    """Minimum of f on [lo, hi]: dense sampling, then Brent around the best few samples."""
    t = np.linspace(lo, hi, n)
    vals = f(t)
    best = float(vals.min())
    step = (hi - lo) / (n - 1)
    for i in np.argsort(vals)[:N_POLISH]:
        # Brent in a local variable around the sample: its relative tolerance then scales with the step, which
        # matters at kinks (touching shapes), where the error in the argument shows up linearly.
        a, b = max(lo, t[i] - step) - t[i], min(hi, t[i] + step) - t[i]
        r = minimize_scalar(
            lambda s, t0=t[i]: float(f(np.array([t0 + s]))[0]),
            bounds=(a, b),
            method="bounded",
            options={"xatol": 1e-14},
        )
        best = min(best, float(r.fun))
    return best


def oracle_cp(c, n, R, V):
    return _polish_1d(lambda t: _oracle_point_polygon(_circle_points(c, n, R, t), V), 0.0, 2 * np.pi)


def oracle_dp(c, n, R, V):
    best = oracle_cp(c, n, R, V)
    for i in range(len(V)):
        a, b = V[i], V[(i + 1) % len(V)]
        best = min(
            best,
            _polish_1d(
                lambda s, a=a, b=b: _oracle_point_disc(a + s[:, None] * (b - a), c, n, R), 0.0, 1.0, n=400
            ),
        )
    return best


def oracle_pp(Va, Vb):
    """Convex QP: min |sum la_i a_i - sum mu_j b_j| over simplex weights (several starts)."""
    ka, kb = len(Va), len(Vb)

    def f(w):
        return float(np.sum((w[:ka] @ Va - w[ka:] @ Vb) ** 2))

    cons = [
        {"type": "eq", "fun": lambda w: np.sum(w[:ka]) - 1},
        {"type": "eq", "fun": lambda w: np.sum(w[ka:]) - 1},
    ]
    best = np.inf
    rng = np.random.default_rng(0)
    for _ in range(3):
        w0 = np.r_[rng.dirichlet(np.ones(ka)), rng.dirichlet(np.ones(kb))]
        r = minimize(
            f,
            w0,
            method="SLSQP",
            bounds=[(0, 1)] * (ka + kb),
            constraints=cons,
            options={"ftol": 1e-16, "maxiter": 500},
        )
        w = np.clip(r.x, 0, None)
        la, mu = w[:ka] / w[:ka].sum(), w[ka:] / w[ka:].sum()
        best = min(best, float(np.linalg.norm(la @ Va - mu @ Vb)))
    return best


# ------------------------------------------------------------------------------------------------------------
# strategies


def _polygon_vertices(center, normal, rx, ry, angles, spin):
    u, v, _ = _frame(np.asarray(normal, float))
    a = np.sort(np.asarray(angles)) + spin
    return np.asarray(center) + rx * np.cos(a)[:, None] * u + ry * np.sin(a)[:, None] * v


vec3 = st.tuples(*[st.floats(-1.0, 1.0)] * 3).map(np.array)
direction = vec3.filter(lambda v: np.linalg.norm(v) > 0.2)


@st.composite
def polygons(draw):
    k = draw(st.integers(3, 7))
    # Angles spread over the circle with a minimum gap keep the ellipse polygon strictly convex and well
    # shaped.
    base = np.linspace(0, 2 * np.pi, k, endpoint=False)
    jitter = np.array(draw(st.lists(st.floats(-0.3, 0.3), min_size=k, max_size=k))) * (2 * np.pi / k)
    return _polygon_vertices(
        draw(vec3),
        draw(direction),
        draw(st.floats(0.1, 1.0)),
        draw(st.floats(0.1, 1.0)),
        base + jitter,
        draw(st.floats(0, 2 * np.pi)),
    )


circles = st.tuples(vec3, direction, st.floats(0.05, 1.0))


def _check_points_on_circle(p, c, n, R, tol=POINT_TOL):
    n = n / np.linalg.norm(n)
    assert abs((p - c) @ n) < tol
    assert abs(np.linalg.norm(p - c) - R) < tol


def _check_point_in_polygon(p, V):
    assert _oracle_point_polygon(p[None], V)[0] < POINT_TOL


def _check_point_in_disc(p, c, n, R):
    assert _oracle_point_disc(p[None], c, n, R)[0] < POINT_TOL


# ------------------------------------------------------------------------------------------------------------
# fun_CP


@settings(max_examples=60, deadline=None)
@given(circles, polygons())
def test_fun_cp_matches_oracle(circ, V):
    c, n, R = circ
    res = fun_CP(Circle(c, n, R), Polygon(V))
    _check_points_on_circle(res.point_a, c, n, R)
    _check_point_in_polygon(res.point_b, V)
    assert abs(np.linalg.norm(res.point_a - res.point_b) - res.distance) < POINT_TOL
    assert res.distance == pytest.approx(oracle_cp(c, n, R, V), abs=EXACT_TOL)


@settings(max_examples=40, deadline=None)
@given(circles, polygons(), st.floats(0.0, 1.0), st.floats(0.05, 0.95))
def test_fun_cp_zero_when_circle_pierces_polygon(circ, V, where, tilt):
    # Put a circle point exactly on an interior point of the polygon.
    _, n, R = circ
    w = np.linspace(1.0, 2.0, len(V))
    inner = (w / w.sum()) @ V
    c = inner - R * _frame(n)[0]
    res = fun_CP(Circle(c, n, R), Polygon(V))
    assert res.distance < 1e-12


def test_fun_cp_symmetric_cases():
    square = Polygon([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]])
    z = np.array([0.0, 0.0, 1.0])
    # Circle parallel above the square, axis through its centre: distance = height.
    assert fun_CP(Circle([0, 0, 0.3], z, 0.5), square).distance == pytest.approx(0.3, abs=1e-15)
    # Parallel, overhanging the square: still the height (some circle points project inside).
    assert fun_CP(Circle([0, 0, 0.3], z, 1.2), square).distance == pytest.approx(0.3, abs=1e-15)
    # Parallel, the square wholly inside the circle's projection: hypotenuse to the corners.
    expect = np.hypot(0.3, 2.0 - np.sqrt(2.0))
    assert fun_CP(Circle([0, 0, 0.3], z, 2.0), square).distance == pytest.approx(expect, abs=1e-15)
    # Coplanar: circle inside the square (touches nothing), circle containing the square, circle crossing an
    # edge.
    assert fun_CP(Circle([0, 0, 0], z, 0.5), square).distance == 0.0
    assert fun_CP(Circle([0, 0, 0], z, 2.0), square).distance == pytest.approx(2.0 - np.sqrt(2.0), abs=1e-15)
    assert fun_CP(Circle([3, 0, 0], z, 1.5), square).distance == pytest.approx(0.5, abs=1e-15)
    assert fun_CP(Circle([1, 0, 0], z, 0.5), square).distance == 0.0
    # Circle axis in the square's plane (circle perpendicular), passing through it: distance 0.
    assert fun_CP(Circle([0, 0, 0], [1, 0, 0], 0.5), square).distance == 0.0
    # Perpendicular circle above the square: lowest point height.
    assert fun_CP(Circle([0, 0, 1.0], [1, 0, 0], 0.5), square).distance == pytest.approx(0.5, abs=1e-15)
    # Perpendicular circle beside an edge, its plane parallel to the edge.
    assert fun_CP(Circle([0, 2.0, 0], [0, 1, 0], 0.5), square).distance == pytest.approx(1.0, abs=1e-14)


def test_circle_segment_distance_closed_forms():
    circ = Circle([0, 0, 0], [0, 0, 1], 1.0)
    # Segment along the axis through the centre: every circle point is at the same distance R.
    assert circle_segment_distance(circ, [0, 0, -1], [0, 0, 1]).distance == pytest.approx(1.0, abs=1e-15)
    # Segment parallel to the axis outside the circle.
    assert circle_segment_distance(circ, [3, 0, -1], [3, 0, 1]).distance == pytest.approx(2.0, abs=1e-15)
    # Tangent line in the circle's plane.
    assert circle_segment_distance(circ, [1, -1, 0], [1, 1, 0]).distance < 1e-15
    # Zero-length segment = point.
    assert circle_segment_distance(circ, [0, 0, 2], [0, 0, 2]).distance == pytest.approx(
        np.sqrt(5.0), abs=1e-15
    )


@settings(max_examples=60, deadline=None)
@given(circles, vec3, vec3)
def test_circle_segment_matches_oracle(circ, a, b):
    c, n, R = circ
    circle = Circle(c, n, R)
    res = circle_segment_distance(circle, a, b)
    D = b - a

    def f(t):
        x = _circle_points(c, n, R, t)
        s = np.clip((x - a) @ D / max(D @ D, 1e-300), 0, 1)
        return np.linalg.norm(x - a - s[:, None] * D, axis=1)

    tol = EXACT_TOL if np.linalg.norm(D) >= 1e-6 else DEGENERATE_TOL
    assert res.distance == pytest.approx(_polish_1d(f, 0, 2 * np.pi), abs=tol)
    _check_points_on_circle(res.point_a, c, n, R, tol=max(tol, POINT_TOL))


# ------------------------------------------------------------------------------------------------------------
# disc-polygon


@settings(max_examples=40, deadline=None)
@given(circles, polygons())
def test_fun_dp_matches_oracle(circ, V):
    c, n, R = circ
    res = fun_DP(Disc(c, n, R), Polygon(V))
    _check_point_in_disc(res.point_a, c, n, R)
    _check_point_in_polygon(res.point_b, V)
    assert abs(np.linalg.norm(res.point_a - res.point_b) - res.distance) < POINT_TOL
    assert res.distance == pytest.approx(oracle_dp(c, n, R, V), abs=EXACT_TOL)


def test_fun_dp_cases():
    square = Polygon([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]])
    # Disc parallel above the square's centre: height (the rim alone would give the same).
    assert fun_DP(Disc([0, 0, 0.4], [0, 0, 1], 0.2), square).distance == pytest.approx(0.4, abs=1e-15)
    # Disc standing on the square's edge region from above: its lowest rim point.
    assert fun_DP(Disc([0, 0, 0.5], [1, 0, 0], 0.2), square).distance == pytest.approx(0.3, abs=1e-15)
    # A square corner poking through the disc interior (the rim is far): 0 for the disc, not for its rim.
    disc = Disc([1.0, 1.0, 0.0], [1, 1, 0], 1.0)
    assert fun_DP(disc, square).distance < 1e-15
    # Square edge under the disc centre, disc parallel to the square far above: the disc interior is closest.
    tilted = Polygon([[-1, -1, 0], [1, -1, 0], [1, 1, 1], [-1, 1, 1]])
    d = fun_DP(Disc([0, 0, 3.0], [0, 0, 1], 5.0), tilted).distance
    assert d == pytest.approx(2.0, abs=1e-14)
    assert fun_CP(Circle([0, 0, 3.0], [0, 0, 1], 5.0), tilted).distance > 2.5


# ------------------------------------------------------------------------------------------------------------
# fun_PP


@settings(max_examples=40, deadline=None)
@given(polygons(), polygons())
def test_fun_pp_matches_qp_oracle(Va, Vb):
    res = fun_PP(Polygon(Va), Polygon(Vb))
    _check_point_in_polygon(res.point_a, Va)
    _check_point_in_polygon(res.point_b, Vb)
    assert abs(np.linalg.norm(res.point_a - res.point_b) - res.distance) < POINT_TOL
    ref = oracle_pp(Va, Vb)
    # The QP value is achieved by feasible points, so the exact distance cannot exceed it.
    assert res.distance <= ref + EXACT_TOL
    assert res.distance >= ref - QP_TOL


def test_fun_pp_cases():
    sq = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], float)
    a = Polygon(sq)
    # Parallel, overlapping in projection.
    assert fun_PP(a, Polygon(sq + [0.5, 0.2, 0.7])).distance == pytest.approx(0.7, abs=1e-15)
    # Parallel, offset sideways: diagonal gap.
    assert fun_PP(a, Polygon(sq + [3.0, 0.0, 0.4])).distance == pytest.approx(np.hypot(1.0, 0.4), abs=1e-15)
    # Coplanar, disjoint and overlapping.
    assert fun_PP(a, Polygon(sq + [2.5, 0.0, 0.0])).distance == pytest.approx(0.5, abs=1e-15)
    assert fun_PP(a, Polygon(sq * 0.5)).distance == 0.0
    # Crossing: a vertical square through the middle (no vertex and no edge pair touches, only an edge
    # pierces).
    vert = Polygon([[-0.5, 0, -0.5], [0.5, 0, -0.5], [0.5, 0, 0.5], [-0.5, 0, 0.5]])
    assert fun_PP(a, vert).distance == 0.0
    # Identical polygons.
    assert fun_PP(a, a).distance == 0.0


# ------------------------------------------------------------------------------------------------------------
# batch API


def test_batches_match_single_and_mix_vertex_counts():
    rng = np.random.default_rng(3)
    polys = []
    for k in (3, 4, 7, 4, 12, 3):
        polys.append(
            Polygon(
                _polygon_vertices(
                    rng.uniform(-1, 1, 3),
                    rng.normal(size=3),
                    0.5,
                    0.3,
                    np.linspace(0, 2 * np.pi, k, endpoint=False),
                    0.3,
                )
            )
        )
    pb = PolygonBatch.from_polygons(polys)
    circs = [Circle(rng.uniform(-1, 1, 3), rng.normal(size=3), rng.uniform(0.1, 0.6)) for _ in range(5)]
    cb = CircleBatch.from_circles(circs)
    ic, ip = np.meshgrid(np.arange(5), np.arange(len(polys)), indexing="ij")
    ic, ip = ic.ravel(), ip.ravel()
    d, pa, pb_pts = fun_CP_pairs(cb, pb, ic, ip)
    d_disc, _, _ = fun_DP_batch(cb.centers[ic], cb.normals[ic], cb.radii[ic], pb.vertices[ip], pb.counts[ip])
    for m in range(ic.size):
        single = fun_CP(circs[ic[m]], polys[ip[m]])
        assert d[m] == pytest.approx(single.distance, abs=1e-14)
        assert d_disc[m] == pytest.approx(
            fun_DP(
                Disc(circs[ic[m]].center, circs[ic[m]].normal, circs[ic[m]].radius), polys[ip[m]]
            ).distance,
            abs=1e-14,
        )
        assert d_disc[m] <= d[m] + 1e-15
    # Padded layout without counts gives the same answers (padding edges are points at the last vertex).
    d_nocount, _, _ = fun_CP_batch(cb.centers[ic], cb.normals[ic], cb.radii[ic], pb.vertices[ip])
    np.testing.assert_allclose(d_nocount, d, atol=1e-14)
    ia, ib = np.meshgrid(np.arange(len(polys)), np.arange(len(polys)), indexing="ij")
    dpp, _, _ = fun_PP_pairs(pb, pb, ia.ravel(), ib.ravel())
    for m, (i, j) in enumerate(zip(ia.ravel(), ib.ravel(), strict=True)):
        assert dpp[m] == pytest.approx(fun_PP(polys[i], polys[j]).distance, abs=1e-14)
    dpp2, _, _ = fun_PP_batch(pb.vertices[ia.ravel()], None, pb.vertices[ib.ravel()], None)
    np.testing.assert_allclose(dpp2, dpp, atol=1e-14)


def test_broad_phase_is_conservative():
    rng = np.random.default_rng(5)
    cb = CircleBatch.from_arrays(
        rng.uniform(-2, 2, (30, 3)), rng.normal(size=(30, 3)), rng.uniform(0.05, 0.3, 30)
    )
    polys = [
        Polygon(
            _polygon_vertices(
                rng.uniform(-2, 2, 3),
                rng.normal(size=3),
                0.4,
                0.2,
                np.linspace(0, 2 * np.pi, 5, endpoint=False),
                0.0,
            )
        )
        for _ in range(20)
    ]
    pb = PolygonBatch.from_polygons(polys)
    cc, cr = circle_bounding_spheres(cb)
    pc, pr = polygon_bounding_spheres(pb)
    ic, ip = np.meshgrid(np.arange(30), np.arange(20), indexing="ij")
    d, _, _ = fun_CP_pairs(cb, pb, ic.ravel(), ip.ravel())
    lb = sphere_lower_bounds(cc[ic.ravel()], cr[ic.ravel()], pc[ip.ravel()], pr[ip.ravel()])
    assert np.all(lb <= d + 1e-15)
    cutoff = 0.5
    ia, ib = candidate_pairs(cc, cr, pc, pr, cutoff)
    kept = np.zeros((30, 20), bool)
    kept[ia, ib] = True
    assert np.all(d.reshape(30, 20)[~kept] >= cutoff)


# ------------------------------------------------------------------------------------------------------------
# primitive validation


def test_polygon_validation_messages():
    with pytest.raises(GeometryError, match="at least 3 vertices"):
        Polygon([[0, 0, 0], [1, 0, 0]])
    with pytest.raises(GeometryError, match="vertex index 3 .* duplicates vertex index 1"):
        Polygon([[0, 0, 0], [1, 0, 0], [1, 1, 0], [1, 0, 0]])
    with pytest.raises(GeometryError, match=r"vertex index \d .* from the polygon's best-fit plane"):
        Polygon([[0, 0, 0], [1, 0, 0], [1, 1, 0.01], [0, 1, 0]])
    with pytest.raises(GeometryError, match="not convex or its vertices are out of order"):
        Polygon([[0, 0, 0], [1, 1, 0], [1, 0, 0], [0, 1, 0]])
    with pytest.raises(GeometryError, match="not convex"):
        Polygon([[0, 0, 0], [2, 0, 0], [1, 0.2, 0], [2, 2, 0], [0, 2, 0]])
    with pytest.raises(GeometryError, match="collinear"):
        Polygon([[0, 0, 0], [1, 0, 0], [2, 0, 0], [2, 2, 0]])
    star = [[np.cos(a), np.sin(a), 0.0] for a in 4 * np.pi * np.arange(5) / 5]
    with pytest.raises(GeometryError, match="wind 2.00 times"):
        Polygon(star)
    # Both windings are accepted.
    Polygon([[0, 0, 0], [0, 1, 0], [1, 1, 0], [1, 0, 0]])


def test_circle_validation_messages():
    with pytest.raises(GeometryError, match="radius must be positive"):
        Circle([0, 0, 0], [0, 0, 1], 0.0)
    with pytest.raises(GeometryError, match="radius must be positive"):
        Disc([0, 0, 0], [0, 0, 1], -1.0)
    with pytest.raises(GeometryError, match="zero vector"):
        Circle([0, 0, 0], [0, 0, 0], 1.0)
    with pytest.raises(GeometryError, match="shape"):
        Circle([0, 0], [0, 0, 1], 1.0)
    np.testing.assert_allclose(Circle([0, 0, 0], [0, 0, 2], 1.0).normal, [0, 0, 1])
    with pytest.raises(GeometryError, match="radius index 1"):
        CircleBatch.from_arrays(np.zeros((2, 3)), np.ones((2, 3)), [1.0, 0.0])
    with pytest.raises(GeometryError, match="padding rows must repeat"):
        PolygonBatch.from_arrays(np.array([[[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 0, 0]]], float), [3])


@settings(max_examples=40, deadline=None)
@given(circles, polygons(), polygons(), st.tuples(*[st.floats(-8.0, 8.0)] * 3).map(np.array))
def test_translation_invariance_at_robot_scale(circ, Va, Vb, offset):
    # The TACCS spans about 7 m; distances must not lose accuracy far from the origin.
    c, n, R = circ
    for f, args, moved in (
        (fun_CP, (Circle(c, n, R), Polygon(Va)), (Circle(c + offset, n, R), Polygon(Va + offset))),
        (fun_DP, (Disc(c, n, R), Polygon(Va)), (Disc(c + offset, n, R), Polygon(Va + offset))),
        (fun_PP, (Polygon(Va), Polygon(Vb)), (Polygon(Va + offset), Polygon(Vb + offset))),
    ):
        assert f(*moved).distance == pytest.approx(f(*args).distance, abs=EXACT_TOL)
