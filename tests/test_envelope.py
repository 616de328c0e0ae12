"""Tests of taccs.geometry.envelope (slices, box faces, circumscribed prisms) and of the Fig. 6 study."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar

from taccs.errors import GeometryError
from taccs.geometry.envelope import (
    box_faces,
    box_faces_from_pose,
    circle_frame,
    circumscribed_polygon,
    cylinder_slices,
    max_envelope_error,
    n_edges,
    prism_faces,
)
from taccs.geometry.envelope_error import (
    CLAIM_BOUND_MM,
    CLAIM_EPSILON_MM,
    EDGE_CENTER_MM,
    EDGE_NORMAL,
    EDGE_RADIUS_MM,
    N_REFERENCE,
    WORKED_POINT,
    WORKED_POINT_TOL_MM,
    envelope_error_table,
)
from taccs.geometry.primitives import PolygonBatch, newell_normal

#: Geometric identities of the envelopes [m].
GEOM_TOL = 1e-12
#: The independent exact disc-circle distance against d_r, beyond the reference polygon's own error [mm].
EXACT_TOL_MM = 1e-6

# Table A1 obstacles, mm.
O1 = [
    [850, 450, 500],
    [1150, 450, 500],
    [1150, 750, 500],
    [850, 750, 500],
    [850, 450, 1300],
    [1150, 450, 1300],
    [1150, 750, 1300],
    [850, 750, 1300],
]
O10_PUBLISHED = [
    [3580, 410.12, 579.83],
    [3820, 410.12, 579.83],
    [3820, 579.83, 410.12],
    [3580, 579.83, 410.12],
    [3580, 692.97, 862.67],
    [3820, 692.97, 862.67],
    [3580, 862.67, 692.97],
    [3580, 862.67, 692.97],
]


def test_n_edges_rule_and_paper_example():
    # Section 3: R = 50 mm, epsilon = 5 mm gives N_e >= 7.3, so 8 edges.
    assert math.pi / math.acos(50 / 55) == pytest.approx(7.3, abs=0.05)
    assert n_edges(0.050, 0.005) == 8
    assert max_envelope_error(0.050, 8) <= 0.005
    with pytest.raises(GeometryError, match="epsilon must be positive"):
        n_edges(0.05, 0.0)
    with pytest.raises(GeometryError, match="radius must be positive"):
        n_edges(-0.05, 0.005)


@settings(max_examples=200, deadline=None)
@given(st.floats(0.01, 2.0), st.floats(1e-4, 0.5))
def test_n_edges_meets_the_error_bound_minimally(R, eps):
    ne = n_edges(R, eps)
    assert max_envelope_error(R, ne) <= eps * (1 + 1e-12)
    if ne - 1 >= 3:
        assert max_envelope_error(R, ne - 1) > eps * (1 - 1e-12)


def test_circle_frame_is_deterministic():
    np.testing.assert_allclose(circle_frame([0, 0, 1]), np.eye(3), atol=GEOM_TOL)
    # Axis along world x: world y seeds the frame.
    np.testing.assert_allclose(circle_frame([2, 0, 0]), [[0, 1, 0], [0, 0, 1], [1, 0, 0]], atol=GEOM_TOL)
    F = circle_frame([1, 2, 3])
    np.testing.assert_allclose(F @ F.T, np.eye(3), atol=GEOM_TOL)
    assert np.linalg.det(F) == pytest.approx(1.0)
    assert np.cross([1, 0, 0], F[0]) @ F[2] == pytest.approx(
        0.0, abs=GEOM_TOL
    )  # x lies in span(world x, axis)
    assert F[0][0] > 0


def test_circumscribed_polygon():
    c, axis, R, n = np.array([0.1, 0.2, 0.3]), np.array([0.0, 0.0, 1.0]), 0.15, 7
    V = circumscribed_polygon(c, axis, R, n)
    np.testing.assert_allclose(V[0], c + [R / math.cos(math.pi / n), 0, 0], atol=GEOM_TOL)
    mids = 0.5 * (V + np.roll(V, -1, axis=0))
    np.testing.assert_allclose(np.linalg.norm(mids - c, axis=1), R, atol=GEOM_TOL)  # edges touch the circle
    assert newell_normal(V) @ axis > 0  # counter-clockwise about the axis


def test_cylinder_slices():
    env = cylinder_slices([0, 0, 0], [0, 0, 1.0], 0.1, 0.3)
    assert len(env.slices) == 5  # ceil(1 / 0.3) + 1
    assert env.spacing == pytest.approx(0.25)
    np.testing.assert_allclose(env.slices.centers[[0, -1]], [[0, 0, 0], [0, 0, 1]], atol=GEOM_TOL)
    np.testing.assert_allclose(env.slices.normals, np.tile([0, 0, 1.0], (5, 1)))
    np.testing.assert_allclose(env.end_discs.centers, [[0, 0, 0], [0, 0, 1]])
    # Exact multiple: L / h = 4 gives 5 slices at spacing h.
    assert len(cylinder_slices([0, 0, 0], [1.0, 0, 0], 0.1, 0.25).slices) == 5
    with pytest.raises(GeometryError, match="zero length"):
        cylinder_slices([0, 0, 0], [0, 0, 0], 0.1, 0.05)
    with pytest.raises(GeometryError, match="spacing must be positive"):
        cylinder_slices([0, 0, 0], [0, 0, 1], 0.1, 0.0)


def _outward(batch: PolygonBatch, centre) -> np.ndarray:
    cent = np.array([batch.vertices[m, : batch.counts[m]].mean(axis=0) for m in range(len(batch))])
    return np.einsum("ij,ij->i", batch.normals(), cent - centre)


def test_box_faces_table_a1():
    faces = box_faces(np.array(O1) * 1e-3, name="O1")
    PolygonBatch.from_arrays(faces.vertices, faces.counts)  # every face validates
    assert np.all(_outward(faces, np.mean(O1, axis=0) * 1e-3) > 0)
    areas = np.linalg.norm(newell_normal(faces.vertices), axis=1) / 2
    np.testing.assert_allclose(sorted(areas), sorted([0.09, 0.09, 0.24, 0.24, 0.24, 0.24]), atol=GEOM_TOL)
    # Case 2's obstacle 10 as published: vertex 8 (index 7) repeats vertex 7 (index 6).
    with pytest.raises(GeometryError, match=r"O10: vertex index 7 .* duplicates vertex index 6"):
        box_faces(np.array(O10_PUBLISHED) * 1e-3, name="O10")
    fixed = np.array(O10_PUBLISHED)
    fixed[6] = [3820, 862.67, 692.97]
    faces = box_faces(fixed * 1e-3, name="O10")  # rounded to 0.01 mm, planar within the default tolerance
    assert np.all(_outward(faces, fixed.mean(axis=0) * 1e-3) > 0)
    # Reversed order (0-3 clockwise from the top) gives the same outward faces.
    flipped = np.array(O1)[[3, 2, 1, 0, 7, 6, 5, 4]] * 1e-3
    assert np.all(_outward(box_faces(flipped), np.mean(O1, axis=0) * 1e-3) > 0)
    with pytest.raises(GeometryError, match="shape"):
        box_faces(np.zeros((7, 3)))


def test_box_faces_from_pose():
    th = 0.4
    Rz = np.array([[math.cos(th), -math.sin(th), 0], [math.sin(th), math.cos(th), 0], [0, 0, 1]])
    faces = box_faces_from_pose([1, 2, 3], [0.2, 0.4, 0.6], Rz)
    c = np.array([1, 2, 3])
    offsets = np.einsum("ij,ij->i", faces.normals(), faces.vertices[:, 0] - c)
    np.testing.assert_allclose(sorted(offsets), [0.1, 0.1, 0.2, 0.2, 0.3, 0.3], atol=GEOM_TOL)
    with pytest.raises(GeometryError, match="rotation"):
        box_faces_from_pose([0, 0, 0], [1, 1, 1], 2 * np.eye(3))


@settings(max_examples=25, deadline=None)
@given(
    st.floats(0.05, 0.6),
    st.floats(0.001, 0.05),
    st.tuples(*[st.floats(-1, 1)] * 3),
    st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda v: np.linalg.norm(v) > 0.1),
)
def test_prism_envelope_contains_cylinder_within_epsilon(R, eps, p1, axis):
    p1, axis = np.array(p1), np.array(axis)
    p2 = p1 + axis
    prism = prism_faces(p1, p2, R, epsilon=eps)
    ne = n_edges(R, eps)
    assert len(prism) == ne + 2
    np.testing.assert_array_equal(prism.counts, [4] * ne + [ne, ne])
    PolygonBatch.from_arrays(prism.vertices, prism.counts)  # every face validates, padding included
    mid = 0.5 * (p1 + p2)
    nrm = prism.normals()
    assert np.all(_outward(prism, mid) > 0)
    # Side planes are tangent to the cylinder (distance R from the axis), caps through p1 and p2.
    off = np.einsum("ij,ij->i", nrm, prism.vertices[:, 0] - mid)
    np.testing.assert_allclose(off[:ne], R, rtol=1e-10)
    np.testing.assert_allclose(off[ne:], np.linalg.norm(axis) / 2, rtol=1e-10)
    # Vertices are at most epsilon outside the cylinder; the first one on the frame's +x.
    a = axis / np.linalg.norm(axis)
    w = prism.vertices[:ne, 0] - p1
    radial = np.linalg.norm(w - np.outer(w @ a, a), axis=1)
    assert np.all(radial - R <= eps + GEOM_TOL)
    x_dir = circle_frame(a)[0]
    np.testing.assert_allclose(w[0] / np.linalg.norm(w[0]), x_dir, atol=1e-9)
    # Points of the cylinder lie inside every face's half-space.
    rng = np.random.default_rng(0)
    F = circle_frame(a)
    t, ang, r = rng.uniform(0, 1, 200), rng.uniform(0, 2 * np.pi, 200), R * np.sqrt(rng.uniform(0, 1, 200))
    pts = p1 + np.outer(t, axis) + (r * np.cos(ang))[:, None] * F[0] + (r * np.sin(ang))[:, None] * F[1]
    signed = np.einsum("pmi,mi->pm", pts[:, None, :] - prism.vertices[None, :, 0], nrm)
    assert np.all(signed <= GEOM_TOL)


def test_prism_with_fixed_edge_count_and_errors():
    prism = prism_faces([0, 0, 0.55], [0, 0, 1.3], 0.2, n=12)  # Table A1 obstacle 3 with N_e = 12
    assert len(prism) == 14
    with pytest.raises(GeometryError, match="exactly one of epsilon and n"):
        prism_faces([0, 0, 0], [0, 0, 1], 0.2)
    with pytest.raises(GeometryError, match="at least 3"):
        prism_faces([0, 0, 0], [0, 0, 1], 0.2, n=2)


# ------------------------------------------------------------------------------------------------------------
# Fig. 6


def _exact_disc_circle_mm(R_mm: float) -> float:
    """Independent exact distance between the study's circular edge and the disc of radius R (closed form for
    a point against a disc, minimised over the edge's angle by dense sampling and bounded Brent)."""
    c = np.array(EDGE_CENTER_MM)
    n = np.array(EDGE_NORMAL) / np.linalg.norm(EDGE_NORMAL)
    u = np.cross(n, [0.0, 0.0, 1.0])
    u /= np.linalg.norm(u)
    v = np.cross(n, u)

    def f(t):
        t = np.atleast_1d(t)
        x = c + EDGE_RADIUS_MM * (np.cos(t)[:, None] * u + np.sin(t)[:, None] * v)
        rho = np.hypot(x[:, 0], x[:, 1])
        return np.hypot(x[:, 2], np.maximum(rho - R_mm, 0.0))

    t = np.linspace(0, 2 * np.pi, 20001)
    i = int(np.argmin(f(t)))
    step = t[1] - t[0]
    r = minimize_scalar(
        lambda s: float(f(t[i] + s)[0]), bounds=(-step, step), method="bounded", options={"xatol": 1e-14}
    )
    return float(r.fun)


