"""Analytic screw-based inverse kinematics of one TACCS arm (Section 2), vectorised over poses.

The arm family: J1 intersects J2 at the shoulder point ``r`` and is perpendicular to it; J2 || J3; J4, J5, J6
meet at the wrist centre ``p_w`` (a spherical wrist) with J4 _|_ J5. The arms of docs/decisions.md
(Kinematic reading) are z-y-y-z-y-z.
The solution is derived from the geometry of the screw axes, not from the printed Eq. 5 (which carries
typos, see docs/decisions.md, Kinematic reading):

1. ``g = T M^-1 = exp(xi_1 q_1) ... exp(xi_6 q_6)``; J4-J6 leave ``p_w`` fixed, so the target wrist centre is
   ``g p_w``. J1 and J2 pass through ``r``, so only J3 changes ``|p_w - r|``: ``q_3`` by sub-problem 3
   (2 branches, elbow up / down).
2. ``exp(xi_1 q_1) exp(xi_2 q_2) (exp(xi_3 q_3) p_w - r) = g p_w - r``: ``q_1, q_2`` by sub-problem 2
   (2 branches, shoulder front / back).
3. The J6 axis direction ``w_6``: ``R_4 R_5 w_6 = (R_1 R_2 R_3)^T R_g w_6``: ``q_4, q_5`` by sub-problem 2
   (2 branches, wrist flip).
4. ``R_6 = (R_1 ... R_5)^T R_g``: ``q_6`` by sub-problem 1 on a vector normal to ``w_6``.

That gives up to 8 solutions, wrapped to (-pi, pi] and filtered by the joint limits. Singular cases return
valid solutions: at the wrist singularity (``w_6`` rotated onto the J4 axis, e.g. ``q_5 = 0``) the split of
the rotation between J4 and J6 is arbitrary and ``q_4 = 0`` is chosen; at the shoulder singularity (wrist
centre on the J1 axis) ``q_1`` is arbitrary and ``q_1 = 0`` is chosen. Branches that coincide (the two
signs of a sub-problem at a singularity, or a double root of sub-problem 3 at full stretch) are reported once.

Three implementations share one sequence of floating-point operations: the numpy reference
:func:`ik_batch_reference` (over a batch), the scalar Python reference :func:`ik_reference` (one pose,
:mod:`taccs.kinematics._scalar_ik`, ~20 us instead of ~0.5 ms for numpy with N = 1), and the numba kernels of
:mod:`taccs.kinematics._compiled_ik`, which :func:`ik_batch` and :func:`ik` run once they are compiled
(:mod:`taccs._jit`: in the background on a machine's first use, the references serving meanwhile). Their
solutions agree to the ulp (``atan2`` of numpy and of ``math`` may round differently in the last bit),
singular cases included.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from taccs.errors import RobotDescriptionError
from taccs.kinematics import _ik_kernels, _scalar_ik
from taccs.kinematics.screws import check_transform
from taccs.kinematics.subproblems import (
    DEGENERATE_TOLERANCE,
    DOMAIN_TOLERANCE,
    subproblem1,
)

#: Number of branch slots of the batched IK (2 elbow x 2 shoulder x 2 wrist).
N_BRANCHES = 8

#: Two solutions whose joint angles all agree to this (mod 2 pi) [rad] are the same solution.
DEDUPE_TOLERANCE = 1e-9

#: The two elbow roots ``theta0 +/- phi`` closer than this [rad] are one (double) root: at full stretch the
#: square root turns round-off of order 1e-16 in ``1 -/+ cos(phi)`` into ~1e-8 rad.
ELBOW_DEDUPE_TOLERANCE = 2e-7

#: Solutions this far [rad] beyond a joint limit (round-off) still count as within it.
LIMIT_TOLERANCE = 1e-12

#: Poses per chunk of the batched IK (keeps the (chunk, 8) temporaries in cache).
CHUNK_SIZE = 2048

#: Angular tolerance of the arm-family checks (parallel / perpendicular axes) [rad].
FAMILY_ANGLE_TOLERANCE = 1e-9

#: Length tolerance of the arm-family checks (axes meeting in a point) [m].
FAMILY_LENGTH_TOLERANCE = 1e-9


def wrap_angle(theta: ArrayLike) -> NDArray[np.float64]:
    """Wrap angle(s) [rad] to (-pi, pi]; any shape."""
    theta = np.asarray(theta, dtype=float)
    # ceil instead of np.mod: several times faster, and maps -pi (and pi) to pi. The subtraction can round
    # to one ulp above pi; the second step folds that back into the interval.
    w = theta - (2.0 * np.pi) * np.ceil((theta - np.pi) / (2.0 * np.pi))
    return np.where(w > np.pi, w - 2.0 * np.pi, w)


def _fold(theta: NDArray[np.float64]) -> NDArray[np.float64]:
    """Map an ``atan2`` result in [-pi, pi] to (-pi, pi] (only -pi itself moves)."""
    return np.where(theta <= -np.pi, theta + 2.0 * np.pi, theta)


def angle_distance(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """Absolute difference of angles modulo 2 pi, in [0, pi] [rad]; broadcasts."""
    d = np.abs(wrap_angle(np.asarray(a, dtype=float) - np.asarray(b, dtype=float)))
    return d


def nearest_turn(
    q: ArrayLike, reference: ArrayLike, lower: ArrayLike, upper: ArrayLike
) -> NDArray[np.float64]:
    """Angles q (..., n) moved by whole turns to the equivalent nearest ``reference`` (n,) within the joint
    limits [lower, upper] (n,) [rad]; an angle whose nearest equivalent is outside the limits stays.

    The IK returns angles in (-pi, pi]: with limits of +-pi, a joint at -pi comes back as +pi, the same
    configuration but a motion from the start that turns the other way round.
    """
    q = np.asarray(q, dtype=float)
    moved = q + 2.0 * np.pi * np.round((np.asarray(reference, dtype=float) - q) / (2.0 * np.pi))
    lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    inside = (moved >= lo - LIMIT_TOLERANCE) & (moved <= hi + LIMIT_TOLERANCE)
    return np.where(inside, np.clip(moved, lo, hi), q)


def _closest_points(
    p1: NDArray[np.float64], w1: NDArray[np.float64], p2: NDArray[np.float64], w2: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Closest points of two non-parallel lines ``p1 + s w1`` and ``p2 + t w2``."""
    d = p2 - p1
    c = w1 @ w2
    den = 1.0 - c * c
    s = (d @ w1 - c * (d @ w2)) / den
    t = (c * (d @ w1) - d @ w2) / den
    return p1 + s * w1, p2 + t * w2


