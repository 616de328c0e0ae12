"""Exact reference distances with Coal through Pinocchio, and the robot's self-distances.

The robot's geometry is the URDF's collision geometry (``pin.buildGeomFromUrdf``); Pinocchio names those
objects ``<link>_<i>`` (i = index of the collision element within its link), so the part names (``R22``) are
read back from the URDF's ``<collision name=...>`` in file order. Obstacles are added as fixed geometry:
polytopes as ``coal.Convex`` hulls of their vertices, cylinders and the capsule as ``coal.Cylinder`` (Coal
cylinders run along their local z axis and are centred, so each is placed at the midpoint of ``p1 p2`` with z
along ``p2 - p1``).

Distances are exact for the true shapes (GJK/EPA, accurate to ~1e-6 m); overlapping shapes have distance 0
here (Coal's negative penetration depth is clipped), so ``lower_bound == distance``.

Self-distances: every pair of robot parts except "adjacent" ones, where adjacent means (a) rigidly joined:
moved by the same joint (the same link, or links joined by fixed joints: R11 on arm1_link6 and R12 on
docking_link), or (b) on two links joined by one revolute joint (e.g. R2/R3 and R4/R5/R6 around arm-1 J2,
R11/R12 and R13/R14 around arm-2 J1), whose housings overlap or touch by construction, or (c) in contact at
home (distance <= ``CONTACT_TOL`` at q = 0). Both arms and the docking link take part: arm 2 against arm 1 and
the base, and each arm against its own non-neighbouring links.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from taccs.collision.clearance import MOUNTED_PARTS, ClearanceBatch, ClearanceResult
from taccs.collision.robot_envelope import N_JOINTS, robot_geometry
from taccs.errors import RobotDescriptionError
from taccs.kinematics.robot import load_robot
from taccs.obstacles import BoxObstacle, CylinderObstacle

#: Two parts closer than this at home [m] are in contact by construction and not self-checked.
CONTACT_TOL = 1e-6


@dataclass(frozen=True)
class SelfDistanceResult:
    """Least distance between non-adjacent robot parts of one configuration.

    Attributes:
        distance: [m], 0 when two parts overlap.
        pair: the two parts, e.g. ``("R8", "R2")``.
        point_a, point_b: the closest points, shape (3,) [m] in frame 1.
    """

    distance: float
    pair: tuple[str, str]
    point_a: NDArray[np.float64]
    point_b: NDArray[np.float64]


def _obstacle_geometry(obs) -> tuple[coal.CollisionGeometry, pin.SE3]:
    if isinstance(obs, BoxObstacle):
        verts = [np.asarray(v, dtype=float) for v in obs.vertices]
        return coal.Convex.convexHull(verts, False, ""), pin.SE3.Identity()
    if isinstance(obs, CylinderObstacle):
        p1, p2 = np.asarray(obs.p1, dtype=float), np.asarray(obs.p2, dtype=float)
        z = (p2 - p1) / np.linalg.norm(p2 - p1)
        helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        x = np.cross(helper, z)
        x /= np.linalg.norm(x)
        rot = np.column_stack([x, np.cross(z, x), z])
        return coal.Cylinder(obs.radius, float(np.linalg.norm(p2 - p1))), pin.SE3(rot, (p1 + p2) / 2)
    raise TypeError(f"obstacle {getattr(obs, 'name', obs)!r} is neither a box nor a cylinder")


class ReferenceModel:
    """Pinocchio + Coal model of one case: robot collision geometry, obstacles, and the pairs to check.

    Attributes:
        model, data: the Pinocchio model of the case's URDF.
        geom: the GeometryModel (robot parts first, then the obstacles, the capsule last).
        part_names: robot part of each robot geometry object; ``obstacle_names``: the obstacles.
        self_pairs: the (part a, part b) pairs of the self-distance check.
    """

    def __init__(self, case) -> None:
        path = str(case.robot_path)
        robot = getattr(case, "robot", None)
        robot = load_robot(case.robot_path) if robot is None else robot
        self.model = robot.model
        self.data = self.model.createData()
        # q12 is the chain order; Pinocchio's q must be the same (one revolute joint per q entry, in order).
        idx_q = [self.model.joints[j].idx_q for j in range(1, self.model.njoints)]
        if self.model.nq != N_JOINTS or idx_q != list(range(N_JOINTS)):
            raise RobotDescriptionError(
                f"URDF {path}: expected {N_JOINTS} revolute joints in chain order, "
                f"got nq = {self.model.nq}, idx_q = {idx_q}"
            )
        # The same collision geometry and part names as the envelope (one reader of the URDF).
        geom, self.part_names, self._part_moving = robot_geometry(robot)
        n_robot = len(geom.geometryObjects)
        obstacles = (*case.obstacles, case.capsule)
        self.obstacle_names = tuple(o.name for o in obstacles)
        for obs in obstacles:
            shape, placement = _obstacle_geometry(obs)
            geom.addGeometryObject(pin.GeometryObject(obs.name, 0, 0, placement, shape))
        # Robot x obstacle pairs (not the mounted parts against the capsule).
        self._obs_pairs: list[tuple[int, int]] = []
        for i, part in enumerate(self.part_names):
            for j, obs in enumerate(obstacles):
                if obs is case.capsule and part in MOUNTED_PARTS:
                    continue
                self._obs_pairs.append((i, j))
        self._self_pairs = self._select_self_pairs(geom, n_robot)
        self.self_pairs = tuple((self.part_names[a], self.part_names[b]) for a, b in self._self_pairs)
        for i, j in self._obs_pairs:
            geom.addCollisionPair(pin.CollisionPair(i, n_robot + j))
        for a, b in self._self_pairs:
            geom.addCollisionPair(pin.CollisionPair(a, b))
        self.geom = geom
        self.gdata = pin.GeometryData(geom)
        self._n_robot = n_robot
        self._n_obs_pairs = len(self._obs_pairs)
        #: For each self pair, how many leading joints of q12 move each of its two parts (smaller first),
        #: shape (P, 2): only joints ``lo + 1 .. hi`` move one part relative to the other.
        self.self_pair_moving = np.sort(
            np.array(
                [[self._part_moving[a], self._part_moving[b]] for a, b in self._self_pairs], dtype=np.intp
            ).reshape(-1, 2),
            axis=1,
        )
        # Robot parts and self pairs only, so self-distance queries skip the obstacle pairs.
        self_geom = pin.GeometryModel()
        for g in geom.geometryObjects[:n_robot]:
            self_geom.addGeometryObject(g)
        for a, b in self._self_pairs:
            self_geom.addCollisionPair(pin.CollisionPair(a, b))
        self._self_geom, self._self_gdata = self_geom, pin.GeometryData(self_geom)

    def _select_self_pairs(self, geom: pin.GeometryModel, n_robot: int) -> list[tuple[int, int]]:
        """Pairs of robot parts that are neither rigidly joined, nor on joints connected to each other, nor in
        contact at home."""
        model = self.model
        joint = [g.parentJoint for g in geom.geometryObjects[:n_robot]]
        home = pin.neutral(model)
        probe = pin.GeometryModel()
        for g in geom.geometryObjects[:n_robot]:
            probe.addGeometryObject(g)
        for a in range(n_robot):
            for b in range(a + 1, n_robot):
                probe.addCollisionPair(pin.CollisionPair(a, b))
        pdata = pin.GeometryData(probe)
        pin.computeDistances(model, self.data, probe, pdata, home)
        pairs = []
        for k, cp in enumerate(probe.collisionPairs):
            a, b = cp.first, cp.second
            ja, jb = joint[a], joint[b]
            if ja == jb or model.parents[ja] == jb or model.parents[jb] == ja:
                continue
            if pdata.distanceResults[k].min_distance <= CONTACT_TOL:
                continue
            pairs.append((a, b))
        return pairs

    # ----------------------------------------------------------------------------------------------- queries
    def _compute(self, q: NDArray[np.float64]) -> None:
        pin.computeDistances(self.model, self.data, self.geom, self.gdata, q)

    def _best(self, lo: int, hi: int) -> tuple[int, float, NDArray[np.float64], NDArray[np.float64]]:
        res = self.gdata.distanceResults
        dists = np.array([res[k].min_distance for k in range(lo, hi)])
        k = int(np.argmin(dists))
        r = res[lo + k]
        return k, max(float(dists[k]), 0.0), np.array(r.getNearestPoint1()), np.array(r.getNearestPoint2())

    def distance(self, q12: ArrayLike) -> ClearanceResult:
        """Exact robot-obstacle distance for one configuration (12,) [rad]; ``lower_bound == distance``."""
        q = _check_q(q12)
        self._compute(q)
        k, d, x, y = self._best(0, self._n_obs_pairs)
        i, j = self._obs_pairs[k]
        return ClearanceResult(d, d, (self.part_names[i], self.obstacle_names[j]), x, y)

    def distance_batch(self, q: ArrayLike) -> ClearanceBatch:
        """Exact robot-obstacle distances for (N, 12) configurations [rad] (a loop over Coal)."""
        q = np.asarray(q, dtype=float)
        if q.ndim != 2 or q.shape[1] != N_JOINTS:
            raise ValueError(f"q must have shape (N, {N_JOINTS}), got {q.shape}")
        if not np.isfinite(q).all():
            raise ValueError(
                f"q must be finite; row {int(np.flatnonzero(~np.isfinite(q).all(axis=1))[0])} is not"
            )
        n = q.shape[0]
        d = np.empty(n)
        part = np.empty(n, dtype=np.intp)
        obst = np.empty(n, dtype=np.intp)
        x, y = np.empty((n, 3)), np.empty((n, 3))
        for t in range(n):
            self._compute(q[t])
            k, d[t], x[t], y[t] = self._best(0, self._n_obs_pairs)
            part[t], obst[t] = self._obs_pairs[k]
        return ClearanceBatch(
            d, d.copy(), part, obst, x, y, np.zeros(n, dtype=bool), self.part_names, self.obstacle_names
        )

    def pair_distances(self, q12: ArrayLike) -> dict[tuple[str, str], float]:
        """Exact distance [m] of every robot part x obstacle pair of one configuration."""
        self._compute(_check_q(q12))
        res = self.gdata.distanceResults
        return {
            (self.part_names[i], self.obstacle_names[j]): max(res[k].min_distance, 0.0)
            for k, (i, j) in enumerate(self._obs_pairs)
        }

    def self_distance_pairs(self, q: ArrayLike) -> NDArray[np.float64]:
        """Coal distance [m] of every self pair (:attr:`self_pairs`, in that order), 0 where parts overlap.

        Args:
            q: joint angles [rad], shape (N, 12) or (12,).

        Returns:
            shape (N, P) or (P,), P = ``len(self_pairs)``.
        """
        qa = np.asarray(q, dtype=float)
        single = qa.ndim == 1
        qb = np.atleast_2d(qa)
        if qb.ndim != 2 or qb.shape[1] != N_JOINTS:
            raise ValueError(f"q must have shape (N, {N_JOINTS}) or ({N_JOINTS},), got {qa.shape}")
        out = np.empty((qb.shape[0], len(self._self_pairs)))
        res = self._self_gdata.distanceResults
        for t, row in enumerate(qb):
            pin.computeDistances(self.model, self.data, self._self_geom, self._self_gdata, row)
            out[t] = [r.min_distance for r in res]
        np.maximum(out, 0.0, out=out)
        return out[0] if single else out

    def self_distance(self, q12: ArrayLike) -> SelfDistanceResult:
        """Least distance between non-adjacent robot parts of one configuration (12,) [rad]."""
        self._compute(_check_q(q12))
        k, d, x, y = self._best(self._n_obs_pairs, self._n_obs_pairs + len(self._self_pairs))
        a, b = self._self_pairs[k]
        return SelfDistanceResult(d, (self.part_names[a], self.part_names[b]), x, y)


def _check_q(q12: ArrayLike) -> NDArray[np.float64]:
    q = np.asarray(q12, dtype=float)
    if q.shape != (N_JOINTS,):
        raise ValueError(f"q12 must have shape ({N_JOINTS},), got {q.shape}")
    if not np.isfinite(q).all():  # a NaN would leave Coal's cached GJK guesses NaN for later calls
        raise ValueError(f"q12 must be finite, got {q.tolist()}")
    return q


_MODELS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def reference_model(case) -> ReferenceModel:
    """The :class:`ReferenceModel` of ``case``, built on first use and cached while the case lives."""
    model = _MODELS.get(case)
    if model is None:
        model = ReferenceModel(case)
        _MODELS[case] = model
    return model


def exact_distance(case, q12: ArrayLike) -> ClearanceResult:
    """Exact (Coal) robot-obstacle distance of one configuration (12,) [rad], as ``min_distance`` reports."""
    return reference_model(case).distance(q12)


def exact_distance_batch(case, q: ArrayLike) -> ClearanceBatch:
    """Exact (Coal) robot-obstacle distances of (N, 12) configurations [rad]."""
    return reference_model(case).distance_batch(q)


def self_distance(case, q12: ArrayLike) -> SelfDistanceResult:
    """Least distance between non-adjacent robot parts (both arms, the docking link) of one configuration."""
    return reference_model(case).self_distance(q12)


def self_distance_pairs(case, q: ArrayLike) -> tuple[NDArray[np.float64], tuple[tuple[str, str], ...]]:
    """Coal distance of every checked pair of robot parts (both arms, the docking link), per configuration.

    Args:
        case: a :class:`~taccs.case.Case`.
        q: joint angles [rad], shape (N, 12) or (12,).

    Returns:
        distances [m] of shape (N, P) (or (P,) for one configuration), 0 where two parts overlap, and the P
        pairs ``(part a, part b)`` in column order (``reference_model(case).self_pairs``; which joints move
        each pair's parts: ``reference_model(case).self_pair_moving``).
    """
    ref = reference_model(case)
    return ref.self_distance_pairs(q), ref.self_pairs
