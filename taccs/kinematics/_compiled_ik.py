"""Private: the analytic arm IK (Section 2) compiled with numba, one pose at a time.

The same algorithm, formulas, order of floating-point operations, tolerances and singular-case conventions as
the scalar reference :func:`taccs.kinematics._scalar_ik.solve` (which follows the batched numpy code
:func:`taccs.kinematics.ik._ik_chunk`), written once as :func:`_slots`, which fills the 8 branch slots
``4 i_elbow + 2 i_shoulder + i_wrist`` of one pose like the batched code. Four entry points, each one compiled
call (the per-call cost of numpy or of the interpreter is what the scalar and batched references spend most of
their time on):

* :func:`arm_pose`: one arm, one pose -> the distinct solutions (``Arm.ik``),
* :func:`arm_batch`: one arm, N poses -> 8 slots per pose (``ik_batch``),
* :func:`robot_pose`: both arms, one frame-2 pose and one task pose -> up to 64 combinations (``Robot.ik``),
* :func:`robot_batch`: both arms, N poses -> 64 slots per pose (``Robot.ik_batch``).

Each validates its poses first with the arithmetic of :func:`taccs.kinematics._scalar_ik._is_rigid` (finite,
bottom row, ``R^T R = I``, ``det R = 1``, the tolerance of ``check_transform``) and reports a pose that fails
instead of solving; the caller then lets ``check_transform`` raise its usual error.

An arm's numbers come as one float64 array ``P`` (:func:`taccs.kinematics.ik.kernel_params`): the 58
:func:`taccs.kinematics._scalar_ik.scalar_constants`, then the joint limits widened by the limit tolerance
(6 lower, 6 upper), then 1.0 if the limits are tested (0.0 for full-circle limits).

Compiled lazily (:mod:`taccs.kinematics._ik_kernels`, explicit signatures); ``cache=True`` keeps the machine
code.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from taccs.kinematics.screws import SE3_TOLERANCE
from taccs.kinematics.subproblems import DEGENERATE_TOLERANCE, DOMAIN_TOLERANCE

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_DEG2 = DEGENERATE_TOLERANCE**2
_NEG_DOM = -DOMAIN_TOLERANCE
_TOL = SE3_TOLERANCE
_NAN = math.nan

#: Length of an arm's parameter array ``P``: constants, widened limits, limit flag.
N_CONSTANTS = 58
N_PARAMS = N_CONSTANTS + 13

_JIT = dict(cache=True, nogil=True, error_model="numpy")


@njit(**_JIT)
def _is_rigid(m):
    """``_scalar_ik._is_rigid`` of 16 row-major entries ``m`` (a flat view): the same arithmetic."""
    s = 0.0
    for k in range(16):
        s += m[k]
    if s - s != 0.0:  # nan or inf somewhere (or an overflowing sum: check_transform decides)
        return False
    r00, r01, r02 = m[0], m[1], m[2]
    r10, r11, r12 = m[4], m[5], m[6]
    r20, r21, r22 = m[8], m[9], m[10]
    if abs(m[12]) > _TOL or abs(m[13]) > _TOL or abs(m[14]) > _TOL or abs(m[15] - 1.0) > _TOL:
        return False
    if (
        abs(r00 * r00 + r10 * r10 + r20 * r20 - 1.0) > _TOL
        or abs(r01 * r01 + r11 * r11 + r21 * r21 - 1.0) > _TOL
        or abs(r02 * r02 + r12 * r12 + r22 * r22 - 1.0) > _TOL
        or abs(r00 * r01 + r10 * r11 + r20 * r21) > _TOL
        or abs(r00 * r02 + r10 * r12 + r20 * r22) > _TOL
        or abs(r01 * r02 + r11 * r12 + r21 * r22) > _TOL
    ):
        return False
    det = r00 * (r11 * r22 - r12 * r21) - r01 * (r10 * r22 - r12 * r20) + r02 * (r10 * r21 - r11 * r20)
    return abs(det - 1.0) <= _TOL


@njit(**_JIT)
def _fold(t):
    """An ``atan2`` result in [-pi, pi] mapped to (-pi, pi]."""
    return t + _TWO_PI if t <= -_PI else t


@njit(**_JIT)
def _unit(ys, xs):
    """``cos`` and ``sin`` of ``atan2(ys, xs)`` without trigonometric calls (``(1, ys)`` for ``(0, 0)``)."""
    h = math.sqrt(xs * xs + ys * ys)
    if h == 0.0:
        return 1.0, ys
    inv = 1.0 / h
    return xs * inv, ys * inv


@njit(**_JIT)
def _within(P, j, x):
    """Whether angle ``x`` of joint ``j`` is within the widened limits (always, for full-circle limits)."""
    return P[N_PARAMS - 1] == 0.0 or (P[N_CONSTANTS + j] <= x <= P[N_CONSTANTS + 6 + j])


@njit(**_JIT)
def _shoulder(P, i_s, degenerate, g, u2, v2, vn, aw2, awn, ae2, aen):
    """Shoulder branch ``i_s`` (sub-problem 2 about J1, J2): ``(ok, q1, g, R_1^T R_g w6, R_1^T R_g e6)``."""
    if degenerate:
        gg, ys, xs = g, 0.0, 1.0
    elif i_s == 0:
        gg, ys, xs = g, u2 * vn - g * v2, u2 * v2 + g * vn
    else:
        gg, ys, xs = -g, u2 * vn + g * v2, u2 * v2 - g * vn
    q1 = _fold(math.atan2(ys, xs))
    if not _within(P, 0, q1):
        return False, q1, gg, 0.0, 0.0, 0.0, 0.0
    c1, s1 = _unit(ys, xs)
    return True, q1, gg, aw2 * c1 + awn * s1, awn * c1 - aw2 * s1, ae2 * c1 + aen * s1, aen * c1 - ae2 * s1


@njit(**_JIT)
def _slots(r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz, P, q):
    """The 8 branch slots of one validated pose (top 12 entries, row-major), as ``ik._ik_chunk`` fills them.

    Writes ``q`` (8, 6) [rad], NaN in invalid slots, and returns the valid slots as a bit mask (bit ``s``: a
    solution exists in slot ``s``, lies within the limits and does not coincide with the other sign of its
    sub-problem). Statements in the order of ``_scalar_ik.solve``.
    """
    for s in range(8):
        for j in range(6):
            q[s, j] = _NAN
    hw0, hw1, hw2, h60, h61, h62, he0, he1, he2 = P[0], P[1], P[2], P[3], P[4], P[5], P[6], P[7], P[8]
    sh0, sh1, sh2 = P[9], P[10], P[11]
    A00, A01, A02, A10, A11, A12 = P[12], P[13], P[14], P[15], P[16], P[17]
    A20, A21, A22 = P[18], P[19], P[20]
    axial2, lmm, lpp, hab, theta0, c0, s0, j3s = P[21], P[22], P[23], P[24], P[25], P[26], P[27], P[28]
    d1, dn, k1, kn, u2, u2sq = P[29], P[31], P[32], P[34], P[35], P[36]
    C00, C01, C02, C10, C11, C12 = P[37], P[38], P[39], P[40], P[41], P[42]
    C20, C21, C22 = P[43], P[44], P[45]
    wu1, wu2, wun, wu2sq = P[46], P[47], P[48], P[49]
    e60, e61, e62, f60, f61, f62 = P[50], P[51], P[52], P[53], P[54], P[55]
    elbow_tol = P[57]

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
    if not (om >= _NEG_DOM and op >= _NEG_DOM):  # (written so that NaN fails, as in ik_batch)
        return 0
    sphi = math.sqrt((om if om > 0.0 else 0.0) * (op if op > 0.0 else 0.0))
    cphi = 0.5 * (op - om)
    phi = math.atan2(sphi, cphi)
    cp, sp = _unit(sphi, cphi)
    n_elbow = 1 if 2.0 * min(phi, _PI - phi) < elbow_tol else 2
    sp = j3s * sp

    # 2. Shoulder, sub-problem 2 about J1, J2: q1 does not depend on the elbow branch, q2 does.
    vp2 = v2 * v2 + vn * vn
    scale = v1 * v1 + vp2
    g2 = vp2 - u2sq
    if not g2 >= _NEG_DOM * scale:
        return 0
    tiny = _DEG2 * scale
    g = math.sqrt(g2) if g2 > 0.0 else 0.0
    degenerate = vp2 <= tiny
    if degenerate:  # wrist centre on the J1 axis: q1 = 0 (atan2(0, 1)), one branch
        n_shoulder = 1
        g = vn
    elif g2 > tiny:
        n_shoulder = 2
    else:
        n_shoulder = 1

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
    sh0 = _shoulder(P, 0, degenerate, g, u2, v2, vn, aw2, awn, ae2, aen)
    sh1 = _shoulder(P, 1, degenerate, g, u2, v2, vn, aw2, awn, ae2, aen) if n_shoulder == 2 else sh0

    mask = 0
    for i_e in range(n_elbow):
        if i_e == 0:
            t = theta0 + phi
            c3, s3 = c0 * cp - s0 * sp, s0 * cp + c0 * sp
        else:
            t = theta0 + -phi
            c3, s3 = c0 * cp + s0 * sp, s0 * cp - c0 * sp
        q3 = t - _TWO_PI * math.ceil((t - _PI) / _TWO_PI)
        if q3 > _PI:
            q3 -= _TWO_PI
        if not _within(P, 2, q3):
            continue
        u1 = d1 * c3 + dn * s3 + k1
        un = dn * c3 - d1 * s3 + kn
        for i_s in range(n_shoulder):
            ok, q1, gg, bw2, bwn, be2, ben = sh0 if i_s == 0 else sh1
            if not ok:
                continue
            ys = un * v1 - u1 * gg
            xs = u1 * v1 + un * gg
            q2 = _fold(math.atan2(ys, xs))
            if not _within(P, 1, q2):
                continue
            c2, s2 = _unit(ys, xs)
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
            if not wg2 >= _NEG_DOM * wscale:
                continue
            wtiny = _DEG2 * wscale
            wg = math.sqrt(wg2) if wg2 > 0.0 else 0.0
            if wp2 <= wtiny:  # w6 on the J4 axis: q4 = 0 (atan2(0, 1)), one branch
                n_wrist = 1
                wg = hn
            elif wg2 > wtiny:
                n_wrist = 2
            else:
                n_wrist = 1
            for i_w in range(n_wrist):
                if wp2 <= wtiny:
                    wgg, ys, xs = wg, 0.0, 1.0
                elif i_w == 0:
                    wgg, ys, xs = wg, wu2 * hn - wg * h2, wu2 * h2 + wg * hn
                else:
                    wgg, ys, xs = -wg, wu2 * hn + wg * h2, wu2 * h2 - wg * hn
                q4 = _fold(math.atan2(ys, xs))
                c4, s4 = _unit(ys, xs)
                ys = wun * h1 - wu1 * wgg
                xs = wu1 * h1 + wun * wgg
                q5 = _fold(math.atan2(ys, xs))
                c5, s5 = _unit(ys, xs)

                # 4. q6 by sub-problem 1 on e6.
                t2 = z2 * c4 + zn * s4
                tn = zn * c4 - z2 * s4
                t1 = z1 * c5 - tn * s5
                tn = tn * c5 + z1 * s5
                q6 = _fold(math.atan2(f60 * t1 + f61 * t2 + f62 * tn, e60 * t1 + e61 * t2 + e62 * tn))
                if not (_within(P, 3, q4) and _within(P, 4, q5) and _within(P, 5, q6)):
                    continue
                slot = 4 * i_e + 2 * i_s + i_w
                q[slot, 0] = q1
                q[slot, 1] = q2
                q[slot, 2] = q3
                q[slot, 3] = q4
                q[slot, 4] = q5
                q[slot, 5] = q6
                mask |= 1 << slot
    return mask


@njit(**_JIT)
def _same(a, b, tol):
    """Whether ``|wrap(a_k - b_k)| < tol`` [rad] for every joint (``ik.dedupe_solutions``' test)."""
    for k in range(a.shape[0]):
        d = a[k] - b[k]
        w = d - _TWO_PI * math.ceil((d - _PI) / _TWO_PI)
        if w > _PI:
            w -= _TWO_PI
        if abs(w) >= tol:
            return False
    return True


@njit(**_JIT)
def _distinct(q, mask, tol):
    """Compact the valid slots (bit ``mask``) of ``q`` (8, 6) to its first rows, in slot order, dropping any
    equal to an earlier valid one (dropped or not), as ``ik.dedupe_solutions(q[valid])``; returns how many
    were kept. The decisions read the slots before any row moves."""
    keep = 0
    for s in range(8):
        if not (mask >> s) & 1:
            continue
        dup = False
        for r in range(s):
            if (mask >> r) & 1 and _same(q[s], q[r], tol):
                dup = True
                break
        if not dup:
            keep |= 1 << s
    k = 0
    for s in range(8):
        if (keep >> s) & 1:
            if k != s:  # k < s: row k was already read
                for j in range(6):
                    q[k, j] = q[s, j]
            k += 1
    return k


@njit(**_JIT)
def _solve_distinct(m, P, out):
    """The distinct solutions of one validated pose (16 row-major entries ``m``) in the first rows of
    ``out`` (8, 6); returns their number."""
    mask = _slots(m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8], m[9], m[10], m[11], P, out)
    if mask == 0:
        return 0
    return _distinct(out, mask, P[56])


