"""The TACCS robot: both arms loaded from the URDF with Pinocchio, screw FK / analytic IK (Eqs. 1-5, 7).

Frames (docs/decisions.md, Units and frames): frame 1 = ``base`` (system base, base of arm 1);
frame 2 = ``arm1_ee`` (end of arm 1, base of arm 2); frame 3 = ``arm2_ee`` (end of arm 2, the task
frame). ``T_b_in_a`` is the pose of frame ``b`` in frame ``a``. Screw axes are ``[w; v]`` (Pinocchio's
twists are ``[v; w]``, see
:mod:`taccs.kinematics.screws`). The screw axes and home poses are read from the Pinocchio model at ``q = 0``,
not typed in a second time.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from taccs.data import urdf_path
from taccs.errors import InvalidTransformError, RobotDescriptionError
from taccs.kinematics import _ik_kernels, _scalar_ik
from taccs.kinematics.ik import (
    LIMIT_TOLERANCE,
    N_BRANCHES,
    ArmGeometry,
    _batch_poses,
    _ik_batch_compiled,
    arm_geometry,
    ik_batch_reference,
    kernel_params,
    pose_array,
    pose_solutions,
    solutions_array,
)
from taccs.kinematics.screws import (
    PoeTables,
    check_transform,
    exp_products,
    poe_fk,
    poe_tables,
    twist_from_pinocchio,
)

#: The URDF shipped inside the package (``taccs/data/urdf/taccs.urdf``; ``urdf/taccs.urdf`` in a clone).
DEFAULT_URDF = urdf_path("taccs.urdf")

#: Joint names of each arm, in chain order.
ARM1_JOINTS = tuple(f"arm1_joint{i}" for i in range(1, 7))
ARM2_JOINTS = tuple(f"arm2_joint{i}" for i in range(1, 7))

#: Frame names of frames 1, 2, 3.
FRAME1, FRAME2, FRAME3 = "base", "arm1_ee", "arm2_ee"

_REVOLUTE = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned")


@dataclass(frozen=True, eq=False)
class Arm:
    """One six-joint arm: PoE forward kinematics and analytic inverse kinematics in its own base frame.

    Attributes:
        name: ``"arm1"`` or ``"arm2"``.
        joint_names: its joints in chain order, 6 names.
        screws: space screw axes ``[w; v]`` at home in the arm's base frame, shape (6, 6) [-, m].
        home: end-frame pose at ``q = 0`` in the base frame, shape (4, 4) [m].
        lower, upper: joint position limits, shape (6,) [rad].
        velocity_limit: joint speed limits, shape (6,) [rad/s].
        geometry: constants of the analytic IK (shoulder point, wrist centre, ...).
    """

    name: str
    joint_names: tuple[str, ...]
    screws: NDArray[np.float64]
    home: NDArray[np.float64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    velocity_limit: NDArray[np.float64]
    geometry: ArmGeometry = field(repr=False)

    @classmethod
    def from_screws(
        cls,
        name: str,
        screws: ArrayLike,
        home: ArrayLike,
        lower: ArrayLike | None = None,
        upper: ArrayLike | None = None,
        velocity_limit: ArrayLike | None = None,
        joint_names: tuple[str, ...] | None = None,
    ) -> Arm:
        """Build an arm from screw axes ``[w; v]`` (6, 6) and home pose (4, 4); limits default to +-pi, inf.

        Raises:
            RobotDescriptionError: the axes are not of the supported family (see :func:`arm_geometry`).
        """
        screws = np.array(screws, dtype=float)
        home = np.array(home, dtype=float)
        return cls(
            name=name,
            joint_names=joint_names or tuple(f"{name}_joint{i}" for i in range(1, 7)),
            screws=screws,
            home=home,
            lower=np.full(6, -np.pi) if lower is None else np.array(lower, dtype=float),
            upper=np.full(6, np.pi) if upper is None else np.array(upper, dtype=float),
            velocity_limit=np.full(6, np.inf)
            if velocity_limit is None
            else np.array(velocity_limit, dtype=float),
            geometry=arm_geometry(screws, home, name),
        )

    def fk(self, q: ArrayLike) -> NDArray[np.float64]:
        """End-frame pose in the arm's base frame by the product of exponentials (Eqs. 4, 7).

        Args:
            q: joint angles [rad], shape (6,) or (N, 6).

        Returns:
            ``T_ee_in_base``, shape (4, 4) or (N, 4, 4) [m]; for arm 1 the pose of frame 2 in frame 1,
            for arm 2 that of frame 3 in frame 2.
        """
        q = np.asarray(q, dtype=float)
        if not np.isfinite(q).all():
            raise ValueError(
                f"{self.name}: joint angles must be finite (NaN or inf found), got shape {q.shape}"
            )
        return poe_fk(self.screws, self.home, q, self._poe_tables)

    @cached_property
    def _poe_tables(self) -> PoeTables:
        """The constants of the exponentials (:func:`taccs.kinematics.screws.poe_tables`), made once."""
        return poe_tables(self.screws)

    def ik(self, T_ee_in_base: ArrayLike) -> NDArray[np.float64]:
        """All distinct IK solutions within the limits, angles in (-pi, pi] (Section 2).

        One compiled call (~1 us, :func:`taccs.kinematics.ik.ik`), or the scalar reference (~20 us) while
        numba compiles it; the same solutions, in the same order, as the de-duplicated valid slots of
        :meth:`ik_batch` (to the ulp).

        Args:
            T_ee_in_base: pose of the end frame in the arm's base frame, shape (4, 4) [m].

        Returns:
            shape (k, 6) [rad], ``0 <= k <= 8``; ``(0, 6)`` if the pose is unreachable.

        Raises:
            InvalidTransformError: (a ValueError) ``T_ee_in_base`` is not a rigid transform.
        """
        kernel = _ik_kernels.ARM_POSE.get()
        if kernel is not None:
            return pose_solutions(kernel, T_ee_in_base, self._params)
        return self._ik_reference(T_ee_in_base)

    def _ik_reference(self, T_ee_in_base: ArrayLike) -> NDArray[np.float64]:
        """:meth:`ik` by the scalar reference (:mod:`taccs.kinematics._scalar_ik`)."""
        m = _scalar_ik.pose_list(T_ee_in_base, "T_ee_in_base")
        return solutions_array(_scalar_ik.solve(self.geometry.scalar_constants, m, self._bounds), 6)

    @cached_property
    def _bounds(self) -> tuple | None:
        """The joint limits of the scalar IK (read once: the limits of an arm do not change)."""
        return _scalar_ik.limit_bounds(self.lower, self.upper, LIMIT_TOLERANCE)

    @cached_property
    def _params(self) -> NDArray[np.float64]:
        """The arm's numbers for the compiled IK (:func:`taccs.kinematics.ik.kernel_params`), read once."""
        return kernel_params(self.geometry, self.lower, self.upper)

    def ik_batch(self, T_ee_in_base: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Batched IK in 8 fixed branch slots (see :func:`taccs.kinematics.ik.ik_batch`).

        Args:
            T_ee_in_base: poses, shape (N, 4, 4) [m].

        Returns:
            ``q`` shape (N, 8, 6) [rad] (NaN in invalid slots) and ``valid`` shape (N, 8).
        """
        kernel = _ik_kernels.ARM_BATCH.get()
        if kernel is not None:
            return _ik_batch_compiled(kernel, T_ee_in_base, self._params, True)
        return ik_batch_reference(self.geometry, T_ee_in_base, self.lower, self.upper)


def _relative_poses(T_a: NDArray[np.float64], T_b: NDArray[np.float64]) -> NDArray[np.float64]:
    """``T_a^-1 T_b`` for rigid transforms (N, 4, 4) and (4, 4) or (N, 4, 4), shape (N, 4, 4).

    Entry by entry in the arithmetic of the single-pose path (:func:`_scalar_ik.relative_pose_entries`).
    """
    n = T_a.shape[0]
    a = [T_a[:, i, j] for i in range(3) for j in range(4)]
    b = [T_b[..., i, j] for i in range(3) for j in range(4)]
    out = np.zeros((n, 4, 4))
    out[:, :3, :] = np.stack(np.broadcast_arrays(*_scalar_ik.relative_pose_entries(a, b)), axis=-1).reshape(
        n, 3, 4
    )
    out[:, 3, 3] = 1.0
    return out


def _pin_frame(model: pin.Model, name: str, path: Path) -> int:
    if not model.existFrame(name):
        raise RobotDescriptionError(f"{path}: the URDF has no link/frame named '{name}'")
    return model.getFrameId(name)


def _pin_joint(model: pin.Model, name: str, path: Path) -> int:
    if not model.existJointName(name):
        raise RobotDescriptionError(f"{path}: the URDF has no joint named '{name}'")
    jid = model.getJointId(name)
    kind = model.joints[jid].shortname()
    if kind not in _REVOLUTE:
        raise RobotDescriptionError(f"{path}: joint '{name}' is {kind}, expected a revolute joint")
    return jid


class Robot:
    """The two-arm cascade: arm 1 on frame 1, arm 2 on frame 2 (the end of arm 1).

    Attributes:
        model: the Pinocchio model of the whole system.
        urdf_path: the URDF it was loaded from.
        joint_names: the 12 joints in the order of ``q12`` (arm 1 J1-J6, then arm 2 J1-J6).
        arm1: arm 1, in frame 1; ``arm1.fk`` gives ``T_2_in_1``.
        arm2: arm 2, in frame 2; ``arm2.fk`` gives ``T_3_in_2``.
        q_index: position of each of the 12 joints in Pinocchio's configuration vector, shape (12,).
    """

    def __init__(self, model: pin.Model, urdf_path: Path) -> None:
        self.model = model
        self.urdf_path = urdf_path
        self.joint_names: tuple[str, ...] = ARM1_JOINTS + ARM2_JOINTS
        jids = [_pin_joint(model, name, urdf_path) for name in self.joint_names]
        fids = [_pin_frame(model, name, urdf_path) for name in (FRAME1, FRAME2, FRAME3)]
        self.q_index = np.array([model.joints[j].idx_q for j in jids])
        v_index = np.array([model.joints[j].idx_v for j in jids])
        data = model.createData()
        q0 = pin.neutral(model)
        pin.computeJointJacobians(model, data, q0)
        pin.updateFramePlacements(model, data)
        # Columns of the WORLD Jacobian at q = 0 are the space screw axes in Pinocchio's [v; w] order.
        S_in_world = twist_from_pinocchio(np.asarray(data.J)[:, v_index].T)  # (12, 6) [w; v]
        T_1_in_world = data.oMf[fids[0]]
        T_2_in_world = data.oMf[fids[1]]
        T_3_in_world = data.oMf[fids[2]]

        def _screws_in(frame: pin.SE3, rows: NDArray[np.float64]) -> NDArray[np.float64]:
            out = []
            for s in rows:
                m = frame.actInv(pin.Motion(np.concatenate([s[3:], s[:3]])))
                out.append(np.concatenate([m.angular, m.linear]))
            return np.array(out)

        lower = np.asarray(model.lowerPositionLimit)[self.q_index]
        upper = np.asarray(model.upperPositionLimit)[self.q_index]
        vel = np.asarray(model.velocityLimit)[v_index]
        self.arm1 = Arm.from_screws(
            "arm1",
            _screws_in(T_1_in_world, S_in_world[:6]),
            (T_1_in_world.actInv(T_2_in_world)).homogeneous,
            lower[:6],
            upper[:6],
            vel[:6],
            ARM1_JOINTS,
        )
        self.arm2 = Arm.from_screws(
            "arm2",
            _screws_in(T_2_in_world, S_in_world[6:]),
            (T_2_in_world.actInv(T_3_in_world)).homogeneous,
            lower[6:],
            upper[6:],
            vel[6:],
            ARM2_JOINTS,
        )

    @property
    def lower(self) -> NDArray[np.float64]:
        """Lower joint limits of the 12 joints, shape (12,) [rad]."""
        return np.concatenate([self.arm1.lower, self.arm2.lower])

    @property
    def upper(self) -> NDArray[np.float64]:
        """Upper joint limits of the 12 joints, shape (12,) [rad]."""
        return np.concatenate([self.arm1.upper, self.arm2.upper])

    @property
    def velocity_limit(self) -> NDArray[np.float64]:
        """Speed limits of the 12 joints, shape (12,) [rad/s]."""
        return np.concatenate([self.arm1.velocity_limit, self.arm2.velocity_limit])

    def to_pinocchio_q(self, q12: ArrayLike) -> NDArray[np.float64]:
        """Pinocchio configuration(s) from ``q12`` in ``joint_names`` order.

        Shapes: (12,) -> (nq,), (N, 12) -> (N, nq) [rad].
        """
        q12 = np.asarray(q12, dtype=float)
        out = np.zeros(q12.shape[:-1] + (self.model.nq,))
        out[..., self.q_index] = q12
        return out

    def fk(self, q12: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Poses of frames 2 and 3 in frame 1 (Eq. 3: ``T_3_in_1 = T_2_in_1 T_3_in_2``).

        Args:
            q12: joint angles [rad], shape (12,) or (N, 12), arm 1 first.

        Returns:
            ``(T_2_in_1, T_3_in_1)``, each (4, 4) or (N, 4, 4) [m].
        """
        q12 = np.asarray(q12, dtype=float)
        if q12.shape[-1] != 12:
            raise ValueError(f"q12 must have 12 joint angles per row, got shape {q12.shape}")
        if not np.isfinite(q12).all():
            raise ValueError("q12 must be finite (NaN or inf found)")
        T_2_in_1 = self.arm1.fk(q12[..., :6])
        T_3_in_2 = self.arm2.fk(q12[..., 6:])
        return T_2_in_1, T_2_in_1 @ T_3_in_2

    def ik(self, T_2_in_1: ArrayLike, T_3_in_1: ArrayLike) -> NDArray[np.float64]:
        """All TACCS IK solutions for a frame-2 pose and a task pose (Eq. 3), shape (k, 12), ``k <= 64``.

        Arm 2's target is ``T_3_in_2 = T_2_in_1^-1 T_3_in_1``; every arm-1 solution is combined with every
        arm-2 solution (arm-1 major). Empty ``(0, 12)`` if either arm cannot reach.

        Raises:
            InvalidTransformError: (a ValueError) either pose is not a rigid transform of shape (4, 4).
        """
        kernel = _ik_kernels.ROBOT_POSE.get()
        if kernel is not None:
            out = np.empty((N_BRANCHES * N_BRANCHES, 12))
            P1, P2 = self.arm1._params, self.arm2._params
            try:  # numba's dispatch takes C-ordered float64 2-d arrays, and the kernel checks them
                k = kernel(T_2_in_1, T_3_in_1, P1, P2, out)
            except TypeError:  # anything else is validated and converted (T_2_in_1 first), then solved
                k = kernel(pose_array(T_2_in_1, "T_2_in_1"), pose_array(T_3_in_1, "T_3_in_1"), P1, P2, out)
            if k >= 0:
                return out if k == len(out) else out[:k]
            # A pose failed the kernel's check: the reference raises the usual error (or, in the corner case
            # of an overflowing sum, accepts the pose and solves it).
        return self._ik_reference(T_2_in_1, T_3_in_1)

    def _ik_reference(self, T_2_in_1: ArrayLike, T_3_in_1: ArrayLike) -> NDArray[np.float64]:
        """:meth:`ik` by the scalar reference (:mod:`taccs.kinematics._scalar_ik`)."""
        m2 = _scalar_ik.pose_list(T_2_in_1, "T_2_in_1")
        m3 = _scalar_ik.pose_list(T_3_in_1, "T_3_in_1")
        q_arm1 = _scalar_ik.solve(self.arm1.geometry.scalar_constants, m2, self.arm1._bounds)
        if not q_arm1:
            return np.empty((0, 12))
        m32 = _scalar_ik.relative_pose(m2, m3)
        q_arm2 = _scalar_ik.solve(self.arm2.geometry.scalar_constants, m32, self.arm2._bounds)
        k1, k2 = len(q_arm1), len(q_arm2)
        out = np.empty((k1, k2, 12))
        if k2:
            out[:, :, :6] = np.array(q_arm1)[:, None, :]
            out[:, :, 6:] = np.array(q_arm2)[None, :, :]
        return out.reshape(k1 * k2, 12)

    def arm2_target(self, T_2_in_1: ArrayLike, T_3_in_1: ArrayLike) -> NDArray[np.float64]:
        """Arm 2's target in its own base frame, ``T_3_in_2 = T_2_in_1^-1 T_3_in_1`` (Eq. 3).

        Shapes: (4, 4) or (N, 4, 4) frame-2 poses, a (4, 4) or (N, 4, 4) task pose -> (4, 4) or (N, 4, 4).
        """
        T2 = np.asarray(T_2_in_1, dtype=float)
        out = _relative_poses(T2.reshape(-1, 4, 4), np.asarray(T_3_in_1, dtype=float))
        return out[0] if T2.ndim == 2 else out

    def ik_batch(
        self, T_2_in_1: ArrayLike, T_3_in_1: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Batched TACCS IK for the planners (Eqs. 2, 3), in 64 fixed slots ``8 i_arm1 + i_arm2``.

        Args:
            T_2_in_1: frame-2 poses, shape (N, 4, 4) [m].
            T_3_in_1: task pose(s), shape (4, 4) (shared) or (N, 4, 4).

        Returns:
            ``q`` shape (N, 64, 12) [rad] (NaN in invalid slots) and ``valid`` shape (N, 64).

        Raises:
            InvalidTransformError: (a ValueError) a pose is not a rigid transform.

        One compiled call (:func:`taccs.kinematics._compiled_ik.robot_batch`) once numba has it, else numpy.
        """
        kernel = _ik_kernels.ROBOT_BATCH.get()
        if kernel is not None:
            T2, check2 = _batch_poses(T_2_in_1, "T_2_in_1", True)
            try:
                T3, check3 = _batch_poses(T_3_in_1, "T_3_in_1", True)
            except InvalidTransformError:
                check_transform(T_2_in_1, "T_2_in_1")  # a bad T_2_in_1 is reported first
                raise
            n = T2.shape[0]
            if T2.ndim == T3.ndim == 3 and T3.shape[0] in (1, n):
                q = np.empty((n, N_BRANCHES * N_BRANCHES, 12))
                valid = np.empty((n, N_BRANCHES * N_BRANCHES), dtype=bool)
                args = (T2, T3, self.arm1._params, self.arm2._params, q, valid)
                if kernel(*args, check2 or check3) >= 0:
                    # check_transform raises its usual error (or accepts, see ik._ik_batch_compiled)
                    check_transform(T_2_in_1, "T_2_in_1")
                    check_transform(T_3_in_1, "T_3_in_1")
                    kernel(*args, False)
                return q, valid
        return self._ik_batch_reference(T_2_in_1, T_3_in_1)

    def _ik_batch_reference(
        self, T_2_in_1: ArrayLike, T_3_in_1: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """:meth:`ik_batch` in numpy (the reference of the compiled kernel)."""
        T_2_in_1 = check_transform(T_2_in_1, "T_2_in_1")
        T_3_in_1 = check_transform(T_3_in_1, "T_3_in_1")
        if T_2_in_1.ndim == 2:
            T_2_in_1 = T_2_in_1[None]
        n = T_2_in_1.shape[0]
        T_3_in_2 = _relative_poses(T_2_in_1, T_3_in_1)
        q1, v1 = ik_batch_reference(self.arm1.geometry, T_2_in_1, self.arm1.lower, self.arm1.upper, False)
        q2, v2 = ik_batch_reference(self.arm2.geometry, T_3_in_2, self.arm2.lower, self.arm2.upper, False)
        q = np.empty((n, N_BRANCHES, N_BRANCHES, 12))
        q[..., :6] = q1[:, :, None, :]
        q[..., 6:] = q2[:, None, :, :]
        valid = v1[:, :, None] & v2[:, None, :]
        q = q.reshape(n, N_BRANCHES * N_BRANCHES, 12)
        valid = valid.reshape(n, N_BRANCHES * N_BRANCHES)
        q[~valid] = np.nan
        return q, valid

    @cached_property
    def space_screws(self) -> NDArray[np.float64]:
        """Screw axes ``[w; v]`` of the 12 joints at home, all in frame 1, shape (12, 6) [-, m].

        Arm 2's axes are mapped from frame 2 by the home pose of frame 2: ``S = Ad(T_2_in_1(0)) S'``.
        """
        M = self.arm1.home
        R, p = M[:3, :3], M[:3, 3]
        w2 = self.arm2.screws[:, :3] @ R.T
        v2 = self.arm2.screws[:, 3:] @ R.T + np.cross(p, w2)
        return np.concatenate([self.arm1.screws, np.concatenate([w2, v2], axis=1)])

    @cached_property
    def _poe_tables(self) -> PoeTables:
        """Per-joint constants of :meth:`joint_transforms` (:func:`taccs.kinematics.screws.poe_tables`)."""
        return poe_tables(self.space_screws)

    def joint_transforms(self, q12: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Cumulative products of exponentials of the 12 joints in frame 1 (Eqs. 4, 7), batched.

        ``T_k(q) = exp(xi_1 q_1) ... exp(xi_k q_k)`` for ``k = 0..12`` (``T_0`` the identity), with the
        space screws :attr:`space_screws`. A point fixed to a body that the first k joints move, at ``x0`` in
        frame 1 at home, is at ``R_k x0 + p_k`` (Eq. 7); the pose of such a body's frame is
        ``T_k T_body(0)``. So ``T_6 T_2_in_1(0)`` is frame 2 and ``T_12 T_3_in_1(0)`` frame 3 (as :meth:`fk`).

        Args:
            q12: joint angles [rad], shape (N, 12) or (12,), arm 1 first.

        Returns:
            ``(R, p)``: rotations (N, 13, 3, 3) and translations (N, 13, 3) [m] (N = 1 for a single q12).
        """
        q = np.atleast_2d(np.asarray(q12, dtype=float))
        if q.ndim != 2 or q.shape[1] != 12:
            raise ValueError(f"q12 must have shape (N, 12) or (12,), got {np.shape(q12)}")
        T = exp_products(self._poe_tables, q)  # (N, 13, 4, 4)
        return T[:, :, :3, :3], T[:, :, :3, 3]

    def __repr__(self) -> str:
        return f"Robot(urdf_path={str(self.urdf_path)!r}, joints={len(self.joint_names)})"


def load_robot(path: str | Path | None = None) -> Robot:
    """Load the TACCS from a URDF (default: the shipped ``taccs/data/urdf/taccs.urdf``) with Pinocchio.

    Args:
        path: URDF file; ``None`` for :data:`DEFAULT_URDF`.

    Raises:
        RobotDescriptionError: (a ValueError) the file is missing or unreadable, lacks one of the joints
            ``arm{1,2}_joint{1..6}`` or the frames ``base``, ``arm1_ee``, ``arm2_ee``, or an arm is not of
            the supported family (J1 _|_ J2 meeting, J2 || J3, spherical wrist J4-J5-J6 with J4 _|_ J5).
    """
    urdf_path = Path(DEFAULT_URDF if path is None else path)
    if not urdf_path.is_file():
        raise RobotDescriptionError(f"robot description not found: {urdf_path}")
    try:
        model = pin.buildModelFromUrdf(str(urdf_path))
    except (RuntimeError, ValueError) as exc:
        raise RobotDescriptionError(f"{urdf_path}: Pinocchio cannot parse the URDF: {exc}") from exc
    return Robot(model, urdf_path)
