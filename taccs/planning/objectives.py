"""Objective functions of the single (Eq. 8) and bi-layer (Eqs. 11-13) optimisations, and Table 4's F.

Each function is one equation of Section 4, vectorised over a leading batch axis (joint arrays (N, 6), times
(N,), results (N,)). The energy term is chosen by name (:mod:`taccs.trajectory.energy`); the weights are an
:class:`~taccs.settings.ObjectiveSettings`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from taccs.settings import ObjectiveSettings
from taccs.trajectory.energy import (
    ENERGY_TERMS,
    EnergyTerm,
    energy_effort,
    energy_path,
    get_energy,
    register_energy,
)
from taccs.trajectory.motion import Motion

__all__ = [
    "ENERGY_TERMS",
    "EnergyTerm",
    "ObjectiveSettings",
    "Table4Metrics",
    "energy_effort",
    "energy_path",
    "f_b1",
    "f_b2",
    "f_b3",
    "f_s",
    "get_energy",
    "register_energy",
    "table4_f",
    "table4_metrics",
]

_DEFAULT_SETTINGS = ObjectiveSettings()


def _arm_objective(
    theta_s: ArrayLike, theta_e: ArrayLike, duration: ArrayLike, settings: ObjectiveSettings
) -> NDArray[np.float64]:
    T = np.asarray(duration, dtype=float)
    energy = settings.energy_term()(np.asarray(theta_s, float), np.asarray(theta_e, float), T)
    return settings.w1 * T + settings.w2 * settings.w_prime * energy


def f_s(
    q1_start: ArrayLike,
    q1_end: ArrayLike,
    q2_start: ArrayLike,
    q2_end: ArrayLike,
    t_a1: ArrayLike,
    t_a2: ArrayLike,
    settings: ObjectiveSettings = _DEFAULT_SETTINGS,
) -> NDArray[np.float64]:
    """Objective of the single optimisation, Eq. 8: w1 (T_A1 + T_A2) + w2 w' (E_A1 + E_A2).

    Args:
        q1_start, q1_end: arm-1 angles, shape (..., 6) [rad], e.g. a swarm (N, 6).
        q2_start, q2_end: arm-2 angles, shape (..., 6) [rad].
        t_a1, t_a2: motion times, shape (...) [s].
        settings: weights and energy term.

    Returns:
        Shape (...).
    """
    term = settings.energy_term()
    T1 = np.asarray(t_a1, dtype=float)
    T2 = np.asarray(t_a2, dtype=float)
    energy = term(np.asarray(q1_start, float), np.asarray(q1_end, float), T1) + term(
        np.asarray(q2_start, float), np.asarray(q2_end, float), T2
    )
    return settings.w1 * (T1 + T2) + settings.w2 * settings.w_prime * energy


def f_b1(theta_a1: ArrayLike, theta_a2: ArrayLike) -> NDArray[np.float64]:
    """Layer-1 objective of the bi-layer optimisation, Eq. 11: sqrt(sum theta_A1,i^2 + sum theta_A2,i^2).

    Args:
        theta_a1: arm-1 target angles (IK solution), shape (..., 6) [rad].
        theta_a2: arm-2 target angles, shape (..., 6) [rad].

    Returns:
        Shape (...) [rad].
    """
    a1 = np.asarray(theta_a1, dtype=float)
    a2 = np.asarray(theta_a2, dtype=float)
    return np.sqrt(np.sum(a1**2, axis=-1) + np.sum(a2**2, axis=-1))


def f_b2(
    theta_s: ArrayLike,
    theta_e: ArrayLike,
    t_a1: ArrayLike,
    settings: ObjectiveSettings = _DEFAULT_SETTINGS,
) -> NDArray[np.float64]:
    """Layer-2 objective of arm 1, Eq. 12: w1 T_A1 + w2 w' E_A1.

    Args:
        theta_s, theta_e: arm-1 start / end angles, shape (..., 6) [rad] (or (6,) broadcast against T).
        t_a1: T_A1, shape (...) [s], e.g. the swarm of the 1-D layer-2 PSO (N,).
        settings: weights and energy term.

    Returns:
        Shape broadcast of (...) of the angles and of ``t_a1``.
    """
    return _arm_objective(theta_s, theta_e, t_a1, settings)


def f_b3(
    theta_s: ArrayLike,
    theta_e: ArrayLike,
    t_a2: ArrayLike,
    settings: ObjectiveSettings = _DEFAULT_SETTINGS,
) -> NDArray[np.float64]:
    """Layer-2 objective of arm 2, Eq. 13: w1 T_A2 + w2 w' E_A2 (same form as :func:`f_b2`)."""
    return _arm_objective(theta_s, theta_e, t_a2, settings)


def table4_f(total_time: ArrayLike, path: ArrayLike) -> NDArray[np.float64]:
    """F = T + Path as reported in Table 4 (T in s, Path in rad; e.g. 4.67 + 9.82 = 14.49)."""
    return np.asarray(total_time, dtype=float) + np.asarray(path, dtype=float)


@dataclass(frozen=True)
class Table4Metrics:
    """The columns of Table 4 for one motion.

    Attributes:
        total_time: T = T_A1 + T_A2 [s].
        path: sum over the 12 joints of |theta_E - theta_S| [rad].
        f: F = T + Path (Table 4's convention, whatever the energy term of the optimisation).
        v_max: largest |joint velocity| over all joints and times [rad/s].
        a_max: largest |joint acceleration| over all joints and times [rad/s^2].
    """

    total_time: float
    path: float
    f: float
    v_max: float
    a_max: float

    @property
    def v_max_deg(self) -> float:
        """v_max in deg/s, Table 4's unit."""
        return float(np.degrees(self.v_max))

    @property
    def a_max_deg(self) -> float:
        """a_max in deg/s^2, Table 4's unit."""
        return float(np.degrees(self.a_max))


def table4_metrics(motion: Motion) -> Table4Metrics:
    """Table 4's T, Path, F, V_max, A_max of a two-arm motion (peaks from the closed forms of Eq. 9)."""
    path = motion.path_length
    return Table4Metrics(
        total_time=motion.duration,
        path=path,
        f=float(table4_f(motion.duration, path)),
        v_max=float(motion.peak_velocity().max()),
        a_max=float(motion.peak_acceleration().max()),
    )
