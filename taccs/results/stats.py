"""Statistics of Section 5 as the paper defines them: population sigma, c_v, reductions and gaps.

``sigma`` is the *population* standard deviation (divide by n, not n - 1), ``c_v = sigma / mu x 100 %``,
and a method's reduction over another is ``(mu_s - mu_b) / mu_s x 100 %`` (Table 3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike


@dataclass(frozen=True)
class Stats:
    """Mean, population standard deviation and coefficient of variation (Section 5, Table 3).

    Attributes:
        n: number of values.
        mean: mu.
        std: sigma = sqrt(sum (t_i - mu)^2 / n) (population, as the paper defines it).
        cv: c_v = sigma / mu x 100 [%] (NaN if mu = 0).
    """

    n: int
    mean: float
    std: float
    cv: float


def population_stats(values: ArrayLike) -> Stats:
    """mu, sigma (population, ddof = 0) and c_v [%] of a 1-D sample, as Table 3 defines them.

    Raises:
        ValueError: empty or non-finite input.
    """
    x = np.asarray(values, dtype=float).ravel()
    if x.size == 0:
        raise ValueError("population_stats: no values")
    if not np.isfinite(x).all():
        raise ValueError(f"population_stats: non-finite values {x[~np.isfinite(x)].tolist()}")
    mu = float(x.mean())
    sigma = float(np.sqrt(np.mean((x - mu) ** 2)))
    cv = 100.0 * sigma / mu if mu != 0.0 else math.nan
    return Stats(n=int(x.size), mean=mu, std=sigma, cv=cv)


def reduction(reference: float, other: float) -> float:
    """(reference - other) / reference x 100 [%], e.g. Table 3's (mu_s - mu_b) / mu_s; NaN at reference 0."""
    return 100.0 * (reference - other) / reference if reference != 0.0 else math.nan


def gap_to_best(value: float, best: float) -> float:
    """(value - best) / |best| x 100 [%]: how far a method's F is above the best-known F."""
    return 100.0 * (value - best) / abs(best) if best != 0.0 else math.nan
