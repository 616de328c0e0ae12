"""Single-pose analytic IK on plain Python floats (``math``), the scalar twin of ``ik._ik_chunk``.

For one pose numpy costs far more in per-call overhead (~0.5 ms for the batched code with N = 1) than in
arithmetic, so the single-pose path repeats the batched algorithm (Section 2: sub-problem 3 for J3,
sub-problem 2 for J1, J2 and for J4, J5, sub-problem 1 for J6) on Python floats. It follows
:func:`taccs.kinematics.ik._ik_chunk` step by step: the same formulas in the same order, the same tolerances,
the same singular-case conventions (wrist ``q_5 = 0`` -> ``q_4 = 0``, shoulder -> ``q_1 = 0``), the same
branch slots ``4 i_elbow + 2 i_shoulder + i_wrist``, the same limit test and the same de-duplication, so both
paths return the same solution sets. Every intermediate value is bit-identical (the batched code writes its
products out rather than calling BLAS); only the final angles may differ by an ulp, where numpy's ``arctan2``
and ``math.atan2`` round differently. Branches are pruned as soon as they fail (no solution, coinciding
sign, joint outside its limits), which the batched code cannot do, and which changes no result.

Cost: ~4,000 bytecodes per pose (~16 us of arithmetic in CPython 3.11, ~20 us per ``Arm.ik`` call with the
SE(3) check and the output array); the rest of the gap to a C++ solver (~4 us) is the interpreter.

The geometry constants of an arm are read once into a flat tuple (:func:`scalar_constants`); a pose is a flat
list of its 16 entries, row-major.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from taccs.errors import InvalidTransformError
from taccs.kinematics.screws import SE3_TOLERANCE, check_transform
from taccs.kinematics.subproblems import DEGENERATE_TOLERANCE, DOMAIN_TOLERANCE

if TYPE_CHECKING:
    from taccs.kinematics.ik import ArmGeometry

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_DEG2 = DEGENERATE_TOLERANCE**2
_NEG_DOM = -DOMAIN_TOLERANCE


def scalar_constants(
    geom: ArmGeometry, dedupe_tolerance: float, elbow_dedupe_tolerance: float
) -> tuple[float, ...]:
    """Pose-independent numbers of :func:`solve` as a flat tuple of floats (computed once per arm).

    ``R_g x = R_t (M_R^T x)``, so the three vectors the IK maps through ``R_g`` (the wrist centre offset,
    ``w6`` and ``e6``) are stored premultiplied by ``M_R^T``.
    """
    K = geom.constants
    A = geom.basis_a
    u2 = float(K.d_a[1] + K.k_a[1])
    w6_b = K.w6_b
    out = [
        *K.hw,
        *K.h6,
        *K.he,
        *geom.shoulder,
        *A.ravel(),
        K.axial * K.axial,
        (K.la - K.lb) ** 2,
        (K.la + K.lb) ** 2,
        0.5 / (K.la * K.lb),
        K.theta0,
        K.c0,
        K.s0,
        geom.j3_sign,
        *K.d_a,
        *K.k_a,
        u2,
        u2 * u2,
        *K.a_to_b.ravel(),
        *w6_b,
        w6_b[1] * w6_b[1],
        *K.e6_b,
        *K.f6_b,
        dedupe_tolerance,
        elbow_dedupe_tolerance,
    ]
    return tuple(float(x) for x in out)


def pose_list(T: object, name: str) -> list[float]:
    """The 16 entries (row-major) of a validated single pose; the checks and messages of ``check_transform``.

    A float64 (4, 4) array is checked here with scalar arithmetic (the same formulas as
    :func:`taccs.kinematics.screws.check_transform`); anything that fails, and any other input, goes through
    ``check_transform`` itself, which raises the usual :class:`InvalidTransformError`.

    Raises:
        InvalidTransformError: (a ValueError) not a rigid transform, or not of shape (4, 4).
    """
    if type(T) is np.ndarray and T.shape == (4, 4) and T.dtype == np.float64:
        m = T.ravel().tolist()
        if _is_rigid(m):
            return m
    arr = check_transform(T, name)
    if arr.shape != (4, 4):
        raise InvalidTransformError(
            f"{name} must have shape (4, 4) for a single pose, got {arr.shape}; use ik_batch"
        )
    return arr.ravel().tolist()


def _is_rigid(m: list[float], tol: float = SE3_TOLERANCE) -> bool:
    """Whether 16 finite row-major entries pass the checks of ``check_transform`` (same arithmetic)."""
    s = sum(m)
    if s - s != 0.0:  # nan or inf somewhere (or an overflowing sum: check_transform decides)
        return False
    r00, r01, r02, _, r10, r11, r12, _, r20, r21, r22, _, b0, b1, b2, b3 = m
    if abs(b0) > tol or abs(b1) > tol or abs(b2) > tol or abs(b3 - 1.0) > tol:
        return False
    # R^T R - I, entry by entry in check_transform's order
    if (
        abs(r00 * r00 + r10 * r10 + r20 * r20 - 1.0) > tol
        or abs(r01 * r01 + r11 * r11 + r21 * r21 - 1.0) > tol
        or abs(r02 * r02 + r12 * r12 + r22 * r22 - 1.0) > tol
        or abs(r00 * r01 + r10 * r11 + r20 * r21) > tol
        or abs(r00 * r02 + r10 * r12 + r20 * r22) > tol
        or abs(r01 * r02 + r11 * r12 + r21 * r22) > tol
    ):
        return False
    det = r00 * (r11 * r22 - r12 * r21) - r01 * (r10 * r22 - r12 * r20) + r02 * (r10 * r21 - r11 * r20)
    return abs(det - 1.0) <= tol


def relative_pose(a: list[float], b: list[float]) -> list[float]:
    """``a^-1 b`` of two rigid transforms given as 16 row-major entries (``T_3_in_2`` from Eq. 3)."""
    return relative_pose_entries(a, b) + [0.0, 0.0, 0.0, 1.0]


def relative_pose_entries(a: Sequence, b: Sequence) -> list:
    """The top 12 row-major entries of ``a^-1 b`` from the top 12 of ``a`` and ``b``.

    Written for Python floats and numpy arrays alike (entries of shape (N,) for a batch), so that the batched
    and the single-pose TACCS IK see the same arm-2 target to the last bit.
    """
    a00, a01, a02, ax, a10, a11, a12, ay, a20, a21, a22, az = a[:12]
    b00, b01, b02, bx, b10, b11, b12, by, b20, b21, b22, bz = b[:12]
    dx, dy, dz = bx - ax, by - ay, bz - az
    return [
        a00 * b00 + a10 * b10 + a20 * b20,
        a00 * b01 + a10 * b11 + a20 * b21,
        a00 * b02 + a10 * b12 + a20 * b22,
        a00 * dx + a10 * dy + a20 * dz,
        a01 * b00 + a11 * b10 + a21 * b20,
        a01 * b01 + a11 * b11 + a21 * b21,
        a01 * b02 + a11 * b12 + a21 * b22,
        a01 * dx + a11 * dy + a21 * dz,
        a02 * b00 + a12 * b10 + a22 * b20,
        a02 * b01 + a12 * b11 + a22 * b21,
        a02 * b02 + a12 * b12 + a22 * b22,
        a02 * dx + a12 * dy + a22 * dz,
    ]


def limit_bounds(lower: ArrayLike, upper: ArrayLike, limit_tolerance: float) -> tuple | None:
    """``(lower - tol, upper + tol)`` [rad] as float lists of 6, or ``None`` for full-circle limits (+-pi)."""
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    if not (np.any(lower > -np.pi) or np.any(upper < np.pi)):
        return None
    return (lower - limit_tolerance).tolist(), (upper + limit_tolerance).tolist()


def solve(K: tuple[float, ...], m: list[float], bounds: tuple | None) -> list[list[float]]:
    """All distinct IK solutions of one arm for one pose, as lists of 6 angles in (-pi, pi] [rad].

    Args:
        K: :func:`scalar_constants` of the arm.
        m: the pose's 16 entries, row-major (validated).
        bounds: :func:`limit_bounds` of the arm.

    Returns:
        up to 8 solutions in branch-slot order, duplicates (mod 2 pi) of an earlier one removed.
    """
    atan2 = math.atan2
    sqrt = math.sqrt
    ceil = math.ceil
    PI = _PI
    TWO_PI = _TWO_PI
    NEG_DOM = _NEG_DOM
    DEG2 = _DEG2
    (
        hw0, hw1, hw2, h60, h61, h62, he0, he1, he2, sh0, sh1, sh2,
        A00, A01, A02, A10, A11, A12, A20, A21, A22,
        axial2, lmm, lpp, hab, theta0, c0, s0, j3s,
        d1, d2c, dn, k1, _k2, kn, u2, u2sq,
        C00, C01, C02, C10, C11, C12, C20, C21, C22,
        wu1, wu2, wun, wu2sq, e60, e61, e62, f60, f61, f62,
        dedupe_tol, elbow_tol,
    ) = K  # fmt: skip
    r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz = m[:12]

    # g = T M^-1: R_g x = R_t (M_R^T x); everything in basis A.
    x0 = r00 * hw0 + r01 * hw1 + r02 * hw2 + (px - sh0)
    x1 = r10 * hw0 + r11 * hw1 + r12 * hw2 + (py - sh1)
    x2 = r20 * hw0 + r21 * hw1 + r22 * hw2 + (pz - sh2)
    v1 = A00 * x0 + A01 * x1 + A02 * x2
    v2 = A10 * x0 + A11 * x1 + A12 * x2
    vn = A20 * x0 + A21 * x1 + A22 * x2

    # 1. Elbow, sub-problem 3 about J3.
    dsq = v1 * v1 + v2 * v2 + vn * vn - axial2
    om = (dsq - lmm) * hab
    op = (lpp - dsq) * hab
    if om < NEG_DOM or op < NEG_DOM:
        return []
    sphi = sqrt((om if om > 0.0 else 0.0) * (op if op > 0.0 else 0.0))
    cphi = 0.5 * (op - om)
    phi = atan2(sphi, cphi)
    h = sqrt(cphi * cphi + sphi * sphi)
    if h == 0.0:
        cp, sp = 1.0, sphi
    else:
        inv = 1.0 / h
        cp, sp = cphi * inv, sphi * inv
    n_elbow = 1 if 2.0 * min(phi, PI - phi) < elbow_tol else 2
    sp = j3s * sp
    elbows = []
    for t, c3, s3 in (
        (theta0 + phi, c0 * cp - s0 * sp, s0 * cp + c0 * sp),
        (theta0 + -phi, c0 * cp + s0 * sp, s0 * cp - c0 * sp),
    )[:n_elbow]:
        q3 = t - TWO_PI * ceil((t - PI) / TWO_PI)
        if q3 > PI:
            q3 -= TWO_PI
        if bounds is not None and not (bounds[0][2] <= q3 <= bounds[1][2]):
            continue
        elbows.append((q3, c3, s3, d1 * c3 + dn * s3 + k1, dn * c3 - d1 * s3 + kn))
    if not elbows:
        return []

    # 2. Shoulder, sub-problem 2 about J1, J2 (q1 does not depend on the elbow branch, q2 does).
    vp2 = v2 * v2 + vn * vn
    scale = v1 * v1 + vp2
    g2 = vp2 - u2sq
    if g2 < NEG_DOM * scale:
        return []
    tiny = DEG2 * scale
    g = sqrt(g2) if g2 > 0.0 else 0.0
    if vp2 <= tiny:  # wrist centre on the J1 axis: q1 = 0 (atan2(0, 1)), one branch
        g = vn
        shoulder_args = ((g, 0.0, 1.0),)
    elif g2 > tiny:
        shoulder_args = ((g, u2 * vn - g * v2, u2 * v2 + g * vn), (-g, u2 * vn + g * v2, u2 * v2 - g * vn))
    else:
        shoulder_args = ((g, u2 * vn - g * v2, u2 * v2 + g * vn),)

    # The wrist vectors R_g w6 and R_g e6 in basis A, then through R_1^T (per shoulder branch).
    y0 = r00 * h60 + r01 * h61 + r02 * h62
    y1 = r10 * h60 + r11 * h61 + r12 * h62
    y2 = r20 * h60 + r21 * h61 + r22 * h62
    aw1 = A00 * y0 + A01 * y1 + A02 * y2
    aw2 = A10 * y0 + A11 * y1 + A12 * y2
    awn = A20 * y0 + A21 * y1 + A22 * y2
    y0 = r00 * he0 + r01 * he1 + r02 * he2
    y1 = r10 * he0 + r11 * he1 + r12 * he2
    y2 = r20 * he0 + r21 * he1 + r22 * he2
    ae1 = A00 * y0 + A01 * y1 + A02 * y2
    ae2 = A10 * y0 + A11 * y1 + A12 * y2
    aen = A20 * y0 + A21 * y1 + A22 * y2
    shoulders = []
    for gg, ys, xs in shoulder_args:
        q1 = atan2(ys, xs)
        if q1 <= -PI:
            q1 += TWO_PI
        if bounds is not None and not (bounds[0][0] <= q1 <= bounds[1][0]):
            continue
        h = sqrt(xs * xs + ys * ys)
        if h == 0.0:
            c1, s1 = 1.0, ys
        else:
            inv = 1.0 / h
            c1, s1 = xs * inv, ys * inv
        shoulders.append(
            (q1, gg, aw2 * c1 + awn * s1, awn * c1 - aw2 * s1, ae2 * c1 + aen * s1, aen * c1 - ae2 * s1)
        )

    groups: list[tuple[float, float, float, list[list[float]]]] = []
    for q3, c3, s3, u1, un in elbows:
        for q1, gg, bw2, bwn, be2, ben in shoulders:
            ys = un * v1 - u1 * gg
            xs = u1 * v1 + un * gg
            q2 = atan2(ys, xs)
            if q2 <= -PI:
                q2 += TWO_PI
            if bounds is not None and not (bounds[0][1] <= q2 <= bounds[1][1]):
                continue
            h = sqrt(xs * xs + ys * ys)
            if h == 0.0:
                c2, s2 = 1.0, ys
            else:
                inv = 1.0 / h
                c2, s2 = xs * inv, ys * inv
            c23 = c2 * c3 - s2 * s3
            s23 = s2 * c3 + c2 * s3

            # 3. Wrist: H w6 and H e6 in basis B, H = R_123^T R_g (R_23^T about A's second vector).
            t1 = aw1 * c23 - bwn * s23
            tn = bwn * c23 + aw1 * s23
            h1 = C00 * t1 + C01 * bw2 + C02 * tn
            h2 = C10 * t1 + C11 * bw2 + C12 * tn
            hn = C20 * t1 + C21 * bw2 + C22 * tn
            t1 = ae1 * c23 - ben * s23
            tn = ben * c23 + ae1 * s23
            z1 = C00 * t1 + C01 * be2 + C02 * tn
            z2 = C10 * t1 + C11 * be2 + C12 * tn
            zn = C20 * t1 + C21 * be2 + C22 * tn

            wp2 = h2 * h2 + hn * hn
            wscale = h1 * h1 + wp2
            wg2 = wp2 - wu2sq
            if wg2 < NEG_DOM * wscale:
                continue
            wtiny = DEG2 * wscale
            wg = sqrt(wg2) if wg2 > 0.0 else 0.0
            if wp2 <= wtiny:  # w6 on the J4 axis: q4 = 0 (atan2(0, 1)), one branch
                wg = hn
                wrist_args = ((wg, 0.0, 1.0),)
            elif wg2 > wtiny:
                wrist_args = (
                    (wg, wu2 * hn - wg * h2, wu2 * h2 + wg * hn),
                    (-wg, wu2 * hn + wg * h2, wu2 * h2 - wg * hn),
                )
            else:
                wrist_args = ((wg, wu2 * hn - wg * h2, wu2 * h2 + wg * hn),)
            members = []
            for wgg, ys, xs in wrist_args:
                q4 = atan2(ys, xs)
                if q4 <= -PI:
                    q4 += TWO_PI
                h = sqrt(xs * xs + ys * ys)
                if h == 0.0:
                    c4, s4 = 1.0, ys
                else:
                    inv = 1.0 / h
                    c4, s4 = xs * inv, ys * inv
                ys = wun * h1 - wu1 * wgg
                xs = wu1 * h1 + wun * wgg
                q5 = atan2(ys, xs)
                if q5 <= -PI:
                    q5 += TWO_PI
                h = sqrt(xs * xs + ys * ys)
                if h == 0.0:
                    c5, s5 = 1.0, ys
                else:
                    inv = 1.0 / h
                    c5, s5 = xs * inv, ys * inv

                # 4. q6 by sub-problem 1 on e6.
                t2 = z2 * c4 + zn * s4
                tn = zn * c4 - z2 * s4
                t1 = z1 * c5 - tn * s5
                tn = tn * c5 + z1 * s5
                q6 = atan2(f60 * t1 + f61 * t2 + f62 * tn, e60 * t1 + e61 * t2 + e62 * tn)
                if q6 <= -PI:
                    q6 += TWO_PI
                if bounds is not None:
                    lo, hi = bounds
                    if not (lo[3] <= q4 <= hi[3] and lo[4] <= q5 <= hi[4] and lo[5] <= q6 <= hi[5]):
                        continue
                members.append([q1, q2, q3, q4, q5, q6])
            if members:
                groups.append((q1, q2, q3, members))
    return _dedupe(groups, dedupe_tol)


def _dedupe(groups: list[tuple[float, float, float, list[list[float]]]], tol: float) -> list[list[float]]:
    """:func:`taccs.kinematics.ik.dedupe_solutions` on solutions grouped by their (q1, q2, q3).

    A solution is dropped if it equals (every joint to ``tol`` mod 2 pi) any earlier one, dropped or not.
    Members of a group share q1-q3 exactly and two groups whose q1-q3 differ hold no equal pair, so only the
    wrist joints of pairs within a group, or within groups with equal q1-q3, are compared. ``tol <= |d| <= 6``
    settles "different" without wrapping (see :func:`_equal`); q2 differs between generic groups, q4
    between the two members of a generic group.
    """
    out: list[list[float]] = []
    for gi in range(len(groups)):
        group = groups[gi]
        q2 = group[1]
        near: list[list[float]] = []
        for j in range(gi):
            d = q2 - groups[j][1]
            if tol <= d <= 6.0 or -6.0 <= d <= -tol:
                continue
            if _equal(group, groups[j], (2, 0, 1), tol):
                near += groups[j][3]
        members = group[3]  # one or two wrist branches
        if not near:
            out.append(members[0])
            if len(members) == 2:
                q = members[1]
                d = q[3] - members[0][3]
                if tol <= d <= 6.0 or -6.0 <= d <= -tol or not _equal(q, members[0], (3, 4, 5), tol):
                    out.append(q)
            continue
        for i in range(len(members)):
            q = members[i]
            if not any(_equal(q, p, (3, 4, 5), tol) for p in near + members[:i]):
                out.append(q)
    return out


def _equal(a: tuple | list, b: tuple | list, joints: tuple[int, ...], tol: float) -> bool:
    """Whether ``|wrap(a[k] - b[k])| < tol`` [rad] for every ``k`` in ``joints``.

    The wrap is only computed near ``|d| = 2 pi``: angles in (-pi, pi] give ``|d| <= 2 pi``, and for
    ``|d| <= 6`` the wrapped difference is ``d`` or ``d -/+ 2 pi``, of magnitude ``>= min(|d|, 2 pi - 6)``.
    """
    for k in joints:
        d = a[k] - b[k]
        ad = d if d >= 0.0 else -d
        if ad < tol:
            continue
        if ad <= 6.0:
            return False
        w = d - _TWO_PI * math.ceil((d - _PI) / _TWO_PI)
        if w > _PI:
            w -= _TWO_PI
        if abs(w) >= tol:
            return False
    return True
