"""Pre-checks of the clearance: the end link at the target, the robot at the start (Coal's distances).

``target_clearance`` needs no configuration (the target alone fixes the end link's pose);
``start_joint_range`` and ``start_clearance`` check the start configuration.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from taccs.planning.prechecks.refusal import _fail, _name

#: Parts mounted on the capsule, not checked against it (docs/decisions.md, The capsule).
_MOUNTED = ("R1", "R2")


def _coal_obstacle(obs: Any) -> tuple[Any, NDArray[np.float64]]:
    """Coal geometry of an obstacle and its pose in frame 1 (4, 4)."""
    import coal

    T = np.eye(4)
    if hasattr(obs, "vertices"):
        verts = [np.asarray(v, dtype=float) for v in obs.vertices]
        return coal.Convex.convexHull(verts, False, ""), T
    p1, p2 = np.asarray(obs.p1, dtype=float), np.asarray(obs.p2, dtype=float)
    z = (p2 - p1) / np.linalg.norm(p2 - p1)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    T[:3, 3] = (p1 + p2) / 2
    return coal.Cylinder(float(obs.radius), float(np.linalg.norm(p2 - p1))), T


def obstacle_boxes(problem: Any) -> tuple[tuple[Any, ...], NDArray[np.float64], NDArray[np.float64]]:
    """The obstacles (the capsule last) and their axis-aligned bounding boxes ``lo, hi`` (n, 3) [m]."""
    obstacles = (*problem.obstacles, problem.capsule)
    lo, hi = np.empty((len(obstacles), 3)), np.empty((len(obstacles), 3))
    boxes = [i for i, o in enumerate(obstacles) if hasattr(o, "vertices")]
    if boxes:  # one reduction over all box vertices (fast for thousands of obstacles)
        verts = [np.asarray(obstacles[i].vertices, dtype=float) for i in boxes]
        starts = np.cumsum([0] + [len(v) for v in verts[:-1]])
        stacked = np.concatenate(verts)
        lo[boxes] = np.minimum.reduceat(stacked, starts, axis=0)
        hi[boxes] = np.maximum.reduceat(stacked, starts, axis=0)
    for i, o in enumerate(obstacles):
        if not hasattr(o, "vertices"):
            p = np.array([o.p1, o.p2], dtype=float)
            lo[i], hi[i] = p.min(axis=0) - o.radius, p.max(axis=0) + o.radius
    return obstacles, lo, hi


def home_parts(robot: Any) -> tuple[list[tuple[str, Any, int, NDArray[np.float64]]], NDArray[np.float64]]:
    """Every collision part of the robot at home: (name, Coal geometry, number of leading joints that move
    it, pose in frame 1 (4, 4)), and frame 3's home pose in frame 1 (4, 4): what the end-link and the wrist
    checks pose from the target."""
    import pinocchio as pin

    from taccs.collision.robot_envelope import robot_geometry

    geom, names, n_moving = robot_geometry(robot)
    model = robot.model
    data, gdata = model.createData(), pin.GeometryData(geom)
    pin.updateGeometryPlacements(model, data, geom, gdata, pin.neutral(model))
    pin.updateFramePlacements(model, data)
    base = data.oMf[model.getFrameId("base")]
    parts = [
        (name, g.geometry, int(k), np.asarray(base.actInv(M).homogeneous))
        for g, name, k, M in zip(geom.geometryObjects, names, n_moving, gdata.oMg, strict=True)
    ]
    return parts, np.asarray(robot.fk(np.zeros(12))[1])


def end_link_parts(robot: Any, home: Any = None) -> list[tuple[str, Any, NDArray[np.float64]]]:
    """The parts moved by all 12 joints (R22): name, Coal geometry, pose relative to frame 3 (4, 4).

    Their pose in frame 1 is ``T_3_in_1 @ T_part_in_3`` for any configuration that reaches ``T_3_in_1``.
    ``home``: :func:`home_parts` of the robot, if already computed.
    """
    parts, T3_home = home_parts(robot) if home is None else home
    T3_inv = np.linalg.inv(T3_home)
    return [(name, shape, T3_inv @ M) for name, shape, k, M in parts if k == 12]


def _signed_distance(shape_a: Any, T_a: NDArray, shape_b: Any, T_b: NDArray) -> float:
    """Coal's signed distance [m] (negative: penetration depth)."""
    import coal

    req, res = coal.DistanceRequest(), coal.DistanceResult()
    req.enable_signed_distance = True
    ta = coal.Transform3s(T_a[:3, :3].copy(), T_a[:3, 3].copy())
    tb = coal.Transform3s(T_b[:3, :3].copy(), T_b[:3, 3].copy())
    return float(coal.distance(shape_a, ta, shape_b, tb, req, res))


