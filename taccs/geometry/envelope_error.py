"""The envelope error study of Section 3 / Fig. 6: how much the circumscribed-polygon envelope of a disc
changes its distance to a circular edge.

Setup (Section 3): discs ("circular planes") of R = 50, 100, 150, 200 mm centred at C = (0, 0, 0) with normal
n = (0, 0, 1); a circular edge of R_e = 150 mm centred at C_e = (200, 300, 400) mm with normal (1, 1, 1) /
sqrt(3). For each epsilon, N_e = ceil(pi / acos(R / (epsilon + R))); the disc is replaced by its circumscribed
regular N_e-gon (first vertex on +x); d_p = fun_CP(edge, polygon); d_r the same with N_e = 1000; E = d_r -
d_p. The paper's worked point: R = 150 mm, epsilon = 17 mm gives E = 11.51 mm; and E < 5 mm for all radii when
epsilon <= 5 mm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from taccs.geometry.distance import fun_CP_batch
from taccs.geometry.envelope import circumscribed_polygon, n_edges

#: Paper's setup, mm.
RADII_MM = (50.0, 100.0, 150.0, 200.0)
EDGE_RADIUS_MM = 150.0
EDGE_CENTER_MM = (200.0, 300.0, 400.0)
EDGE_NORMAL = (1.0, 1.0, 1.0)
DISC_CENTER_MM = (0.0, 0.0, 0.0)
DISC_NORMAL = (0.0, 0.0, 1.0)
#: Edges of the "real" (reference) polygon.
N_REFERENCE = 1000
#: The worked point of Section 3 (R [mm], epsilon [mm], E [mm]) and the tolerance used to call it reproduced
#: [mm].
WORKED_POINT = (150.0, 17.0, 11.51)
WORKED_POINT_TOL_MM = 0.05
#: The claim of Section 3: E below this [mm] for every radius when epsilon <= CLAIM_EPSILON_MM.
CLAIM_EPSILON_MM = 5.0
CLAIM_BOUND_MM = 5.0


@dataclass(frozen=True)
class EnvelopeErrorTable:
    """One row per (R, epsilon), columns as arrays (mm, N_e integer)."""

    R_mm: NDArray[np.float64]
    epsilon_mm: NDArray[np.float64]
    N_e: NDArray[np.intp]
    d_r_mm: NDArray[np.float64]
    d_p_mm: NDArray[np.float64]
    E_mm: NDArray[np.float64]

    COLUMNS = ("R_mm", "epsilon_mm", "N_e", "d_r_mm", "d_p_mm", "E_mm")

    def rows(self) -> list[tuple]:
        return list(zip(*(getattr(self, c).tolist() for c in self.COLUMNS), strict=True))

    def error_at(self, R_mm: float, epsilon_mm: float) -> float:
        """E [mm] of the row (R, epsilon); raises KeyError if the table has no such row."""
        hit = np.flatnonzero(np.isclose(self.R_mm, R_mm) & np.isclose(self.epsilon_mm, epsilon_mm))
        if hit.size == 0:
            raise KeyError(f"no row with R = {R_mm} mm, epsilon = {epsilon_mm} mm")
        return float(self.E_mm[hit[0]])


def _polygons(
    radii_m: NDArray[np.float64],
    counts: NDArray[np.intp],
    center: NDArray[np.float64],
    normal: NDArray[np.float64],
) -> NDArray[np.float64]:
    k = int(counts.max())
    out = np.empty((radii_m.size, k, 3))
    for m, (r, ne) in enumerate(zip(radii_m, counts, strict=True)):
        v = circumscribed_polygon(center, normal, float(r), int(ne))
        out[m, :ne] = v
        out[m, ne:] = v[-1]
    return out


def envelope_error_table(
    epsilons_mm: ArrayLike | None = None, radii_mm: ArrayLike = RADII_MM, n_reference: int = N_REFERENCE
) -> EnvelopeErrorTable:
    """Compute Fig. 6: E = d_r - d_p for every radius and epsilon (Section 3).

    Args:
        epsilons_mm: (n_eps,) epsilon values [mm]; default 1, 2, ..., 20.
        radii_mm: disc radii [mm].
        n_reference: edges of the reference polygon that gives d_r.

    Returns:
        Table of len(radii) * n_eps rows, radius-major, in mm.
    """
    eps = np.arange(1.0, 21.0) if epsilons_mm is None else np.asarray(epsilons_mm, dtype=np.float64)
    radii = np.asarray(radii_mm, dtype=np.float64)
    R_col = np.repeat(radii, eps.size)
    e_col = np.tile(eps, radii.size)
    n_col = np.array([n_edges(r * 1e-3, e * 1e-3) for r, e in zip(R_col, e_col, strict=True)], dtype=np.intp)
    center, normal = np.array(DISC_CENTER_MM) * 1e-3, np.array(DISC_NORMAL)
    ce = np.array(EDGE_CENTER_MM) * 1e-3
    ne = np.array(EDGE_NORMAL) / np.linalg.norm(EDGE_NORMAL)
    re = EDGE_RADIUS_MM * 1e-3

    def distances(radii_m: NDArray[np.float64], counts: NDArray[np.intp]) -> NDArray[np.float64]:
        m = radii_m.size
        d, _, _ = fun_CP_batch(
            np.tile(ce, (m, 1)),
            np.tile(ne, (m, 1)),
            np.full(m, re),
            _polygons(radii_m, counts, center, normal),
            counts,
        )
        return d

    d_p = distances(R_col * 1e-3, n_col)
    d_ref = distances(radii * 1e-3, np.full(radii.size, int(n_reference), dtype=np.intp))
    d_r = np.repeat(d_ref, eps.size)
    return EnvelopeErrorTable(R_col, e_col, n_col, d_r * 1e3, d_p * 1e3, (d_r - d_p) * 1e3)