@dataclass(frozen=True)
class ArmGeometry:
    """Constants of the analytic IK of one arm, read from its screw axes at home.

    Attributes:
        axes: unit joint axes ``w_i`` at home, shape (6, 3).
        points: a point on each axis (closest to the origin) [m], shape (6, 3).
        shoulder: intersection ``r`` of J1 and J2 [m], shape (3,).
        wrist: wrist centre ``p_w`` (J4, J5, J6 meet there) [m], shape (3,).
        home: end-frame pose ``M`` at ``q = 0``, shape (4, 4).
        j3_sign: +1 if ``w_3 = w_2``, -1 if ``w_3 = -w_2``.
        basis_a: rows ``(w1, w2, w1 x w2)``, the shoulder basis, shape (3, 3).
        basis_b: rows ``(w4, w5, w4 x w5)``, the wrist basis, shape (3, 3).
        e6: a unit vector normal to ``w6``, shape (3,).
        constants: pose-independent numbers of the batched IK.
        scalar_constants: the same numbers as a flat tuple of floats for the single-pose IK
            (:func:`taccs.kinematics._scalar_ik.solve`).
    """

    axes: NDArray[np.float64]
    points: NDArray[np.float64]
    shoulder: NDArray[np.float64]
    wrist: NDArray[np.float64]
    home: NDArray[np.float64]
    j3_sign: float
    basis_a: NDArray[np.float64] = field(repr=False)
    basis_b: NDArray[np.float64] = field(repr=False)
    e6: NDArray[np.float64] = field(repr=False)
    constants: _IKConstants = field(repr=False, default=None)  # type: ignore[assignment]
    scalar_constants: tuple[float, ...] = field(repr=False, default=None, compare=False)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        if self.constants is None:
            object.__setattr__(self, "constants", _ik_constants(self))
        if self.scalar_constants is None:
            object.__setattr__(
                self,
                "scalar_constants",
                _scalar_ik.scalar_constants(self, DEDUPE_TOLERANCE, ELBOW_DEDUPE_TOLERANCE),
            )


