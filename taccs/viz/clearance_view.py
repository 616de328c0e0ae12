"""The minimum-distance pair the viewer draws as the clearance segment.

The distances are Coal's exact distances between the true shapes (the URDF's collision primitives, the
obstacles' polytopes and cylinders, and the capsule), not the planner's envelope model: the viewer shows what
the robot really clears. R1 and R2 are mounted on the capsule and are not checked against it
(docs/decisions.md, The capsule). Self-distance between the arms is not drawn.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from taccs.viz.robot_model import RobotDrawing, frame_z_along

#: Parts mounted on the capsule, not checked against it (docs/decisions.md, The capsule).
MOUNTED_ON_CAPSULE = ("R1", "R2")


@dataclass(frozen=True)
class ClosestPair:
    """The minimum-distance robot-obstacle pair at each sample.

    Attributes:
        distance: shape (n,) [m] (negative when Coal reports penetration).
        part: robot part name at each sample, length n.
        obstacle: obstacle name at each sample, length n.
        p_robot: closest point on the part, shape (n, 3) [m], frame 1.
        p_obstacle: closest point on the obstacle, shape (n, 3) [m], frame 1.
    """

    distance: np.ndarray
    part: tuple[str, ...]
    obstacle: tuple[str, ...]
    p_robot: np.ndarray
    p_obstacle: np.ndarray


def _coal_obstacle(obs: Any):
    import coal

    if hasattr(obs, "faces"):
        pts = coal.StdVec_Vec3s()
        for p in np.asarray(obs.vertices, dtype=float):
            pts.append(p)
        return coal.Convex.convexHull(pts, False, ""), coal.Transform3s()
    p1, p2 = np.asarray(obs.p1, float), np.asarray(obs.p2, float)
    T = frame_z_along(p1, p2)
    return coal.Cylinder(float(obs.radius), float(np.linalg.norm(p2 - p1))), coal.Transform3s(
        T[:3, :3], T[:3, 3]
    )


def closest_pairs(
    robot: RobotDrawing, case: Any, q: np.ndarray, parts_T: np.ndarray | None = None
) -> ClosestPair:
    """Minimum robot-obstacle distance and its closest points at each configuration (Coal, exact shapes).

    Args:
        robot: the robot drawing (its Coal collision geometries).
        case: the ``Case`` (``obstacles``, ``capsule``).
        q: joint angles, shape (n, 12) [rad].
        parts_T: the parts' poses from ``robot.placements(q)[0]``, shape (n, n_parts, 4, 4), if already known.

    Returns:
        The :class:`ClosestPair` of every sample.
    """
    import coal

    if parts_T is None:
        parts_T = robot.placements(q)[0]
    shapes = robot.coal_geometries()
    obstacles = [(o.name, *_coal_obstacle(o)) for o in (*case.obstacles, case.capsule)]
    pairs = [
        (j, k)
        for j, part in enumerate(robot.parts)
        for k, (oname, _, _) in enumerate(obstacles)
        if not (oname == "capsule" and part.name in MOUNTED_ON_CAPSULE)
    ]
    n = parts_T.shape[0]
    dist = np.empty(n)
    p_r, p_o = np.empty((n, 3)), np.empty((n, 3))
    part_names: list[str] = []
    obs_names: list[str] = []
    req = coal.DistanceRequest()
    # Coal's distance is one call per pair; a replay has a few hundred samples x ~280 pairs.
    for i in range(n):
        tf_parts = [coal.Transform3s(T[:3, :3], T[:3, 3]) for T in parts_T[i]]
        best = (np.inf, -1, -1, None, None)
        for j, k in pairs:
            res = coal.DistanceResult()
            d = coal.distance(shapes[j], tf_parts[j], obstacles[k][1], obstacles[k][2], req, res)
            if d < best[0]:
                best = (d, j, k, np.array(res.getNearestPoint1()), np.array(res.getNearestPoint2()))
        dist[i], j, k, p_r[i], p_o[i] = best
        part_names.append(robot.parts[j].name)
        obs_names.append(obstacles[k][0])
    return ClosestPair(
        distance=dist, part=tuple(part_names), obstacle=tuple(obs_names), p_robot=p_r, p_obstacle=p_o
    )
