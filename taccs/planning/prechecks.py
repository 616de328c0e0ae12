"""Pre-checks: refuse, before any search, a task that cannot have a solution (docs/decisions.md, Pre-checks).

Each check takes milliseconds and names the cause with numbers; a failed check raises
:class:`taccs.errors.PlanningError` whose ``.constraint`` names the check:

================  ==========================================================================================
``reach``         the target's distance from arm 1's shoulder exceeds the robot's reach (a sound bound: the
                  sum of the link lengths between successive joint axes)
``target_clearance``  the end link (R22), whose pose the target fixes alone, is inside an obstacle or closer
                  to one than the clearance threshold (Coal's exact distance, penetration depth inside)
``start_joint_range``  a start joint outside its range
``start_clearance``  the start configuration is closer to an obstacle than the threshold (Coal)
``frame2_ik``     no frame-2 pose in the bounds box has an IK solution for both arms within the joint ranges:
                  first a sound test (the box is out of arm 1's reach, or too far from the target for arm 2),
                  then a seeded batch of sampled poses
``T_max``         T_max is below a lower bound of the time any target configuration needs: the end effector
                  must travel the distance (and turn the angle) between its start and target poses, and the
                  joints' speed and acceleration limits bound how far they can move it within T_max
================  ==========================================================================================

Only ``frame2_ik``'s sampled stage can refuse a task that has a solution (a feasible region too small for
:data:`FRAME2_SAMPLES` uniform samples to hit); the planners' own swarms would then almost surely miss it too.

The checks read only the attributes shared by :class:`taccs.case.Case` and the planner's problem type
(``target, q_start, bounds, joint_lower, joint_upper, v_max, a_max, T_max, clearance_threshold, obstacles,
capsule``) plus an explicit robot, so they work for either.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from taccs.errors import PlanningError

__all__ = [
    "FRAME2_SAMPLES",
    "RobotReach",
    "check_frame2_ik",
    "check_reach",
    "check_start",
    "check_t_max",
    "check_target_clearance",
    "robot_reach",
    "run_prechecks",
]

#: Frame-2 poses sampled by :func:`check_frame2_ik` (batched IK in chunks of 512, about 30 ms in all).
FRAME2_SAMPLES = 2048
#: Seed of that sample: the check is deterministic.
FRAME2_SEED = 12345
#: Parts mounted on the capsule, not checked against it (docs/decisions.md, The capsule).
_MOUNTED = ("R1", "R2")


@dataclass(frozen=True)
class RobotReach:
    """Distances of the robot that bound what it can reach (from its joint axes at home).

    Attributes:
        shoulder: arm 1's shoulder point (J1 meets J2) in frame 1, shape (3,) [m].
        reach1: largest distance from arm 1's shoulder to frame 2's origin [m].
        base2_to_shoulder2: distance from frame 2's origin to arm 2's shoulder [m].
        reach2: largest distance from arm 2's shoulder to frame 3's origin [m].
        lever: for each of the 12 joints, a bound of the distance from its axis to frame 3's origin in any
            configuration, shape (12,) [m].
    """

    shoulder: NDArray[np.float64]
    reach1: float
    base2_to_shoulder2: float
    reach2: float
    lever: NDArray[np.float64]

    @property
    def total(self) -> float:
        """Largest distance from arm 1's shoulder to frame 3's origin [m]."""
        return self.reach1 + self.base2_to_shoulder2 + self.reach2


def _arm_reach(geometry: Any) -> float:
    """Largest |end - shoulder| of one arm: J3 alone sets |wrist - shoulder| (a rotation about J3's axis)."""
    axis3, point3 = geometry.axes[2], geometry.points[2]

    def radial_axial(p: NDArray[np.float64]) -> tuple[float, float]:
        d = p - point3
        axial = float(d @ axis3)
        return float(np.linalg.norm(d - axial * axis3)), axial

    rho_r, h_r = radial_axial(geometry.shoulder)
    rho_w, h_w = radial_axial(geometry.wrist)
    wrist_reach = math.hypot(rho_r + rho_w, h_w - h_r)
    return wrist_reach + float(np.linalg.norm(geometry.home[:3, 3] - geometry.wrist))


def robot_reach(robot: Any) -> RobotReach:
    """The reach bounds of a :class:`taccs.kinematics.robot.Robot` (a few microseconds)."""
    g1, g2 = robot.arm1.geometry, robot.arm2.geometry
    reach1, reach2 = _arm_reach(g1), _arm_reach(g2)
    base2 = float(np.linalg.norm(g2.shoulder))  # arm 2's geometry is in frame 2
    # Lever of joint j: a point on its axis and frame 3's origin are at most the chain's length apart
    # (points on successive axes are fixed in one link, so their distances never change). The joints'
    # frame origins at home lie on their axes.
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    base = data.oMf[model.getFrameId("base")]
    jids = [model.getJointId(name) for name in robot.joint_names]
    axis_pts = [np.asarray(base.actInv(data.oMi[j]).translation) for j in jids]
    _, T3_home = robot.fk(np.zeros(12))
    pts = np.array([*axis_pts, np.asarray(T3_home)[:3, 3]])  # 12 axis points, then frame 3 at home
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)  # (12,)
    lever = np.array([seg[j:].sum() for j in range(12)])
    return RobotReach(np.asarray(g1.shoulder, dtype=float), reach1, base2, reach2, lever)


