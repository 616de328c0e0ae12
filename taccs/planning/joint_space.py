"""The joint-space problem of the local refinement: objective, constraints and their Jacobians, for SLSQP.

Variables ``x = (q (12), t (2), s (12))``: the 12 target joint angles, the motion times T_A1, T_A2 and the
path slacks ``s >= |q - q_start|``, which make the path energy and the minimum time (a max over joints)
linear and smooth. Equalities: frame 3 at the task pose (position and log3 rotation). Inequalities: the
slacks, the closed forms of Eq. 9 (``t_i >= 15 s / (8 v)``, ``t_i^2 >= 10 s / (sqrt 3 a)``),
``t1 + t2 <= T_max``, the frame-2 box and orientation bounds, and the clearance rows: Coal's exact distance
of a (segment, sigma, pair) ``>= DI_thred + margin`` with its joint-space gradient
(:class:`~taccs.collision.pair_gradients.PairDistances`); a row that the solve's start keeps within the
margin asks for a little less than it keeps, never for less than what the refinement accepts
(:meth:`JointSpaceProblem.set_rows`).
The driver is :mod:`taccs.planning.refine`.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize

from taccs.description.joints import ARM1, ARM2, ARMS, N_JOINTS
from taccs.kinematics.pose import full_angle_range, zyx_angles_with_gradients
from taccs.kinematics.robot import FRAME1, FRAME2, FRAME3
from taccs.kinematics.screws import skew
from taccs.planning.arm2_projection import project_arm2
from taccs.planning.objectives import f_s
from taccs.planning.workspace import Workspace
from taccs.settings import ObjectiveSettings, RefineSettings
from taccs.trajectory.motion import two_arm_segments
from taccs.trajectory.quintic import ACCELERATION_PEAK_FACTOR, EFFORT_FACTOR, VELOCITY_PEAK_FACTOR

__all__ = [
    "ACCEPT_MINIMA",
    "ACCEPT_SAMPLES",
    "JointSpaceProblem",
    "segment_configs",
    "solve",
]

#: What the refinement accepts (:func:`taccs.planning.refine.refine_target`), in fractions of its margin
#: above DI_thred: at the fine samples, and at a pair's minimum located between them. The samples keep room
#: for the dips between the rows of the next solve; a minimum is where the distance is least, and needs only
#: the little room the certificate's bisection needs to prove it.
ACCEPT_SAMPLES = 0.5
ACCEPT_MINIMA = 0.1
#: How much closer than at the solve's start a row may come in one solve [fraction of the margin].
_ROW_GIVE = 0.25
#: The frame-2 box is imposed this far inside its faces, so round-off never leaves it [m].
_BOX_MARGIN = 1e-9
_N_VAR = N_JOINTS + 2 + N_JOINTS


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
        v = (J[:3].T + J[3:].T @ skew(p1)) @ R1  # R1^T (v - p1 x w)
        return (T1.actInv(T2)).homogeneous, (T1.actInv(T3)).homogeneous, w, v


class JointSpaceProblem:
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
        self.angle_rows = np.flatnonzero(~full_angle_range(p.bounds[3:]))
        self.angle_lo = p.bounds[3:, 0] + _BOX_MARGIN
        self.angle_hi = p.bounds[3:, 1] - _BOX_MARGIN
        self.margin = margin
        self.level = p.clearance_threshold + margin
        # What the refinement accepts at its samples and at the minima between them.
        self.accepted = p.clearance_threshold + ACCEPT_SAMPLES * margin
        self.accepted_minima = p.clearance_threshold + ACCEPT_MINIMA * margin
        self.rows: list[tuple[int, float, int]] = []  # (segment, sigma, pair index) of each clearance row
        self.row_levels = np.zeros(0)  # the distance each row asks for [m]
        self._layout = _RowLayout(self.rows)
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
        # Rows u (k, 3) give u x p = u @ [p]: np.cross costs ~50 us a call on arrays this small.
        Jpos = (w @ skew(T3[:3, 3]) + v).T  # (3, 12): w x p + v
        Jrot = pin.Jlog3(R_err) @ T3[:3, :3].T @ w.T  # body angular velocity through Jlog3
        eq = np.concatenate([pos_err, rot_err])
        J_eq = np.zeros((6, _N_VAR))
        J_eq[:3, :N_JOINTS] = Jpos
        J_eq[3:, :N_JOINTS] = Jrot
        # Frame-2 box (only arm 1 moves frame 2).
        p2 = T2[:3, 3]
        J2 = np.zeros((3, _N_VAR))
        J2[:, :6] = (w[:6] @ skew(p2) + v[:6]).T
        box = np.concatenate([p2 - self.box_lo, self.box_hi - p2])
        J_box = np.vstack([J2, -J2])
        if self.angle_rows.size:
            angles, J_angles = zyx_angles_with_gradients(T2[:3, :3], w[:6])
            k = self.angle_rows
            Ja = np.zeros((len(k), _N_VAR))
            Ja[:, :6] = J_angles[k]
            box = np.concatenate([box, angles[k] - self.angle_lo[k], self.angle_hi[k] - angles[k]])
            J_box = np.vstack([J_box, Ja, -Ja])
        clear, J_clear = self._clearance(q)
        self._cache_x = x.copy()
        self._cache = (eq, J_eq, np.concatenate([box, clear]), np.vstack([J_box, J_clear]))
        return self._cache

    def set_rows(
        self,
        rows: list[tuple[int, float, int]],
        q: NDArray[np.float64],
        minima: frozenset[tuple[int, float, int]] = frozenset(),
    ) -> None:
        """Impose the clearance rows (segment, sigma, pair index) on solves that start from target q (12,);
        those in ``minima`` sit at a pair's minimum located between the samples.

        A row asks for DI_thred + margin, or, when q keeps less, for a quarter margin less than q keeps, but
        never for less than the refinement accepts (:data:`ACCEPT_SAMPLES`; a row at a minimum asks for
        everything that much less, down to :data:`ACCEPT_MINIMA`). A colliding start is pushed out to the
        accepted level. Two rules this replaces stalled the refinement on scene C, where F pays about 0.3 %
        per millimetre of clearance: asking the full margin of a row that q keeps only partly (rows appear
        within the margin at new samples, SLSQP bought the margin back at the objective's cost and the step
        was refused as worse: 0.8 % above the optimum), and asking exactly what q keeps (a ratchet: a
        motion could never come closer than its first accepted point, and its minima, accepted down to
        DI_thred + ACCEPT_MINIMA margins, were pushed up to the samples' level).
        """
        self.rows = list(rows)
        self.row_levels = np.full(len(self.rows), self.level)
        self._cache_x = None
        self._layout = _RowLayout(self.rows)
        if self.rows:
            d = self._row_distances(q)[0]
            lowered = (self.accepted - self.accepted_minima) * np.array([r in minima for r in self.rows])
            give = _ROW_GIVE * self.margin
            self.row_levels = np.clip(d - give, self.accepted - lowered, self.level - lowered)

    def _clearance(self, q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        d, J = self._row_distances(q)
        return d - self.row_levels, J

    def _row_distances(self, q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The exact distance of each clearance row at target q (n,) [m], and its gradient (n, 26)."""
        n = len(self.rows)
        if n == 0:
            return np.zeros(0), np.zeros((0, _N_VAR))
        lay = self._layout
        d, g = self.ws.pairs.evaluate_rows(lay.configs(self.qs, q), lay.config, lay.pair)
        J = np.zeros((n, _N_VAR))
        J[:, :N_JOINTS] = lay.chain * g
        return d, J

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


def segment_configs(
    qs: NDArray[np.float64], q: NDArray[np.float64], seg: ArrayLike, sigma: NDArray
) -> NDArray:
    """Configurations at path parameters sigma (n,) of segment ``seg`` (0: arm 1 moves, 1: arm 2 moves; one
    for all samples, or one per sample (n,)) of the two-arm motion from qs to target q: shape (n, 12)."""
    (a0, a1), (b0, b1) = two_arm_segments(qs, q)
    first = (np.broadcast_to(np.asarray(seg), np.shape(sigma)) == 0)[:, None]
    start, end = np.where(first, a0, b0), np.where(first, a1, b1)
    return start + np.asarray(sigma, dtype=float)[:, None] * (end - start)


class _RowLayout:
    """Where the clearance rows (segment, sigma, pair) sit in one batch of Coal queries
    (:meth:`~taccs.collision.pair_gradients.PairDistances.evaluate_rows`): the distinct (segment, sigma)
    configurations, each row's configuration and pair, and each row's chain rule (d config / d q).

    Made once per solve (:meth:`JointSpaceProblem.set_rows`): every SLSQP iteration reuses it.
    """

    def __init__(self, rows: list[tuple[int, float, int]]) -> None:
        keys: dict[tuple[int, float], int] = {}
        for seg, sigma, _ in rows:
            keys.setdefault((seg, sigma), len(keys))
        self.seg = np.array([k[0] for k in keys], dtype=np.intp)
        self.sigma = np.array([k[1] for k in keys], dtype=float)
        #: Each row's configuration (index into the distinct ones) and pair.
        self.config = np.array([keys[(seg, sigma)] for seg, sigma, _ in rows], dtype=np.intp)
        self.pair = np.array([pair for _, _, pair in rows], dtype=np.intp)
        # d config / d q of each row: segment 0 moves arm 1 by sigma (arm 2 at its start); segment 1 has
        # arm 1 at its target and moves arm 2 by sigma.
        row_seg = self.seg[self.config]
        row_sigma = self.sigma[self.config][:, None]
        self.chain = np.empty((len(rows), N_JOINTS))
        self.chain[:, ARM1] = np.where(row_seg[:, None] == 0, row_sigma, 1.0)
        self.chain[:, ARM2] = np.where(row_seg[:, None] == 0, 0.0, row_sigma)

    def configs(self, qs: NDArray[np.float64], q: NDArray[np.float64]) -> NDArray[np.float64]:
        """The distinct (segment, sigma) configurations for target q (12,): shape (k, 12)."""
        return segment_configs(qs, q, self.seg, self.sigma)


def solve(
    prob: JointSpaceProblem,
    q: NDArray[np.float64],
    rows: list[tuple[int, float, int]],
    settings: RefineSettings,
    radius: float = np.inf,
    minima: frozenset[tuple[int, float, int]] = frozenset(),
) -> NDArray[np.float64] | None:
    """One SLSQP solve from q with the given clearance rows (those in ``minima`` at pairs' minima between
    the samples: :meth:`JointSpaceProblem.set_rows`), the joints within ``radius`` of q [rad]; the result
    projected onto the FK equality (None when the projection has no IK solution)."""
    prob.set_rows(rows, q, minima)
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
    return project_arm2(prob.ws, np.clip(res.x[:N_JOINTS], p.joint_lower, p.joint_upper))
