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
from taccs.kinematics.robot import FRAME1, FRAME2, FRAME3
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
#: The trust region of the constrained refinement stops shrinking below this [rad].
_MIN_RADIUS = 1e-3
#: Rejected steps in a row from a clear point that end the constrained refinement.
_MAX_REJECTED = 3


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
    """FK of frames 2 and 3 and the joints' current screw axes, in frame 1, by Pinocchio (one C++ call).

    The columns of Pinocchio's world Jacobian are the joints' current twists ``[v; w]``; they are moved from
    the world to frame 1 (the base; the identity for the shipped URDF, but not assumed).
    """

    def __init__(self, ws: Workspace) -> None:
        robot = ws.robot
        self._model = robot.model
        self._data = robot.model.createData()
        self._q_index = np.asarray(robot.q_index)
        self._frames = [robot.model.getFrameId(name) for name in (FRAME1, FRAME2, FRAME3)]
        self._v_index = np.array(
            [robot.model.joints[robot.model.getJointId(n)].idx_v for n in robot.joint_names]
        )
        self._qp = pin.neutral(robot.model)

    def frames(self, q: NDArray[np.float64]):  # noqa: ANN201
        """(T2 (4,4), T3 (4,4), w (12,3), v (12,3)): poses and the joints' current space screws, frame 1."""
        qp = self._qp
        qp[self._q_index] = q
        pin.computeJointJacobians(self._model, self._data, qp)
        pin.updateFramePlacements(self._model, self._data)
        T1, T2, T3 = (self._data.oMf[f] for f in self._frames)
        J = np.asarray(self._data.J)[:, self._v_index]  # (6, 12): [v; w] in the world
        R1, p1 = T1.rotation, T1.translation
        w = J[3:].T @ R1  # R1^T w
        v = (J[:3].T - np.cross(p1, J[3:].T)) @ R1  # R1^T (v - p1 x w)
        return (T1.actInv(T2)).homogeneous, (T1.actInv(T3)).homogeneous, w, v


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
        # The orientation bounds (Eq. 2's alpha, beta, gamma) that restrict anything: constrained too.
        self.angle_rows = np.flatnonzero(~_full_angle_range(p.bounds[3:]))
        self.angle_lo = p.bounds[3:, 0] + _BOX_MARGIN
        self.angle_hi = p.bounds[3:, 1] - _BOX_MARGIN
        self.level = p.clearance_threshold + margin
        self.rows: list[tuple[int, float, int]] = []  # (segment, sigma, pair index) of each clearance row
        self._linear = self._linear_rows()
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

    def bounds(self, around: NDArray[np.float64] | None = None, radius: float = np.inf) -> list:
        """Variable bounds: the joint ranges, intersected with a box of ``radius`` [rad] around ``around``."""
        p = self.ws.problem
        lo, hi = p.joint_lower, p.joint_upper
        if around is not None and np.isfinite(radius):
            lo, hi = np.maximum(lo, around - radius), np.minimum(hi, around + radius)
        qb = list(zip(lo, hi, strict=True))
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
        if self.angle_rows.size:
            angles, J_angles = _zyx_angles(T2[:3, :3], w[:6])
            k = self.angle_rows
            Ja = np.zeros((len(k), _N_VAR))
            Ja[:, :6] = J_angles[k]
            box = np.concatenate([box, angles[k] - self.angle_lo[k], self.angle_hi[k] - angles[k]])
            J_box = np.vstack([J_box, Ja, -Ja])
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

    def _linear_rows(self) -> NDArray[np.float64]:
        """The rows of the slack, time and T_max constraints (49, 26); only the acceleration rows' t entries
        change with x (they are filled in by :meth:`ineq_jac`)."""
        p = self.ws.problem
        eye = np.eye(N_JOINTS)
        J = np.zeros((4 * N_JOINTS + 1, _N_VAR))
        J[:N_JOINTS, :N_JOINTS], J[:N_JOINTS, N_JOINTS + 2 :] = -eye, eye  # s - d >= 0
        J[N_JOINTS : 2 * N_JOINTS, :N_JOINTS], J[N_JOINTS : 2 * N_JOINTS, N_JOINTS + 2 :] = eye, eye  # s + d
        for k, arm in enumerate(ARMS):
            rv = 2 * N_JOINTS + 12 * k + np.arange(6)  # t_k - 15 s / (8 v) >= 0
            ra = rv + 6  # t_k^2 a / (10 / sqrt 3) - s >= 0
            cols = N_JOINTS + 2 + np.arange(N_JOINTS)[arm]
            J[rv, N_JOINTS + k] = 1.0
            J[rv, cols] = -VELOCITY_PEAK_FACTOR / p.v_max[arm]
            J[ra, cols] = -1.0
        J[-1, N_JOINTS : N_JOINTS + 2] = -1.0  # T_max - t1 - t2 >= 0
        return J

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
        J = self._linear.copy()
        for k, arm in enumerate(ARMS):
            ra = 2 * N_JOINTS + 12 * k + 6 + np.arange(6)
            J[ra, N_JOINTS + k] = 2.0 * t[k] * p.a_max[arm] / ACCELERATION_PEAK_FACTOR
        return np.vstack([J, self._evaluate(x)[3]])

    def eq(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        return self._evaluate(x)[0]

    def eq_jac(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        return self._evaluate(x)[1]


def _full_angle_range(bounds: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Whether each of the (alpha, beta, gamma) bounds (3, 2) spans its whole range (so it binds nothing)."""
    return (bounds[:, 1] - bounds[:, 0]) >= np.array([2 * np.pi, np.pi, 2 * np.pi]) - 1e-9


def _zyx_angles(R: NDArray[np.float64], w: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
    """Eq. 2's (alpha, beta, gamma) of R = Rz(alpha) Ry(beta) Rx(gamma), and their gradients (3, k) with
    respect to joints whose space axes are w (k, 3) (dR/dq_j = [w_j] R)."""
    dR = np.cross(w[:, None, :], R.T[None, :, :]).transpose(0, 2, 1)  # (k, 3, 3): column i is w x R[:, i]
    x, y = R[0, 0], R[1, 0]
    c2 = x * x + y * y
    c = np.sqrt(c2)
    alpha = np.arctan2(y, x)
    beta = np.arctan2(-R[2, 0], c)
    gamma = np.arctan2(R[2, 1], R[2, 2])
    dx, dy = dR[:, 0, 0], dR[:, 1, 0]
    d_alpha = (x * dy - y * dx) / c2
    dc = (x * dx + y * dy) / c
    d_beta = (c * -dR[:, 2, 0] + R[2, 0] * dc) / (c2 + R[2, 0] ** 2)
    d_gamma = (R[2, 2] * dR[:, 2, 1] - R[2, 1] * dR[:, 2, 2]) / (R[2, 1] ** 2 + R[2, 2] ** 2)
    return np.array([alpha, beta, gamma]), np.stack([d_alpha, d_beta, d_gamma])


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
        # Along the segment a pair's distance is smooth: constraining it at its local minima keeps it above
        # the level (the exchange rounds add the minima that move to new samples).
        padded = np.vstack([np.full((1, d.shape[1]), np.inf), d, np.full((1, d.shape[1]), np.inf)])
        minimum = (d <= padded[:-2]) & (d <= padded[2:]) & (d < level)
        for i, c in zip(*np.nonzero(minimum), strict=True):
            rows.add((seg, float(sig[i]), int(c)))
        # The true minimum of a pair lies between samples: add it where a parabola through the sampled
        # minimum and its neighbours puts it (rounded, so that rows of nearby solves coincide).
        for i, c in zip(*np.nonzero(minimum), strict=True):
            if 0 < i < len(sig) - 1 and np.isfinite(d[i - 1, c]) and np.isfinite(d[i + 1, c]):
                a, b, e = d[i - 1, c], d[i, c], d[i + 1, c]
                curvature = a - 2.0 * b + e
                if curvature > 0.0:
                    shift = 0.5 * (a - e) / curvature  # in sample spacings, within [-0.5, 0.5]
                    rows.add((seg, round(float(sig[i] + shift * (sig[1] - sig[0])), 6), int(c)))
    return rows, least


def _solve(
    prob: _Problem,
    q: NDArray[np.float64],
    rows: list[tuple[int, float, int]],
    settings: RefineSettings,
    radius: float = np.inf,
) -> NDArray[np.float64] | None:
    """One SLSQP solve from q with the given clearance rows, the joints within ``radius`` of q [rad]; the
    result projected onto the FK equality (None when the projection has no IK solution)."""
    prob.rows = rows
    prob._cache_x = None
    res = minimize(
        prob.f,
        prob.pack(q),
        jac=prob.grad,
        bounds=prob.bounds(q, radius),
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
    # With the clearance: a trust-region sequence of SLSQP solves. The clearance rows are the pairs that
    # come within ``activation`` of the threshold at the current point's motion samples (and at the
    # kinematic optimum ``hint``, which shows where they bind), kept from round to round. A step is taken
    # only if it keeps (or, from an infeasible start, improves) the exact clearance at the fine samples and
    # does not raise the objective; otherwise the trust region shrinks. SLSQP alone would jump across
    # obstacles that no row yet describes, since the problem is nearly linear.
    rows, least = _close_rows(ws, q0, fine, settings.activation)
    rows |= extra_rows or set()
    if hint is not None:
        rows |= _close_rows(ws, hint, fine, settings.activation)[0]
    q = q0
    value = evaluate_target(ws, q, objective, kind).value
    radius = settings.trust_radius
    rejected = 0
    for _ in range(settings.rounds):
        q_new = _solve(prob, q, sorted(rows), settings, radius)
        if q_new is None:
            radius *= 0.5
            continue
        new_rows, new_least = _close_rows(ws, q_new, fine, settings.activation)
        rows |= new_rows
        new_value = evaluate_target(ws, q_new, objective, kind).value
        feasible_step = new_least >= level and new_value <= value + 1e-12
        restoring = least < level and new_least > least
        if feasible_step or restoring:
            moved = float(np.max(np.abs(q_new - q)))
            converged = least >= level and value - new_value < settings.ftol_outer and moved < 0.5 * radius
            q, least, value = q_new, new_least, new_value
            if converged:
                break
            if moved > 0.5 * radius:
                radius = min(2.0 * radius, np.pi)
            rejected = 0
        else:
            radius *= 0.5
            rejected += 1
            # From a clear point a few rejected steps in a row mean a local minimum (up to the rows).
            if radius < _MIN_RADIUS or (least >= level and rejected >= _MAX_REJECTED):
                break
    if least < level:
        q = q0  # never got clear: the start itself (the caller's certificate decides about it)
    return evaluate_target(ws, q, objective, kind)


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