def _fail(message: str, constraint: str) -> None:
    raise PlanningError(f"pre-check {constraint}: {message}", constraint=constraint)


def _name(problem: Any) -> str:
    return f"case {getattr(problem, 'name', '?')}"


# ----------------------------------------------------------------------------------------------------- reach
def check_reach(problem: Any, robot: Any, reach: RobotReach | None = None) -> None:
    """Refuse a target farther from arm 1's shoulder than the robot can reach.

    Raises:
        PlanningError: ``constraint="reach"``, with the distance and the reach in mm.
    """
    reach = reach or robot_reach(robot)
    p3 = np.asarray(problem.target, dtype=float)[:3, 3]
    d = float(np.linalg.norm(p3 - reach.shoulder))
    if d > reach.total:
        _fail(
            f"{_name(problem)}: the target is {d * 1e3:.1f} mm from arm 1's shoulder, beyond the robot's "
            f"reach of {reach.total * 1e3:.1f} mm (arm 1 {reach.reach1 * 1e3:.1f} mm + "
            f"{reach.base2_to_shoulder2 * 1e3:.1f} mm + arm 2 {reach.reach2 * 1e3:.1f} mm)",
            "reach",
        )


# ------------------------------------------------------------------------------------------ end link, start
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


def end_link_parts(robot: Any) -> list[tuple[str, Any, NDArray[np.float64]]]:
    """The parts moved by all 12 joints (R22): name, Coal geometry, pose relative to frame 3 (4, 4).

    Their pose in frame 1 is ``T_3_in_1 @ T_part_in_3`` for any configuration that reaches ``T_3_in_1``.
    """
    import pinocchio as pin

    from taccs.collision.robot_envelope import robot_geometry

    geom, names, n_moving = robot_geometry(robot)
    model = robot.model
    data, gdata = model.createData(), pin.GeometryData(geom)
    q0 = pin.neutral(model)
    pin.updateGeometryPlacements(model, data, geom, gdata, q0)
    pin.updateFramePlacements(model, data)
    base = data.oMf[model.getFrameId("base")]
    _, T3_home = robot.fk(np.zeros(12))
    T3_inv = np.linalg.inv(np.asarray(T3_home))
    out = []
    for g, name, k, M in zip(geom.geometryObjects, names, n_moving, gdata.oMg, strict=True):
        if int(k) == 12:
            T_in_1 = np.asarray(base.actInv(M).homogeneous)
            out.append((name, g.geometry, T3_inv @ T_in_1))
    return out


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