def _closest_obstacle(
    problem: Any, parts: list[tuple[str, Any, NDArray[np.float64]]], threshold: float, boxes: Any = None
) -> tuple[float, str, str] | None:
    """The least signed distance below ``threshold`` between posed parts and the obstacles, or None.

    Args:
        parts: (part name, Coal geometry, pose in frame 1 (4, 4)).

    Obstacles are culled by their bounding boxes against each part's bounding sphere first (10,000
    obstacles cost about a millisecond per part), then measured with Coal (negative: penetration depth).
    """
    obstacles, lo, hi = obstacle_boxes(problem) if boxes is None else boxes
    worst: tuple[float, str, str] | None = None
    for name, shape, T in parts:
        centre = T[:3, 3]
        gap = np.linalg.norm(np.maximum(0.0, np.maximum(lo - centre, centre - hi)), axis=1)
        for i in np.flatnonzero(gap - _bounding_radius(shape) < threshold):
            obs = obstacles[i]
            if obs is problem.capsule and name in _MOUNTED:
                continue
            g, T_obs = _coal_obstacle(obs)
            d = _signed_distance(shape, T, g, T_obs)
            if d < threshold and (worst is None or d < worst[0]):
                worst = (d, name, obs.name)
    return worst


def check_target_clearance(
    problem: Any, robot: Any, end_parts: list | None = None, boxes: Any = None
) -> None:
    """Refuse a target at which the end link is inside an obstacle or closer than the threshold.

    The end link's pose is fixed by the target alone (whatever the configuration), so no plan can exist.

    Raises:
        PlanningError: ``constraint="target_clearance"``, naming the part, the obstacle and the depth or
            distance against the threshold, in mm.
    """
    end_parts = end_link_parts(robot) if end_parts is None else end_parts
    target = np.asarray(problem.target, dtype=float)
    thr = float(problem.clearance_threshold)
    worst = _closest_obstacle(problem, [(n, g, target @ T_rel) for n, g, T_rel in end_parts], thr, boxes)
    if worst is not None:
        d, name, obs_name = worst
        where = (
            f"inside obstacle {obs_name} (penetration depth {-d * 1e3:.1f} mm)"
            if d < 0
            else f"{d * 1e3:.1f} mm from obstacle {obs_name}"
        )
        _fail(
            f"{_name(problem)}: at the target the end link {name} (its pose is fixed by the target "
            f"alone) is {where}; the clearance threshold is {thr * 1e3:.1f} mm",
            "target_clearance",
        )


def posed_parts(robot: Any, q12: NDArray[np.float64]) -> list[tuple[str, Any, NDArray[np.float64]]]:
    """Every collision part of the robot at ``q12``: name, Coal geometry, pose in frame 1 (4, 4)."""
    import pinocchio as pin

    from taccs.collision.robot_envelope import robot_geometry

    geom, names, _ = robot_geometry(robot)
    model = robot.model
    data, gdata = model.createData(), pin.GeometryData(geom)
    pin.framesForwardKinematics(model, data, robot.to_pinocchio_q(q12))
    pin.updateGeometryPlacements(model, data, geom, gdata)
    base = data.oMf[model.getFrameId("base")]
    return [
        (name, g.geometry, np.asarray(base.actInv(M).homogeneous))
        for g, name, M in zip(geom.geometryObjects, names, gdata.oMg, strict=True)
    ]


def _bounding_radius(shape: Any) -> float:
    import coal

    if isinstance(shape, coal.Cylinder):
        return math.hypot(float(shape.radius), float(shape.halfLength))
    if isinstance(shape, coal.Box):
        return float(np.linalg.norm(shape.halfSide))
    return float("inf")  # unknown shape: no culling


def check_start(problem: Any, robot: Any, reference: Any = None, boxes: Any = None) -> None:
    """Refuse a start configuration outside the joint ranges or closer to an obstacle than the threshold.

    Args:
        reference: an object with ``distance(q12)`` returning Coal's exact clearance (a
            ``ReferenceModel``); ``None``: the robot's parts at the start, culled against the obstacles'
            bounding boxes and measured with Coal (fast for many obstacles).

    Raises:
        PlanningError: ``constraint="start_joint_range"`` (the joint, its angle and range in deg) or
            ``"start_clearance"`` (the part, the obstacle and the distance in mm).
    """
    q = np.asarray(problem.q_start, dtype=float)
    lower, upper = np.asarray(problem.joint_lower, float), np.asarray(problem.joint_upper, float)
    bad = np.flatnonzero(~np.isfinite(q) | (q < lower) | (q > upper))
    if bad.size:
        j = int(bad[0])
        _fail(
            f"{_name(problem)}: start joint {j + 1} is at {math.degrees(q[j]):.3f} deg, outside its range "
            f"[{math.degrees(lower[j]):.3f}, {math.degrees(upper[j]):.3f}] deg",
            "start_joint_range",
        )
    thr = float(problem.clearance_threshold)
    if reference is not None:
        res = reference.distance(q)
        worst = None if res.distance >= thr else (res.distance, *(getattr(res, "pair", None) or ("?", "?")))
    else:
        worst = _closest_obstacle(problem, posed_parts(robot, q), thr, boxes)
    if worst is not None:
        d, part, obs_name = worst
        pair_txt = f" ({part}-{obs_name})"
        state = "in collision" if d <= 0 else f"{d * 1e3:.1f} mm from an obstacle"
        _fail(
            f"{_name(problem)}: the start configuration is {state}{pair_txt}; the clearance threshold is "
            f"{thr * 1e3:.1f} mm",
            "start_clearance",
        )
