"""Frame-2 pose from the six layer-1 variables (Eq. 2) and back.

``x = (dx, dy, dz, alpha, beta, gamma)`` [m, rad]; ``T_2_in_1 = [[Rz(alpha) Ry(beta) Rx(gamma), (dx, dy, dz)],
[0, 1]]`` (Eq. 2), the pose ``gst_E1`` of frame 2 in frame 1.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from taccs.kinematics.screws import check_transform, skew

#: Below this ``|cos(beta)|`` the Z-Y-X angles are at gimbal lock and ``gamma`` is set to 0.
GIMBAL_TOLERANCE = 1e-12


def frame2_pose(x: ArrayLike) -> NDArray[np.float64]:
    """Pose of frame 2 in frame 1 from the layer-1 variables, Eq. 2.

    Args:
        x: ``(dx, dy, dz, alpha, beta, gamma)`` [m, m, m, rad, rad, rad], shape (6,) or (N, 6).

    Returns:
        ``T_2_in_1``, shape (4, 4) or (N, 4, 4).
    """
    x = np.asarray(x, dtype=float)
    if x.shape[-1] != 6 or x.ndim not in (1, 2):
        raise ValueError(f"x must have shape (6,) or (N, 6) (dx, dy, dz, alpha, beta, gamma), got {x.shape}")
    ca, sa = np.cos(x[..., 3]), np.sin(x[..., 3])
    cb, sb = np.cos(x[..., 4]), np.sin(x[..., 4])
    cg, sg = np.cos(x[..., 5]), np.sin(x[..., 5])
    T = np.zeros(x.shape[:-1] + (4, 4))
    T[..., 0, 0] = ca * cb
    T[..., 0, 1] = ca * sb * sg - sa * cg
    T[..., 0, 2] = ca * sb * cg + sa * sg
    T[..., 1, 0] = sa * cb
    T[..., 1, 1] = sa * sb * sg + ca * cg
    T[..., 1, 2] = sa * sb * cg - ca * sg
    T[..., 2, 0] = -sb
    T[..., 2, 1] = cb * sg
    T[..., 2, 2] = cb * cg
    T[..., :3, 3] = x[..., :3]
    T[..., 3, 3] = 1.0
    return T


def frame2_params(T_2_in_1: ArrayLike) -> NDArray[np.float64]:
    """Inverse of Eq. 2: layer-1 variables of a frame-2 pose.

    Args:
        T_2_in_1: pose(s), shape (4, 4) or (N, 4, 4).

    Returns:
        ``(dx, dy, dz, alpha, beta, gamma)``, shape (6,) or (N, 6), with ``beta`` in [-pi/2, pi/2] and
        ``alpha``, ``gamma`` in [-pi, pi]; at gimbal lock (``cos(beta) = 0``) ``gamma = 0``.

    Raises:
        InvalidTransformError: (a ValueError) not a rigid transform.
    """
    T = check_transform(T_2_in_1, "T_2_in_1")
    R = T[..., :3, :3]
    cb = np.hypot(R[..., 0, 0], R[..., 1, 0])
    beta = np.arctan2(-R[..., 2, 0], cb)
    lock = cb < GIMBAL_TOLERANCE
    alpha = np.where(lock, np.arctan2(-R[..., 0, 1], R[..., 1, 1]), np.arctan2(R[..., 1, 0], R[..., 0, 0]))
    gamma = np.where(lock, 0.0, np.arctan2(R[..., 2, 1], R[..., 2, 2]))
    return np.concatenate([T[..., :3, 3], np.stack([alpha, beta, gamma], axis=-1)], axis=-1)


def full_angle_range(bounds: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Whether each of the (alpha, beta, gamma) bounds (3, 2) spans its whole range (so it binds nothing)."""
    return (bounds[:, 1] - bounds[:, 0]) >= np.array([2 * np.pi, np.pi, 2 * np.pi]) - 1e-9


def zyx_angles_with_gradients(R: NDArray[np.float64], w: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
    """Eq. 2's (alpha, beta, gamma) of R = Rz(alpha) Ry(beta) Rx(gamma), and their gradients (3, k) with
    respect to joints whose space axes are w (k, 3) (dR/dq_j = [w_j] R)."""
    dR = skew(w) @ R  # (k, 3, 3): [w_j] R, column i is w_j x R[:, i]
    x, y = R[0, 0], R[1, 0]
    c2 = x * x + y * y
    c = np.sqrt(c2)
    alpha = np.arctan2(y, x)
    beta = np.arctan2(-R[2, 0], c)
    gamma = np.arctan2(R[2, 1], R[2, 2])
    dx, dy = dR[:, 0, 0], dR[:, 1, 0]
    # At beta = +-pi/2 (gimbal lock) alpha and gamma are not differentiable: 0/0 there. A NaN row would
    # reach SLSQP (scene C's bi-layer came there), so the undefined gradients are 0 (the row locally flat).
    with np.errstate(divide="ignore", invalid="ignore"):
        d_alpha = (x * dy - y * dx) / c2
        dc = (x * dx + y * dy) / c
        d_beta = (c * -dR[:, 2, 0] + R[2, 0] * dc) / (c2 + R[2, 0] ** 2)
        d_gamma = (R[2, 2] * dR[:, 2, 1] - R[2, 1] * dR[:, 2, 2]) / (R[2, 1] ** 2 + R[2, 2] ** 2)
    gradients = np.stack([d_alpha, d_beta, d_gamma])
    return np.array([alpha, beta, gamma]), np.where(np.isfinite(gradients), gradients, 0.0)
