"""The refinement's clearance between its samples: the least distance it reports for a motion (and so the
steps it accepts) is the pair's true minimum along the segment, located between the samples, not the least
sampled value. Judged against a dense scan of Coal's exact distances (no code shared with the search)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from taccs.case import load_case
from taccs.planning.clearance_rows import close_rows
from taccs.planning.joint_space import segment_configs
from taccs.planning.workspace import Workspace

#: Samples per segment of the refinement's fine grid (RefineSettings.constraint_samples 17: 4 * 16 + 1).
FINE = 65
#: Dense reference samples per segment.
DENSE = 8193
#: The located minimum agrees with the dense scan to this [m] (the scan's spacing, 1.2e-4 of sigma, at the
#: steepest slopes seen, about 4 m per unit sigma, leaves it up to about 0.25 mm above the true minimum).
ATOL = 3e-4

#: A bi-layer refinement's target on scene A whose arm-1 motion dips 5.7 mm below its fine samples near an
#: obstacle edge (to 47.8 mm at sigma 0.336; it failed its certificate before the minima were located).
DIPPING_TARGET = np.array([
    -0.8013178329109562, 0.16836738701344053, 1.3822852115340543, 1.011089933144825,
    1.3393094240032453, 0.7150547660861943, 0.5410899814502664, 0.26836209544204304,
    -0.43721485680377015, 0.5378254973956618, -0.8856284029962744, 0.3861653883513432,
])  # fmt: skip


@pytest.fixture(scope="module")
def ws() -> Workspace:
    case = load_case("sceneA_blocked_sweep")
    return Workspace.build(
        case.problem, case.robot, clearance=case.clearance_model, reference=case.reference_model
    )


def _dense_minimum(ws: Workspace, q: np.ndarray, reach: float) -> tuple[float, float]:
    """Least exact distance over both segments at DENSE samples (clipped at DI_thred + reach), and the least
    at the FINE samples alone."""
    level = ws.problem.clearance_threshold + reach
    dense = fine = level
    for seg in (0, 1):
        sig = np.linspace(0.0, 1.0, DENSE)[1 if seg == 0 else 0 :]
        d = ws.pairs.all_distances(segment_configs(ws.problem.q_start, q, seg, sig)).min(axis=1)
        dense = min(dense, float(d.min()))
        on_fine = np.isin(np.round(sig * (FINE - 1), 9) % 1, 0.0)
        fine = min(fine, float(d[on_fine].min()))
    return dense, fine


def test_the_least_distance_is_located_between_the_samples(ws: Workspace) -> None:
    reach = 0.05
    dense, fine = _dense_minimum(ws, DIPPING_TARGET, reach)
    assert fine > dense + 2e-3, "the example must dip well below its samples"
    least = close_rows(ws, DIPPING_TARGET, FINE, reach)[1]
    assert least == pytest.approx(dense, abs=ATOL)


@settings(max_examples=12, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_the_least_distance_matches_a_dense_scan_near_the_obstacles(ws: Workspace, seed: int) -> None:
    """Targets around the dipping one (up to 0.15 rad per joint): where the shapes stay apart, the reported
    least distance agrees with the dense scan's to ATOL (above it, steps that come closer would be
    accepted)."""
    q = DIPPING_TARGET + np.random.default_rng(seed).uniform(-0.15, 0.15, 12)
    reach = 0.05
    dense, _ = _dense_minimum(ws, q, reach)
    least = close_rows(ws, q, FINE, reach)[1]
    if dense >= ws.problem.clearance_threshold + reach:
        assert least == pytest.approx(dense)
    elif dense < 0.0:  # overlapping shapes (a penetration depth, not smooth): flagged as colliding is enough
        assert least < ws.problem.clearance_threshold
    else:
        assert dense - ATOL <= least <= dense + ATOL
