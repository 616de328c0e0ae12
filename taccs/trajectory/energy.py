"""Energy terms of the objectives (Eqs. 8, 12, 13), by name.

The energy term of Eqs. 8, 12 and 13 is printed as a sum over joints of "integral of S(t) dt", which is not an
energy (it depends on where the joint angles are measured from). Table 4 shows what the paper computed:
F = T + Path with Path = sum over joints of |theta_E - theta_S| in rad (docs/decisions.md, "Energy term").
The term is therefore pluggable, chosen by name from :data:`ENERGY_TERMS`:

- ``"path"`` (default): sum_i |theta_E,i - theta_S,i| [rad]; independent of T, so the best T is the
  shortest the limits allow (:func:`taccs.trajectory.quintic.min_duration`).
- ``"effort"``: sum_i integral_0^T S_i'(t)^2 dt = sum_i (10/7) d_i^2 / T [rad^2/s] for the quintic of
  Eq. 9; this one trades time against speed, so the best T is interior.

Add your own with :func:`register_energy`. Every function is vectorised over a leading batch axis:
joint arrays (N, 6), times (N,), results (N,).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from taccs.trajectory.quintic import effort_integral

__all__ = ["ENERGY_TERMS", "EnergyTerm", "energy_effort", "energy_path", "get_energy", "register_energy"]

#: An energy term: (theta_S (..., n_joints) [rad], theta_E (..., n_joints) [rad], T (...) [s]) -> (...).
EnergyTerm = Callable[[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]]


def energy_path(theta_s: ArrayLike, theta_e: ArrayLike, duration: ArrayLike) -> NDArray[np.float64]:
    """Joint path length sum_i |theta_E,i - theta_S,i| [rad] ("Path" of Table 4; ``duration`` is unused).

    Args:
        theta_s, theta_e: shape (..., n_joints) [rad].
        duration: T, shape (...) [s] (only broadcast against the batch shape).

    Returns:
        Shape (...).
    """
    d = np.asarray(theta_e, dtype=float) - np.asarray(theta_s, dtype=float)
    out = np.sum(np.abs(d), axis=-1)
    return np.broadcast_to(out, np.broadcast_shapes(out.shape, np.shape(duration))).copy()


def energy_effort(theta_s: ArrayLike, theta_e: ArrayLike, duration: ArrayLike) -> NDArray[np.float64]:
    """Sum over joints of integral_0^T S'(t)^2 dt = (10/7) d^2 / T for the quintic of Eq. 9 [rad^2/s].

    Shapes as :func:`energy_path`; T must be > 0 for an arm that moves.
    """
    return np.sum(effort_integral(theta_s, theta_e, duration), axis=-1)


#: Energy terms by name; extend with :func:`register_energy`.
ENERGY_TERMS: dict[str, EnergyTerm] = {"path": energy_path, "effort": energy_effort}


def register_energy(name: str, term: EnergyTerm, *, overwrite: bool = False) -> None:
    """Make ``term`` available as the energy term ``name`` of :class:`ObjectiveSettings`.

    Args:
        name: the key used in ``ObjectiveSettings(energy=name)``.
        term: callable (theta_S (..., n_joints), theta_E (..., n_joints), T (...)) -> (...), vectorised.
        overwrite: allow replacing an existing name.

    Raises:
        ValueError: if ``name`` exists and ``overwrite`` is False, or ``term`` is not callable.
    """
    if not callable(term):
        raise ValueError(f"register_energy: term for {name!r} is not callable")
    if name in ENERGY_TERMS and not overwrite:
        raise ValueError(f"register_energy: energy term {name!r} exists; pass overwrite=True to replace it")
    ENERGY_TERMS[name] = term


def get_energy(name: str) -> EnergyTerm:
    """The energy term registered as ``name``; ValueError listing the known names otherwise."""
    try:
        return ENERGY_TERMS[name]
    except KeyError:
        raise ValueError(f"unknown energy term {name!r}; known: {sorted(ENERGY_TERMS)}") from None
