"""Feasible-space analysis of frame 2 (Section 5, Fig. 7; point clouds of Figs. 9 and 10).

Monte Carlo over the six layer-1 variables (dx, dy, dz, alpha, beta, gamma) of Eq. 2: each sample is a pose
``T_2_in_1`` of frame 2 (arm 1's end frame = arm 2's base frame). It is *valid* when both inverse-kinematics
problems have a solution within the joint limits:

- arm 1 reaches ``T_2_in_1`` from frame 1;
- arm 2 reaches the case's target from frame 2: ``T_3_in_2 = inv(T_2_in_1) @ T_3_in_1`` (Eq. 3).

The valid samples form the point clouds of Figs. 9/10, one in (dx, dy, dz) and one in (alpha, beta, gamma).
Section 5 then draws a box over the dense part of the (dx, dy, dz) cloud that holds a proportion ``p`` of the
points (the paper settles on p = 90 %), and keeps the angles' full ranges because their density is uniform.

Box rule (the paper gives only the principles "dense region, proportion >= p"; this is the project's rule):
:func:`select_box` with ``rule="shortest"`` (default) builds the box as a product of per-axis *shortest
intervals*: for a share c, the shortest interval holding ceil(c n) of that axis's coordinates (the densest
window of the marginal). The shares (c_x, c_y, c_z) run over a grid of ``levels`` values in [p, 1] each, and
the box of least volume (relative to the cloud's extents) that still holds at least ``ceil(p n)`` of the n
points is taken. The densest windows sit on the dense middle, so sparse edges are cut first.
``rule="quantile"`` instead trims the same quantile ``a`` off both ends of every axis, with ``a`` the largest
for which the box still holds ``ceil(p n)`` points.

Everything is vectorised over the samples (batched IK of both arms over (N, 4, 4) poses), in chunks to keep
memory bounded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from taccs.kinematics.ik import ik_batch
from taccs.kinematics.pose import frame2_pose
from taccs.kinematics.screws import check_transform, inverse_transform

__all__ = [
    "BOX_RULES",
    "DEFAULT_BOX_LEVELS",
    "DEFAULT_CHUNK",
    "FULL_ANGLE_RANGES",
    "FeasibleSpace",
    "box_fraction",
    "default_sample_bounds",
    "feasible_bounds",
    "reach_radius",
    "sample_feasible_space",
    "select_box",
]

#: Samples per IK batch; bounds the memory of one batch (about 1 kB per sample).
DEFAULT_CHUNK = 50_000

#: Full ranges of (alpha, beta, gamma) of Eq. 2 [rad], as in Table 4's constraints.
FULL_ANGLE_RANGES = np.array([[-math.pi, math.pi], [-math.pi / 2, math.pi / 2], [-math.pi, math.pi]])

#: Box selection rules of :func:`select_box`.
BOX_RULES = ("shortest", "quantile")

#: Levels of the per-axis share grid of the ``"shortest"`` box rule.
DEFAULT_BOX_LEVELS = 41


def _axis_distance(p: NDArray[np.float64], point: NDArray[np.float64], w: NDArray[np.float64]) -> float:
    d = p - point
    return float(np.linalg.norm(d - (d @ w) * w))


def reach_radius(geom: Any) -> tuple[NDArray[np.float64], float]:
    """An upper bound of how far an arm's end-frame origin can get from its shoulder point.

    ``|p_ee - r| <= dist(p_w, J3 axis) + dist(r, J3 axis) + |p_ee,home - p_w|`` (triangle inequality: only J3
    changes the shoulder-wrist distance, and the wrist joints keep the end frame on a sphere about p_w).

    Args:
        geom: the arm's :class:`taccs.kinematics.ik.ArmGeometry`.

    Returns:
        (shoulder point r, shape (3,) [m]; the radius [m]).
    """
    w3, c3 = geom.axes[2], geom.points[2]
    radius = (
        _axis_distance(geom.wrist, c3, w3)
        + _axis_distance(geom.shoulder, c3, w3)
        + float(np.linalg.norm(geom.home[:3, 3] - geom.wrist))
    )
    return np.asarray(geom.shoulder, dtype=float), radius


def default_sample_bounds(robot: Any) -> NDArray[np.float64]:
    """Wide sampling bounds: arm 1's reach box about its shoulder for (dx, dy, dz), the full angle ranges.

    Args:
        robot: the model of ``taccs.kinematics.robot.load_robot`` (uses ``robot.arm1.geometry``).

    Returns:
        [min, max] of (dx, dy, dz, alpha, beta, gamma), shape (6, 2) [m, m, m, rad, rad, rad].
    """
    centre, radius = reach_radius(robot.arm1.geometry)
    box = np.stack([centre - radius, centre + radius], axis=1)
    return np.vstack([box, FULL_ANGLE_RANGES])


@dataclass(frozen=True)
class FeasibleSpace:
    """Monte Carlo samples of frame 2 and their IK validity (Fig. 7).

    Attributes:
        samples: all sampled variables, shape (N, 6) [m, m, m, rad, rad, rad].
        valid: both arms have an IK solution within the joint limits, shape (N,).
        q_arm1: one IK solution of arm 1 per valid sample (the lowest valid branch), shape (n_valid, 6) [rad].
        q_arm2: one IK solution of arm 2 per valid sample, shape (n_valid, 6) [rad].
        sample_bounds: the sampling box, shape (6, 2).
        target: T_3_in_1 the arm-2 IK was solved for, shape (4, 4) [m].
        seed: the seed of the sampler.
    """

    samples: NDArray[np.float64]
    valid: NDArray[np.bool_]
    q_arm1: NDArray[np.float64]
    q_arm2: NDArray[np.float64]
    sample_bounds: NDArray[np.float64]
    target: NDArray[np.float64]
    seed: int | None

    @property
    def points(self) -> NDArray[np.float64]:
        """The valid samples (the point clouds of Figs. 9/10), shape (n_valid, 6)."""
        return self.samples[self.valid]

    @property
    def valid_fraction(self) -> float:
        """Share of the samples that are valid."""
        return float(self.valid.mean()) if self.valid.size else math.nan


def _arm_ik(
    arm: Any, T: NDArray[np.float64], lower: NDArray[np.float64], upper: NDArray[np.float64]
) -> tuple:
    """Batched IK of one arm within [lower, upper]: (q (N, 8, 6), valid (N, 8))."""
    return ik_batch(arm.geometry, T, lower, upper, check=False)


def _first_valid(q: NDArray[np.float64], valid: NDArray[np.bool_]) -> NDArray[np.float64]:
    """The lowest valid branch of each row: q (n, 8, 6), valid (n, 8) with a valid slot per row -> (n, 6)."""
    return q[np.arange(q.shape[0]), np.argmax(valid, axis=1)]


def sample_feasible_space(
    robot: Any,
    target: ArrayLike,
    n_samples: int,
    *,
    seed: int | None = None,
    rng: np.random.Generator | None = None,
    sample_bounds: ArrayLike | None = None,
    joint_lower: ArrayLike | None = None,
    joint_upper: ArrayLike | None = None,
    chunk: int = DEFAULT_CHUNK,
) -> FeasibleSpace:
    """Monte Carlo feasible space of frame 2 (Section 5, Fig. 7).

    Args:
        robot: the model of ``taccs.kinematics.robot.load_robot`` (``robot.arm1``, ``robot.arm2``).
        target: T_3_in_1, the task pose of arm 2's end frame, shape (4, 4) [m].
        n_samples: number of Monte Carlo samples N >= 1.
        seed: seed of a new ``numpy.random.default_rng`` (ignored if ``rng`` is given).
        rng: the generator to draw from.
        sample_bounds: [min, max] of the six variables, shape (6, 2) [m, rad]; default
            :func:`default_sample_bounds`. Samples are uniform in the variables (as the paper's Monte Carlo).
        joint_lower, joint_upper: joint ranges D of the 12 joints, shape (12,) [rad] (a case's
            ``joint_lower`` / ``joint_upper``); default the robot's URDF limits.
        chunk: samples per IK batch.

    Returns:
        The :class:`FeasibleSpace`.

    Raises:
        ValueError: n_samples < 1, bounds of the wrong shape or with min > max, or a target that is not a
            rigid transform.
    """
    if int(n_samples) != n_samples or n_samples < 1:
        raise ValueError(f"n_samples must be a positive integer, got {n_samples!r}")
    if int(chunk) != chunk or chunk < 1:
        raise ValueError(f"chunk must be a positive integer, got {chunk!r}")
    target = check_transform(target, "target")
    if target.shape != (4, 4):
        raise ValueError(f"target must have shape (4, 4), got {target.shape}")
    bounds = default_sample_bounds(robot) if sample_bounds is None else np.asarray(sample_bounds, dtype=float)
    if bounds.shape != (6, 2) or not np.isfinite(bounds).all():
        raise ValueError(f"sample_bounds must be finite with shape (6, 2), got shape {bounds.shape}")
    if (bounds[:, 0] > bounds[:, 1]).any():
        bad = int(np.flatnonzero(bounds[:, 0] > bounds[:, 1])[0])
        raise ValueError(f"sample_bounds row {bad} has min {bounds[bad, 0]} > max {bounds[bad, 1]}")
    lower = np.asarray(robot.lower if joint_lower is None else joint_lower, dtype=float)
    upper = np.asarray(robot.upper if joint_upper is None else joint_upper, dtype=float)
    if lower.shape != (12,) or upper.shape != (12,):
        raise ValueError(f"joint limits must have shape (12,), got {lower.shape} and {upper.shape}")
    rng = np.random.default_rng(seed) if rng is None else rng

    samples = bounds[:, 0] + (bounds[:, 1] - bounds[:, 0]) * rng.random((int(n_samples), 6))
    valid = np.zeros(int(n_samples), dtype=bool)
    q1_parts, q2_parts = [], []
    for start in range(0, int(n_samples), int(chunk)):
        x = samples[start : start + int(chunk)]
        T_2_in_1 = frame2_pose(x)
        q1, ok1 = _arm_ik(robot.arm1, T_2_in_1, lower[:6], upper[:6])
        reach1 = ok1.any(axis=1)
        # Arm 2 only where arm 1 reaches: most samples of the wide box fail there already.
        T_3_in_2 = inverse_transform(T_2_in_1[reach1]) @ target
        q2, ok2 = _arm_ik(robot.arm2, T_3_in_2, lower[6:], upper[6:])
        reach2 = ok2.any(axis=1)
        idx = np.flatnonzero(reach1)[reach2]
        valid[start + idx] = True
        q1_parts.append(_first_valid(q1[idx], ok1[idx]))
        q2_parts.append(_first_valid(q2[reach2], ok2[reach2]))
    return FeasibleSpace(
        samples=samples,
        valid=valid,
        q_arm1=np.concatenate(q1_parts, axis=0),
        q_arm2=np.concatenate(q2_parts, axis=0),
        sample_bounds=bounds,
        target=target,
        seed=seed,
    )


def box_fraction(points: ArrayLike, box: ArrayLike) -> float:
    """Share of ``points`` (n, d) inside the closed box ``box`` (d, 2)."""
    pts = np.asarray(points, dtype=float)
    box = np.asarray(box, dtype=float)
    if pts.shape[0] == 0:
        return math.nan
    inside = np.all((pts >= box[:, 0]) & (pts <= box[:, 1]), axis=1)
    return float(inside.mean())


def _shortest_intervals(x: NDArray[np.float64], shares: NDArray[np.float64]) -> NDArray[np.float64]:
    """For each share c, the shortest interval holding ceil(c n) of ``x`` (n,); shape (len(shares), 2)."""
    xs = np.sort(x)
    n = xs.size
    out = np.empty((shares.size, 2))
    for i, c in enumerate(shares):
        m = min(n, max(1, math.ceil(c * n - 1e-9)))
        widths = xs[m - 1 :] - xs[: n - m + 1]
        j = int(np.argmin(widths))
        out[i] = xs[j], xs[j + m - 1]
    return out


def _shortest_box(pts: NDArray[np.float64], keep: int, levels: int) -> NDArray[np.float64]:
    """Least-volume product of per-axis shortest intervals holding ``keep`` points (module docstring)."""
    n, d = pts.shape
    if d != 3:
        raise ValueError(f"select_box rule 'shortest' searches 3-D boxes, got {d}-D points")
    p = keep / n
    shares = np.linspace(p, 1.0, levels)
    intervals = [_shortest_intervals(pts[:, a], shares) for a in range(d)]  # d x (levels, 2)
    inside = [
        ((pts[None, :, a] >= iv[:, None, 0]) & (pts[None, :, a] <= iv[:, None, 1])).astype(np.float32)
        for a, iv in enumerate(intervals)
    ]  # d x (levels, n)
    # counts[i, j, k] = points inside x-interval i, y-interval j and z-interval k (exact: float32 sums of 0/1
    # are exact below 2^24 points).
    counts = np.stack([(inside[0][i] * inside[1]) @ inside[2].T for i in range(levels)])
    lengths = [iv[:, 1] - iv[:, 0] for iv in intervals]
    # Lengths relative to the full extents, plus a tiny floor, so a flat axis does not make every volume 0.
    scale = np.maximum(np.ptp(pts, axis=0), np.finfo(float).tiny)
    rel = [length / scale[a] + 1e-12 for a, length in enumerate(lengths)]
    volume = rel[0][:, None, None] * rel[1][None, :, None] * rel[2][None, None, :]
    volume[counts < keep] = np.inf
    i, j, k = np.unravel_index(int(np.argmin(volume)), volume.shape)
    return np.array([intervals[0][i], intervals[1][j], intervals[2][k]])


def _quantile_box(pts: NDArray[np.float64], keep: int) -> NDArray[np.float64]:
    """Equal two-sided trimming ``a`` on every axis, the largest ``a`` whose box holds ``keep`` points."""

    def _box(a: float) -> NDArray[np.float64]:
        return np.stack([np.quantile(pts, a, axis=0), np.quantile(pts, 1.0 - a, axis=0)], axis=1)

    def _count(box: NDArray[np.float64]) -> int:
        return int(np.all((pts >= box[:, 0]) & (pts <= box[:, 1]), axis=1).sum())

    lo_a, hi_a = 0.0, 0.5  # _count(_box(0)) = n >= keep
    for _ in range(60):
        mid = 0.5 * (lo_a + hi_a)
        if _count(_box(mid)) >= keep:
            lo_a = mid
        else:
            hi_a = mid
    return _box(lo_a)


def select_box(
    points: ArrayLike, proportion: float, rule: str = "shortest", levels: int = DEFAULT_BOX_LEVELS
) -> NDArray[np.float64]:
    """Section 5's box over a point cloud: an axis-aligned box holding at least ``ceil(p n)`` of the n points.

    Args:
        points: the valid samples, shape (n, d) (e.g. (n, 3) for dx, dy, dz), any units.
        proportion: p in (0, 1] (the paper compares 0.5, 0.7, 0.9, 1.0 and uses 0.9).
        rule: ``"shortest"`` (least-volume product of per-axis shortest intervals; 3-D points only) or
            ``"quantile"`` (equal trimming per axis); see the module docstring.
        levels: grid size of the per-axis shares of the ``"shortest"`` rule.

    Returns:
        [min, max] per axis, shape (d, 2); for p = 1 the bounding box of all points.

    Raises:
        ValueError: no points, p outside (0, 1], or an unknown rule.
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[0] == 0:
        raise ValueError(f"select_box: need a non-empty (n, d) point array, got shape {pts.shape}")
    if not np.isfinite(pts).all():
        raise ValueError("select_box: points must be finite")
    if not 0.0 < proportion <= 1.0:
        raise ValueError(f"select_box: proportion must lie in (0, 1], got {proportion!r}")
    if rule not in BOX_RULES:
        raise ValueError(f"select_box: unknown rule {rule!r}; known: {', '.join(BOX_RULES)}")
    keep = max(1, math.ceil(proportion * pts.shape[0] - 1e-9))
    if keep >= pts.shape[0]:
        return np.stack([pts.min(axis=0), pts.max(axis=0)], axis=1)
    return _shortest_box(pts, keep, int(levels)) if rule == "shortest" else _quantile_box(pts, keep)


def feasible_bounds(space: FeasibleSpace, proportion: float, rule: str = "shortest") -> NDArray[np.float64]:
    """Bounds of the six layer-1 variables from a feasible space (Section 5 / Table 4's constraints).

    (dx, dy, dz) from :func:`select_box` on the valid points; (alpha, beta, gamma) keep the sampling ranges,
    as the paper does (their density is uniform).

    Args:
        space: the :class:`FeasibleSpace`.
        proportion: p in (0, 1].
        rule: see :func:`select_box`.

    Returns:
        shape (6, 2) [m, m, m, rad, rad, rad], usable as ``case.with_settings(bounds=...)``.

    Raises:
        ValueError: the space has no valid sample (names the sample count and box).
    """
    pts = space.points
    if pts.shape[0] == 0:
        raise ValueError(
            f"no valid sample among {space.samples.shape[0]} in the sampling box "
            f"{space.sample_bounds.tolist()}; sample more or widen the box"
        )
    out = np.array(space.sample_bounds, dtype=float)
    out[:3] = select_box(pts[:, :3], proportion, rule)
    return out
