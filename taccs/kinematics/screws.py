"""Screw-theory building blocks: skew matrices, exponential of a revolute twist, product-of-exponentials FK.

Twist order convention (used everywhere in :mod:`taccs.kinematics`): a screw axis is ``S = [w; v]`` with the
unit rotation axis ``w`` first and ``v = -w x q = q x w`` (``q`` a point on the axis) second, as in the
screw-theory literature and the paper's Eq. 4. Pinocchio's ``Motion`` / Jacobian columns are ``[v; w]``;
convert with :func:`twist_from_pinocchio` / :func:`twist_to_pinocchio`.

Transforms are named for their frames: ``T_b_in_a`` is the pose of frame ``b`` expressed in frame ``a``
(maps coordinates in ``b`` to coordinates in ``a``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from taccs._arrays import cross
from taccs.errors import InvalidTransformError

#: Tolerance of the SE(3) checks on ``R^T R - I``, ``det R - 1`` and the bottom row (dimensionless).
SE3_TOLERANCE = 1e-9


def skew(w: ArrayLike) -> NDArray[np.float64]:
    """Skew-symmetric matrix ``w^`` with ``w^ x = w x x`` (the paper's ``omega-hat`` of Eq. 4).

    Args:
        w: vector(s), shape (3,) or (N, 3).

    Returns:
        shape (3, 3) or (N, 3, 3).
    """
    w = np.asarray(w, dtype=float)
    out = np.zeros(w.shape[:-1] + (3, 3))
    out[..., 0, 1] = -w[..., 2]
    out[..., 0, 2] = w[..., 1]
    out[..., 1, 0] = w[..., 2]
    out[..., 1, 2] = -w[..., 0]
    out[..., 2, 0] = -w[..., 1]
    out[..., 2, 1] = w[..., 0]
    return out


def twist_from_pinocchio(motion: ArrayLike) -> NDArray[np.float64]:
    """Reorder twist(s) from Pinocchio's ``[v; w]`` to this package's ``[w; v]``; shape (..., 6)."""
    motion = np.asarray(motion, dtype=float)
    return np.concatenate([motion[..., 3:], motion[..., :3]], axis=-1)


def twist_to_pinocchio(twist: ArrayLike) -> NDArray[np.float64]:
    """Reorder twist(s) from this package's ``[w; v]`` to Pinocchio's ``[v; w]``; shape (..., 6)."""
    twist = np.asarray(twist, dtype=float)
    return np.concatenate([twist[..., 3:], twist[..., :3]], axis=-1)


def revolute_screw(axis: ArrayLike, point: ArrayLike) -> NDArray[np.float64]:
    """Screw axis ``[w; v]`` (shape (6,)) of a revolute joint about unit ``axis`` through ``point`` [m]."""
    w = np.asarray(axis, dtype=float)
    w = w / np.linalg.norm(w)
    q = np.asarray(point, dtype=float)
    return np.concatenate([w, np.cross(q, w)])


def exp_twist(screw: ArrayLike, theta: ArrayLike) -> NDArray[np.float64]:
    """Exponential of a revolute twist, Eq. 4.

    ``exp(xi^ theta) = [[exp(w^ theta), (I - exp(w^ theta)) (w x v) + theta w w^T v], [0, 1]]``.

    Args:
        screw: ``[w; v]`` with unit ``w``, shape (6,), or screws (n, 6).
        theta: joint angle(s) [rad], any shape ``B`` (with screws (n, 6): broadcast against (n,)).

    Returns:
        homogeneous transform(s), shape ``B + (4, 4)`` (with screws (n, 6): the broadcast shape of ``theta``
        and (n,), then (4, 4)).
    """
    screw = np.asarray(screw, dtype=float)
    theta = np.asarray(theta, dtype=float)
    tables = poe_tables(screw.reshape(-1, 6))
    if screw.ndim == 1:
        return exp_twists(tables, theta[..., None])[..., 0, :, :]
    return exp_twists(tables, np.broadcast_to(theta, np.broadcast_shapes(theta.shape, screw.shape[:1])))


class PoeTables(NamedTuple):
    """Per-joint constants of Eq. 4's exponentials for n screws ``[w; v]``: ``w^`` and ``w^2`` (n, 3, 3),
    ``w x v`` and ``(w . v) w`` (n, 3). Made once per arm (:func:`poe_tables`): they are most of an
    exponential's cost on one configuration."""

    W: NDArray[np.float64]
    W2: NDArray[np.float64]
    wxv: NDArray[np.float64]
    wwv: NDArray[np.float64]


def poe_tables(screws: ArrayLike) -> PoeTables:
    """The :class:`PoeTables` of screw axes ``[w; v]`` (n, 6) with unit ``w``."""
    screws = np.asarray(screws, dtype=float)
    w, v = screws[:, :3], screws[:, 3:]
    W = skew(w)
    return PoeTables(W, W @ W, cross(w, v), np.einsum("ji,ji->j", w, v)[:, None] * w)


def exp_twists(tables: PoeTables, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Every joint's exponential ``exp(xi_i q_i)`` (Eq. 4) for angles q (..., n) [rad]: shape
    (..., n, 4, 4)."""
    s, c = np.sin(q)[..., None, None], np.cos(q)[..., None, None]
    # Rodrigues (below Eq. 4): exp(w^ q) = I + w^ sin(q) + w^2 (1 - cos(q)).
    rot = np.eye(3) + s * tables.W + (1.0 - c) * tables.W2
    out = np.zeros(q.shape + (4, 4))
    out[..., :3, :3] = rot
    # (I - R) (w x v) + q w w^T v
    out[..., :3, 3] = tables.wxv - (rot @ tables.wxv[:, :, None])[..., 0] + q[..., None] * tables.wwv
    out[..., 3, 3] = 1.0
    return out


def exp_products(tables: PoeTables, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """The products ``exp(xi_1 q_1) ... exp(xi_k q_k)`` for ``k = 0..n`` (the identity first) for angles
    q (N, n) [rad]: shape (N, n + 1, 4, 4). Forward kinematics, the space Jacobian and
    :meth:`taccs.kinematics.robot.Robot.joint_transforms` all walk this chain."""
    E = exp_twists(tables, q)
    T = np.empty((q.shape[0], q.shape[1] + 1, 4, 4))
    T[:, 0] = np.eye(4)
    T[:, 1] = E[:, 0]
    for k in range(1, q.shape[1]):
        np.matmul(T[:, k], E[:, k], out=T[:, k + 1])
    return T


def poe_fk(
    screws: ArrayLike, home: ArrayLike, q: ArrayLike, tables: PoeTables | None = None
) -> NDArray[np.float64]:
    """Product-of-exponentials forward kinematics ``T(q) = exp(xi_1 q_1) ... exp(xi_n q_n) M`` (Eqs. 4, 7).

    Args:
        screws: space-frame screw axes ``[w; v]``, shape (n, 6).
        home: pose ``M`` of the end frame at ``q = 0``, shape (4, 4).
        q: joint angles [rad], shape (n,) or (N, n).
        tables: ``poe_tables(screws)``, if the caller keeps them (an arm does: :class:`PoeTables`).

    Returns:
        end-frame pose(s) in the base frame, shape (4, 4) or (N, 4, 4).
    """
    home = np.asarray(home, dtype=float)
    q = np.asarray(q, dtype=float)
    single = q.ndim == 1
    qb = np.atleast_2d(q)
    tables = poe_tables(screws) if tables is None else tables
    n = tables.W.shape[0]
    if qb.shape[-1] != n:
        raise ValueError(f"q has {qb.shape[-1]} joints per row, the screws describe {n}")
    T = exp_products(tables, qb)[:, -1] @ home
    return T[0] if single else T


def poe_points(screws: ArrayLike, q: ArrayLike, points: ArrayLike) -> NDArray[np.float64]:
    """Move points attached after the last given joint from their home position, Eq. 7.

    ``q_e' = [prod_i exp(xi_i theta_i)] q_s'``, the product over the ``n`` joints that move the points.

    Args:
        screws: screw axes ``[w; v]`` of the joints that move the points, shape (n, 6).
        q: joint angles [rad], shape (n,) or (N, n).
        points: home coordinates ``q_s'`` [m], shape (P, 3).

    Returns:
        moved points ``q_e'`` [m], shape (P, 3) or (N, P, 3).
    """
    points = np.asarray(points, dtype=float)
    T = poe_fk(screws, np.eye(4), q)
    return points @ np.swapaxes(T[..., :3, :3], -1, -2) + T[..., None, :3, 3]


def space_jacobian(screws: ArrayLike, q: ArrayLike, tables: PoeTables | None = None) -> NDArray[np.float64]:
    """Space Jacobian of the PoE map: column i is ``Ad(exp(xi_1 q_1) ... exp(xi_{i-1} q_{i-1})) xi_i``.

    Args:
        screws: space screw axes ``[w; v]``, shape (n, 6).
        q: joint angles [rad], shape (n,) or (N, n).
        tables: ``poe_tables(screws)``, if the caller keeps them.

    Returns:
        shape (6, n) or (N, 6, n), rows in ``[w; v]`` order (Pinocchio's WORLD Jacobian has ``[v; w]``).
    """
    screws = np.asarray(screws, dtype=float)
    q = np.asarray(q, dtype=float)
    single = q.ndim == 1
    qb = np.atleast_2d(q)
    n = qb.shape[1]
    # The products of the exponentials before each joint, then every column at once.
    before = exp_products(poe_tables(screws) if tables is None else tables, qb)[:, :n]
    R, p = before[..., :3, :3], before[..., :3, 3]
    w = np.einsum("bnij,nj->bni", R, screws[:, :3])
    v = np.einsum("bnij,nj->bni", R, screws[:, 3:]) + cross(p, w)
    J = np.concatenate([w, v], axis=-1).transpose(0, 2, 1)  # (N, 6, n)
    return J[0] if single else J


def inverse_transform(T: ArrayLike) -> NDArray[np.float64]:
    """Inverse of rigid transform(s) ``T_b_in_a -> T_a_in_b``, shape (..., 4, 4) (no SE(3) check)."""
    T = np.asarray(T, dtype=float)
    Rt = np.swapaxes(T[..., :3, :3], -1, -2)
    out = np.zeros(T.shape)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -(Rt @ T[..., :3, 3, None])[..., 0]
    out[..., 3, 3] = 1.0
    return out


def _se3_defects(F: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
    """Per-row defects of flattened 4x4 matrices ``F`` (n, 16): max |R^T R - I|, det R, bottom-row error."""
    r = [[F[:, 4 * i + j] for j in range(3)] for i in range(3)]
    ortho = np.zeros(F.shape[0])
    for i in range(3):
        for j in range(i, 3):
            g = r[0][i] * r[0][j] + r[1][i] * r[1][j] + r[2][i] * r[2][j]
            if i == j:
                g = g - 1.0
            np.maximum(ortho, np.abs(g), out=ortho)
    det = (
        r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
        - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
        + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0])
    )
    bottom = np.maximum(np.abs(F[:, 12:15]).max(axis=1), np.abs(F[:, 15] - 1.0))
    return ortho, det, bottom


#: Rows per chunk of the SE(3) check (cache-sized; the check is memory-bound).
_CHECK_CHUNK = 4096


def check_transform(T: ArrayLike, name: str = "T", tolerance: float = SE3_TOLERANCE) -> NDArray[np.float64]:
    """Validate rigid transform(s) and return them as a float array.

    Args:
        T: candidate transform(s), shape (4, 4) or (N, 4, 4).
        name: how the message refers to the argument.
        tolerance: allowed deviation of ``R^T R`` from ``I``, of ``det R`` from 1 and of the bottom row.

    Returns:
        ``T`` as a float array, same shape.

    Raises:
        InvalidTransformError: (a ValueError) naming the reason: shape, non-finite entries, ``R^T R != I``,
            ``det R != 1``, or a bottom row other than ``[0, 0, 0, 1]``; for a batch, the first bad index.
    """
    try:
        arr = np.asarray(T, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidTransformError(f"{name} is not a numeric array: {exc}") from exc
    if arr.ndim not in (2, 3) or arr.shape[-2:] != (4, 4):
        raise InvalidTransformError(f"{name} must have shape (4, 4) or (N, 4, 4), got {arr.shape}")
    flat = arr.reshape(-1, 16)

    def _where(i: int) -> str:
        return f"{name}[{i}]" if arr.ndim == 3 else name

    if not np.isfinite(flat).all():
        i = int(np.flatnonzero(~np.isfinite(flat).all(axis=1))[0])
        raise InvalidTransformError(f"{_where(i)} has non-finite entries (nan or inf)")
    for start in range(0, flat.shape[0], _CHECK_CHUNK):
        ortho, det, bottom = _se3_defects(flat[start : start + _CHECK_CHUNK])
        bad_bottom = bottom > tolerance
        bad_ortho = ortho > tolerance
        bad_det = np.abs(det - 1.0) > tolerance
        if not (bad_bottom.any() or bad_ortho.any() or bad_det.any()):
            continue
        if bad_bottom.any():
            i = int(np.flatnonzero(bad_bottom)[0])
            row = flat[start + i, 12:].tolist()
            raise InvalidTransformError(f"{_where(start + i)} has bottom row {row}, expected [0, 0, 0, 1]")
        if bad_ortho.any():
            i = int(np.flatnonzero(bad_ortho)[0])
            raise InvalidTransformError(
                f"{_where(start + i)} rotation is not orthonormal: "
                f"max |R^T R - I| = {ortho[i]:.3e} > {tolerance:g}"
            )
        i = int(np.flatnonzero(bad_det)[0])
        raise InvalidTransformError(
            f"{_where(start + i)} rotation has det R = {det[i]:.6g}, "
            "expected 1 (a reflection is not a rigid motion)"
        )
    return arr
