"""Paden-Kahan sub-problems 1-3, vectorised over a batch (Section 2; Murray, Li and Sastry, Ch. 3.2).

All vectors are relative to a point on the rotation axis (or, for sub-problem 2, to the intersection of the
two axes), so every function works on directions and rotations only. Axes are constant unit vectors of shape
(3,); data arrays have any batch shape ``B`` followed by 3, and broadcast against each other.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Relative amount by which a squared quantity that must be >= 0 (a ``sqrt`` argument, ``1 -/+ cos``) may be
#: negative from round-off and still count as zero; beyond it the sub-problem has no solution.
DOMAIN_TOLERANCE = 1e-12

#: Relative length under which a vector counts as lying on the rotation axis (the angle is then arbitrary).
DEGENERATE_TOLERANCE = 1e-12


def cross_const(w: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
    """``w x x`` for a constant vector ``w`` (3,) and a batch ``x`` (..., 3), as one matrix product."""
    W = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    return x @ W.T


def rotate(w: NDArray[np.float64], theta: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotate vectors ``x`` (B, 3) about the unit axis ``w`` (3,) by ``theta`` (B) [rad] (Rodrigues)."""
    c = np.cos(theta)[..., None]
    s = np.sin(theta)[..., None]
    return x * c + cross_const(w, x) * s + w * ((x @ w)[..., None] * (1.0 - c))


def subproblem1(w: ArrayLike, u: ArrayLike, v: ArrayLike) -> NDArray[np.float64]:
    """Paden-Kahan sub-problem 1: the angle ``theta`` with ``exp(w^ theta) u = v``.

    Args:
        w: unit rotation axis, shape (3,).
        u, v: vectors from a point on the axis, shape (B, 3) (broadcast).

    Returns:
        ``theta`` in [-pi, pi] [rad], shape B. When ``u`` or ``v`` lies on the axis the angle is arbitrary and
        ``atan2`` returns its value for the round-off residue (0 for an exact zero); callers that care detect
        the degenerate case themselves.
    """
    w = np.asarray(w, dtype=float)
    u = np.asarray(u, dtype=float)
    v = np.asarray(v, dtype=float)
    # Project before the dot product: u . v - (w . u)(w . v) cancels catastrophically when both vectors lie
    # close to the axis (the shoulder / wrist singularities), the projections do not.
    up = u - (u @ w)[..., None] * w
    vp = v - (v @ w)[..., None] * w
    sin_part = np.sum(cross_const(w, up) * vp, axis=-1)
    cos_part = np.sum(up * vp, axis=-1)
    return np.arctan2(sin_part, cos_part)


def subproblem2(
    w1: ArrayLike, w2: ArrayLike, u: ArrayLike, v: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]:
    """Paden-Kahan sub-problem 2: angles with ``exp(w1^ theta1) exp(w2^ theta2) u = v`` (intersecting axes).

    The intermediate point is ``c = exp(w2^ theta2) u = exp(-w1^ theta1) v = a w1 + b w2 + g (w1 x w2)``,
    with two signs of ``g``.

    Args:
        w1, w2: unit axes, not parallel, shape (3,).
        u, v: vectors from the intersection point with ``|u| = |v|``, shape (B, 3) (broadcast).

    Returns:
        ``theta1``, ``theta2`` [rad], shape B + (2,) (last axis: ``g >= 0``, ``g <= 0``);
        ``ok`` (B): a solution exists (``g^2`` is not negative beyond round-off);
        ``degenerate`` (B): ``v`` lies on the ``w1`` axis, so ``theta1`` is arbitrary; it is then set to 0
        (and ``theta2`` solves ``exp(w2^ theta2) u = v``) rather than left to round-off.
    """
    w1 = np.asarray(w1, dtype=float)
    w2 = np.asarray(w2, dtype=float)
    u = np.asarray(u, dtype=float)
    v = np.asarray(v, dtype=float)
    shape = np.broadcast_shapes(u.shape, v.shape)
    u = np.broadcast_to(u, shape)
    v = np.broadcast_to(v, shape)
    c12 = float(w1 @ w2)
    n = np.cross(w1, w2)
    n2 = float(n @ n)
    w1v = v @ w1
    w2u = u @ w2
    v_norm2 = np.sum(v * v, axis=-1)
    if abs(c12) < 1e-15:
        # Orthonormal frame (w1, w2, n): g^2 = |v - a w1|^2 - b^2 without the cancellation of |v|^2 - a^2.
        a = w1v
        b = w2u
        v_perp = v - a[..., None] * w1
        v_perp2 = np.sum(v_perp * v_perp, axis=-1)
        g2 = v_perp2 - b * b
    else:
        den = c12 * c12 - 1.0
        a = (c12 * w2u - w1v) / den
        b = (c12 * w1v - w2u) / den
        g2 = (v_norm2 - a * a - b * b - 2.0 * a * b * c12) / n2
        v_perp2 = v_norm2 - w1v * w1v
    scale = np.maximum(v_norm2, np.sum(u * u, axis=-1))
    ok = g2 >= -DOMAIN_TOLERANCE * scale
    g = np.sqrt(np.clip(g2, 0.0, None))
    degenerate = v_perp2 <= (DEGENERATE_TOLERANCE**2) * scale
    base = a[..., None] * w1 + b[..., None] * w2
    theta1 = np.empty(shape[:-1] + (2,))
    theta2 = np.empty(shape[:-1] + (2,))
    for k, sign in enumerate((1.0, -1.0)):
        c = base + (sign * g)[..., None] * n
        t1 = subproblem1(w1, c, v)
        t2 = subproblem1(w2, u, c)
        if degenerate.any():
            t1 = np.where(degenerate, 0.0, t1)
            t2 = np.where(degenerate, subproblem1(w2, u, v), t2)
        theta1[..., k] = t1
        theta2[..., k] = t2
    return theta1, theta2, ok, degenerate


