"""Objective functions of the single (Eq. 8) and bi-layer (Eqs. 11-13) optimisations, and Table 4's F.

The energy term of Eqs. 8, 12 and 13 is printed as a sum over joints of "integral of S(t) dt", which is not an
energy (it depends on where the joint angles are measured from). Table 4 shows what the paper computed:
F = T + Path with Path = sum over joints of |theta_E - theta_S| in rad (docs/decisions.md, Energy term).
The energy term is therefore pluggable, chosen by name from :data:`ENERGY_TERMS`:

- ``"path"`` (default): sum_i |theta_E,i - theta_S,i| [rad]; independent of T, so the best T is the
  shortest the limits allow (:func:`taccs.trajectory.quintic.min_duration`).
- ``"effort"``: sum_i integral_0^T S_i'(t)^2 dt = sum_i (10/7) d_i^2 / T [rad^2/s] for the quintic of
  Eq. 9; this one trades time against speed, so the best T is interior.

Add your own with :func:`register_energy`. Every function here is vectorised over a leading swarm axis:
joint arrays (N, 6), times (N,), results (N,).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from taccs.trajectory.quintic import TwoArmTrajectory, effort_integral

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


@dataclass(frozen=True)
class ObjectiveSettings:
    """Weights of Eqs. 8, 12, 13 and the energy term used in them.

    Attributes:
        w1: weight of the motion time (the paper: w1 + w2 = 1; not enforced).
        w2: weight of the energy term.
        w_prime: w', the scale factor that brings the energy term to the magnitude of the time term.
        energy: name of the energy term in :data:`ENERGY_TERMS` ("path" or "effort" built in).
    """

    w1: float = 0.5
    w2: float = 0.5
    w_prime: float = 1.0
    energy: str = "path"

    def __post_init__(self) -> None:
        for name in ("w1", "w2", "w_prime"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0.0:
                raise ValueError(f"ObjectiveSettings.{name} must be finite and >= 0, got {value}")
        get_energy(self.energy)

    def energy_term(self) -> EnergyTerm:
        """The callable of :attr:`energy`."""
        return get_energy(self.energy)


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


def table4_metrics(motion: TwoArmTrajectory) -> Table4Metrics:
    """Table 4's T, Path, F, V_max, A_max of a two-arm motion (peaks from the closed forms of Eq. 9)."""
    path = motion.path_length
    return Table4Metrics(
        total_time=motion.duration,
        path=path,
        f=float(table4_f(motion.duration, path)),
        v_max=float(motion.peak_velocity().max()),
        a_max=float(motion.peak_acceleration().max()),
    )