@njit(**_JIT)
def arm_pose(T, P, out):
    """One arm, one pose ``T`` (4, 4): its distinct solutions in the first rows of ``out`` (8, 6) [rad] and
    their number (those of ``_scalar_ik.solve``, in its order), or -1 if ``T`` is not (4, 4) or fails the
    rigid-transform check."""
    if T.shape[0] != 4 or T.shape[1] != 4:
        return -1
    m = T.reshape(16)
    if not _is_rigid(m):
        return -1
    return _solve_distinct(m, P, out)


@njit(**_JIT)
def arm_batch(T, P, q, valid, check):
    """One arm, poses ``T`` (N, 4, 4) into ``q`` (N, 8, 6) [rad] and ``valid`` (N, 8), as ``ik_batch``.

    Returns -1, or the index of the first pose that fails the rigid-transform check (when ``check``; the
    outputs are then incomplete).
    """
    for i in range(T.shape[0]):
        m = T[i].reshape(16)
        if check and not _is_rigid(m):
            return i
        mask = _slots(m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8], m[9], m[10], m[11], P, q[i])
        for s in range(8):
            valid[i, s] = (mask >> s) & 1 == 1
    return -1


@njit(**_JIT)
def _relative(a, b, out):
    """Top 12 row-major entries of ``a^-1 b`` into ``out`` (``_scalar_ik.relative_pose_entries``' order)."""
    a00, a01, a02, ax, a10, a11, a12, ay, a20, a21, a22, az = (
        a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10], a[11]
    )  # fmt: skip
    b00, b01, b02, bx, b10, b11, b12, by, b20, b21, b22, bz = (
        b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7], b[8], b[9], b[10], b[11]
    )  # fmt: skip
    dx, dy, dz = bx - ax, by - ay, bz - az
    out[0] = a00 * b00 + a10 * b10 + a20 * b20
    out[1] = a00 * b01 + a10 * b11 + a20 * b21
    out[2] = a00 * b02 + a10 * b12 + a20 * b22
    out[3] = a00 * dx + a10 * dy + a20 * dz
    out[4] = a01 * b00 + a11 * b10 + a21 * b20
    out[5] = a01 * b01 + a11 * b11 + a21 * b21
    out[6] = a01 * b02 + a11 * b12 + a21 * b22
    out[7] = a01 * dx + a11 * dy + a21 * dz
    out[8] = a02 * b00 + a12 * b10 + a22 * b20
    out[9] = a02 * b01 + a12 * b11 + a22 * b21
    out[10] = a02 * b02 + a12 * b12 + a22 * b22
    out[11] = a02 * dx + a12 * dy + a22 * dz