# ------------------------------------------------------------------------------------------------ frame 2
def check_frame2_ik(
    problem: Any, robot: Any, reach: RobotReach | None = None, n_samples: int = FRAME2_SAMPLES
) -> None:
    """Refuse a bounds box in which no frame-2 pose has an IK solution for both arms in the joint ranges.

    Sound stage: the box's nearest point to arm 1's shoulder is beyond arm 1's reach, or its nearest point
    to the target is farther than arm 2 can reach. Sampled stage: ``n_samples`` seeded uniform poses in the
    box, one batched IK.

    Raises:
        PlanningError: ``constraint="frame2_ik"``, with the distances or the sample size.
    """
    reach = reach or robot_reach(robot)
    bounds = np.asarray(problem.bounds, dtype=float)
    lo, hi = bounds[:3, 0], bounds[:3, 1]
    p3 = np.asarray(problem.target, dtype=float)[:3, 3]
    near_shoulder = float(np.linalg.norm(reach.shoulder - np.clip(reach.shoulder, lo, hi)))
    if near_shoulder > reach.reach1:
        _fail(
            f"{_name(problem)}: the bounds box of (dx, dy, dz) is {near_shoulder * 1e3:.1f} mm from arm 1's "
            f"shoulder at its nearest, beyond arm 1's reach of {reach.reach1 * 1e3:.1f} mm",
            "frame2_ik",
        )
    arm2 = reach.base2_to_shoulder2 + reach.reach2
    near_target = float(np.linalg.norm(p3 - np.clip(p3, lo, hi)))
    if near_target > arm2:
        _fail(
            f"{_name(problem)}: the bounds box of (dx, dy, dz) is {near_target * 1e3:.1f} mm from the "
            f"target at its nearest, beyond arm 2's reach of {arm2 * 1e3:.1f} mm",
            "frame2_ik",
        )
    from taccs.kinematics.pose import frame2_pose

    rng = np.random.default_rng(FRAME2_SEED)
    lower, upper = np.asarray(problem.joint_lower, float), np.asarray(problem.joint_upper, float)
    target = np.asarray(problem.target, dtype=float)
    n_any = 0
    chunk = 512  # a feasible box is usually confirmed by the first chunk
    for start in range(0, n_samples, chunk):
        x = bounds[:, 0] + rng.random((min(chunk, n_samples - start), 6)) * (bounds[:, 1] - bounds[:, 0])
        q, valid = robot.ik_batch(frame2_pose(x), target)
        with np.errstate(invalid="ignore"):
            inside = valid & np.all((q >= lower) & (q <= upper), axis=-1)
        if inside.any():
            return
        n_any += int(valid.any(axis=1).sum())
    _fail(
        f"{_name(problem)}: none of {n_samples} frame-2 poses sampled uniformly in the bounds box has an "
        f"IK solution for both arms within the joint ranges ({n_any} have one within the URDF's limits); "
        "widen the bounds (scripts/feasible_space.py proposes a box) or the joint ranges",
        "frame2_ik",
    )


# ------------------------------------------------------------------------------------------------- T_max
def _rotation_angle(R: NDArray[np.float64]) -> float:
    return float(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))