def subproblem3(
    w: ArrayLike, u: ArrayLike, v: ArrayLike, delta: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Paden-Kahan sub-problem 3: angles with ``|exp(w^ theta) u - v| = delta``.

    ``theta = theta0 +/- phi`` with ``theta0`` the angle from ``u'`` to ``v'`` (projections on the plane
    normal to ``w``) and ``cos(phi) = (|u'|^2 + |v'|^2 - delta'^2) / (2 |u'| |v'|)``; ``phi`` comes from
    ``atan2`` of ``sqrt((1 - cos)(1 + cos))`` with both factors formed as differences of squares, which keeps
    full precision near the stretched and folded configurations.

    Args:
        w: unit axis, shape (3,).
        u, v: vectors from a point on the axis, neither on the axis, shape (B, 3) (broadcast).
        delta: required distance [m], shape B.

    Returns:
        ``theta`` [rad], shape B + (2,) (``+phi``, ``-phi``); ``ok`` (B): a solution exists.
    """
    w = np.asarray(w, dtype=float)
    u = np.asarray(u, dtype=float)
    v = np.asarray(v, dtype=float)
    delta = np.asarray(delta, dtype=float)
    up = u - (u @ w)[..., None] * w
    vp = v - (v @ w)[..., None] * w
    a = np.sqrt(np.sum(up * up, axis=-1))
    b = np.sqrt(np.sum(vp * vp, axis=-1))
    axial = (u - v) @ w
    d2 = delta * delta - axial * axial
    theta0 = subproblem1(w, up, vp)
    two_ab = 2.0 * a * b
    one_minus = (d2 - (a - b) ** 2) / two_ab
    one_plus = ((a + b) ** 2 - d2) / two_ab
    ok = (one_minus >= -DOMAIN_TOLERANCE) & (one_plus >= -DOMAIN_TOLERANCE)
    one_minus = np.clip(one_minus, 0.0, None)
    one_plus = np.clip(one_plus, 0.0, None)
    phi = np.arctan2(np.sqrt(one_minus * one_plus), 0.5 * (one_plus - one_minus))
    theta = np.stack(np.broadcast_arrays(theta0 + phi, theta0 - phi), axis=-1)
    return theta, ok


def subproblem2_orthonormal(
    u: tuple[ArrayLike, ArrayLike, ArrayLike], v: tuple[ArrayLike, ArrayLike, ArrayLike]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]:
    """Sub-problem 2 for perpendicular axes, in the coordinates of the basis ``(w1, w2, w1 x w2)``.

    Same problem as :func:`subproblem2` (``exp(w1^ theta1) exp(w2^ theta2) u = v``), but with ``w1 _|_ w2``
    the intermediate point is ``c = a w1 + b w2 + g n`` with ``a = v_1``, ``b = u_2``,
    ``g = +/-sqrt(v_2^2 + v_n^2 - b^2)``, and both angles follow from scalar formulas (no 3-vectors):
    ``theta2 = atan2(u_n a - u_1 g, u_1 a + u_n g)``, ``theta1 = atan2(b v_n - g v_2, b v_2 + g v_n)``.

    Args:
        u: coordinates ``(u_1, u_2, u_n)`` of ``u``, each of a shape broadcasting to ``B``.
        v: coordinates ``(v_1, v_2, v_n)`` of ``v``, same.

    Returns:
        ``theta1``, ``theta2`` [rad] of shape ``B + (2,)`` (last axis: the two signs of ``g``), ``ok``
        (``B``),
        ``degenerate`` (``B``): ``v`` on the ``w1`` axis; ``theta1`` is then 0 and ``theta2`` solves
        ``exp(w2^ theta2) u = v``.
    """
    u1, u2, un = (np.asarray(x, dtype=float) for x in u)
    v1, v2, vn = (np.asarray(x, dtype=float) for x in v)
    v_perp2 = v2 * v2 + vn * vn
    scale = v1 * v1 + v_perp2
    g2 = v_perp2 - u2 * u2
    ok = g2 >= -DOMAIN_TOLERANCE * scale
    degenerate = v_perp2 <= (DEGENERATE_TOLERANCE**2) * scale
    g = np.sqrt(np.clip(g2, 0.0, None))
    # At the degenerate point c = v: replace g by v_n (both signs) and take theta1 = 0.
    g_pos = np.where(degenerate, vn, g)[..., None]
    g = np.concatenate([g_pos, np.where(degenerate, vn, -g)[..., None]], axis=-1)
    a = v1[..., None]
    b = u2[..., None]
    v2e = v2[..., None]
    vne = vn[..., None]
    theta1 = np.arctan2(b * vne - g * v2e, b * v2e + g * vne)
    theta1 = np.where(degenerate[..., None], 0.0, theta1)
    u1e = u1[..., None]
    une = un[..., None]
    theta2 = np.arctan2(une * a - u1e * g, u1e * a + une * g)
    return theta1, theta2, ok, degenerate
