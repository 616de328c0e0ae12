"""Local refinement of a target configuration in joint space (SLSQP with the FK equality).

The planners' search variables (the frame-2 pose and an IK branch pair) make the objective non-smooth where it
matters: optima sit on the bounds of the frame-2 box and at arm-1 J5 = 0, a wrist singularity where J4, J6 and
arm-2 J1 tie and the IK's angles are not differentiable in the pose. In joint space the same problem is
smooth:

    minimise   w1 (t1 + t2) + w2 w' E        (Eq. 8; or Eq. 11's sum of squared target angles)
    over       q (12 target joint angles), t (T_A1, T_A2), s (12 path slacks, s >= |q - q_start|)
    subject to FK_frame3(q) = T_3_in_1                             (6 equalities: position and log3 rotation)
               frame-2 position (FK of arm 1) inside the bounds box
               t_i >= 15 s_k / (8 v_k),  t_i^2 >= 10 s_k / (sqrt 3 a_k)    (the closed forms of Eq. 9)
               t1 + t2 <= T_max,  q within the joint ranges
               d_pair(q(sigma)) >= DI_thred + margin at path samples sigma of both straight segments,
               for every robot-obstacle pair closer than DI_thred + activation there (Coal, exact distances
               with their joint-space gradients, :class:`~taccs.collision.pair_gradients.PairDistances`).

The slacks make the path energy (sum |d|) and the minimum time (a max over joints) linear and smooth. The
clearance constraints are exchanged in rounds: after a solve, the motion is sampled more densely and
samples or
pairs that come close are added, then the problem is solved again from there. At the end arm 2 is re-solved by
the analytic IK on the frame-2 pose of arm 1 (the nearest solution), so the FK equality holds to machine
precision; the times are then the closed forms of :func:`taccs.planning.timing.best_times`.

The result is a candidate, not a plan: the caller certifies it.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from scipy.optimize import minimize

from taccs.description.joints import ARM1, ARM2, ARMS, N_JOINTS
from taccs.planning.objectives import f_b1, f_s
from taccs.planning.timing import best_times
from taccs.planning.workspace import Workspace
from taccs.settings import ObjectiveSettings, RefineSettings
from taccs.trajectory.quintic import ACCELERATION_PEAK_FACTOR, EFFORT_FACTOR, VELOCITY_PEAK_FACTOR

__all__ = [
    "OBJECTIVES",
    "Refined",
    "branch_of",
    "check_target",
    "close_rows_at",
    "evaluate_target",
    "motion_clearance",
    "objective_value",
    "refine_target",
]

logger = logging.getLogger(__name__)

#: What a refinement minimises: Eq. 8 with its optimal times, or Eq. 11 (layer 1 of the bi-layer method).
OBJECTIVES = ("eq8", "eq11")
#: The frame-2 box is imposed this far inside its faces, so round-off never leaves it [m].
_BOX_MARGIN = 1e-9
#: Largest FK error accepted after the final IK projection [m or rad].
_FK_TOL = 1e-9
_N_VAR = N_JOINTS + 2 + N_JOINTS
#: A solve that ends at most this far inside the clearance threshold is a warm start for the next one [m].
_WARM_DEPTH = 0.01


@dataclass(frozen=True)
class Refined:
    """A refined target configuration.

    Attributes:
        q: target configuration, shape (12,) [rad].
        times: its optimal (T_A1, T_A2) [s].
        value: the refined objective (Eq. 8 value, or Eq. 11's f_b1) at ``q`` with ``times``.
        ok: the result meets the kinematic constraints (FK, box, ranges, T_max) and the sampled clearance.
        message: why not, when ``ok`` is False.
    """

    q: NDArray[np.float64]
    times: NDArray[np.float64]
    value: float
    ok: bool
    message: str = ""


def objective_value(
    ws: Workspace, q: NDArray[np.float64], objective: ObjectiveSettings, kind: str = "eq8"
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """Objective value, optimal times and feasibility of targets q (..., 12).

    ``kind`` ``"eq8"``: f_s (Eq. 8) at the optimal times; ``"eq11"``: f_b1 (Eq. 11).
    Returns values (...), times (..., 2) [s], feasible (...) (T_min,A1 + T_min,A2 <= T_max).
    """
    p = ws.problem
    times, feasible = best_times(p.q_start, q, p.v_max, p.a_max, p.T_max, objective)
    if kind == "eq11":
        value = f_b1(q[..., ARM1], q[..., ARM2])
    else:
        qs = p.q_start
        value = f_s(qs[ARM1], q[..., ARM1], qs[ARM2], q[..., ARM2], times[..., 0], times[..., 1], objective)
    return np.where(feasible, value, np.inf), times, feasible


class _Kinematics:
    """FK of frames 2 and 3 and their space Jacobians, from the robot's PoE tables (Eqs. 4, 7)."""

    def __init__(self, ws: Workspace) -> None:
        robot = ws.robot
        T2_home, T3_home = robot.fk(np.zeros(N_JOINTS))
        self._home2, self._home3 = T2_home, T3_home
        self._robot = robot
        self._w0, self._v0 = robot.space_screws[:, :3], robot.space_screws[:, 3:]

    def frames(self, q: NDArray[np.float64]):  # noqa: ANN201
        """(T2 (4,4), T3 (4,4), w (12,3), v (12,3)): poses and the joints' current space screws."""
        R, p = self._robot.joint_transforms(q)
        R, p = R[0], p[0]
        T6 = np.eye(4)
        T6[:3, :3], T6[:3, 3] = R[6], p[6]
        T12 = np.eye(4)
        T12[:3, :3], T12[:3, 3] = R[12], p[12]
        w = np.einsum("jab,jb->ja", R[:N_JOINTS], self._w0)
        v = np.einsum("jab,jb->ja", R[:N_JOINTS], self._v0) + np.cross(p[:N_JOINTS], w)
        return T6 @ self._home2, T12 @ self._home3, w, v


class _Problem:
    """The SLSQP problem of one refinement (objective, constraints and their Jacobians, cached per x)."""

    def __init__(self, ws: Workspace, objective: ObjectiveSettings, kind: str, margin: float) -> None:
        self.ws, self.obj, self.kind = ws, objective, kind
        p = ws.problem
        self.qs = p.q_start
        self.kin = _Kinematics(ws)
        self.target = p.target
        self.box_lo = p.bounds[:3, 0] + _BOX_MARGIN
        self.box_hi = p.bounds[:3, 1] - _BOX_MARGIN
        self.level = p.clearance_threshold + margin
        self.rows: list[tuple[int, float, int]] = []  # (segment, sigma, pair index) of each clearance row
        self._cache_x: NDArray | None = None
        self._cache: tuple | None = None

    # -------------------------------------------------------------------------------- decision vector
    def pack(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        p = self.ws.problem
        d = np.abs(q - self.qs)
        t = np.array([self._t_needed(d, arm) for arm in ARMS])
        return np.concatenate([q, np.minimum(t * (1 + 1e-9) + 1e-12, p.T_max), d + 1e-12])

    def _t_needed(self, s: NDArray[np.float64], arm: slice) -> float:
        p = self.ws.problem
        tv = VELOCITY_PEAK_FACTOR * s[arm] / p.v_max[arm]
        ta = np.sqrt(ACCELERATION_PEAK_FACTOR * s[arm] / p.a_max[arm])
        return float(max(tv.max(), ta.max()))

    def bounds(self) -> list[tuple[float, float]]:
        p = self.ws.problem
        qb = list(zip(p.joint_lower, p.joint_upper, strict=True))
        return qb + [(0.0, p.T_max)] * 2 + [(0.0, 2.0 * np.pi)] * N_JOINTS

    # ---------------------------------------------------------------------------------------- objective
    def f(self, x: NDArray[np.float64]) -> float:
        q, t, s = x[:N_JOINTS], x[N_JOINTS : N_JOINTS + 2], x[N_JOINTS + 2 :]
        o = self.obj
        if self.kind == "eq11":
            return float(np.sum(q**2))
        if o.energy == "path":
            return float(o.w1 * t.sum() + o.w2 * o.w_prime * s.sum())
        if o.energy == "effort":
            d = q - self.qs
            e = sum(EFFORT_FACTOR * np.sum(d[arm] ** 2) / max(t[k], 1e-9) for k, arm in enumerate(ARMS))
            return float(o.w1 * t.sum() + o.w2 * o.w_prime * e)
        return float(f_s(self.qs[ARM1], q[ARM1], self.qs[ARM2], q[ARM2], t[0], t[1], o))

    def grad(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        q, t = x[:N_JOINTS], x[N_JOINTS : N_JOINTS + 2]
        o = self.obj
        g = np.zeros(_N_VAR)
        if self.kind == "eq11":
            g[:N_JOINTS] = 2.0 * q
            return g
        if o.energy == "path":
            g[N_JOINTS : N_JOINTS + 2] = o.w1
            g[N_JOINTS + 2 :] = o.w2 * o.w_prime
            return g
        if o.energy == "effort":
            d = q - self.qs
            for k, arm in enumerate(ARMS):
                tk = max(t[k], 1e-9)
                g[:N_JOINTS][arm] = o.w2 * o.w_prime * 2.0 * EFFORT_FACTOR * d[arm] / tk
                g[N_JOINTS + k] = o.w1 - o.w2 * o.w_prime * EFFORT_FACTOR * np.sum(d[arm] ** 2) / tk**2
            return g
        h = 1e-7
        for i in range(N_JOINTS + 2):
            e = np.zeros(_N_VAR)
            e[i] = h
            g[i] = (self.f(x + e) - self.f(x - e)) / (2 * h)
        return g

    # -------------------------------------------------------------------------------------- constraints
    def _evaluate(self, x: NDArray[np.float64]) -> tuple:
        if self._cache_x is not None and np.array_equal(x, self._cache_x):
            return self._cache
        q = x[:N_JOINTS]
        T2, T3, w, v = self.kin.frames(q)
        # Equalities: frame-3 position and rotation error (log3 of R_target^T R).
        pos_err = T3[:3, 3] - self.target[:3, 3]
        R_err = self.target[:3, :3].T @ T3[:3, :3]
        rot_err = pin.log3(R_err)
        Jpos = (np.cross(w, T3[:3, 3]) + v).T  # (3, 12)
        Jrot = pin.Jlog3(R_err) @ T3[:3, :3].T @ w.T  # body angular velocity through Jlog3
        eq = np.concatenate([pos_err, rot_err])
        J_eq = np.zeros((6, _N_VAR))
        J_eq[:3, :N_JOINTS] = Jpos
        J_eq[3:, :N_JOINTS] = Jrot
        # Frame-2 box (only arm 1 moves frame 2).
        p2 = T2[:3, 3]
        J2 = np.zeros((3, _N_VAR))
        J2[:, :6] = (np.cross(w[:6], p2) + v[:6]).T
        box = np.concatenate([p2 - self.box_lo, self.box_hi - p2])
        J_box = np.vstack([J2, -J2])
        clear, J_clear = self._clearance(q)
        self._cache_x = x.copy()
        self._cache = (eq, J_eq, np.concatenate([box, clear]), np.vstack([J_box, J_clear]))
        return self._cache

    def _clearance(self, q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        n = len(self.rows)
        if n == 0:
            return np.zeros(0), np.zeros((0, _N_VAR))
        configs, select, keys = _sample_configs(self.qs, q, self.rows, len(self.ws.pairs))
        d, g = self.ws.pairs.evaluate(configs, select)
        val = np.empty(n)
        J = np.zeros((n, _N_VAR))
        for r, (seg, sigma, pair) in enumerate(self.rows):
            c = keys[(seg, sigma)]
            val[r] = d[c, pair] - self.level
            gc = g[c, pair]
            if seg == 0:
                J[r, :6] = sigma * gc[:6]
            else:
                J[r, :6] = gc[:6]
                J[r, 6:N_JOINTS] = sigma * gc[6:]
        return val, J

    def ineq(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        q, t, s = x[:N_JOINTS], x[N_JOINTS : N_JOINTS + 2], x[N_JOINTS + 2 :]
        p = self.ws.problem
        d = q - self.qs
        parts = [s - d, s + d]
        for k, arm in enumerate(ARMS):
            parts.append(t[k] - VELOCITY_PEAK_FACTOR * s[arm] / p.v_max[arm])
            parts.append(t[k] ** 2 * p.a_max[arm] / ACCELERATION_PEAK_FACTOR - s[arm])
        parts.append(np.array([p.T_max - t.sum()]))
        parts.append(self._evaluate(x)[2])
        return np.concatenate(parts)

    def ineq_jac(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        t = x[N_JOINTS : N_JOINTS + 2]
        p = self.ws.problem
        eye = np.eye(N_JOINTS)
        rows = [
            np.hstack([-eye, np.zeros((N_JOINTS, 2)), eye]),
            np.hstack([eye, np.zeros((N_JOINTS, 2)), eye]),
        ]
        for k, arm in enumerate(ARMS):
            jv = np.zeros((6, _N_VAR))
            jv[:, N_JOINTS + k] = 1.0
            jv[np.arange(6), N_JOINTS + 2 + np.arange(N_JOINTS)[arm]] = -VELOCITY_PEAK_FACTOR / p.v_max[arm]
            ja = np.zeros((6, _N_VAR))
            ja[:, N_JOINTS + k] = 2.0 * t[k] * p.a_max[arm] / ACCELERATION_PEAK_FACTOR
            ja[np.arange(6), N_JOINTS + 2 + np.arange(N_JOINTS)[arm]] = -1.0
            rows += [jv, ja]
        jt = np.zeros((1, _N_VAR))
        jt[0, N_JOINTS : N_JOINTS + 2] = -1.0
        rows.append(jt)
        rows.append(self._evaluate(x)[3])
        return np.vstack(rows)

    def eq(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        return self._evaluate(x)[0]

    def eq_jac(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        return self._evaluate(x)[1]


def _segments_at(qs: NDArray[np.float64], q: NDArray[np.float64], seg: int, sigma: NDArray) -> NDArray:
    """Configurations at path parameters sigma (n,) of segment 0 (arm 1 moves) or 1 (arm 2 moves)."""
    out = np.empty((len(sigma), N_JOINTS))
    if seg == 0:
        out[:, ARM1] = qs[ARM1] + sigma[:, None] * (q[ARM1] - qs[ARM1])
        out[:, ARM2] = qs[ARM2]
    else:
        out[:, ARM1] = q[ARM1]
        out[:, ARM2] = qs[ARM2] + sigma[:, None] * (q[ARM2] - qs[ARM2])
    return out


def _sample_configs(qs, q, rows, n_pairs):  # noqa: ANN001, ANN202
    """The distinct (segment, sigma) configurations of the clearance rows and which pairs each needs."""
    keys: dict[tuple[int, float], int] = {}
    for seg, sigma, _ in rows:
        keys.setdefault((seg, sigma), len(keys))
    configs = np.empty((len(keys), N_JOINTS))
    for (seg, sigma), c in keys.items():
        configs[c] = _segments_at(qs, q, seg, np.array([sigma]))[0]
    select = np.zeros((len(keys), n_pairs), dtype=bool)
    for seg, sigma, pair in rows:
        select[keys[(seg, sigma)], pair] = True
    return configs, select, keys


def _close_rows(
    ws: Workspace, q: NDArray[np.float64], n_samples: int, reach: float
) -> tuple[set[tuple[int, float, int]], float]:
    """(segment, sigma, pair) rows whose exact distance is below DI_thred + reach, and the least distance."""
    qs = ws.problem.q_start
    sigma = np.linspace(0.0, 1.0, n_samples)
    rows: set[tuple[int, float, int]] = set()
    least = np.inf
    level = ws.problem.clearance_threshold + reach
    half_h = 0.5 * ws.problem.slice_spacing
    for seg in (0, 1):
        sig = sigma[1:] if seg == 0 else sigma  # sigma 0 of segment 0 is the start: it cannot be changed
        configs = _segments_at(qs, q, seg, sig)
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
        # Along the segment a pair's distance is smooth: constraining it at its local minima (and their
        # neighbours, so that a minimum moving between samples stays held) keeps it above the level.
        padded = np.vstack([np.full((1, d.shape[1]), np.inf), d, np.full((1, d.shape[1]), np.inf)])
        minimum = (d <= padded[:-2]) & (d <= padded[2:]) & (d < level)
        keep = minimum.copy()
        keep[1:] |= minimum[:-1]
        keep[:-1] |= minimum[1:]
        for i, c in zip(*np.nonzero(keep & (d < level + reach)), strict=True):
            rows.add((seg, float(sig[i]), int(c)))
    return rows, least


def _solve(
    prob: _Problem, q: NDArray[np.float64], rows: list[tuple[int, float, int]], settings: RefineSettings
) -> NDArray[np.float64] | None:
    """One SLSQP solve from q with the given clearance rows; the result projected onto the FK equality."""
    prob.rows = rows
    prob._cache_x = None
    res = minimize(
        prob.f,
        prob.pack(q),
        jac=prob.grad,
        bounds=prob.bounds(),
        constraints=[
            {"type": "eq", "fun": prob.eq, "jac": prob.eq_jac},
            {"type": "ineq", "fun": prob.ineq, "jac": prob.ineq_jac},
        ],
        method="SLSQP",
        options={"maxiter": settings.max_iter, "ftol": settings.ftol},
    )
    p = prob.ws.problem
    return _project(prob.ws, np.clip(res.x[:N_JOINTS], p.joint_lower, p.joint_upper))


def close_rows_at(
    ws: Workspace, q: NDArray[np.float64], segment: int, sigma: float, settings: RefineSettings
) -> set[tuple[int, float, int]]:
    """Clearance rows at ``sigma`` of a segment and its two neighbours at the fine spacing: the pairs there
    closer than DI_thred + activation (for a certificate that failed near ``sigma``)."""
    step = 1.0 / (4 * (settings.constraint_samples - 1))
    sig = np.unique(np.clip([sigma - step, sigma, sigma + step], 0.0, 1.0))
    if segment == 0:
        sig = sig[sig > 0.0]
    d = ws.pairs.all_distances(_segments_at(ws.problem.q_start, q, segment, sig))
    level = ws.problem.clearance_threshold + settings.activation
    return {(segment, float(sig[i]), int(c)) for i, c in zip(*np.nonzero(d < level), strict=True)}


def motion_clearance(ws: Workspace, q: NDArray[np.float64], settings: RefineSettings, reach: float) -> float:
    """Least exact distance [m] along the two straight motions to target q at the refinement's fine samples,
    or DI_thred + ``reach`` if the motion stays farther than that from every obstacle."""
    least = _close_rows(ws, q, 4 * (settings.constraint_samples - 1) + 1, reach)[1]
    return min(least, ws.problem.clearance_threshold + reach)


def _project(ws: Workspace, q: NDArray[np.float64]) -> NDArray[np.float64] | None:
    """q with arm 2 re-solved by the analytic IK for arm 1's frame-2 pose (nearest solution), or None."""
    robot = ws.robot
    T2 = robot.arm1.fk(q[ARM1])
    T32 = np.linalg.solve(T2, ws.problem.target)
    T32[3] = (0.0, 0.0, 0.0, 1.0)
    sols = robot.arm2.ik(T32)
    if len(sols) == 0:
        return None
    best = sols[np.argmin(np.abs(sols - q[ARM2]).sum(axis=1))]
    out = q.copy()
    out[ARM2] = best
    return out


def check_target(ws: Workspace, q: NDArray[np.float64]) -> str:
    """Why target q (12,) violates a kinematic constraint (FK, frame-2 box, joint ranges), or ""."""
    p = ws.problem
    if np.any(q < p.joint_lower - 1e-12) or np.any(q > p.joint_upper + 1e-12):
        return "a target joint is outside its range"
    T2, T3 = ws.robot.fk(q)
    if np.abs(T3 - p.target).max() > _FK_TOL:
        return f"FK of the target misses the task pose by {np.abs(T3 - p.target).max():.2e}"
    if np.any(T2[:3, 3] < p.bounds[:3, 0] - 1e-12) or np.any(T2[:3, 3] > p.bounds[:3, 1] + 1e-12):
        return "frame 2 is outside the bounds box"
    from taccs.kinematics.pose import frame2_params

    x = frame2_params(T2)
    lo, hi = p.bounds[3:, 0], p.bounds[3:, 1]
    full = (hi - lo) >= np.array([2 * np.pi, np.pi, 2 * np.pi]) - 1e-9
    if np.any(~full & ((x[3:] < lo - 1e-12) | (x[3:] > hi + 1e-12))):
        return "the frame-2 orientation is outside the bounds"
    return ""


def refine_target(
    ws: Workspace,
    q0: NDArray[np.float64],
    objective: ObjectiveSettings,
    settings: RefineSettings,
    *,
    kind: str = "eq8",
    margin: float = 0.0005,
    clearance: bool = True,
    extra_rows: set[tuple[int, float, int]] | None = None,
    hint: NDArray[np.float64] | None = None,
) -> Refined:
    """Refine target q0 (12,) to a local minimum of the objective under every constraint (module docstring).

    Args:
        ws: the workspace.
        q0: the start, a target configuration (e.g. a screened IK branch combination), shape (12,) [rad].
        objective: weights and energy (Eq. 8).
        settings: iterations, tolerances, clearance sampling.
        kind: ``"eq8"`` (F) or ``"eq11"`` (the bi-layer's layer-1 objective).
        margin: the clearance constraints ask for DI_thred + margin [m].
        clearance: impose the clearance constraints; False solves the kinematic problem alone (cheap: the
            clearance is often not active, which :func:`motion_clearance` then shows).
        extra_rows: clearance rows (segment, sigma, pair index) to impose from the start (e.g. where a
            certificate failed).
        hint: a target whose close rows are imposed from the start too (e.g. the kinematic optimum of the
            same start, which shows where the clearance will bind).

    Returns:
        :class:`Refined`: with the clearance constraints, the best point whose motion kept the clearance at
        the fine samples (the start itself if no solve did); ``ok`` reports the kinematic constraints.
    """
    if kind not in OBJECTIVES:
        raise ValueError(f"kind must be one of {OBJECTIVES}, got {kind!r}")
    prob = _Problem(ws, objective, kind, margin)
    q0 = np.asarray(q0, dtype=float).copy()
    fine = 4 * (settings.constraint_samples - 1) + 1
    level = ws.problem.clearance_threshold + 0.5 * margin
    if not clearance:
        q_free = _solve(prob, q0, [], settings)
        return evaluate_target(ws, q0 if q_free is None else q_free, objective, kind)
    # Clearance constraints at the samples where a pair comes close, exchanged in rounds. Each solve starts
    # from the last point whose motion kept the clearance: SLSQP linearises the distances there, where the
    # pairs are apart and their gradients are exact; a solve that ends in collision only adds its close
    # rows (and is discarded).
    rows, _ = _close_rows(ws, q0, settings.constraint_samples, settings.activation)
    rows |= extra_rows or set()
    if hint is not None:
        rows |= _close_rows(ws, hint, fine, settings.activation)[0]
    q_ok = q_warm = q0
    for _ in range(settings.rounds):
        q_new = _solve(prob, q_warm, sorted(rows), settings)
        if q_new is None:
            break
        new_rows, least = _close_rows(ws, q_new, fine, settings.activation)
        if least >= level:
            q_ok = q_warm = q_new
        elif least >= ws.problem.clearance_threshold - _WARM_DEPTH:
            q_warm = q_new  # barely short: the next solve may start there (the pairs are still apart)
        else:
            q_warm = q_ok
        if new_rows <= rows:
            break
        rows |= new_rows
    return evaluate_target(ws, q_ok, objective, kind)


def evaluate_target(
    ws: Workspace, q: NDArray[np.float64], objective: ObjectiveSettings, kind: str = "eq8"
) -> Refined:
    """A target q (12,) as a :class:`Refined`: its objective, optimal times and kinematic feasibility."""
    value, times, feasible = objective_value(ws, q, objective, kind)
    message = check_target(ws, q)
    if not message and not feasible:
        message = "T_min,A1 + T_min,A2 exceeds T_max"
    return Refined(q=q, times=times, value=float(value), ok=not message, message=message)


def branch_of(ws: Workspace, q: NDArray[np.float64]) -> tuple[int, int]:
    """The IK branch slots (arm 1, arm 2) that reproduce target q (12,) (the nearest solution of each arm)."""
    robot = ws.robot
    T2 = robot.arm1.fk(q[ARM1])
    T32 = np.linalg.solve(T2, ws.problem.target)
    T32[3] = (0.0, 0.0, 0.0, 1.0)
    slots = []
    for arm, T in ((robot.arm1, T2), (robot.arm2, T32)):
        sol, valid = arm.ik_batch(T[None])
        err = np.where(
            valid[0], np.nansum(np.abs(sol[0] - q[ARM1 if arm is robot.arm1 else ARM2]), axis=1), np.inf
        )
        slots.append(int(np.argmin(err)))
    return slots[0], slots[1]