@pytest.fixture(scope="module")
def table():
    return envelope_error_table(np.arange(1.0, 20.5, 0.5))


def test_error_between_zero_and_epsilon(table):
    ref_slack = np.array([max_envelope_error(R, N_REFERENCE) for R in table.R_mm])  # mm, the 1000-gon's own
    assert np.all(table.E_mm >= -ref_slack - 1e-9)
    assert np.all(table.E_mm <= table.epsilon_mm)
    assert np.all(
        [
            max_envelope_error(R, n) <= e
            for R, e, n in zip(table.R_mm, table.epsilon_mm, table.N_e, strict=True)
        ]
    )


def test_worked_point_and_claim(table):
    R, eps, E_paper = WORKED_POINT
    assert table.error_at(R, eps) == pytest.approx(E_paper, abs=WORKED_POINT_TOL_MM)
    assert table.N_e[np.flatnonzero((table.R_mm == R) & (table.epsilon_mm == eps))[0]] == 7
    sel = table.epsilon_mm <= CLAIM_EPSILON_MM
    assert np.all(table.E_mm[sel] < CLAIM_BOUND_MM)


def test_reference_distance_against_exact_disc(table):
    for R in np.unique(table.R_mm):
        d_r = table.d_r_mm[table.R_mm == R][0]
        exact = _exact_disc_circle_mm(R)
        # The 1000-gon contains the disc, so it is nearer, by at most its own envelope error.
        assert d_r <= exact + EXACT_TOL_MM
        assert exact - d_r <= max_envelope_error(R, N_REFERENCE) + EXACT_TOL_MM
