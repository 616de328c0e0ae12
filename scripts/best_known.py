"""An independent reference optimum per case: the best-known F (Table 4's T + Path) and Eq. 11's f_b1.

This search shares nothing with ``taccs.planning``. It reads the case file (``taccs.case.load_case``), uses
the robot's Pinocchio model for forward kinematics and Jacobians, its own Coal geometry model for the exact
distances (robot collision geometry from the URDF, the case's obstacles as Coal shapes), and the project's
analytic IK only to produce starting points. The problem is the one of the README ("Planning") and
docs/decisions.md: choose the 12 target joint angles ``q_T`` with

* frame 3 at the case's target pose, frame 2's position and Eq. 2 angles within ``bounds``;
* every joint within ``[joint_lower, joint_upper]`` (straight joint-space motions, no wrap-around);
* arm 1 moves first (arm 2 held at its start), then arm 2 (arm 1 held at its target), each on the quintic
  time scaling of Eq. 9 in its closed-form minimum time
  ``T_arm = max_j max(15 |d_j| / (8 v_j), sqrt(10 |d_j| / (sqrt(3) a_j)))`` with ``T_A1 + T_A2 <= T_max``;
* exact (Coal) robot-obstacle distance ``>= clearance_threshold`` and self-distance ``> 0`` (the project's
  self pairs) at dense samples of both straight motions (max joint step ``--verify-step``, then 4x denser);

minimising ``F = T_A1 + T_A2 + sum_j |q_T - q_start|`` (``--objectives F``), or Eq. 11's
``f_b1 = sqrt(sum_j q_T,j^2)`` with the clearance (a) at the target only (``fb1_target``) or (b) along both
motions (``fb1_motion``).

Routes (each result says which one found it):

1. ``sample``: ``--samples`` random frame-2 poses in the box (uniform rotations within the angle bounds),
   every IK branch pair, ranked by the objective in closed form; the best distinct candidates that pass a
   coarse clearance screen become starts.
2. ``slsqp``: SLSQP in joint space (12 joints plus epigraph variables, so the objective is linear and the
   times are smooth constraints) with the frame-3 pose as 6 equality residuals (Pinocchio's log6 of the pose
   error, with its Jacobian), frame-2 box inequalities, and one clearance inequality per motion sample (the
   least exact Coal distance over the robot-obstacle pairs, its gradient from the witness points and the
   joint Jacobians; the same for the self pairs). Samples where the dense check finds a violation are added
   and the solve is repeated.
3. ``de``: scipy's differential evolution over the six frame-2 variables (the value of a pose is its best
   IK branch pair that passes the coarse screen), its best pose polished by SLSQP.
4. ``hop``: basin hopping from the incumbent: arm-1 joints perturbed, arm 2 by IK on every branch, SLSQP.
5. ``candidate`` (``--candidates``): the target ``q_target`` of plan files (``taccs.plan/1`` or ``/2``, read
   here with ``json``, nothing imported from ``taccs.planning``) of the case the plan names. Each is first
   verified from scratch exactly like a reported optimum (below) and, if it passes, kept as found as it is;
   then it is a start of SLSQP (not of DE; hops start from it when it is the incumbent). The
   JSON entry lists every candidate's own check (``candidates``) and, when the best came from one, its file
   (``candidate_file``). Candidates run first in each objective and are not cut by ``--time-budget``.

Every reported optimum is re-verified from scratch: FK residual < 1e-9 (position [m] and rotation [rad]),
joint limits, the frame-2 box, times and F recomputed from the closed forms, and Coal distances at dense
samples of both motions (``--verify-step`` and 4x denser), with this script's model and with the project's
``taccs.collision.reference`` model as a second opinion.

Example (about 3-4 minutes per case on one core)::

    OPENBLAS_NUM_THREADS=1 python scripts/best_known.py --out docs/results/best_known.json
    python scripts/best_known.py --cases configs/case1.yaml --samples 4000 --starts 4 --de-iter 0 --hops 0
    python scripts/best_known.py --cases configs/scenes/sceneC_under_shelf.yaml --objectives F \
        --candidates plan.json --merge --out docs/results/best_known.json
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import coal
import numpy as np
import pinocchio as pin
import scipy
import scipy.stats
from numpy.typing import NDArray
from scipy.optimize import differential_evolution, minimize
from scipy.spatial.transform import Rotation

from taccs.case import load_case
from taccs.obstacles import BoxObstacle, CylinderObstacle

_REPO = Path(__file__).resolve().parents[1]
_DEFAULT_CASES = [
    str(_REPO / "configs" / "case1.yaml"),
    str(_REPO / "configs" / "case2.yaml"),
    *sorted(str(p) for p in (_REPO / "configs" / "scenes").glob("*.yaml")),
]
DEG = math.pi / 180.0
OBJECTIVES = ("F", "fb1_target", "fb1_motion")
#: Frames 1, 2, 3 of the URDF (README, Conventions).
FRAMES = ("base", "arm1_ee", "arm2_ee")
#: Parts closer than this to the capsule at home are mounted on it and not checked against it [m].
MOUNT_TOL = 1e-6
#: Two local optima within this of each other in the objective count as the same optimum.
SAME_TOL = 1e-4


def log(msg: str) -> None:
    """Progress on stderr."""
    print(msg, file=sys.stderr, flush=True)


# ------------------------------------------------------------------------------------------- timing and F
def arm_times(d: NDArray[np.float64], v: NDArray[np.float64], a: NDArray[np.float64]) -> NDArray[np.float64]:
    """Closed-form least quintic duration [s] of each row of joint strokes ``d`` (..., 6) [rad]."""
    d = np.abs(d)
    return np.maximum(15.0 * d / (8.0 * v), np.sqrt(10.0 * d / (math.sqrt(3.0) * a))).max(axis=-1)


@dataclass(frozen=True)
class Limits:
    """The case's numbers this search needs, in SI (shapes (12,) unless said)."""

    q_start: NDArray[np.float64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    v: NDArray[np.float64]
    a: NDArray[np.float64]
    T_max: float
    threshold: float
    bounds: NDArray[np.float64]  # (6, 2): dx, dy, dz [m], alpha, beta, gamma [rad]
    target: NDArray[np.float64]  # (4, 4) T_3_in_1

    @classmethod
    def of(cls, case: Any) -> Limits:
        return cls(
            np.array(case.q_start, float),
            np.array(case.joint_lower, float),
            np.array(case.joint_upper, float),
            np.array(case.v_max, float),
            np.array(case.a_max, float),
            float(case.T_max),
            float(case.clearance_threshold),
            np.array(case.bounds, float),
            np.array(case.target, float),
        )

    def times(self, q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """T_A1, T_A2 [s] of target(s) ``q`` (..., 12)."""
        d = q - self.q_start
        return (
            arm_times(d[..., :6], self.v[:6], self.a[:6]),
            arm_times(d[..., 6:], self.v[6:], self.a[6:]),
        )

    def F(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """Table 4's F = T_A1 + T_A2 + Path [s + rad] of target(s) ``q`` (..., 12)."""
        t1, t2 = self.times(q)
        return t1 + t2 + np.abs(q - self.q_start).sum(axis=-1)

    def fb1(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """Eq. 11's f_b1 = |q_T| [rad]."""
        return np.sqrt((np.asarray(q) ** 2).sum(axis=-1))

    def value(self, objective: str, q: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.F(q) if objective == "F" else self.fb1(q)

    def angle_bounds_bite(self) -> bool:
        """Whether the Eq. 2 angle rows narrow the rotations (alpha, gamma in +-180, beta in +-90 do not)."""
        b = self.bounds
        full = (b[3, 0] <= -math.pi) & (b[3, 1] >= math.pi) & (b[5, 0] <= -math.pi) & (b[5, 1] >= math.pi)
        return not (full and b[4, 0] <= -math.pi / 2 and b[4, 1] >= math.pi / 2)


def eq2_angles(R: NDArray[np.float64]) -> NDArray[np.float64]:
    """(alpha, beta, gamma) [rad] with R = Rz(alpha) Ry(beta) Rx(gamma) (Eq. 2), via Pinocchio's rpy."""
    roll, pitch, yaw = pin.rpy.matrixToRpy(np.asarray(R, float))
    return np.array([yaw, pitch, roll])


# ------------------------------------------------------------------------------------ the exact model
def _collision_names(urdf: Path) -> dict[str, str]:
    """Pinocchio geometry name ``<link>_<i>`` -> the URDF ``<collision name>`` (the part, e.g. R5)."""
    out = {}
    for link in ET.parse(urdf).getroot().findall("link"):
        for i, col in enumerate(link.findall("collision")):
            out[f"{link.get('name')}_{i}"] = col.get("name") or f"{link.get('name')}_{i}"
    return out


def _obstacle_shape(obs: Any) -> tuple[coal.CollisionGeometry, pin.SE3]:
    if isinstance(obs, BoxObstacle):
        pts = [np.asarray(v, float) for v in obs.vertices]
        return coal.Convex.convexHull(pts, False, ""), pin.SE3.Identity()
    if isinstance(obs, CylinderObstacle):
        p1, p2 = np.asarray(obs.p1, float), np.asarray(obs.p2, float)
        z = (p2 - p1) / np.linalg.norm(p2 - p1)
        # Coal cylinders are centred on their local z axis: any frame with z along the axis will do.
        R = Rotation.align_vectors([z], [[0.0, 0.0, 1.0]])[0].as_matrix()
        return coal.Cylinder(float(obs.radius), float(np.linalg.norm(p2 - p1))), pin.SE3(R, (p1 + p2) / 2)
    raise TypeError(f"obstacle {getattr(obs, 'name', obs)!r}: unsupported kind {type(obs).__name__}")


def _project_self_pairs(case: Any) -> tuple[tuple[str, str], ...]:
    """The project's self-collision pairs (part names), from taccs.collision.reference."""
    from taccs.collision import reference

    cls = getattr(reference, "ReferenceModel", None)
    if cls is not None and hasattr(cls, "for_problem"):
        return tuple(cls.for_problem(case.robot, case).self_pairs)
    return tuple(reference.reference_model(case).self_pairs)


class ExactModel:
    """Pinocchio + Coal model of one case, built here (not taken from the project's collision package).

    Attributes:
        model, data: the robot's Pinocchio model (12 revolute joints in q12 order).
        geom, gdata: robot collision objects first, then the obstacles (capsule last).
        pairs: (P, 2) geometry indices, robot-obstacle pairs first (``n_obs_pairs``), then the self pairs.
        pair_names: (part, obstacle or part) per pair.
    """

    def __init__(self, case: Any) -> None:
        robot = case.robot
        if robot is None:
            from taccs.kinematics.robot import load_robot

            robot = load_robot(case.robot_path)
        self.model = robot.model
        self.data = self.model.createData()
        m = self.model
        if m.nq != 12 or [m.joints[j].idx_q for j in range(1, m.njoints)] != list(range(12)):
            raise ValueError(f"{case.robot_path}: expected 12 revolute joints in chain order")
        self.fids = [m.getFrameId(f) for f in FRAMES]
        pin.framesForwardKinematics(m, self.data, np.zeros(12))
        self.T_1_in_world = self.data.oMf[self.fids[0]].copy()
        geom = pin.buildGeomFromUrdf(m, str(robot.urdf_path), pin.COLLISION)
        names = _collision_names(Path(robot.urdf_path))
        self.part_names = [names[g.name] for g in geom.geometryObjects]
        n_robot = len(self.part_names)
        obstacles = (*case.obstacles, case.capsule)
        self.obstacle_names = [o.name for o in obstacles]
        world_1 = self.T_1_in_world
        for obs in obstacles:
            shape, placement = _obstacle_shape(obs)
            geom.addGeometryObject(pin.GeometryObject(obs.name, 0, 0, world_1 * placement, shape))
        # Robot-obstacle pairs, except parts mounted on the capsule (touching it at home).
        probe = pin.GeometryData(geom)
        cap = n_robot + len(obstacles) - 1
        pin.updateGeometryPlacements(m, self.data, geom, probe, np.zeros(12))
        pairs, pair_names = [], []
        self.mounted = []
        for i in range(n_robot):
            for j, name in enumerate(self.obstacle_names):
                if n_robot + j == cap:
                    req, res = coal.DistanceRequest(), coal.DistanceResult()
                    d = coal.distance(
                        geom.geometryObjects[i].geometry,
                        coal.Transform3s(probe.oMg[i].rotation, probe.oMg[i].translation),
                        geom.geometryObjects[cap].geometry,
                        coal.Transform3s(probe.oMg[cap].rotation, probe.oMg[cap].translation),
                        req,
                        res,
                    )
                    if d <= MOUNT_TOL:
                        self.mounted.append(self.part_names[i])
                        continue
                pairs.append((i, n_robot + j))
                pair_names.append((self.part_names[i], name))
        self.n_obs_pairs = len(pairs)
        index = {n: i for i, n in enumerate(self.part_names)}
        self.self_pair_names = _project_self_pairs(case)
        for a, b in self.self_pair_names:
            pairs.append((index[a], index[b]))
            pair_names.append((a, b))
        for a, b in pairs:
            geom.addCollisionPair(pin.CollisionPair(int(a), int(b)))
        self.geom, self.gdata = geom, pin.GeometryData(geom)
        self.pairs = np.array(pairs, dtype=np.intp)
        self.pair_names = pair_names
        self.n_robot = n_robot
        self.joint_of = np.array([g.parentJoint for g in geom.geometryObjects], dtype=np.intp)
        self._reach = self._joint_reach()
        # Which joints move each pair's geometry relative to the other: (P, 12) 0/1 masks.
        moved = np.zeros((len(pairs), 12))
        for k, (a, b) in enumerate(pairs):
            ja, jb = self.joint_of[a], self.joint_of[b]
            lo, hi = sorted((ja, jb)) if b < n_robot else (0, ja)
            moved[k, lo:hi] = 1.0
        self._pair_moved = moved

    def _joint_reach(self) -> NDArray[np.float64]:
        """r_j (12,) [m]: a bound on the distance of every point that joint j moves from joint j's origin.

        Between two configurations on a straight joint-space segment a point moves at most
        ``sum_j |dq_j| r_j``; so a pair's distance falls by at most that much (both parts moving: the sum of
        both bounds, taken here as the bound over the joints between them, each with its own reach).
        """
        m = self.model
        reach = np.zeros(12)
        # Offsets of each joint from its parent (fixed, whatever q) and each geometry's bounding sphere.
        off = [float(np.linalg.norm(m.jointPlacements[j].translation)) for j in range(m.njoints)]
        spheres = []
        for g in self.geom.geometryObjects[: self.n_robot]:
            g.geometry.computeLocalAABB()
            c = g.placement.act(np.asarray(g.geometry.aabb_center, float))
            spheres.append((g.parentJoint, float(np.linalg.norm(c)) + float(g.geometry.aabb_radius)))
        for j in range(1, 13):
            best = 0.0
            for pj, rad in spheres:
                if pj < j:
                    continue
                # from joint j's origin down the chain to joint pj, then to the far side of the sphere
                best = max(best, sum(off[k] for k in range(j + 1, pj + 1)) + rad)
            reach[j - 1] = best
        return reach

    # ------------------------------------------------------------------------------------------- kinematics
    def frames(self, q: NDArray[np.float64]) -> tuple[pin.SE3, pin.SE3]:
        """Frame 2 and frame 3 in frame 1 for one configuration (12,) [rad]."""
        pin.framesForwardKinematics(self.model, self.data, q)
        inv = self.T_1_in_world.inverse()
        return inv * self.data.oMf[self.fids[1]], inv * self.data.oMf[self.fids[2]]

    def pose_error(self, q: NDArray[np.float64], target: pin.SE3) -> tuple[NDArray, NDArray]:
        """6 residuals log6(target^-1 T_3(q)) ([v; w], m and rad) and their Jacobian (6, 12)."""
        m, d = self.model, self.data
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        M3 = self.T_1_in_world.inverse() * d.oMf[self.fids[2]]
        E = target.inverse() * M3
        err = pin.log6(E).vector
        J = pin.getFrameJacobian(m, d, self.fids[2], pin.LOCAL)
        return err, pin.Jlog6(E) @ J

    def frame2_position(self, q: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
        """Frame-2 origin in frame 1 (3,) [m] and its Jacobian (3, 12); call after :meth:`pose_error`."""
        m, d = self.model, self.data
        R1 = self.T_1_in_world.rotation
        p = self.T_1_in_world.inverse().act(d.oMf[self.fids[1]].translation)
        J = pin.getFrameJacobian(m, d, self.fids[1], pin.LOCAL_WORLD_ALIGNED)[:3]
        return p, R1.T @ J

    # ------------------------------------------------------------------------------------------- distances
    def distances_all(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """Exact distance of every pair (P,) [m] for one configuration (Coal, all pairs, no culling)."""
        pin.computeDistances(self.model, self.data, self.geom, self.gdata, q)
        return np.fromiter((r.min_distance for r in self.gdata.distanceResults), float, len(self.pairs))

    def profile(
        self,
        qs: NDArray[np.float64],
        cutoff: float,
        grad_below: float | None = None,
        stop_below: float | None = None,
    ) -> dict[str, Any]:
        """Least distances along an ordered sequence of configurations on straight segments.

        A pair is evaluated only when its distance could have fallen below ``cutoff`` since it was last
        evaluated (the bound of :meth:`_joint_reach`), so the returned minima are exact where below
        ``cutoff`` and clipped to ``cutoff`` elsewhere.

        Args:
            qs: (N, 12) [rad], consecutive rows on a straight joint-space segment (or equal).
            cutoff: [m].
            grad_below: also return gradients d(min distance)/dq (N, 12) where the minimum is below this.
            stop_below: stop at the first sample whose robot-obstacle minimum is below this (screening).

        Returns:
            ``obs`` (N,) and ``self`` (N,) minima [m], ``obs_pair`` / ``self_pair`` indices (-1: clipped),
            ``grad_obs`` / ``grad_self`` (N, 12) when asked, ``stopped`` (index or -1).
        """
        n = len(qs)
        P, n_obs = len(self.pairs), self.n_obs_pairs
        lb = np.full(P, -np.inf)
        out_obs, out_self = np.full(n, cutoff), np.full(n, cutoff)
        arg_obs, arg_self = np.full(n, -1), np.full(n, -1)
        want = grad_below is not None
        g_obs, g_self = (np.zeros((n, 12)), np.zeros((n, 12))) if want else (None, None)
        res = self.gdata.distanceResults
        m, d, geom, gdata = self.model, self.data, self.geom, self.gdata
        stopped = -1
        prev = None
        for k in range(n):
            q = qs[k]
            if prev is not None:
                lb -= self._pair_moved @ (np.abs(q - prev) * self._reach)
            prev = q
            todo = np.flatnonzero(lb < cutoff)
            if todo.size == 0:
                continue
            pin.updateGeometryPlacements(m, d, geom, gdata, q)
            for p in todo.tolist():
                pin.computeDistance(geom, gdata, p)
                lb[p] = res[p].min_distance
            vals = lb[todo]
            o = todo < n_obs
            if o.any():
                i = int(np.argmin(np.where(o, vals, np.inf)))
                if vals[i] < cutoff:
                    out_obs[k], arg_obs[k] = vals[i], todo[i]
            if (~o).any():
                i = int(np.argmin(np.where(~o, vals, np.inf)))
                if vals[i] < cutoff:
                    out_self[k], arg_self[k] = vals[i], todo[i]
            if want and (out_obs[k] < grad_below or out_self[k] < grad_below):
                pin.computeJointJacobians(m, d, q)
                if out_obs[k] < grad_below:
                    g_obs[k] = self._pair_gradient(int(arg_obs[k]))
                if out_self[k] < grad_below:
                    g_self[k] = self._pair_gradient(int(arg_self[k]))
            if stop_below is not None and out_obs[k] < stop_below:
                stopped = k
                break
        return {
            "obs": out_obs,
            "self": out_self,
            "obs_pair": arg_obs,
            "self_pair": arg_self,
            "grad_obs": g_obs,
            "grad_self": g_self,
            "stopped": stopped,
        }

    def _point_jacobian(self, gi: int, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """Linear Jacobian (3, 12) of the point ``x`` (world) fixed to geometry ``gi``'s joint."""
        j = int(self.joint_of[gi])
        if j == 0:
            return np.zeros((3, 12))
        J = pin.getJointJacobian(self.model, self.data, j, pin.LOCAL_WORLD_ALIGNED)
        r = x - self.data.oMi[j].translation
        # v_x = v_j + w_j x r = v_j - r x w_j
        skew = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
        return J[:3] - skew @ J[3:]

    def _pair_gradient(self, p: int) -> NDArray[np.float64]:
        """Gradient (12,) of the distance of pair ``p`` (after computeJointJacobians at the same q)."""
        r = self.gdata.distanceResults[p]
        a, b = self.pairs[p]
        x1, x2 = np.asarray(r.getNearestPoint1(), float), np.asarray(r.getNearestPoint2(), float)
        n = np.asarray(r.normal, float)  # from object 1 to object 2: the distance grows when x1 moves by -n
        nn = np.linalg.norm(n)
        if nn < 1e-12:
            diff = x2 - x1
            nn = np.linalg.norm(diff)
            if nn < 1e-12:
                return np.zeros(12)
            n = diff
        n = n / nn
        return -n @ self._point_jacobian(int(a), x1) + n @ self._point_jacobian(int(b), x2)


# ------------------------------------------------------------------------------------------- motions
def motion_samples(
    q_start: NDArray[np.float64], q_T: NDArray[np.float64], s1: NDArray, s2: NDArray
) -> NDArray[np.float64]:
    """Configurations at fractions ``s1`` of arm 1's motion then ``s2`` of arm 2's, shape (n1 + n2, 12)."""
    a = np.repeat(q_start[None], len(s1), axis=0)
    a[:, :6] = q_start[:6] + s1[:, None] * (q_T[:6] - q_start[:6])
    b = np.repeat(q_T[None], len(s2), axis=0)
    b[:, 6:] = q_start[6:] + s2[:, None] * (q_T[6:] - q_start[6:])
    return np.concatenate([a, b])


def dense_fractions(stroke: float, step: float) -> NDArray[np.float64]:
    """Fractions 0..1 with at most ``step`` [rad] of the largest joint stroke between neighbours."""
    n = max(1, math.ceil(stroke / step))
    return np.linspace(0.0, 1.0, n + 1)


@dataclass
class Check:
    """A from-scratch check of one target configuration."""

    ok: bool
    reasons: list[str]
    fk_pos_err: float
    fk_rot_err: float
    min_clear: float
    min_clear_pair: tuple[str, str]
    min_clear_where: str
    min_self: float
    min_self_pair: tuple[str, str]
    project_min_clear: float | None = None
    n_samples: int = 0


def verify(
    em: ExactModel,
    lim: Limits,
    q: NDArray[np.float64],
    step: float,
    motion: bool = True,
    project: bool = False,
) -> Check:
    """Check a target ``q`` (12,) from scratch: FK, limits, box, T_max and Coal distances (all pairs).

    The distances are evaluated at every sample of both motions with at most ``step`` [rad] of the largest
    joint stroke between samples (``motion=False``: the target configuration only). ``project``: also ask the
    project's ``taccs.collision.reference`` model at the same samples.
    """
    reasons = []
    T2, T3 = em.frames(q)
    E = pin.SE3(lim.target).inverse() * T3
    pos_err = float(np.linalg.norm(E.translation))
    rot_err = float(np.linalg.norm(pin.log3(E.rotation)))
    if pos_err >= 1e-9 or rot_err >= 1e-9:
        reasons.append(f"FK residual {pos_err:.2e} m / {rot_err:.2e} rad")
    if (q < lim.lower).any() or (q > lim.upper).any():
        reasons.append("joint limits")
    p2 = T2.translation
    if (p2 < lim.bounds[:3, 0]).any() or (p2 > lim.bounds[:3, 1]).any():
        reasons.append(f"frame-2 position {p2} outside the box")
    if lim.angle_bounds_bite():
        ang = eq2_angles(T2.rotation)
        if (ang < lim.bounds[3:, 0]).any() or (ang > lim.bounds[3:, 1]).any():
            reasons.append("frame-2 angles outside the bounds")
    t1, t2 = lim.times(q)
    if t1 + t2 > lim.T_max:
        reasons.append("T_max")
    d = q - lim.q_start
    if motion:
        qs = motion_samples(
            lim.q_start,
            q,
            dense_fractions(np.abs(d[:6]).max(), step),
            dense_fractions(np.abs(d[6:]).max(), step),
        )
        n1 = len(dense_fractions(np.abs(d[:6]).max(), step))
    else:
        qs, n1 = q[None], 0
    D = np.array([em.distances_all(x) for x in qs])  # (N, P)
    Do, Ds = D[:, : em.n_obs_pairs], D[:, em.n_obs_pairs :]
    k = np.unravel_index(np.argmin(Do), Do.shape)
    min_clear = float(Do[k])
    where = "target" if not motion else (f"arm 1 s={k[0] / max(n1 - 1, 1):.4f}" if k[0] < n1 else "arm 2")
    if k[0] >= n1 and motion:
        n2 = len(qs) - n1
        where = f"arm 2 s={(k[0] - n1) / max(n2 - 1, 1):.4f}"
    ks = np.unravel_index(np.argmin(Ds), Ds.shape) if Ds.size else (0, 0)
    min_self = float(Ds[ks]) if Ds.size else math.inf
    if min_clear < lim.threshold:
        reasons.append(f"clearance {min_clear * 1e3:.4f} mm < threshold")
    if min_self <= 0.0:
        reasons.append("self-collision")
    check = Check(
        not reasons,
        reasons,
        pos_err,
        rot_err,
        min_clear,
        tuple(em.pair_names[int(k[1])]),
        where,
        min_self,
        tuple(em.pair_names[em.n_obs_pairs + int(ks[1])]) if Ds.size else ("", ""),
        n_samples=len(qs),
    )
    if project:
        from taccs.collision.reference import exact_distance_batch

        pd = float(np.min(exact_distance_batch(_CASES[id(em)], qs).distance))
        check.project_min_clear = pd
        if pd < lim.threshold:
            check.ok = False
            check.reasons.append(f"project's Coal model: clearance {pd * 1e3:.4f} mm")
    return check


_CASES: dict[int, Any] = {}  # ExactModel id -> its case, for the project's second opinion only


# ------------------------------------------------------------------------------------------- candidates
#: Plan file formats whose ``q_target`` this script takes (``taccs.planning.result.FORMATS``, not imported).
PLAN_FORMATS = ("taccs.plan/1", "taccs.plan/2")


class CandidateFileError(ValueError):
    """A candidate plan file that cannot be read or lacks a usable field (the message names both)."""


@dataclass(frozen=True)
class Candidate:
    """The target configuration of one plan file, and what the file claims about it (not trusted)."""

    path: str
    case_name: str
    q: NDArray[np.float64]
    q_start: NDArray[np.float64] | None
    method: str | None
    seed: int | None
    claimed_F: float | None


def _numbers(v: Any, n: int) -> bool:
    return (
        isinstance(v, list)
        and len(v) == n
        and all(isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x) for x in v)
    )


def _short(v: Any) -> str:
    text = json.dumps(v) if not isinstance(v, str) else repr(v)
    return text if len(text) <= 80 else text[:77] + "..."


def load_candidate(path: str | Path) -> Candidate:
    """The candidate of a plan file (``taccs.save_plan`` / ``Plan.to_json`` / ``taccs plan --out``).

    Only the format, ``case.name`` and ``q_target`` (12 finite numbers [rad]) are required; ``q_start``,
    ``F``, ``method`` and ``seed`` are read when present, for the report only (every number that matters
    is recomputed from ``q_target``).

    Raises:
        CandidateFileError: the file is missing, unreadable, not JSON, or a field is missing or malformed.
    """
    src = str(path)

    def fail(msg: str) -> None:
        raise CandidateFileError(f"candidate {src}: {msg}")

    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        fail(f"cannot read the plan file: {exc.strerror or exc}")
    except UnicodeDecodeError as exc:
        fail(f"not a text file: byte {exc.start} is not UTF-8")
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        fail(f"not valid JSON (line {exc.lineno}, column {exc.colno}): {exc.msg}")
    if not isinstance(doc, dict):
        fail(f"expected a JSON object (a taccs plan), got {type(doc).__name__}")
    if doc.get("format") not in PLAN_FORMATS:
        fail(f"field format: expected one of {', '.join(PLAN_FORMATS)}, got {_short(doc.get('format'))}")
    case = doc.get("case")
    if not isinstance(case, dict) or not isinstance(case.get("name"), str) or not case["name"]:
        got = case.get("name") if isinstance(case, dict) else case
        fail(f"field case.name: must name the plan's case, got {_short(got)}")
    if "q_target" not in doc:
        fail("field q_target: missing")
    if not _numbers(doc["q_target"], 12):
        fail(f"field q_target: must be 12 finite numbers [rad], got {_short(doc['q_target'])}")
    q_start = doc.get("q_start")
    if q_start is not None and not _numbers(q_start, 12):
        fail(f"field q_start: must be 12 finite numbers [rad], got {_short(q_start)}")
    claimed = doc.get("F")
    claimed = float(claimed) if isinstance(claimed, int | float) and not isinstance(claimed, bool) else None
    seed = doc.get("seed")
    return Candidate(
        src,
        case["name"],
        np.array(doc["q_target"], float),
        None if q_start is None else np.array(q_start, float),
        doc.get("method") if isinstance(doc.get("method"), str) else None,
        seed if isinstance(seed, int) and not isinstance(seed, bool) else None,
        claimed,
    )


def _repo_relative(path: str | Path) -> str:
    """``path`` relative to the repository if inside it (as given: symbolic links are not followed)."""
    p = Path(os.path.abspath(path))
    return str(p.relative_to(_REPO)) if p.is_relative_to(_REPO) else str(path)


# ------------------------------------------------------------------------------------------- the searcher
@dataclass
class Found:
    """One verified local optimum."""

    q: NDArray[np.float64]
    value: float
    route: str
    start: str
    source: str | None = None  # route ``candidate``: the plan file


@dataclass
class Settings:
    samples: int = 20000
    screen_budget: int = 20000
    starts: int = 8
    opt_step: float = 1.0 * DEG
    verify_step: float = 0.5 * DEG
    screen_step: float = 2.0 * DEG
    margin: float = 2e-5
    self_margin: float = 1e-4
    cutoff: float = 0.25
    de_iter: int = 20
    de_pop: int = 8
    hops: int = 6
    hop_sigma: float = 15.0 * DEG
    maxiter: int = 150
    rounds: int = 4
    solve_cap: float = 30.0
    seed: int = 0
    time_budget: float = 300.0


@dataclass
class Search:
    """Everything one case's search needs; results per objective in :attr:`found`."""

    case: Any
    settings: Settings
    em: ExactModel = field(init=False)
    lim: Limits = field(init=False)
    found: dict[str, list[Found]] = field(init=False)

    def __post_init__(self) -> None:
        self.em = ExactModel(self.case)
        _CASES[id(self.em)] = self.case
        self.lim = Limits.of(self.case)
        self.found = {o: [] for o in OBJECTIVES}
        self.rng = np.random.default_rng(self.settings.seed)
        self.robot = self.case.robot
        self.target_se3 = pin.SE3(self.lim.target)
        self.n_solves = {o: 0 for o in OBJECTIVES}
        self.wall: dict[str, float] = {}
        #: per objective, the from-scratch check of every candidate and where its polish ended
        self.candidate_reports: dict[str, list[dict[str, Any]]] = {o: [] for o in OBJECTIVES}
        self.t0 = time.perf_counter()

    # ------------------------------------------------------------------------------- feasibility screens
    def screen(self, q: NDArray[np.float64], motion: bool, step: float | None = None) -> bool:
        """Cheap exactness-preserving screen: Coal clearance at samples ``step`` apart (early exit)."""
        lim, em = self.lim, self.em
        if (q < lim.lower).any() or (q > lim.upper).any():
            return False
        t1, t2 = lim.times(q)
        if t1 + t2 > lim.T_max:
            return False
        if not motion:
            D = em.distances_all(q)
            return bool(D[: em.n_obs_pairs].min() >= lim.threshold and D[em.n_obs_pairs :].min() > 0)
        step = self.settings.screen_step if step is None else step
        d = q - lim.q_start
        qs = motion_samples(
            lim.q_start,
            q,
            dense_fractions(np.abs(d[:6]).max(), step)[1:],
            dense_fractions(np.abs(d[6:]).max(), step),
        )
        # target first: most candidates fail there
        qs = np.concatenate([q[None], qs])
        pr = self.em.profile(qs, cutoff=lim.threshold + 1e-3, stop_below=lim.threshold)
        return pr["stopped"] < 0 and bool(pr["self"].min() > 0)

    # ------------------------------------------------------------------------------- candidate generation
    def random_poses(self, n: int) -> NDArray[np.float64]:
        """(n, 4, 4) frame-2 poses: uniform positions in the box, uniform rotations within the angle rows."""
        b = self.lim.bounds
        out = np.zeros((n, 4, 4))
        out[:, 3, 3] = 1.0
        out[:, :3, 3] = self.rng.uniform(b[:3, 0], b[:3, 1], (n, 3))
        if self.lim.angle_bounds_bite():
            ang = self.rng.uniform(b[3:, 0], b[3:, 1], (n, 3))
            out[:, :3, :3] = Rotation.from_euler("ZYX", ang).as_matrix()
        else:
            out[:, :3, :3] = Rotation.random(n, random_state=self.rng).as_matrix()
        return out

    def ik_candidates(self, poses: NDArray[np.float64]) -> NDArray[np.float64]:
        """Every valid IK branch pair of each frame-2 pose, (M, 12) [rad]."""
        q, valid = self.robot.ik_batch(poses, self.lim.target)
        q = q[valid]
        ok = ((q >= self.lim.lower) & (q <= self.lim.upper)).all(axis=1)
        return q[ok]

    def collect_starts(self, objective: str, qcand: NDArray[np.float64], k: int) -> list[NDArray]:
        """Up to ``k`` distinct screened starts, best objective first (distinct: > 0.2 rad apart)."""
        motion = objective != "fb1_target"
        val = self.lim.value(objective, qcand)
        order = np.argsort(val)
        starts: list[NDArray] = []
        checked = 0
        for i in order:
            q = qcand[i]
            if any(np.abs(q - s).max() < 0.2 for s in starts):
                continue
            checked += 1
            if self.screen(q, motion):
                starts.append(q)
                if len(starts) >= k:
                    break
            if checked >= self.settings.screen_budget:
                break
        log(
            f"  {objective}: {len(starts)} starts from {checked} screened "
            f"(best {val[order[0]]:.4f}, candidates {len(qcand)})"
        )
        return starts

    # ------------------------------------------------------------------------------- the local solver
    def local_solve(self, objective: str, q0: NDArray[np.float64], route: str, tag: str) -> Found | None:
        """SLSQP in joint space from ``q0``; the result projected onto the FK equality and verified."""
        s, lim, em = self.settings, self.lim, self.em
        motion = objective != "fb1_target"
        q0 = np.clip(q0, lim.lower, lim.upper)
        extra1, extra2 = np.empty(0), np.empty(0)
        q_best = None
        thr = lim.threshold + s.margin
        q_init = q0
        for _round in range(s.rounds):
            d0 = q_init - lim.q_start
            if motion:
                # sample grids fixed for this round; a stroke that grows by half gets a new round
                s1 = np.union1d(dense_fractions(1.2 * np.abs(d0[:6]).max() + 1e-9, s.opt_step)[1:], extra1)
                s2 = np.union1d(dense_fractions(1.2 * np.abs(d0[6:]).max() + 1e-9, s.opt_step), extra2)
            else:
                s1, s2 = np.empty(0), np.array([1.0])
            x = self._solve(objective, q_init, s1, s2, thr)
            if x is None:
                break
            q = self.project(x)
            if q is None:
                break
            chk = self._dense_violations(q, motion)
            if chk is None:
                q_best = q
                break
            # add the fractions where the dense check found the clearance short, and solve again from there
            (v1, v2), short = chk
            extra1, extra2 = np.union1d(extra1, v1), np.union1d(extra2, v2)
            thr += max(0.0, short) * 0.5
            q_init = q
        self.n_solves[objective] += 1
        if q_best is None:
            return None
        c = verify(em, lim, q_best, s.verify_step, motion)
        if not c.ok:
            return None
        val = float(lim.value(objective, q_best))
        f = Found(q_best, val, route, tag)
        self.found[objective].append(f)
        return f

    def _dense_violations(self, q: NDArray[np.float64], motion: bool):
        """None if ``q`` passes the screen at the verification step and 4x denser; else the fractions of
        the local minima below the threshold (arm 1, arm 2) and the largest shortfall [m]."""
        lim, em, s = self.lim, self.em, self.settings
        if not motion:
            D = em.distances_all(q)
            short = lim.threshold - D[: em.n_obs_pairs].min()
            if short <= 0 and D[em.n_obs_pairs :].min() > 0:
                return None
            return (np.empty(0), np.array([1.0])), max(short, 1e-4)
        d = q - lim.q_start
        f1 = dense_fractions(np.abs(d[:6]).max(), s.verify_step / 4)
        f2 = dense_fractions(np.abs(d[6:]).max(), s.verify_step / 4)
        qs = motion_samples(lim.q_start, q, f1, f2)
        pr = em.profile(qs, cutoff=lim.threshold + 0.01)
        o, sd = pr["obs"], pr["self"]
        bad = (o < lim.threshold) | (sd <= 0)
        if not bad.any():
            return None
        # local minima among the bad samples
        idx = np.flatnonzero(bad)
        keep = []
        for i in idx:
            lo, hi = max(i - 1, 0), min(i + 1, len(o) - 1)
            if o[i] <= o[lo] and o[i] <= o[hi] or sd[i] <= 0:
                keep.append(i)
        keep = np.array(keep, dtype=int)
        n1 = len(f1)
        v1 = f1[keep[keep < n1]]
        v2 = f2[keep[keep >= n1] - n1]
        return (v1, v2), float(lim.threshold - o.min())

    def _solve(self, objective: str, q0: NDArray, s1: NDArray, s2: NDArray, thr: float) -> NDArray | None:
        """One SLSQP run. Variables x = [q (12), u (12), t1, t2]: u_j >= |q_j - q_start,j| and t_arm >= each
        joint's least time, so F = t1 + t2 + sum u is linear and the times are smooth constraints."""
        s, lim, em = self.settings, self.lim, self.em
        qS = lim.q_start
        c15 = 15.0 / (8.0 * lim.v)  # t >= c15 u
        c10 = math.sqrt(3.0) * lim.a / 10.0  # c10 t^2 >= u
        arm = np.r_[np.zeros(6, int), np.ones(6, int)]
        box_lo, box_hi = lim.bounds[:3, 0] + 1e-7, lim.bounds[:3, 1] - 1e-7
        bite = lim.angle_bounds_bite()
        n1 = len(s1)
        cache: dict[bytes, tuple] = {}

        def evaluate(x: NDArray) -> tuple:
            key = x.tobytes()
            if key in cache:
                return cache[key]
            q, u, t = x[:12], x[12:24], x[24:26]
            err, Jerr = em.pose_error(q, self.target_se3)
            p2, Jp2 = em.frame2_position(q)
            g, G = [], []
            # epigraph constraints
            dq = q - qS
            eye = np.eye(12)
            Z = np.zeros((12, 26))
            A = Z.copy()
            A[:, :12], A[:, 12:24] = -eye, eye
            g.append(u - dq)
            G.append(A)
            A = Z.copy()
            A[:, :12], A[:, 12:24] = eye, eye
            g.append(u + dq)
            G.append(A)
            A = Z.copy()
            A[:, 12:24] = -np.diag(c15)
            A[np.arange(12), 24 + arm] = 1.0
            g.append(t[arm] - c15 * u)
            G.append(A)
            A = Z.copy()
            A[:, 12:24] = -eye
            A[np.arange(12), 24 + arm] = 2.0 * c10 * t[arm]
            g.append(c10 * t[arm] ** 2 - u)
            G.append(A)
            A = np.zeros((1, 26))
            A[0, 24:] = -1.0
            g.append(np.array([lim.T_max - t.sum()]))
            G.append(A)
            # frame-2 box
            A = np.zeros((6, 26))
            A[:3, :12], A[3:, :12] = Jp2, -Jp2
            g.append(np.r_[p2 - box_lo, box_hi - p2])
            G.append(A)
            if bite:
                ang, Jang = self._angles_with_jacobian(q)
                A = np.zeros((6, 26))
                A[:3, :12], A[3:, :12] = Jang, -Jang
                g.append(np.r_[ang - lim.bounds[3:, 0], lim.bounds[3:, 1] - ang])
                G.append(A)
            # clearance at the samples
            qs = motion_samples(qS, q, s1, s2)
            pr = em.profile(qs, cutoff=s.cutoff, grad_below=s.cutoff)
            dgo, dgs = pr["grad_obs"], pr["grad_self"]
            # chain rule: arm-1 samples depend on q[:6] through s; arm-2 samples on q[:6] fully, q[6:] by s
            w = np.ones((len(qs), 12))
            w[:n1, :6] = s1[:, None]
            w[:n1, 6:] = 0.0
            w[n1:, 6:] = s2[:, None]
            A = np.zeros((len(qs), 26))
            A[:, :12] = dgo * w
            g.append(pr["obs"] - thr)
            G.append(A)
            A = np.zeros((len(qs), 26))
            A[:, :12] = dgs * w
            g.append(pr["self"] - s.self_margin)
            G.append(A)
            out = (err, Jerr, np.concatenate(g), np.concatenate(G))
            if len(cache) > 8:
                cache.clear()
            cache[key] = out
            return out

        if objective == "F":
            cobj = np.r_[np.zeros(12), np.ones(12), 1.0, 1.0]

            def fun(x):
                return float(cobj @ x), cobj

        else:

            def fun(x):
                q = x[:12]
                gr = np.zeros(26)
                gr[:12] = 2.0 * q
                return float(q @ q), gr

        t1, t2 = lim.times(q0)
        x0 = np.r_[q0, np.abs(q0 - qS) + 1e-6, t1 + 1e-6, t2 + 1e-6]
        bounds = [(lo, hi) for lo, hi in zip(lim.lower, lim.upper, strict=True)]
        bounds += [(0.0, None)] * 12 + [(0.0, lim.T_max)] * 2
        cons = [
            {"type": "eq", "fun": lambda x: evaluate(x)[0], "jac": lambda x: evaluate(x)[1] @ _PAD},
            {"type": "ineq", "fun": lambda x: evaluate(x)[2], "jac": lambda x: evaluate(x)[3]},
        ]
        t_start = time.perf_counter()

        def cap(_x: NDArray) -> None:
            if time.perf_counter() - t_start > s.solve_cap:
                raise StopIteration

        try:
            res = minimize(
                fun,
                x0,
                jac=True,
                method="SLSQP",
                bounds=bounds,
                constraints=cons,
                options={"maxiter": s.maxiter, "ftol": 1e-12},
                callback=cap,
            )
        except (ValueError, np.linalg.LinAlgError) as exc:
            log(f"    SLSQP failed: {exc}")
            return None
        return res.x[:12]

    def _angles_with_jacobian(self, q: NDArray) -> tuple[NDArray, NDArray]:
        """Eq. 2 angles of frame 2 (3,) and their Jacobian (3, 12) by central differences (FK only)."""
        base = eq2_angles(self.em.frames(q)[0].rotation)
        J = np.zeros((3, 12))
        for j in range(6):
            e = np.zeros(12)
            e[j] = 1e-6
            J[:, j] = (
                eq2_angles(self.em.frames(q + e)[0].rotation) - eq2_angles(self.em.frames(q - e)[0].rotation)
            ) / 2e-6
        # restore the pinocchio data for the callers that read it next
        self.em.pose_error(q, self.target_se3)
        return base, J

    def project(self, q: NDArray[np.float64]) -> NDArray[np.float64] | None:
        """Newton steps on arm 2's joints (then all 12, least norm) until the frame-3 residual is < 1e-12."""
        q = q.copy()
        for it in range(30):
            err, J = self.em.pose_error(q, self.target_se3)
            if np.abs(err).max() < 1e-13:
                return q
            cols = slice(6, 12) if it < 15 else slice(0, 12)
            step = np.linalg.lstsq(J[:, cols], -err, rcond=None)[0]
            q[cols] += step
            q = np.clip(q, self.lim.lower, self.lim.upper)
        err, _ = self.em.pose_error(q, self.target_se3)
        return q if np.abs(err).max() < 1e-11 else None

    # ------------------------------------------------------------------------------- routes
    def best(self, objective: str) -> Found | None:
        f = self.found[objective]
        return min(f, key=lambda r: r.value) if f else None

    def over_budget(self) -> bool:
        return time.perf_counter() - self.t0 > self.settings.time_budget

    def run_starts(self, objective: str, starts: list[NDArray], route: str) -> None:
        for i, q0 in enumerate(starts):
            if self.over_budget():
                log("  time budget reached")
                return
            t = time.perf_counter()
            f = self.local_solve(objective, q0, route, f"{route}#{i}")
            b = self.best(objective)
            msg = "infeasible" if f is None else f"{f.value:.6f}"
            log(
                f"    {objective} {route} start {i}: {float(self.lim.value(objective, q0)):.4f} -> {msg}"
                f"  (best {b.value if b else math.nan:.6f}, {time.perf_counter() - t:.1f} s)"
            )

    def de_route(self, objective: str, seeds: list[NDArray] | None = None) -> None:
        """Differential evolution over the six frame-2 variables; its best pose's branch polished by SLSQP."""
        s, lim = self.settings, self.lim
        if s.de_iter <= 0:
            return
        motion = objective != "fb1_target"
        memo: dict[str, Any] = {"best": math.inf, "q": None, "evals": 0}
        b = lim.bounds.copy()
        b[3:, 0] = np.maximum(b[3:, 0], [-math.pi, -math.pi / 2, -math.pi])
        b[3:, 1] = np.minimum(b[3:, 1], [math.pi, math.pi / 2, math.pi])

        def value(z: NDArray) -> float:
            memo["evals"] += 1
            T2 = np.eye(4)
            T2[:3, :3] = Rotation.from_euler("ZYX", z[3:]).as_matrix()
            T2[:3, 3] = z[:3]
            qc = self.robot.ik(T2, lim.target)
            if len(qc) == 0:
                return 1e3
            qc = qc[((qc >= lim.lower) & (qc <= lim.upper)).all(axis=1)]
            if len(qc) == 0:
                return 1e3
            vals = lim.value(objective, qc)
            order = np.argsort(vals)
            for i in order[:6]:
                if vals[i] > memo["best"] + 1.0:
                    break  # cannot win: report the value with a penalty, unchecked
                if self.screen(qc[i], motion):
                    if vals[i] < memo["best"]:
                        memo["best"], memo["q"] = float(vals[i]), qc[i]
                    return float(vals[i])
            return float(vals[order[0]]) + 5.0

        # the initial population: Latin hypercube, with the frame-2 poses of the screened starts in it
        n_pop = s.de_pop * 6
        init = scipy.stats.qmc.scale(
            scipy.stats.qmc.LatinHypercube(d=6, seed=self.rng).random(n_pop), b[:, 0], b[:, 1]
        )
        for i, q in enumerate((seeds or [])[: n_pop // 3]):
            T2 = self.em.frames(q)[0]
            z = np.r_[T2.translation, eq2_angles(T2.rotation)]
            init[i] = np.clip(z, b[:, 0], b[:, 1])
        t = time.perf_counter()
        res = differential_evolution(
            value,
            list(map(tuple, b)),
            maxiter=s.de_iter,
            init=init,
            seed=int(self.rng.integers(2**31)),
            polish=False,
            tol=1e-8,
            updating="immediate",
        )
        log(
            f"  {objective} DE: {memo['evals']} evaluations, best screened {memo['best']:.4f} "
            f"(DE value {res.fun:.4f}), {time.perf_counter() - t:.1f} s"
        )
        if memo["q"] is not None:
            self.run_starts(objective, [memo["q"]], "de")

    def hop_route(self, objective: str) -> None:
        """Basin hopping: perturb the incumbent's arm-1 joints, arm 2 by IK on every branch, SLSQP."""
        s, lim = self.settings, self.lim
        motion = objective != "fb1_target"
        for h in range(s.hops):
            if self.over_budget():
                return
            inc = self.best(objective)
            if inc is None:
                return
            starts = []
            for _try in range(200):
                q1 = inc.q[:6] + self.rng.normal(0.0, s.hop_sigma, 6)
                q1 = np.clip(q1, lim.lower[:6], lim.upper[:6])
                qfull = np.r_[q1, np.zeros(6)]
                T2 = self.em.frames(qfull)[0].homogeneous
                qc = self.robot.ik(T2, lim.target)
                if len(qc) == 0:
                    continue
                # keep arm 1 as perturbed (the IK's arm-1 branch nearest to it), every arm-2 branch
                qc = qc[np.abs(qc[:, :6] - q1).max(axis=1) < 1e-6]
                qc = qc[((qc >= lim.lower) & (qc <= lim.upper)).all(axis=1)]
                qc = qc[np.argsort(lim.value(objective, qc))]
                for q in qc[:4]:
                    if self.screen(q, motion):
                        starts.append(q)
                        break
                if starts:
                    break
            if starts:
                self.run_starts(objective, starts, f"hop{h}")

    def cross_starts(self, others: list[NDArray]) -> list[NDArray]:
        """Configurations (of other cases' optima) that reach this case's target, as starts."""
        out = []
        for q in others:
            err, _ = self.em.pose_error(np.asarray(q, float), self.target_se3)
            if np.abs(err).max() < 1e-6:
                out.append(np.asarray(q, float))
        return out

    def candidate_route(self, objective: str, candidates: list[Candidate]) -> None:
        """Verify each candidate from scratch (as :func:`describe` does), keep it if it passes, polish it."""
        s, lim, em = self.settings, self.lim, self.em
        motion = objective != "fb1_target"
        for i, cand in enumerate(candidates):
            q = cand.q
            t = time.perf_counter()
            c1 = verify(em, lim, q, s.verify_step, True, project=True)
            c4 = verify(em, lim, q, s.verify_step / 4, True)
            ct = verify(em, lim, q, s.verify_step, False)
            ok = (c1.ok and c4.ok) if motion else ct.ok
            value = float(lim.value(objective, q))
            tag = f"candidate#{i}"
            if ok:
                as_given = Found(q.copy(), value, "candidate", f"{tag} as given", cand.path)
                self.found[objective].append(as_given)
            polished = self.local_solve(objective, q, "candidate", tag)
            if polished is not None:
                polished.source = cand.path
            t1, t2 = lim.times(q)
            report = {
                "file": _repo_relative(cand.path),
                "method": cand.method,
                "seed": cand.seed,
                "F_claimed": cand.claimed_F,
                "q_start_matches": None
                if cand.q_start is None
                else bool(np.abs(cand.q_start - lim.q_start).max() < 1e-9),
                "value": value,
                "F": float(lim.F(q)),
                "T_A1": float(t1),
                "T_A2": float(t2),
                "verified": ok,
                "failed_checks": sorted(set(c1.reasons + c4.reasons)) if motion else ct.reasons,
                "fk_residual": {"position_m": c1.fk_pos_err, "rotation_rad": c1.fk_rot_err},
                "min_clearance_mm": c4.min_clear * 1e3,
                "min_clearance_pair": list(c4.min_clear_pair),
                "min_clearance_project_model_mm": (c1.project_min_clear or math.nan) * 1e3,
                "clearance_target_mm": ct.min_clear * 1e3,
                "min_self_distance_mm": c4.min_self * 1e3,
                "polished_value": None if polished is None else polished.value,
                "q_T": [float(x) for x in q],
            }
            self.candidate_reports[objective].append(report)
            claimed = "" if cand.claimed_F is None else f" (the file says F {cand.claimed_F:.6f})"
            b = self.best(objective)
            log(
                f"    {objective} candidate {i} {report['file']}: {value:.6f}{claimed}, "
                + ("verified" if ok else "NOT VERIFIED: " + "; ".join(report["failed_checks"]))
                + f"; polished -> {'infeasible' if polished is None else f'{polished.value:.6f}'}"
                f"  (best {b.value if b else math.nan:.6f}, {time.perf_counter() - t:.1f} s)"
            )

    def run(
        self,
        objectives: list[str],
        others: list[NDArray] | None = None,
        candidates: list[Candidate] | None = None,
    ) -> None:
        s = self.settings
        log(f"{self.case.name}: sampling {s.samples} frame-2 poses")
        t = time.perf_counter()
        qcand = self.ik_candidates(self.random_poses(s.samples))
        log(f"  {len(qcand)} IK branch pairs within the limits ({time.perf_counter() - t:.1f} s)")
        for obj in objectives:
            self.t0 = time.perf_counter()  # the time budget is per objective
            if candidates:
                self.candidate_route(obj, candidates)
            starts = self.collect_starts(obj, qcand, s.starts)
            self.run_starts(obj, starts, "sample")
            cross = self.cross_starts(others or [])
            if cross:
                log(f"  {obj}: {len(cross)} starts from the optima of other cases with this target")
                self.run_starts(obj, cross, "cross")
            self.de_route(obj, starts)  # not seeded with the candidates: DE's results stay its own
            self.hop_route(obj)
            b = self.best(obj)
            self.wall[obj] = time.perf_counter() - self.t0
            log(f"  {obj}: best {b.value if b else math.nan:.6f} ({self.wall[obj]:.0f} s)")


_PAD = np.zeros((12, 26))
_PAD[:, :12] = np.eye(12)


# ------------------------------------------------------------------------------------------- reporting
def _versions() -> dict[str, str]:
    import taccs

    return {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "pinocchio": pin.__version__,
        "coal": coal.__version__,
        "taccs": getattr(taccs, "__version__", "unknown"),
    }


def describe(search: Search, objective: str, settings: Settings) -> dict[str, Any] | None:
    """The best result of one objective, re-verified from scratch, as a JSON-ready dict."""
    found = search.found[objective]
    if not found:
        return None
    best = min(found, key=lambda r: r.value)
    lim, em = search.lim, search.em
    q = best.q
    motion = objective != "fb1_target"
    # from scratch: the verification step, then 4x denser, with the project's model as a second opinion
    c1 = verify(em, lim, q, settings.verify_step, True, project=True)
    c4 = verify(em, lim, q, settings.verify_step / 4, True)
    ct = verify(em, lim, q, settings.verify_step, False)
    ok = (c1.ok and c4.ok) if motion else ct.ok
    t1, t2 = lim.times(q)
    T2, _ = em.frames(q)
    ang = eq2_angles(T2.rotation)
    values = sorted(r.value for r in found)
    distinct: list[float] = []
    for v in values:
        if not distinct or v - distinct[-1] > SAME_TOL:
            distinct.append(v)
    reach = [r for r in found if r.value - best.value <= SAME_TOL]
    return {
        "value": best.value,
        "verified": ok,
        "failed_checks": sorted(set(c1.reasons + c4.reasons)) if motion else ct.reasons,
        "constraints": "clearance along both motions" if motion else "clearance at the target only",
        "F": float(lim.F(q)),
        "T_A1": float(t1),
        "T_A2": float(t2),
        "T": float(t1 + t2),
        "Path": float(np.abs(q - lim.q_start).sum()),
        "f_b1": float(lim.fb1(q)),
        "q_T": [float(x) for x in q],
        "q_T_deg": [round(float(x) / DEG, 6) for x in q],
        "frame2_pose": {
            "dx": float(T2.translation[0] * 1e3),
            "dy": float(T2.translation[1] * 1e3),
            "dz": float(T2.translation[2] * 1e3),
            "alpha": float(ang[0] / DEG),
            "beta": float(ang[1] / DEG),
            "gamma": float(ang[2] / DEG),
        },
        "fk_residual": {"position_m": c1.fk_pos_err, "rotation_rad": c1.fk_rot_err},
        "clearance_target_mm": ct.min_clear * 1e3,
        "clearance_target_pair": list(ct.min_clear_pair),
        "self_distance_target_mm": ct.min_self * 1e3,
        # along both motions at 4x the verification density (signed: negative inside an obstacle)
        "motion_feasible": bool(c1.ok and c4.ok),
        "min_clearance_mm": c4.min_clear * 1e3,
        "min_clearance_pair": list(c4.min_clear_pair),
        "min_clearance_where": c4.min_clear_where,
        "min_clearance_project_model_mm": (c1.project_min_clear or math.nan) * 1e3,
        "min_self_distance_mm": c4.min_self * 1e3,
        "min_self_distance_pair": list(c4.min_self_pair),
        "dense_samples": [c1.n_samples, c4.n_samples],
        "route": best.route,
        "start": best.start,
        **({"candidate_file": _repo_relative(best.source)} if best.source else {}),
        "restarts_reaching": len(reach),
        "routes_reaching": sorted({r.route.rstrip("0123456789") for r in reach}),
        "local_solves": search.n_solves[objective],
        "feasible_local_optima": len(found),
        "distinct_optima": distinct[:8],
        **({"candidates": reports} if (reports := search.candidate_reports[objective]) else {}),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    d = Settings()
    parser.add_argument("--cases", nargs="+", default=_DEFAULT_CASES)
    parser.add_argument("--objectives", nargs="+", choices=OBJECTIVES, default=list(OBJECTIVES))
    parser.add_argument("--samples", type=int, default=d.samples, help="random frame-2 poses")
    parser.add_argument(
        "--screen-budget", type=int, default=d.screen_budget, help="candidates screened for starts"
    )
    parser.add_argument("--starts", type=int, default=d.starts, help="SLSQP starts from the samples")
    parser.add_argument("--de-iter", type=int, default=d.de_iter, help="DE generations (0: no DE)")
    parser.add_argument("--de-pop", type=int, default=d.de_pop, help="DE population per variable")
    parser.add_argument("--hops", type=int, default=d.hops, help="basin-hopping restarts")
    parser.add_argument("--hop-sigma", type=float, default=d.hop_sigma / DEG, help="[deg]")
    parser.add_argument("--opt-step", type=float, default=d.opt_step / DEG, help="SLSQP sample step [deg]")
    parser.add_argument("--verify-step", type=float, default=d.verify_step / DEG, help="[deg]")
    parser.add_argument("--margin", type=float, default=d.margin * 1e3, help="clearance margin [mm]")
    parser.add_argument("--maxiter", type=int, default=d.maxiter, help="SLSQP iterations")
    parser.add_argument("--solve-cap", type=float, default=d.solve_cap, help="[s] per SLSQP run")
    parser.add_argument("--time-budget", type=float, default=d.time_budget, help="[s] per objective")
    parser.add_argument("--seed", type=int, default=d.seed)
    parser.add_argument(
        "--seed-from",
        type=Path,
        default=None,
        help="a best_known JSON: its optima that reach a case's target are also starts (route 'cross')",
    )
    parser.add_argument(
        "--candidates",
        nargs="+",
        type=Path,
        default=[],
        metavar="FILE",
        help="plan files (taccs plan --out): their q_target, verified from scratch, is a start for the case "
        "the plan names (route 'candidate')",
    )
    parser.add_argument("--out", type=Path, default=Path("out/best_known.json"))
    parser.add_argument(
        "--merge", action="store_true", help="update the cases in --out, keep its other cases"
    )
    args = parser.parse_args(argv)
    try:
        candidates = [load_candidate(f) for f in args.candidates]
    except CandidateFileError as exc:
        parser.error(str(exc))
    cases = [load_case(path) for path in args.cases]
    names = {c.name for c in cases}
    for cand in candidates:
        if cand.case_name not in names:
            parser.error(
                f"candidate {cand.path}: field case.name: {cand.case_name!r} is none of the --cases "
                f"({', '.join(sorted(names))})"
            )
    settings = Settings(
        samples=args.samples,
        starts=args.starts,
        screen_budget=args.screen_budget,
        de_iter=args.de_iter,
        de_pop=args.de_pop,
        hops=args.hops,
        hop_sigma=args.hop_sigma * DEG,
        opt_step=args.opt_step * DEG,
        verify_step=args.verify_step * DEG,
        margin=args.margin * 1e-3,
        maxiter=args.maxiter,
        solve_cap=args.solve_cap,
        time_budget=args.time_budget,
        seed=args.seed,
    )
    budgets = {
        k: getattr(args, k)
        for k in (
            "samples",
            "starts",
            "de_iter",
            "de_pop",
            "hops",
            "hop_sigma",
            "opt_step",
            "verify_step",
            "margin",
            "maxiter",
            "time_budget",
            "seed",
        )
    }
    budgets["candidates"] = [_repo_relative(f) for f in args.candidates]
    result: dict[str, Any] = {"format": "taccs.best_known/2", "cases": {}}
    if args.merge and args.out.is_file():
        old = json.loads(args.out.read_text())
        if old.get("format") == "taccs.best_known/2":
            result = old
    result["versions"] = _versions()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    for path, case in zip(args.cases, cases, strict=True):
        t0 = time.perf_counter()
        search = Search(case, settings)
        others = []
        if args.seed_from is not None and args.seed_from.is_file():
            for c in json.loads(args.seed_from.read_text())["cases"].values():
                others += [e["q_T"] for e in c.get("objectives", {}).values() if e]
        search.run(list(args.objectives), others, [c for c in candidates if c.case_name == case.name])
        entry: dict[str, Any] = {"case_file": _repo_relative(path), "objectives": {}}
        previous = result["cases"].get(case.name, {}).get("objectives", {}) if args.merge else {}
        entry["objectives"] = {k: v for k, v in previous.items() if k not in args.objectives}
        for obj in args.objectives:
            desc = describe(search, obj, settings)
            if desc is not None:
                desc["search"] = budgets
                desc["wall_time_s"] = search.wall.get(obj, math.nan)
            old = previous.get(obj)
            if (
                old
                and old.get("verified")
                and (desc is None or not desc["verified"] or old["value"] <= desc["value"])
            ):
                # an earlier run holds the better verified optimum: keep it, note this run beside it
                summary = None
                if desc is not None:
                    summary = {k: desc[k] for k in ("value", "route", "restarts_reaching", "local_solves")}
                    summary.update(seed=budgets["seed"], wall_time_s=desc["wall_time_s"])
                    if "candidates" in desc:
                        summary["candidates"] = desc["candidates"]
                old.setdefault("other_runs", []).append(summary)
                desc = old
                log(f"{case.name} {obj}: keeping the earlier {old['value']:.6f}")
            elif old and old.get("verified") and desc is not None:
                # this run's optimum is lower: note the entry it replaces
                replaced = {k: old.get(k) for k in ("value", "route", "restarts_reaching", "local_solves")}
                replaced.update(seed=old.get("search", {}).get("seed"), wall_time_s=old.get("wall_time_s"))
                desc["replaces"] = [replaced, *old.get("replaces", [])]
                log(f"{case.name} {obj}: {desc['value']:.6f} replaces the earlier {old['value']:.6f}")
            entry["objectives"][obj] = desc
            if desc is None:
                log(f"{case.name} {obj}: no feasible solution found")
                continue
            tag = "" if desc["verified"] else "  NOT VERIFIED: " + "; ".join(desc["failed_checks"])
            log(
                f"{case.name} {obj}: {desc['value']:.6f} (F {desc['F']:.6f}, T {desc['T_A1']:.4f} + "
                f"{desc['T_A2']:.4f} s, Path {desc['Path']:.4f}, f_b1 {desc['f_b1']:.6f}), clearance "
                f"{desc['min_clearance_mm']:.2f} mm {desc['min_clearance_pair']} along the motion, "
                f"{desc['clearance_target_mm']:.2f} mm at the target, reached by "
                f"{desc['restarts_reaching']}/{desc['local_solves']} local solves{tag}"
            )
        best_f = entry["objectives"].get("F")
        if best_f:
            # the fields the campaign summary and reproduce_tables read
            entry.update(F=best_f["F"], T=best_f["T"], Path=best_f["Path"], q_T=best_f["q_T"])
        entry["wall_time_s"] = time.perf_counter() - t0
        result["cases"][case.name] = entry
        args.out.write_text(json.dumps(result, indent=2) + "\n")
    log(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
