"""Exact (Coal) robot-obstacle distances of chosen pairs, with their gradients in joint space.

The local refinement of the planners imposes ``d_pair(q) >= threshold`` at motion samples as smooth
constraints. For a pair whose closest points are ``x`` (on a robot part moved by the first k joints) and ``y``
(on the obstacle), with unit normal ``n = (x - y) / |x - y|``, the distance changes with joint j (< k) as

    d d / d q_j = n . (w_j x x + v_j),

where ``(w_j, v_j)`` is joint j's screw axis at q in frame 1 (the space Jacobian column, Eq. 4's screws moved
by the joints before j). The closest points of convex shapes move continuously while the shapes are apart,
so these are the exact derivatives wherever the closest points are unique.

Shapes: configurations (N, 12) [rad]; distances (N, P) [m]; gradients (N, P, 12) [m/rad].
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from taccs.description.joints import N_JOINTS

__all__ = ["GJK_TOLERANCE", "PairDistances"]

#: Tolerance of Coal's GJK for these distances [m].
GJK_TOLERANCE = 1e-10


class PairDistances:
    """Exact distances and joint-space gradients of the robot-obstacle pairs of a reference model.

    Args:
        reference: a :class:`taccs.collision.reference.ReferenceModel` (its geometry and pairs are reused).
        robot: the :class:`taccs.kinematics.robot.Robot` whose screws give the gradients.

    Attributes:
        pairs: (robot part, obstacle) names of the P pairs, in column order.
    """

    def __init__(self, reference, robot) -> None:  # noqa: ANN001
        self._model = reference.model
        self._data = self._model.createData()
        geom = reference.geom
        n_robot = len(reference.part_names)
        self._geom = geom
        self._gdata = pin.GeometryData(geom)
        # GJK's default tolerance (1e-6) makes the distance jitter by microns between calls; the refinement
        # differentiates it, so ask for near machine precision (the cost is a few more GJK iterations).
        for request in self._gdata.distanceRequests:
            request.gjk_tolerance = GJK_TOLERANCE
            request.gjk_initial_guess = coal.GJKInitialGuess.DefaultGuess
        index = [
            k for k, cp in enumerate(geom.collisionPairs) if (cp.first < n_robot) != (cp.second < n_robot)
        ]
        self._pair_index = np.array(index, dtype=np.intp)
        first = np.array(
            [int(min(geom.collisionPairs[k].first, geom.collisionPairs[k].second)) for k in index]
        )
        second = np.array(
            [int(max(geom.collisionPairs[k].first, geom.collisionPairs[k].second)) for k in index]
        )
        self.pairs = tuple(
            (reference.part_names[a], reference.obstacle_names[b - n_robot])
            for a, b in zip(first, second, strict=True)
        )
        #: Joints moving the robot part of each pair (Pinocchio joint index = number of leading joints).
        # A model with the robot-obstacle pairs only, for all-pairs queries in one C++ call per configuration.
        self._all_geom = pin.GeometryModel()
        for obj in geom.geometryObjects:
            self._all_geom.addGeometryObject(obj)
        for a, b in zip(first, second, strict=True):
            self._all_geom.addCollisionPair(pin.CollisionPair(int(a), int(b)))
        self._all_gdata = pin.GeometryData(self._all_geom)
        for request in self._all_gdata.distanceRequests:
            request.gjk_tolerance = GJK_TOLERANCE
            request.gjk_initial_guess = coal.GJKInitialGuess.DefaultGuess
        self._moving = np.array([geom.geometryObjects[int(a)].parentJoint for a in first], dtype=np.intp)
        self._screws = robot.space_screws
        self._robot = robot
        self._q_index = np.asarray(robot.q_index)

    def __len__(self) -> int:
        return len(self.pairs)

    def all_distances(self, q: ArrayLike) -> NDArray[np.float64]:
        """Exact distances of every pair at configurations q (N, 12) [rad]: shape (N, P) [m]."""
        q = np.asarray(q, dtype=float)
        if q.ndim != 2 or q.shape[1] != N_JOINTS or not np.all(np.isfinite(q)):
            raise ValueError(f"q must be finite with shape (N, {N_JOINTS}), got {np.shape(q)}")
        out = np.empty((q.shape[0], len(self.pairs)))
        qp = np.zeros(self._model.nq)
        results = self._all_gdata.distanceResults
        for t, row in enumerate(q):
            qp[self._q_index] = row
            pin.computeDistances(self._model, self._data, self._all_geom, self._all_gdata, qp)
            out[t] = [r.min_distance for r in results]
        return out

    def evaluate(
        self, q: ArrayLike, select: NDArray[np.bool_] | None = None, gradient: bool = True
    ) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
        """Distances (and gradients) of the selected pairs at configurations q.

        Args:
            q: shape (N, 12) [rad].
            select: shape (N, P) bool, the pairs to compute (others are returned as +inf, gradient 0);
                None: all pairs.
            gradient: also return the gradients.

        Returns:
            ``(d, g)``: distances (N, P) [m] (negative when the shapes overlap) and gradients (N, P, 12)
            [m/rad] (None when ``gradient`` is False).
        """
        q = np.asarray(q, dtype=float)
        if q.ndim != 2 or q.shape[1] != N_JOINTS or not np.all(np.isfinite(q)):
            raise ValueError(f"q must be finite with shape (N, {N_JOINTS}), got {np.shape(q)}")
        n, n_pairs = q.shape[0], len(self.pairs)
        sel = np.ones((n, n_pairs), dtype=bool) if select is None else np.asarray(select, dtype=bool)
        d = np.full((n, n_pairs), np.inf)
        g = np.zeros((n, n_pairs, N_JOINTS)) if gradient else None
        if not sel.any():
            return d, g
        rows = np.flatnonzero(sel.any(axis=1))
        if gradient:
            R, p = self._robot.joint_transforms(q[rows])
            w0, v0 = self._screws[:, :3], self._screws[:, 3:]
            # Screw of joint j at q: (R w, R v + p x R w) with (R, p) the product of the joints before j.
            w = np.einsum("njab,jb->nja", R[:, :N_JOINTS], w0)
            v = np.einsum("njab,jb->nja", R[:, :N_JOINTS], v0) + np.cross(p[:, :N_JOINTS], w)
        qp = np.zeros(self._model.nq)
        results = self._gdata.distanceResults
        pairs = self._geom.collisionPairs
        hit_r, hit_t, hit_c, xs, ys, normals = [], [], [], [], [], []
        for r, t in enumerate(rows):
            qp[self._q_index] = q[t]
            pin.updateGeometryPlacements(self._model, self._data, self._geom, self._gdata, qp)
            for c in np.flatnonzero(sel[t]):
                k = int(self._pair_index[c])
                pin.computeDistance(self._geom, self._gdata, k)
                res = results[k]
                d[t, c] = res.min_distance
                if not gradient:
                    continue
                x, y = res.getNearestPoint1(), res.getNearestPoint2()
                if pairs[k].first >= pairs[k].second:
                    x, y = y, x
                hit_r.append(r)
                hit_t.append(t)
                hit_c.append(c)
                xs.append(x)
                ys.append(y)
                normals.append(res.normal)
        if gradient and hit_c:
            hr, ht, hc = np.array(hit_r), np.array(hit_t), np.array(hit_c)
            x = np.array(xs)
            diff = x - np.array(ys)
            norm = np.sqrt(np.einsum("ka,ka->k", diff, diff))
            # Apart: d grows along x - y. Overlapping: Coal's normal points from the robot part to the
            # obstacle, so the penetration shrinks when the part moves against it.
            apart = (d[ht, hc] > 0.0) & (norm > 1e-12)
            n_ = np.where(apart[:, None], diff / np.where(apart, norm, 1.0)[:, None], -np.array(normals))
            # n . (w_j x x + v_j) = (x x n) . w_j + n . v_j for every joint j, masked to the moving ones.
            grad = np.einsum("ka,kja->kj", np.cross(x, n_), w[hr]) + np.einsum("ka,kja->kj", n_, v[hr])
            moving = np.arange(N_JOINTS)[None, :] < self._moving[hc][:, None]
            g[ht, hc] = np.where(moving, grad, 0.0)
        return d, g
