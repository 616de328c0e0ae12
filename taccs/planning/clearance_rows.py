"""The clearance rows of the local refinement: which (segment, sigma, pair) the exact distance is imposed at.

Along the two straight motions to a target, the pairs closer than DI_thred + a reach at the refinement's fine
samples, at their sampled minima and at their true minima between samples (:func:`close_rows`), the rows at
a failed certificate's sample (:func:`close_rows_at`), and the motion's least exact clearance
(:func:`motion_clearance`). Coal's exact distances (:class:`~taccs.collision.pair_gradients.PairDistances`);
the envelope's lower bound skips the configurations that are far.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from taccs.description.joints import ARM1, ARM2, N_JOINTS
from taccs.planning.joint_space import segment_configs
from taccs.planning.workspace import Workspace
from taccs.settings import RefineSettings

__all__ = ["close_rows", "close_rows_at", "fine_samples", "motion_clearance"]

#: Steps of the search for a pair's true minimum between the samples (:func:`_pair_minima`).
_MINIMUM_STEPS = 4


def fine_samples(settings: RefineSettings) -> int:
    """Path samples per segment at which the refinement checks its steps' clearance: four per interval of
    ``settings.constraint_samples`` (sigma 0 and 1 included)."""
    return 4 * (settings.constraint_samples - 1) + 1


def close_rows(
    ws: Workspace,
    q: NDArray[np.float64],
    n_samples: int,
    reach: float,
    also: frozenset[tuple[int, float]] = frozenset(),
    slack: float = 0.0,
) -> tuple[set[tuple[int, float, int]], float, set[tuple[int, float, int]]]:
    """(segment, sigma, pair) rows whose exact distance is below DI_thred + reach, and the least distance, at
    ``n_samples`` even samples per segment and the (segment, sigma) samples ``also``, and at the close pairs'
    minima between them (counted ``slack`` [m] higher); and the rows at those minima (a subset)."""
    qs = ws.problem.q_start
    sigma = np.linspace(0.0, 1.0, n_samples)
    rows: set[tuple[int, float, int]] = set()
    minima: set[tuple[int, float, int]] = set()
    least = np.inf
    level = ws.problem.clearance_threshold + reach
    half_h = 0.5 * ws.problem.slice_spacing
    for seg in (0, 1):
        sig = np.union1d(sigma, [t for s_, t in also if s_ == seg])
        sig = sig[1:] if seg == 0 else sig  # sigma 0 of segment 0 is the start: it cannot be changed
        configs = segment_configs(qs, q, seg, sig)
        # The envelope bounds every true distance from below by DI - h/2: far configurations need no Coal.
        di = ws.clearance.distance_batch(configs, cap=level + half_h).distance
        near = di - half_h < level
        if not np.all(near):
            least = min(least, level)  # the others are known to be >= level
        if not np.any(near):
            continue
        d = np.full((len(sig), len(ws.pairs)), np.inf)
        d[near] = ws.pairs.all_distances(configs[near])
        least = min(least, float(d.min()))
        # Along the segment a pair's distance is smooth: constraining it at its local minima keeps it above
        # the level (the exchange rounds add the minima that move to new samples).
        padded = np.vstack([np.full((1, d.shape[1]), np.inf), d, np.full((1, d.shape[1]), np.inf)])
        minimum = (d <= padded[:-2]) & (d <= padded[2:]) & (d < level)
        for i, c in zip(*np.nonzero(minimum), strict=True):
            rows.add((seg, float(sig[i]), int(c)))
        # The true minimum of a pair lies between samples, and near an obstacle's edge it dips steeply (on
        # scene A 6 mm below the samples, within 1/64 of sigma): locate it (:func:`_pair_minima`), count
        # its distance in ``least`` (else a step is accepted whose motion dips below the threshold between
        # samples, and the certificate refuses it) and impose a row there.
        # A minimum at a segment's end sample is searched for too, on its one side: the distance can turn
        # just before the end (scene A: 1.7 mm below the last sample, at sigma 0.993). So is one whose
        # neighbour is far (not evaluated here; _pair_minima evaluates the bracket's ends itself): on scene
        # A a pair fell from 126 mm to 86 mm between samples, its neighbour beyond the envelope's reach.
        i_min, c_min = np.nonzero(minimum)
        if i_min.size:
            sig_star, d_star = _pair_minima(ws, seg, q, sig, d, i_min, c_min)
            least = min(least, float(d_star.min()) + slack)
            moved = sig_star != sig[i_min]  # else the minimum is the sample itself
            for t, c in zip(sig_star[moved].tolist(), c_min[moved].tolist(), strict=True):
                minima.add((seg, round(t, 6), int(c)))
    return rows | minima, least, minima


def _pair_minima(
    ws: Workspace,
    seg: int,
    q: NDArray[np.float64],
    sig: NDArray[np.float64],
    d: NDArray[np.float64],
    i_min: NDArray[np.intp],
    c_min: NDArray[np.intp],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Where between its neighbouring samples each sampled minimum ``d[i_min, c_min]`` of a pair's exact
    distance along segment ``seg`` really lies, and its distance there: shapes (K,), (K,) [-, m]. A minimum
    at an end sample is searched for between it and its one neighbour.

    Near an obstacle's edge the distance along a segment has a kink (a V), where parabolic interpolation
    converges slowly: the bracket is cut instead where the tangents at its ends meet (exact for a V, and
    superlinear on a smooth minimum), the slope being Coal's gradient along the segment. All K minima are
    searched at once, one batch of :meth:`~taccs.collision.pair_gradients.PairDistances.evaluate_rows` per
    step.
    """
    qs = ws.problem.q_start
    stroke = np.zeros(N_JOINTS)
    arm = ARM1 if seg == 0 else ARM2
    stroke[arm] = q[arm] - qs[arm]  # d config / d sigma on this segment
    k = i_min.size

    def value_slope(s: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        n = s.size
        configs = segment_configs(qs, q, seg, s)
        dist, grad = ws.pairs.evaluate_rows(configs, np.arange(n), np.tile(c_min, n // k))
        return dist, grad @ stroke

    last = len(sig) - 1
    x3 = np.concatenate([sig[np.maximum(i_min - 1, 0)], sig[i_min], sig[np.minimum(i_min + 1, last)]])
    y3, s3 = value_slope(x3)
    (xa, xb, xc), (ya, yb, yc), (sa, sb, sc) = x3.reshape(3, k), y3.reshape(3, k), s3.reshape(3, k)
    best_x, best_y = xb.copy(), yb.copy()
    # The half of the bracket that the middle sample's slope points into.
    down = sb < 0.0
    xa, ya, sa = np.where(down, xb, xa), np.where(down, yb, ya), np.where(down, sb, sa)
    xc, yc, sc = np.where(down, xc, xb), np.where(down, yc, yb), np.where(down, sc, sb)
    for _ in range(_MINIMUM_STEPS):
        with np.errstate(divide="ignore", invalid="ignore"):
            u = (yc - ya + sa * xa - sc * xc) / (sa - sc)
        ok = (sa < 0.0) & (sc > 0.0) & (u > xa) & (u < xc)
        u = np.where(ok, u, 0.5 * (xa + xc))
        yu, su = value_slope(u)
        better = yu < best_y
        best_x, best_y = np.where(better, u, best_x), np.where(better, yu, best_y)
        left = su < 0.0  # the minimum lies right of u
        xa, ya, sa = np.where(left, u, xa), np.where(left, yu, ya), np.where(left, su, sa)
        xc, yc, sc = np.where(left, xc, u), np.where(left, yc, yu), np.where(left, sc, su)
    return best_x, best_y


def close_rows_at(
    ws: Workspace, q: NDArray[np.float64], segment: int, sigma: float, settings: RefineSettings
) -> set[tuple[int, float, int]]:
    """Clearance rows at ``sigma`` of a segment and its two neighbours at the fine spacing: the pairs there
    closer than DI_thred + activation (for a certificate that failed near ``sigma``)."""
    step = 1.0 / (fine_samples(settings) - 1)
    sig = np.unique(np.clip([sigma - step, sigma, sigma + step], 0.0, 1.0))
    if segment == 0:
        sig = sig[sig > 0.0]
    d = ws.pairs.all_distances(segment_configs(ws.problem.q_start, q, segment, sig))
    level = ws.problem.clearance_threshold + settings.activation
    return {(segment, float(sig[i]), int(c)) for i, c in zip(*np.nonzero(d < level), strict=True)}


def motion_clearance(ws: Workspace, q: NDArray[np.float64], settings: RefineSettings, reach: float) -> float:
    """Least exact distance [m] along the two straight motions to target q at the refinement's fine samples,
    or DI_thred + ``reach`` if the motion stays farther than that from every obstacle."""
    least = close_rows(ws, q, fine_samples(settings), reach)[1]
    return min(least, ws.problem.clearance_threshold + reach)