@njit(**_JIT)
def robot_pose(T2, T3, P1, P2, out):
    """Both arms: ``T_2_in_1`` and ``T_3_in_1`` (4, 4) -> the solutions in the first rows of ``out``
    (64, 12) [rad], arm-1 major, as ``Robot.ik``, and their number; -1 or -2 if ``T2`` or ``T3`` is not
    (4, 4) or fails the rigid-transform check."""
    if T2.shape[0] != 4 or T2.shape[1] != 4:
        return -1
    if T3.shape[0] != 4 or T3.shape[1] != 4:
        return -2
    m2 = T2.reshape(16)
    m3 = T3.reshape(16)
    if not _is_rigid(m2):
        return -1
    if not _is_rigid(m3):
        return -2
    s = np.empty((16, 6))
    s1 = s[:8]
    s2 = s[8:]
    k1 = _solve_distinct(m2, P1, s1)
    if k1 == 0:
        return 0
    m32 = np.empty(12)
    _relative(m2, m3, m32)
    k2 = _solve_distinct(m32, P2, s2)
    for a in range(k1):
        for b in range(k2):
            for j in range(6):
                out[a * k2 + b, j] = s1[a, j]
                out[a * k2 + b, 6 + j] = s2[b, j]
    return k1 * k2


@njit(**_JIT)
def robot_batch(T2, T3, P1, P2, q, valid, check):
    """Both arms: ``T_2_in_1`` (N, 4, 4) and ``T_3_in_1`` (1 or N, 4, 4) into ``q`` (N, 64, 12) [rad] and
    ``valid`` (N, 64), slots ``8 i_arm1 + i_arm2``, as ``Robot.ik_batch``.

    Returns -1, or the index of the first pose (of ``T2``, then of ``T3``) that fails the rigid-transform
    check when ``check`` (the outputs are then incomplete).
    """
    n = T2.shape[0]
    shared = T3.shape[0] == 1
    if check:
        for i in range(n):
            if not _is_rigid(T2[i].reshape(16)):
                return i
        for i in range(T3.shape[0]):
            if not _is_rigid(T3[i].reshape(16)):
                return i
    s = np.empty((16, 6))
    q1 = s[:8]
    q2 = s[8:]
    m32 = np.empty(12)
    for i in range(n):
        m2 = T2[i].reshape(16)
        m3 = T3[0].reshape(16) if shared else T3[i].reshape(16)
        v1 = _slots(
            m2[0], m2[1], m2[2], m2[3], m2[4], m2[5], m2[6], m2[7], m2[8], m2[9], m2[10], m2[11], P1, q1
        )  # fmt: skip
        _relative(m2, m3, m32)
        v2 = _slots(
            m32[0], m32[1], m32[2], m32[3], m32[4], m32[5], m32[6], m32[7], m32[8], m32[9], m32[10], m32[11],
            P2, q2,
        )  # fmt: skip
        qi = q[i]
        for a in range(8):
            for b in range(8):
                slot = 8 * a + b
                ok = (v1 >> a) & 1 == 1 and (v2 >> b) & 1 == 1
                valid[i, slot] = ok
                if ok:
                    for j in range(6):
                        qi[slot, j] = q1[a, j]
                        qi[slot, 6 + j] = q2[b, j]
                else:
                    for j in range(12):
                        qi[slot, j] = _NAN
    return -1