@dataclass(frozen=True)
class _IKConstants:
    """Pose-independent numbers of :func:`_ik_chunk` (computed once per arm)."""

    la: float  # |p_w - q_3| normal to J3 [m]
    lb: float  # |r - q_3| normal to J3 [m]
    axial: float  # (p_w - r) . w3 [m]
    theta0: float  # sub-problem 3 base angle [rad]
    c0: float  # cos(s3 theta0)
    s0: float  # sin(s3 theta0)
    d_a: tuple[float, float, float]  # p_w - q_3 in basis A
    k_a: tuple[float, float, float]  # q_3 - r in basis A
    a_to_b: NDArray[np.float64]  # basis-A coordinates -> basis-B coordinates, (3, 3)
    w6_b: tuple[float, float, float]  # w6 in basis B
    e6_b: NDArray[np.float64]  # e6 in basis B
    f6_b: NDArray[np.float64]  # w6 x e6 in basis B
    wrist_in_ee: NDArray[np.float64]  # M_R (p_w - M_p) ... stored as p_w - M_p [m]
    home_rt: NDArray[np.float64]  # M_R^T
    # R_g x = R_t (M_R^T x): the three vectors mapped through R_g, premultiplied by M_R^T
    hw: tuple[float, float, float]  # M_R^T (p_w - M_p) [m]
    h6: tuple[float, float, float]  # M_R^T w6
    he: tuple[float, float, float]  # M_R^T e6


def _ik_constants(geom: ArmGeometry) -> _IKConstants:
    w = geom.axes
    r = geom.shoulder
    w3 = w[2]
    d = geom.wrist - geom.points[2]
    k = geom.points[2] - r
    dp = d - (d @ w3) * w3
    kp = -k - (-k @ w3) * w3
    theta0 = float(subproblem1(w3, dp, kp))
    A, B = geom.basis_a, geom.basis_b
    e6 = geom.e6
    home_rt = np.ascontiguousarray(geom.home[:3, :3].T)
    wrist_in_ee = geom.wrist - geom.home[:3, 3]
    return _IKConstants(
        la=float(np.linalg.norm(dp)),
        lb=float(np.linalg.norm(kp)),
        axial=float((d + k) @ w3),
        theta0=theta0,
        c0=float(np.cos(geom.j3_sign * theta0)),
        s0=float(np.sin(geom.j3_sign * theta0)),
        d_a=tuple(float(x) for x in A @ d),
        k_a=tuple(float(x) for x in A @ k),
        a_to_b=B @ A.T,
        w6_b=tuple(float(x) for x in B @ w[5]),
        e6_b=B @ e6,
        f6_b=B @ np.cross(w[5], e6),
        wrist_in_ee=wrist_in_ee,
        home_rt=home_rt,
        hw=tuple(float(x) for x in home_rt @ wrist_in_ee),
        h6=tuple(float(x) for x in home_rt @ w[5]),
        he=tuple(float(x) for x in home_rt @ e6),
    )


def arm_geometry(screws: ArrayLike, home: ArrayLike, name: str = "arm") -> ArmGeometry:
    """Check that the screw axes are of the supported family and extract the IK constants.

    Args:
        screws: space-frame screw axes ``[w; v]`` at home, shape (6, 6).
        home: end-frame pose at ``q = 0``, shape (4, 4).
        name: arm name used in error messages.

    Raises:
        RobotDescriptionError: a joint is not revolute, J1 is not perpendicular to and intersecting J2,
            J2 is not parallel to J3, J4, J5, J6 do not meet in one point, or J4 is not perpendicular to J5;
            the message names the joints.
    """
    S = np.asarray(screws, dtype=float)
    if S.shape != (6, 6):
        raise RobotDescriptionError(f"{name}: expected 6 screw axes of shape (6, 6), got {S.shape}")
    w = S[:, :3]
    v = S[:, 3:]
    norms = np.linalg.norm(w, axis=1)
    for i in range(6):
        if abs(norms[i] - 1.0) > FAMILY_ANGLE_TOLERANCE or abs(w[i] @ v[i]) > FAMILY_LENGTH_TOLERANCE:
            raise RobotDescriptionError(
                f"{name}: joint {i + 1} is not a revolute joint (screw {S[i].tolist()})"
            )
    points = np.cross(w, v)  # the point of each axis closest to the origin

    def _fail(msg: str) -> None:
        raise RobotDescriptionError(
            f"{name}: not of the supported arm family (J1 _|_ J2, J1 meets J2, "
            f"J2 || J3, J4-J5-J6 meet in a point, J4 _|_ J5): {msg}"
        )

    if abs(w[0] @ w[1]) > FAMILY_ANGLE_TOLERANCE:
        _fail(f"J1 and J2 are not perpendicular (w1 . w2 = {w[0] @ w[1]:.3g})")
    if np.linalg.norm(np.cross(w[1], w[2])) > FAMILY_ANGLE_TOLERANCE:
        _fail("J2 and J3 are not parallel")
    a, b = _closest_points(points[0], w[0], points[1], w[1])
    if np.linalg.norm(a - b) > FAMILY_LENGTH_TOLERANCE:
        _fail(f"J1 and J2 do not intersect (distance {np.linalg.norm(a - b):.3g} m)")
    shoulder = 0.5 * (a + b)
    for i, j in ((3, 4), (4, 5)):
        if np.linalg.norm(np.cross(w[i], w[j])) < 1e-6:
            _fail(f"J{i + 1} and J{j + 1} are parallel")
    if abs(w[3] @ w[4]) > FAMILY_ANGLE_TOLERANCE:
        _fail(f"J4 and J5 are not perpendicular (w4 . w5 = {w[3] @ w[4]:.3g})")
    a45, b45 = _closest_points(points[3], w[3], points[4], w[4])
    a56, b56 = _closest_points(points[4], w[4], points[5], w[5])
    spread = max(np.linalg.norm(a45 - b45), np.linalg.norm(a56 - b56), np.linalg.norm(a45 - a56))
    if spread > FAMILY_LENGTH_TOLERANCE:
        _fail(f"J4, J5, J6 do not meet in one point (spread {spread:.3g} m)")
    wrist = (a45 + b45 + a56 + b56) / 4.0
    # Sub-problem 3 for J3 needs both the wrist centre and the shoulder off the J3 axis.
    for label, p in (("wrist centre", wrist), ("shoulder point", shoulder)):
        off = (p - points[2]) - ((p - points[2]) @ w[2]) * w[2]
        if np.linalg.norm(off) < 1e-6:
            _fail(f"the {label} lies on the J3 axis")
    return ArmGeometry(
        axes=w.copy(),
        points=points,
        shoulder=shoulder,
        wrist=wrist,
        home=np.asarray(home, dtype=float).copy(),
        j3_sign=float(np.sign(w[1] @ w[2])),
        basis_a=_basis(w[0], w[1]),
        basis_b=_basis(w[3], w[4]),
        e6=_normal_to(w[5]),
    )


