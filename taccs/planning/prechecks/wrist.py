"""Pre-check of arm 2's wrist at the target: the parts that only arm-2 J6 can still move.

Once the target fixes frame 3, a part on arm 2's link 5 is moved by J6 alone. By the product of exponentials
(Eq. 7), with ``S12`` arm-2 J6's space screw and ``M3``, ``M_part`` the home poses in frame 1,

    T_part(q) = T_3_in_1 M3^-1 exp(-[S12] q12) M_part.

A part on link 4 that is a cylinder coaxial with arm-2 J5 (R20, J5's housing) is carried by J5 onto itself,
so as a set it is posed by the same formula. Each such part therefore sweeps a one-parameter family of poses
as q12 runs over its range. If, at every angle, some of them is closer than the threshold to an obstacle, no
configuration reaching the target keeps the clearance and the task is refused.

The angles are sampled; between samples a part's points move at most ``r dq`` (``r`` bounds their distance
from J6's axis), and a distance changes no faster than the points move, so an angle within ``dq / 2`` of a
sample ``theta_k`` has distance at most ``d(theta_k) + r dq / 2``. A refusal needs that bound below the
threshold at every sample: it is sound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from taccs.kinematics.screws import exp_twist
from taccs.planning.prechecks.clearance import (
    _MOUNTED,
    _bounding_radius,
    _coal_obstacle,
    _signed_distance,
    home_parts,
    obstacle_boxes,
)
from taccs.planning.prechecks.refusal import _fail, _name

__all__ = ["Wrist", "WristPart", "check_wrist_clearance", "wrist_parts", "wrist_poses"]

#: Spacing of the sampled arm-2 J6 angles [rad] (0.5 deg: with R20, 0.8 mm of slack between samples).
_STEP = math.radians(0.5)
#: Axes closer than this are the same line [m; for directions, the sine of their angle].
_COAXIAL = 1e-9


@dataclass(frozen=True)
class WristPart:
    """A part posed by arm-2 J6 alone once the target is fixed.

    Attributes:
        name: the part (``"R21"``).
        shape: its Coal geometry.
        home: its pose in frame 1 at home, ``M_part`` (4, 4) [m].
        reach: bound of its points' distance from J6's axis [m].
    """

    name: str
    shape: Any
    home: NDArray[np.float64]
    reach: float


@dataclass(frozen=True)
class Wrist:
    """The wrist parts (:func:`wrist_parts`), arm-2 J6's space screw ``[w; v]`` at home (6,) and ``M3^-1``
    (4, 4), the inverse of frame 3's home pose in frame 1."""

    parts: tuple[WristPart, ...]
    screw: NDArray[np.float64]
    home3_inv: NDArray[np.float64]


def _from_axis(point: NDArray[np.float64], screw: NDArray[np.float64]) -> float:
    """Distance [m] of ``point`` (3,) from the axis of the revolute ``screw`` [w; v] (unit w)."""
    w, v = screw[:3], screw[3:]
    return float(np.linalg.norm(np.cross(point - np.cross(w, v), w)))


def wrist_parts(robot: Any, home: Any = None) -> Wrist:
    """The parts of arm 2's link 5, and those of link 4 that are cylinders coaxial with arm-2 J5 (module
    docstring). ``home``: :func:`~taccs.planning.prechecks.clearance.home_parts` of the robot, if already
    computed."""
    import coal

    parts, T3_home = home_parts(robot) if home is None else home
    screws = np.asarray(robot.space_screws, dtype=float)
    j5, j6 = screws[10], screws[11]
    wrist = []
    for name, shape, k, M_part in parts:
        if k == 10:
            # J5 leaves a cylinder in place only if it turns it about the cylinder's own axis.
            coaxial = (
                isinstance(shape, coal.Cylinder)
                and np.linalg.norm(np.cross(M_part[:3, 2], j5[:3])) <= _COAXIAL
                and _from_axis(M_part[:3, 3], j5) <= _COAXIAL
            )
            if not coaxial:
                continue
        elif k != 11:
            continue
        reach = _from_axis(M_part[:3, 3], j6) + _bounding_radius(shape)
        wrist.append(WristPart(name, shape, M_part, reach))
    return Wrist(tuple(wrist), j6, np.linalg.inv(T3_home))


