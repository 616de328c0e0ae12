"""Particle swarm optimisation with feasibility, as in Algorithms A1 and A2 of the paper (Appendix A).

One call of :func:`pso_minimize` is one of the paper's PSO loops. Per iteration k:

1. The objective is evaluated on the whole swarm at once: ``objective(x)`` with ``x`` of shape (N_p, dim)
   returns ``(values (N_p,), feasible (N_p,) bool)`` or ``(values, feasible, info)``.
2. ONLY FEASIBLE particles update their personal best (A1 lines 8-24, A2 lines 9-17); infeasible ones keep
   flying with their old personal best. The global best is the best personal best (A1 lines 27-29).
3. Stopping rule (A1 lines 30-34): ``count`` increments when f_g,k-1 - f_g,k <= tol, else resets to 1;
   the loop stops when count > patience (with tol = 0.001, patience = 15: fifteen successive iterations whose
   global best improved by at most 0.001). Iterations without any feasible point so far keep count at 1 (a
   placeholder best that never changes would otherwise count as converged), and ``max_iter`` caps the loop in
   every case. (Section 4's text states the rule with a strict "< 0.001"; the algorithm's "<=" is used.)
4. Velocities and positions are updated (A1 line 35) with the standard inertia-weight rule

       v <- w v + c1 r1 (p - x) + c2 r2 (g - x),   r1, r2 ~ U(0, 1) per particle and variable,

   clamped to |v_j| <= v_max,j = phi (upper_j - lower_j) (Section 4), then x <- x + v. A coordinate that
   leaves the bounds is clipped onto the bound and its velocity component set to zero ("absorbing wall").

Choices the paper leaves open, made here:

- Initial positions are uniform in the bounds, initial velocities uniform in [-v_max, v_max]; the first
  rows may be given (``initial``) to inject known-good points.
- A particle that has never been feasible has personal best value +inf and personal best position its initial
  position, so its cognitive term pulls it back there (standard PSO initialisation). While no particle has
  ever been feasible the social term is left out (there is no global best to move to).
- The objective's ``info`` (a sequence of length N_p, or a dict of arrays with leading axis N_p) is kept
  for the particle that set the global best, so a planner can recover e.g. the IK branch that produced it.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from taccs.errors import PlanningError
from taccs.settings import PAPER_LAYER1, PAPER_LAYER2, PAPER_SINGLE, PSOSettings

__all__ = [
    "PAPER_LAYER1",
    "PAPER_LAYER2",
    "PAPER_SINGLE",
    "PSOResult",
    "PSOSettings",
    "Objective",
    "pso_minimize",
]

logger = logging.getLogger(__name__)

#: objective(x (N_p, dim)) -> (values (N_p,), feasible (N_p,)) or (values, feasible, info).
Objective = Callable[[NDArray[np.float64]], tuple[Any, ...]]

#: Reasons a run stops.
STOP_CONVERGED = "converged"
STOP_MAX_ITER = "max_iter"


@dataclass(frozen=True)
class PSOResult:
    """Outcome of :func:`pso_minimize`.

    Attributes:
        x: best feasible point found, shape (dim,).
        f: its objective value.
        history: global best value after each iteration, shape (n_iterations,) (+inf before the first feasible
            point), non-increasing.
        n_iterations: iterations run (swarm evaluations).
        n_evaluations: objective evaluations (points), n_iterations * N_p.
        converged: True if the stopping rule fired, False if ``max_iter`` did.
        reason: ``"converged"`` or ``"max_iter"``.
        info: the objective's info payload for the best particle, or None if the objective returns none.
    """

    x: NDArray[np.float64]
    f: float
    history: NDArray[np.float64]
    n_iterations: int
    n_evaluations: int
    converged: bool
    reason: str
    info: Any = None


def _check_bounds(bounds: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    b = np.asarray(bounds, dtype=float)
    if b.ndim != 2 or b.shape[1] != 2 or b.shape[0] < 1:
        raise ValueError(
            f"pso_minimize: bounds must have shape (dim, 2) = [[lower, upper], ...], got {b.shape}"
        )
    lower, upper = b[:, 0].copy(), b[:, 1].copy()
    if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
        raise ValueError(f"pso_minimize: bounds must be finite, got {b.tolist()}")
    bad = np.nonzero(lower > upper)[0]
    if bad.size:
        j = int(bad[0])
        raise ValueError(f"pso_minimize: bounds[{j}] has lower {lower[j]} > upper {upper[j]}")
    return lower, upper


def _take_info(info: Any, index: int, n: int) -> Any:
    """The entry of a per-particle payload belonging to particle ``index``."""
    if isinstance(info, Mapping):
        return {key: _take_info(value, index, n) for key, value in info.items()}
    if isinstance(info, np.ndarray):
        if info.ndim == 0 or info.shape[0] != n:
            raise ValueError(f"pso_minimize: info array must have leading axis N_p = {n}, got {info.shape}")
        return info[index]
    if isinstance(info, Sequence) and not isinstance(info, str):
        if len(info) != n:
            raise ValueError(f"pso_minimize: info sequence must have length N_p = {n}, got {len(info)}")
        return info[index]
    raise ValueError(
        f"pso_minimize: info must be a sequence, array or dict of them, got {type(info).__name__}"
    )


def _evaluate(objective: Objective, x: NDArray[np.float64]) -> tuple[NDArray, NDArray, Any, bool]:
    out = objective(x.copy())
    if not isinstance(out, tuple) or len(out) not in (2, 3):
        raise ValueError(
            "pso_minimize: the objective must return (values, feasible) or (values, feasible, info)"
        )
    n = x.shape[0]
    values = np.asarray(out[0], dtype=float)
    feasible = np.asarray(out[1])
    if values.shape != (n,) or feasible.shape != (n,):
        raise ValueError(
            f"pso_minimize: the objective returned values {values.shape} and feasible {feasible.shape}; "
            f"both must have shape (N_p,) = ({n},)"
        )
    if feasible.dtype != np.bool_:
        raise ValueError(f"pso_minimize: feasible must be a boolean array, got dtype {feasible.dtype}")
    bad = feasible & ~np.isfinite(values)
    if np.any(bad):
        i = int(np.nonzero(bad)[0][0])
        raise ValueError(f"pso_minimize: particle {i} is feasible but its value is {values[i]} (not finite)")
    has_info = len(out) == 3
    return values, feasible, (out[2] if has_info else None), has_info


def pso_minimize(
    objective: Objective,
    bounds: ArrayLike,
    settings: PSOSettings = PAPER_LAYER1,
    *,
    rng: np.random.Generator | int | None = None,
    initial: ArrayLike | None = None,
    max_iter_infeasible: int | None = None,
) -> PSOResult:
    """Minimise ``objective`` over the box ``bounds`` with feasibility-aware PSO (Algorithms A1 / A2).

    Args:
        objective: called with the swarm x, shape (N_p, dim); returns values (N_p,) float, feasible (N_p,)
            bool and optionally an info payload (sequence of length N_p, or dict of arrays with leading axis
            N_p).
            Values of infeasible particles are ignored (they may be inf or nan).
        bounds: shape (dim, 2), rows [lower, upper] (lower == upper fixes a variable).
        settings: PSO settings (default: the paper's layer-1 settings).
        rng: a ``numpy.random.Generator`` or a seed for ``numpy.random.default_rng`` (None: fresh entropy).
        initial: optional known points, shape (k, dim) with k <= N_p, used as the first k initial positions;
            they must lie within the bounds.
        max_iter_infeasible: give up (PlanningError "feasibility") after this many iterations without any
            feasible particle (None: only ``settings.max_iter`` stops the run); for a caller with a fallback.

    Returns:
        :class:`PSOResult` with the best feasible point.

    Raises:
        PlanningError: (constraint "feasibility") if no particle was feasible within ``max_iter`` iterations.
        ValueError: on malformed bounds, ``initial`` or objective output.
    """
    lower, upper = _check_bounds(bounds)
    dim = lower.shape[0]
    n = int(settings.n_particles)
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    v_max = settings.phi * (upper - lower)

    x = lower + gen.random((n, dim)) * (upper - lower)
    v = (2.0 * gen.random((n, dim)) - 1.0) * v_max
    if initial is not None:
        x0 = np.asarray(initial, dtype=float)
        if x0.ndim == 1:
            x0 = x0[None, :]
        if x0.ndim != 2 or x0.shape[1] != dim or x0.shape[0] > n:
            raise ValueError(
                f"pso_minimize: initial must have shape (k, {dim}) with k <= N_p = {n}, "
                f"got {np.shape(initial)}"
            )
        outside = np.nonzero(np.any((x0 < lower) | (x0 > upper) | ~np.isfinite(x0), axis=1))[0]
        if outside.size:
            raise ValueError(
                f"pso_minimize: initial[{int(outside[0])}] = {x0[outside[0]]} is outside the bounds"
            )
        x[: x0.shape[0]] = x0

    p = x.copy()
    fp = np.full(n, np.inf)
    g = np.empty(dim)
    fg = np.inf
    best_info: Any = None
    history: list[float] = []
    count = 1
    previous = np.inf
    reason = STOP_MAX_ITER
    n_iter = 0

    while n_iter < settings.max_iter:
        n_iter += 1
        values, feasible, info, has_info = _evaluate(objective, x)
        better = feasible & (values < fp)
        p[better] = x[better]
        fp[better] = values[better]
        i = int(np.argmin(fp))
        if fp[i] < fg:
            # fg <= min(fp) always holds, so a new global best comes from this iteration's evaluation.
            fg = float(fp[i])
            g = p[i].copy()
            best_info = _take_info(info, i, n) if has_info else None
        history.append(fg)

        if np.isfinite(fg) and previous - fg <= settings.tol:
            count += 1
        else:
            count = 1
        previous = fg
        if max_iter_infeasible is not None and not np.isfinite(fg) and n_iter >= max_iter_infeasible:
            break
        if count > settings.patience:
            reason = STOP_CONVERGED
            break

        r1 = gen.random((n, dim))
        r2 = gen.random((n, dim))
        v = settings.w * v + settings.c1 * r1 * (p - x)
        if np.isfinite(fg):
            v += settings.c2 * r2 * (g - x)
        v = np.clip(v, -v_max, v_max)
        x = x + v
        hit = (x < lower) | (x > upper)
        x = np.clip(x, lower, upper)
        v[hit] = 0.0

    if not np.isfinite(fg):
        raise PlanningError(
            f"pso_minimize: no feasible particle in {n_iter} iterations of {n} particles",
            constraint="feasibility",
        )
    logger.debug("pso_minimize: %s after %d iterations, f = %.6g", reason, n_iter, fg)
    return PSOResult(
        x=g,
        f=fg,
        history=np.asarray(history),
        n_iterations=n_iter,
        n_evaluations=n_iter * n,
        converged=reason == STOP_CONVERGED,
        reason=reason,
        info=best_info,
    )