def _normal_to(w: NDArray[np.float64]) -> NDArray[np.float64]:
    """A unit vector normal to ``w``."""
    trial = np.eye(3)[int(np.argmin(np.abs(w)))]
    e = trial - (trial @ w) * w
    return e / np.linalg.norm(e)


def _basis(wa: NDArray[np.float64], wb: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rows ``(wa, wb, wa x wb)``: the orthonormal basis of two perpendicular axes, shape (3, 3)."""
    return np.stack([wa, wb, np.cross(wa, wb)])


def _trig(y: NDArray[np.float64], x: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``cos`` and ``sin`` of ``atan2(y, x)`` without trigonometric calls (``(1, 0)`` for ``(0, 0)``)."""
    h = np.sqrt(x * x + y * y)
    zero = h == 0.0
    if zero.any():
        h = np.where(zero, 1.0, h)
        x = np.where(zero, 1.0, x)
    inv = 1.0 / h
    return x * inv, y * inv


def ik_batch(
    geom: ArmGeometry,
    T_ee_in_base: ArrayLike,
    lower: ArrayLike,
    upper: ArrayLike,
    check: bool = True,
    chunk: int = CHUNK_SIZE,
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """All analytic IK solutions of one arm for a batch of poses, in fixed branch slots (Section 2).

    The sub-problems are evaluated in the orthonormal bases ``A = (w1, w2, w1 x w2)`` (shoulder) and
    ``B = (w4, w5, w4 x w5)`` (wrist), where every rotation and every sub-problem is a few scalar operations
    per pose and branch (see :func:`taccs.kinematics.subproblems.subproblem2_orthonormal`). Large batches are
    processed in chunks of ``chunk`` poses so that the temporaries stay in cache.

    Args:
        geom: arm constants from :func:`arm_geometry`.
        T_ee_in_base: end-frame poses in the arm's base frame, shape (N, 4, 4) (or (4, 4), treated as N = 1).
        lower, upper: joint limits [rad], shape (6,).
        check: validate the poses (:func:`taccs.kinematics.screws.check_transform`).
        chunk: poses per chunk.

    Returns:
        ``q``: joint angles in (-pi, pi] [rad], shape (N, 8, 6); slot ``4 i_elbow + 2 i_shoulder + i_wrist``;
        invalid slots hold NaN. ``valid``: shape (N, 8), a solution exists in the slot, lies within the
        limits and does not duplicate an earlier slot.

    Raises:
        InvalidTransformError: (a ValueError) a pose is not a rigid transform.

    Runs as one compiled call (:func:`taccs.kinematics._compiled_ik.arm_batch`, ~0.3 us per pose) once numba
    has it (see :mod:`taccs._jit`), else as numpy (:func:`ik_batch_reference`, in chunks of ``chunk``
    poses); the two agree to ~1e-15 rad.
    """
    kernel = _ik_kernels.ARM_BATCH.get()
    if kernel is not None:
        out = _ik_batch_compiled(kernel, T_ee_in_base, kernel_params(geom, lower, upper), check)
        if out is not None:
            return out
    return ik_batch_reference(geom, T_ee_in_base, lower, upper, check, chunk)


def ik_batch_reference(
    geom: ArmGeometry,
    T_ee_in_base: ArrayLike,
    lower: ArrayLike,
    upper: ArrayLike,
    check: bool = True,
    chunk: int = CHUNK_SIZE,
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """:func:`ik_batch` in numpy (the reference of the compiled kernel, and its fallback); same arguments."""
    T = check_transform(T_ee_in_base, "T_ee_in_base") if check else np.asarray(T_ee_in_base, dtype=float)
    if T.ndim == 2:
        T = T[None]
    n = T.shape[0]
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    if n <= chunk:
        return _ik_chunk(geom, T, lower, upper)
    q = np.empty((n, N_BRANCHES, 6))
    valid = np.empty((n, N_BRANCHES), dtype=bool)
    for start in range(0, n, chunk):
        stop = min(start + chunk, n)
        q[start:stop], valid[start:stop] = _ik_chunk(geom, T[start:stop], lower, upper)
    return q, valid


def _ik_chunk(
    geom: ArmGeometry, T: NDArray[np.float64], lower: NDArray[np.float64], upper: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """:func:`ik_batch` on one chunk of validated poses, shape (n, 4, 4)."""
    n = T.shape[0]
    K = geom.constants
    A = geom.basis_a
    s3 = geom.j3_sign
    # g = T M^-1: R_g = R_t M_R^T; target wrist centre g p_w = R_g (p_w - M_p) + p_t. The products are
    # written out, in the order of the scalar single-pose code (_scalar_ik.solve), so that both paths see
    # the same intermediate values to the last bit (a BLAS product would round differently).
    R_t = [[T[:, i, j] for j in range(3)] for i in range(3)]
    sh = geom.shoulder
    v1, v2, vn = _in_basis(A, R_t, K.hw, [T[:, i, 3] - sh[i] for i in range(3)])

    # 1. Elbow, sub-problem 3 about J3: |exp(xi_3 q_3) p_w - r| = |g p_w - r| (J1, J2 pass through r).
    la, lb = K.la, K.lb
    d2 = v1 * v1 + v2 * v2 + vn * vn - K.axial * K.axial
    one_minus = (d2 - (la - lb) ** 2) * (0.5 / (la * lb))
    one_plus = ((la + lb) ** 2 - d2) * (0.5 / (la * lb))
    ok3 = (one_minus >= -DOMAIN_TOLERANCE) & (one_plus >= -DOMAIN_TOLERANCE)
    sin_phi = np.sqrt(np.maximum(one_minus, 0.0) * np.maximum(one_plus, 0.0))
    cos_phi = 0.5 * (one_plus - one_minus)
    phi = np.arctan2(sin_phi, cos_phi)
    cos_phi, sin_phi = _trig(sin_phi, cos_phi)
    q3_dup = 2.0 * np.minimum(phi, np.pi - phi) < ELBOW_DEDUPE_TOLERANCE
    q3 = wrap_angle(K.theta0 + np.stack([phi, -phi], axis=-1))  # (n, 2)
    # cos / sin of s3 * q3 = s3 * (theta0 +/- phi) by the addition formulas
    c0, s0 = K.c0, K.s0
    sp = s3 * sin_phi
    c3 = np.stack([c0 * cos_phi - s0 * sp, c0 * cos_phi + s0 * sp], axis=-1)
    s3_ = np.stack([s0 * cos_phi + c0 * sp, s0 * cos_phi - c0 * sp], axis=-1)

    # u = exp(xi_3 q_3) p_w - r in basis A: J3 = s3 * w2, a rotation about A's second vector.
    d1, d2c, dn = K.d_a
    k1, k2, kn = K.k_a
    u1 = d1 * c3 + dn * s3_ + k1
    un = dn * c3 - d1 * s3_ + kn
    u2 = float(d2c + k2)

    # 2. Shoulder, sub-problem 2 about J1, J2: shapes (n, 1, 2) for q1, (n, 2_elbow, 2_shoulder) for q2.
    y1, x1, y2, x2, ok12, dup12 = _subproblem2_args(u1, u2, un, v1[:, None], v2[:, None], vn[:, None])
    q1 = _fold(np.arctan2(y1, x1))
    q2 = _fold(np.arctan2(y2, x2))
    c1, s1 = _trig(y1, x1)
    c2, s2 = _trig(y2, x2)
    # R_2 R_3 = exp(w2^ (q2 + s3 q3)) since J2 || J3
    c3e, s3e = c3[..., None], s3_[..., None]
    c23 = c2 * c3e - s2 * s3e
    s23 = s2 * c3e + c2 * s3e

    # 3. Wrist: x -> R_123^T R_g x for x = w6 and e6 (normal to w6), in basis B.
    C = K.a_to_b

    def _to_wrist(hx: tuple[float, float, float]) -> tuple[NDArray[np.float64], ...]:
        a1, a2, an = (x[:, None, None] for x in _in_basis(A, R_t, hx))
        # R_1^T about A's first vector, then R_23^T about its second.
        b2 = a2 * c1 + an * s1
        bn = an * c1 - a2 * s1
        y_1 = a1 * c23 - bn * s23
        y_n = bn * c23 + a1 * s23
        return tuple(C[i, 0] * y_1 + C[i, 1] * b2 + C[i, 2] * y_n for i in range(3))

    h1, h2, hn = _to_wrist(K.h6)  # H w6, (n, 2, 2)
    z1, z2, zn = _to_wrist(K.he)  # H e6
    y4, x4, y5, x5, ok45, dup45 = _subproblem2_args(*K.w6_b, h1, h2, hn)  # (n, 2, 2, 2)
    q4 = _fold(np.arctan2(y4, x4))
    q5 = _fold(np.arctan2(y5, x5))
    c4, s4 = _trig(y4, x4)
    c5, s5 = _trig(y5, x5)

    # 4. q6 by sub-problem 1: exp(w6^ q6) e6 = R_5^T R_4^T (H e6), then atan2 against (e6, w6 x e6).
    z1e, z2e, zne = z1[..., None], z2[..., None], zn[..., None]
    t2 = z2e * c4 + zne * s4
    tn = zne * c4 - z2e * s4
    y_1 = z1e * c5 - tn * s5
    y_n = tn * c5 + z1e * s5
    e6b, f6b = K.e6_b, K.f6_b
    q6 = _fold(
        np.arctan2(
            f6b[0] * y_1 + f6b[1] * t2 + f6b[2] * y_n,
            e6b[0] * y_1 + e6b[1] * t2 + e6b[2] * y_n,
        )
    )

    q = np.empty((n, 2, 2, 2, 6))
    q[..., 0] = q1[..., None]
    q[..., 1] = q2[..., None]
    q[..., 2] = q3[:, :, None, None]
    q[..., 3] = q4
    q[..., 4] = q5
    q[..., 5] = q6
    valid = np.broadcast_to((ok3[:, None] & ok12)[..., None, None], (n, 2, 2, 2)) & ok45[..., None]
    if np.any(lower > -np.pi) or np.any(upper < np.pi):
        valid &= np.all((q >= lower - LIMIT_TOLERANCE) & (q <= upper + LIMIT_TOLERANCE), axis=-1)
    # Coinciding branches: keep the first of each equal pair.
    valid[:, 1] &= ~q3_dup[:, None, None]
    valid[:, :, 1] &= ~dup12[..., None]
    valid[..., 1] &= ~dup45
    q = q.reshape(n, N_BRANCHES, 6)
    valid = valid.reshape(n, N_BRANCHES)
    if not valid.all():
        q[~valid] = np.nan
    return q, valid


def _in_basis(
    A: NDArray[np.float64],
    R: list[list[NDArray[np.float64]]],
    h: tuple[float, float, float],
    offset: list[NDArray[np.float64]] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Coordinates in the basis ``A`` (rows) of ``R h (+ offset)``; ``R`` as 3 x 3 nested entries (n,)."""
    x = [R[i][0] * h[0] + R[i][1] * h[1] + R[i][2] * h[2] for i in range(3)]
    if offset is not None:
        x = [x[i] + offset[i] for i in range(3)]
    a = A.tolist()
    return tuple(a[k][0] * x[0] + a[k][1] * x[1] + a[k][2] * x[2] for k in range(3))  # type: ignore[return-value]


def _subproblem2_args(u1, u2, un, v1, v2, vn):  # noqa: ANN001, ANN202 - private, hot path
    """:func:`taccs.kinematics.subproblems.subproblem2_orthonormal`, returning the ``atan2`` arguments.

    Returns ``(y1, x1, y2, x2, ok, double)``: ``theta_i = atan2(y_i, x_i)`` with a trailing sign axis of 2,
    ``ok`` (a solution exists) and ``double`` (the two signs give the same solution).
    """
    v_perp2 = v2 * v2 + vn * vn
    scale = v1 * v1 + v_perp2
    g2 = v_perp2 - u2 * u2
    ok = g2 >= -DOMAIN_TOLERANCE * scale
    tiny = (DEGENERATE_TOLERANCE**2) * scale
    degenerate = v_perp2 <= tiny
    double = degenerate | (g2 <= tiny)
    g = np.sqrt(np.maximum(g2, 0.0))
    if degenerate.any():
        # c = v: g -> v_n for both signs, and theta1 = atan2(0, 1) = 0.
        g = np.where(degenerate, vn, g)
    g = np.stack([g, np.where(degenerate, g, -g)], axis=-1)
    a = v1[..., None]
    v2e = v2[..., None]
    vne = vn[..., None]
    u1e = np.asarray(u1)[..., None]
    une = np.asarray(un)[..., None]
    y1 = u2 * vne - g * v2e
    x1 = u2 * v2e + g * vne
    if degenerate.any():
        y1 = np.where(degenerate[..., None], 0.0, y1)
        x1 = np.where(degenerate[..., None], 1.0, x1)
    y2 = une * a - u1e * g
    x2 = u1e * a + une * g
    return y1, x1, y2, x2, ok, double


def kernel_params(geom: ArmGeometry, lower: ArrayLike, upper: ArrayLike) -> NDArray[np.float64]:
    """The numbers of one arm for the compiled IK (:mod:`taccs.kinematics._compiled_ik`), shape (71,).

    ``geom.scalar_constants`` (58), then the limits widened by :data:`LIMIT_TOLERANCE` [rad] (6 lower,
    6 upper), then 1.0 if the limits are tested, 0.0 for full-circle limits (+-pi, as :func:`ik_batch`).
    """
    bounds = _scalar_ik.limit_bounds(lower, upper, LIMIT_TOLERANCE)
    if bounds is None:
        return np.array([*geom.scalar_constants, *([0.0] * 12), 0.0])
    return np.array([*geom.scalar_constants, *bounds[0], *bounds[1], 1.0])


def _batch_poses(T: ArrayLike, name: str, check: bool) -> tuple[NDArray[np.float64], bool]:
    """Poses as a C-ordered float64 array (N, 4, 4) for a compiled kernel, and whether it must check them.

    A float64 array of the right shape goes straight to the kernel, which checks it in the arithmetic of
    ``check_transform``; anything else is converted (and, if ``check``, validated) by ``check_transform``.
    """
    if type(T) is np.ndarray and T.dtype == np.float64 and T.ndim in (2, 3) and T.shape[-2:] == (4, 4):
        arr, to_check = T, check
    elif check:
        arr, to_check = check_transform(T, name), False
    else:
        arr, to_check = np.asarray(T, dtype=float), False
    if arr.ndim == 2:
        arr = arr[None]
    arr = np.ascontiguousarray(arr)
    # numba types a read-only array apart from a writeable one: the kernels are compiled for the latter
    return (arr if arr.flags.writeable else arr.copy()), to_check


def _ik_batch_compiled(
    kernel, T_ee_in_base: ArrayLike, params: NDArray[np.float64], check: bool
) -> tuple[NDArray[np.float64], NDArray[np.bool_]] | None:  # noqa: ANN001
    """:func:`ik_batch` by the compiled kernel ``kernel`` (``_compiled_ik.arm_batch``); ``None`` for unchecked
    poses of a shape other than (N, 4, 4) (the reference decides what they give)."""
    T, to_check = _batch_poses(T_ee_in_base, "T_ee_in_base", check)
    if T.ndim != 3 or T.shape[1:] != (4, 4):
        return None
    n = T.shape[0]
    q = np.empty((n, N_BRANCHES, 6))
    valid = np.empty((n, N_BRANCHES), dtype=bool)
    if kernel(T, params, q, valid, to_check) >= 0:
        # A pose failed the kernel's check: check_transform raises its usual error (or, in the corner case
        # where only the kernel's finiteness test (an overflowing sum) failed, accepts, and the poses are
        # solved unchecked).
        check_transform(T_ee_in_base, "T_ee_in_base")
        kernel(T, params, q, valid, False)
    return q, valid


def dedupe_solutions(q: ArrayLike, tolerance: float = DEDUPE_TOLERANCE) -> NDArray[np.float64]:
    """Drop solutions equal (mod 2 pi, to ``tolerance`` [rad] per joint) to an earlier one; shape (k, n)."""
    q = np.asarray(q, dtype=float)
    if len(q) < 2:
        return q
    same = angle_distance(q[:, None, :], q[None, :, :]).max(axis=-1) < tolerance
    return q[~np.tril(same, -1).any(axis=1)]


def ik(geom: ArmGeometry, T_ee_in_base: ArrayLike, lower: ArrayLike, upper: ArrayLike) -> NDArray[np.float64]:
    """All analytic IK solutions of one arm for one pose (Section 2).

    One compiled call (:func:`taccs.kinematics._compiled_ik.arm_pose`, ~1 us) once numba has it (see
    :mod:`taccs._jit`), else the scalar Python reference :func:`ik_reference` (~20 us); both give the same
    solutions in the same order as ``dedupe_solutions(q[valid])`` of :func:`ik_batch` (equal to round-off,
    ~1e-15 rad).

    Args:
        geom: arm constants from :func:`arm_geometry`.
        T_ee_in_base: end-frame pose in the arm's base frame, shape (4, 4).
        lower, upper: joint limits [rad], shape (6,).

    Returns:
        distinct solutions in (-pi, pi] [rad], shape (k, 6), ``0 <= k <= 8``; ``(0, 6)`` if unreachable.

    Raises:
        InvalidTransformError: (a ValueError) the pose is not a rigid transform or not of shape (4, 4).
    """
    kernel = _ik_kernels.ARM_POSE.get()
    if kernel is not None:
        return pose_solutions(kernel, T_ee_in_base, kernel_params(geom, lower, upper))
    return ik_reference(geom, T_ee_in_base, lower, upper)


def ik_reference(
    geom: ArmGeometry, T_ee_in_base: ArrayLike, lower: ArrayLike, upper: ArrayLike
) -> NDArray[np.float64]:
    """:func:`ik` on Python floats (:mod:`taccs.kinematics._scalar_ik`): the reference of the compiled kernel
    and its fallback; same arguments, result and errors."""
    m = _scalar_ik.pose_list(T_ee_in_base, "T_ee_in_base")
    bounds = _scalar_ik.limit_bounds(lower, upper, LIMIT_TOLERANCE)
    return solutions_array(_scalar_ik.solve(geom.scalar_constants, m, bounds), 6)


def pose_array(T: ArrayLike, name: str) -> NDArray[np.float64]:
    """One pose as a C-ordered float64 (4, 4) array for a compiled kernel (which checks it).

    Goes through :func:`taccs.kinematics._scalar_ik.pose_list`: the checks and messages of
    ``check_transform``, and the shape (4, 4) of a single pose.
    """
    return np.array(_scalar_ik.pose_list(T, name)).reshape(4, 4)


def pose_solutions(kernel, T_ee_in_base: ArrayLike, params: NDArray[np.float64]) -> NDArray[np.float64]:  # noqa: ANN001
    """:func:`ik` by the compiled ``kernel`` (``_compiled_ik.arm_pose``), for the arm numbers ``params``.

    A C-ordered float64 2-d array goes straight to the kernel, which checks its shape and that it is a rigid
    transform; anything else (numba's dispatch refuses it with a ``TypeError``) is converted first.
    """
    out = np.empty((N_BRANCHES, 6))
    try:
        k = kernel(T_ee_in_base, params, out)
    except TypeError:
        k = kernel(pose_array(T_ee_in_base, "T_ee_in_base"), params, out)
    if k < 0:
        # The kernel's check failed: pose_list raises the usual error (or accepts, in the corner case of
        # an overflowing sum, and the scalar code solves).
        m = _scalar_ik.pose_list(T_ee_in_base, "T_ee_in_base")
        return solutions_array(_scalar_ik.solve(tuple(params[:58].tolist()), m, _params_bounds(params)), 6)
    return out if k == N_BRANCHES else out[:k]


def _params_bounds(params: NDArray[np.float64]) -> tuple | None:
    """The scalar code's limit bounds from :func:`kernel_params`."""
    return (params[58:64].tolist(), params[64:70].tolist()) if params[70] else None


def solutions_array(sols: list[list[float]], n_joints: int) -> NDArray[np.float64]:
    """Solutions as a float array of shape (k, n_joints), ``(0, n_joints)`` for none."""
    if not sols:
        return np.empty((0, n_joints))
    return np.array(sols, dtype=np.float64)


__all__ = [
    "DEDUPE_TOLERANCE",
    "N_BRANCHES",
    "ArmGeometry",
    "angle_distance",
    "arm_geometry",
    "dedupe_solutions",
    "ik",
    "ik_batch",
    "ik_batch_reference",
    "ik_reference",
    "kernel_params",
    "nearest_turn",
    "solutions_array",
    "wrap_angle",
]