def wrist_poses(wrist: Wrist, target: NDArray[np.float64], q12: ArrayLike) -> NDArray[np.float64]:
    """Poses in frame 1 of the wrist parts of any configuration that reaches ``target`` (4, 4) with arm-2
    J6 at the angles ``q12`` (n,) [rad]: shape (n, parts, 4, 4) (module docstring)."""
    turn = exp_twist(wrist.screw, -np.atleast_1d(np.asarray(q12, dtype=float)))  # (n, 4, 4)
    homes = np.array([p.home for p in wrist.parts]).reshape(-1, 4, 4)
    return np.einsum("ij,njk,pkl->npil", np.asarray(target, dtype=float) @ wrist.home3_inv, turn, homes)


def check_wrist_clearance(problem: Any, robot: Any, wrist: Wrist | None = None, boxes: Any = None) -> None:
    """Refuse a target at which, at every arm-2 J6 angle in its range, a wrist part (:func:`wrist_parts`) is
    closer than the clearance threshold to an obstacle (module docstring).

    Raises:
        PlanningError: ``constraint="wrist_clearance"``, naming the parts and obstacles that block the angles
            and the largest distance bound any sampled angle leaves, in mm.
    """
    wrist = wrist_parts(robot) if wrist is None else wrist
    if not wrist.parts:
        return
    obstacles, lo, hi = obstacle_boxes(problem) if boxes is None else boxes
    target = np.asarray(problem.target, dtype=float)
    thr = float(problem.clearance_threshold)
    low, high = float(problem.joint_lower[11]), float(problem.joint_upper[11])
    n = max(2, math.ceil((high - low) / _STEP) + 1)
    angles = np.linspace(low, high, n)
    half_step = 0.5 * (high - low) / (n - 1)
    # A part's points stay within ``reach`` of J6's axis, which the turn leaves in place: its whole sweep lies
    # in the sphere of that radius about its centre's foot on the axis. Obstacles farther never matter.
    base = target @ wrist.home3_inv
    w, v = wrist.screw[:3], wrist.screw[3:]
    axis_point, axis_dir = (base @ np.append(np.cross(w, v), 1.0))[:3], base[:3, :3] @ w
    near = []
    for part in wrist.parts:
        centre = (base @ part.home)[:3, 3]
        foot = axis_point + axis_dir * float(np.dot(centre - axis_point, axis_dir))
        gap = np.linalg.norm(np.maximum(0.0, np.maximum(lo - foot, foot - hi)), axis=1)
        for i in np.flatnonzero(gap - part.reach < thr):
            if not (obstacles[i] is problem.capsule and part.name in _MOUNTED):
                near.append((part, obstacles[i].name, *_coal_obstacle(obstacles[i])))
    if not near:
        return
    index = {p.name: k for k, p in enumerate(wrist.parts)}
    blocked: dict[tuple[str, str], int] = {}
    most = -math.inf  # the largest distance bound that a sampled angle leaves
    for theta in _spread(angles):
        poses = wrist_poses(wrist, target, theta)[0]
        least, pair = math.inf, ("", "")
        for part, obs_name, shape, T_obs in near:
            d = _signed_distance(part.shape, poses[index[part.name]], shape, T_obs) + part.reach * half_step
            if d < least:
                least, pair = d, (part.name, obs_name)
        if least >= thr:
            return  # an angle near this one may keep the clearance
        most = max(most, least)
        blocked[pair] = blocked.get(pair, 0) + 1
    named = ", ".join(f"{p}-{o} at {k}" for (p, o), k in sorted(blocked.items(), key=lambda x: -x[1]))
    _fail(
        f"{_name(problem)}: at the target, every arm-2 J6 angle in [{math.degrees(low):.1f}, "
        f"{math.degrees(high):.1f}] deg leaves a wrist part (posed by J6 alone once the target is fixed) "
        f"closer than the clearance threshold {thr * 1e3:.1f} mm to an obstacle ({named} of {n} sampled "
        f"angles; the best of them leaves {most * 1e3:.1f} mm, negative if overlapping, counting what a part "
        f"can move between samples)",
        "wrist_clearance",
    )


def _spread(angles: NDArray[np.float64]) -> list[float]:
    """``angles`` in an order whose first ones spread over the whole range, so that a free angle, if any,
    comes early."""
    n = len(angles)
    order, seen = [], np.zeros(n, dtype=bool)
    stride = 1 << max(0, (n - 1).bit_length() - 1)
    while stride >= 1:
        for i in range(0, n, stride):
            if not seen[i]:
                seen[i] = True
                order.append(float(angles[i]))
        stride //= 2
    return order