def min_time_bound(problem: Any, robot: Any, reach: RobotReach | None = None) -> float:
    """A lower bound [s] of T_A1 + T_A2 for ANY configuration reaching the target.

    Over a quintic of duration T a joint moves at most ``min(8 v T / 15, sqrt(3) a T^2 / 10)`` (Eq. 9's
    peaks). Frame 3's origin then moves at most ``sum_j lever_j |dq_j|`` and turns at most ``sum_j |dq_j|``,
    which must cover the distance and the angle between its start and target poses. The bound is the least
    T_A1 + T_A2 (bisection, each arm's share scanned on an interval grid with the bound's monotonicity, so
    it never exceeds the true least time).
    """
    reach = reach or robot_reach(robot)
    _, T3_start = robot.fk(np.asarray(problem.q_start, dtype=float))
    target = np.asarray(problem.target, dtype=float)
    dist = float(np.linalg.norm(target[:3, 3] - np.asarray(T3_start)[:3, 3]))
    angle = _rotation_angle(np.asarray(T3_start)[:3, :3].T @ target[:3, :3])
    v = np.asarray(problem.v_max, dtype=float)
    a = np.asarray(problem.a_max, dtype=float)
    lever = reach.lever

    def stroke(T: NDArray[np.float64], j: slice) -> NDArray[np.float64]:
        """(len(T), 6) largest |dq| of arm j's joints in time T."""
        T = T[:, None]
        # 1 + 1e-6: the planners accept peaks up to the limits' relative tolerance
        return (1.0 + 1e-6) * np.minimum(8.0 * v[j] * T / 15.0, math.sqrt(3.0) * a[j] * T**2 / 10.0)

    arms = (slice(0, 6), slice(6, 12))

    def feasible(total: float, n: int = 256) -> bool:
        edges = np.linspace(0.0, total, n + 1)
        a1_hi, a2_hi = edges[1:], total - edges[:-1]  # on [e_k, e_k+1]: T_A1 <= e_k+1, T_A2 <= total - e_k
        s1, s2 = stroke(a1_hi, arms[0]), stroke(a2_hi, arms[1])
        move = s1 @ lever[:6] + s2 @ lever[6:]
        turn = s1.sum(axis=1) + s2.sum(axis=1)
        return bool(np.any((move >= dist) & (turn >= angle)))

    if dist == 0.0 and angle == 0.0:
        return 0.0
    lo, hi = 0.0, 1.0
    while not feasible(hi):
        lo, hi = hi, 2.0 * hi
        if hi > 1e7:
            return float("inf")
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if feasible(mid) else (mid, hi)
    return lo


def check_t_max(problem: Any, robot: Any, reach: RobotReach | None = None) -> None:
    """Refuse a T_max below :func:`min_time_bound`.

    Raises:
        PlanningError: ``constraint="T_max"``, with T_max and the bound in s.
    """
    bound = min_time_bound(problem, robot, reach)
    t_max = float(problem.T_max)
    if t_max < bound:
        _fail(
            f"{_name(problem)}: T_max = {t_max:g} s, but any motion to the target needs at least "
            f"{bound:.3f} s at these joint speed and acceleration limits (frame 3 must travel from its start "
            "pose to the target)",
            "T_max",
        )


# ------------------------------------------------------------------------------------------------- all
def run_prechecks(problem: Any, robot: Any = None, models: Any = None) -> None:
    """Run every pre-check, cheapest first; return None or raise the first failure.

    Args:
        problem: a :class:`taccs.case.Case` or any object with the attributes named in the module docstring.
        robot: the :class:`taccs.kinematics.robot.Robot`; default ``problem.robot``.
        models: optional; ``models.reference`` (or ``models`` itself, if it has ``distance``) is used for the
            start clearance, else ``problem.reference_model`` if present, else the convenience function.

    Raises:
        PlanningError: ``.constraint`` one of ``reach``, ``target_clearance``, ``start_joint_range``,
            ``start_clearance``, ``frame2_ik``, ``T_max``.
    """
    robot = robot if robot is not None else getattr(problem, "robot", None)
    if robot is None:
        raise ValueError(f"{_name(problem)}: the pre-checks need a robot (load the case with its robot)")
    reach = robot_reach(robot)
    check_reach(problem, robot, reach)
    check_t_max(problem, robot, reach)
    check_frame2_ik(problem, robot, reach)
    boxes = obstacle_boxes(problem)  # shared by the two clearance checks
    check_target_clearance(problem, robot, boxes=boxes)
    reference = getattr(models, "reference", None) if models is not None else None
    if reference is None and models is not None and hasattr(models, "distance"):
        reference = models
    check_start(problem, robot, reference, boxes=boxes)
