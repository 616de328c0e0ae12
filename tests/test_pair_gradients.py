"""Exact pair distances and their joint-space gradients (the refinement's clearance rows).

Oracles: Coal through the reference model's own per-pair query (``ReferenceModel.pair_distances``, a different
code path over the same geometry) for the values, central finite differences of the values for the
gradients (pairs apart by more than 1 mm where the distance is smooth, not where the closest features
switch).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from taccs.case import load_case
from taccs.planning.workspace import Workspace

#: Same Coal queries, per pair or all pairs at once (GJK tolerance 1e-10) [m]; overlapping shapes go through
#: EPA, whose depth is looser ...
SAME_ATOL = 1e-8
DEPTH_ATOL = 1e-5
#: ... and against the reference model (GJK tolerance 1e-6, depths clamped to 0) [m], also relative.
DISTANCE_ATOL = 2e-6
#: Central-difference step [rad] and agreement of the gradients [m/rad].
STEP = 1e-5
GRADIENT_ATOL = 2e-4


@pytest.fixture(scope="module")
def ws() -> Workspace:
    case = load_case("sceneA_blocked_sweep")
    return Workspace.build(
        case.problem, case.robot, clearance=case.clearance_model, reference=case.reference_model
    )


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_evaluate_rows_is_evaluate_gathered(ws: Workspace, seed: int) -> None:
    """The refinement's rows in any order (configurations repeated, pairs interleaved) are what ``evaluate``
    gives at ``select[config, pair]``, put back in the caller's order; shapes (R,) and (R, 12)."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (5, 12))
    select = rng.random((5, len(ws.pairs))) < 0.2
    config, pair = np.nonzero(select)
    order = rng.permutation(config.size)
    config, pair = config[order], pair[order]
    d, g = ws.pairs.evaluate(q, select)
    d_rows, g_rows = ws.pairs.evaluate_rows(q, config, pair)
    assert d_rows.shape == (config.size,) and g_rows.shape == (config.size, 12)
    apart = d[config, pair] > 0.0
    np.testing.assert_allclose(d_rows[apart], d[config, pair][apart], atol=SAME_ATOL)
    np.testing.assert_allclose(d_rows, d[config, pair], atol=DEPTH_ATOL)
    # Where the closest points are not unique (parallel faces), Coal's state from the queries before picks
    # one of them: the gradients agree to the finite differences' tolerance, not to the bit.
    np.testing.assert_allclose(g_rows[apart], g[config, pair][apart], atol=GRADIENT_ATOL)
    empty_d, empty_g = ws.pairs.evaluate_rows(q, [], [])
    assert empty_d.shape == (0,) and empty_g.shape == (0, 12)


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_pair_distances_match_the_reference_and_finite_differences(ws: Workspace, seed: int) -> None:
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (6, 12))
    select = rng.random((6, len(ws.pairs))) < 0.2
    d, g = ws.pairs.evaluate(q, select)
    full = ws.pairs.all_distances(q)
    assert np.all(np.isinf(d[~select])) and np.all(g[~select] == 0.0)
    np.testing.assert_allclose(d[select & (full > 0)], full[select & (full > 0)], atol=SAME_ATOL)
    np.testing.assert_allclose(d[select], full[select], atol=DEPTH_ATOL)
    for i in range(2):
        by_name = ws.reference.pair_distances(q[i])
        reference = np.array([by_name[pair] for pair in ws.pairs.pairs])
        # Clamped at 0 there; GJK's tolerance is relative to the distance.
        np.testing.assert_allclose(
            np.maximum(full[i], 0.0), reference, rtol=DISTANCE_ATOL, atol=DISTANCE_ATOL
        )
    apart = select & (full > 1e-3)
    for j in range(12):
        e = np.zeros(12)
        e[j] = STEP
        plus, _ = ws.pairs.evaluate(q + e, apart, gradient=False)
        minus, _ = ws.pairs.evaluate(q - e, apart, gradient=False)
        # Where the closest features switch within the step (a box's face to its edge), the distance has a
        # kink and no derivative: the one-sided differences disagree there, and those pairs are left out.
        kink = np.abs((plus[apart] - d[apart]) - (d[apart] - minus[apart])) / STEP >= GRADIENT_ATOL
        numeric = (plus[apart] - minus[apart]) / (2 * STEP)
        np.testing.assert_allclose(g[apart, j][~kink], numeric[~kink], atol=GRADIENT_ATOL)
