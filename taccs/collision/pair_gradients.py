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
#: Coal's normal is read for pairs closer than this [m]: the gradient follows it where the shapes overlap
#: (or the closest points coincide), and the closest points elsewhere.
_NORMAL_BELOW = 1e-9


def _geometry_data(geom) -> pin.GeometryData:  # noqa: ANN001
    gdata = pin.GeometryData(geom)
    # GJK's default tolerance (1e-6) makes the distance jitter by microns between calls; the refinement
    # differentiates it, so ask for near machine precision (the cost is a few more GJK iterations).
    for request in gdata.distanceRequests:
        request.gjk_tolerance = GJK_TOLERANCE
        request.gjk_initial_guess = coal.GJKInitialGuess.DefaultGuess
    return gdata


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
        self._gdata = _geometry_data(geom)
        index = [
            k for k, cp in enumerate(geom.collisionPairs) if (cp.first < n_robot) != (cp.second < n_robot)
        ]
        self._pair_index = np.array(index, dtype=np.intp)
        cps = [geom.collisionPairs[k] for k in index]
        first = np.array([int(min(cp.first, cp.second)) for cp in cps], dtype=np.intp)
        second = np.array([int(max(cp.first, cp.second)) for cp in cps], dtype=np.intp)
        self.pairs = tuple(
            (reference.part_names[a], reference.obstacle_names[b - n_robot])
            for a, b in zip(first, second, strict=True)
        )
        self._first, self._second = first, second
        #: Coal's nearest points come (obstacle, part) for pairs stored obstacle first.
        self._swap = np.array([cp.first >= cp.second for cp in cps], dtype=bool)
        #: Joints moving the robot part of each pair (Pinocchio joint index = number of leading joints).
        self._moving = np.array([geom.geometryObjects[int(a)].parentJoint for a in first], dtype=np.intp)
        self._q_index = np.asarray(robot.q_index)
        # The gradients read the robot's screws at q from Pinocchio's space Jacobian (its columns [v; w] are
        # the screws [w; v] moved by the joints before each one): one C++ call per configuration.
        home = pin.computeJointJacobians(self._model, self._data, np.zeros(self._model.nq))[:, self._q_index]
        if not np.allclose(np.roll(home, 3, axis=0).T, robot.space_screws, rtol=0.0, atol=1e-9):
            raise ValueError("the robot's screws differ from the reference model's kinematics")
        self._results = list(self._gdata.distanceResults)
        self._any_swap = bool(self._swap.any())
        self._q_identity = bool(np.array_equal(self._q_index, np.arange(self._model.nv)))
        #: (P, 12) 1 where joint j moves the part of pair c, else 0.
        self._moving_mask = (np.arange(N_JOINTS)[None, :] < self._moving[:, None]).astype(float)
        # A model with the robot-obstacle pairs only, for all-pairs queries in one C++ call per configuration.
        self._all_geom = pin.GeometryModel()
        for obj in geom.geometryObjects:
            self._all_geom.addGeometryObject(obj)
        for a, b in zip(first, second, strict=True):
            self._all_geom.addCollisionPair(pin.CollisionPair(int(a), int(b)))
        self._all_gdata = _geometry_data(self._all_geom)
        # Proxies of the results, made once: boost.python builds a new one on every element access (~0.35 us,
        # more than reading the value), and the vector never moves (its size is fixed by the model).
        self._all_results = list(self._all_gdata.distanceResults)
        # For all-pairs queries, by the number c of leading joints that are the same in every configuration
        # of a batch: the pairs whose part only joints 1..c move (one query for the batch) and the others.
        self._splits: dict[int, tuple] = {}

    def __len__(self) -> int:
        return len(self.pairs)

    def _split(self, c: int) -> tuple:
        """(columns, active-pair map, result proxies) of the pairs moved by joints 1..c only, and of the
        others. The two groups share one GeometryData (Coal's per-pair solvers keep state from one query to
        the next), switched by its active pairs."""
        if c not in self._splits:
            n_geom = len(self._all_geom.geometryObjects)
            groups = []
            for cols in (np.flatnonzero(self._moving <= c), np.flatnonzero(self._moving > c)):
                active = np.zeros((n_geom, n_geom), dtype=bool)
                active[self._first[cols], self._second[cols]] = True
                groups.append((cols, active, [self._all_results[i] for i in cols]))
            self._splits[c] = tuple(groups)
        return self._splits[c]

    def _pinocchio_q(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        qp = np.zeros((q.shape[0], self._model.nq))
        qp[:, self._q_index] = q
        return qp

    def all_distances(self, q: ArrayLike) -> NDArray[np.float64]:
        """Exact distances of every pair at configurations q (N, 12) [rad]: shape (N, P) [m]."""
        q = self._checked(q)
        out = np.empty((q.shape[0], len(self.pairs)))
        if q.shape[0] == 0:
            return out
        # A part moved by the first k joints is at the same place in every configuration whose first k
        # angles agree (the refinement's samples of arm 2's motion share arm 1's): same Coal query, once.
        changed = np.any(q != q[0], axis=0)
        fixed, varying = self._split(int(np.argmax(changed)) if changed.any() else N_JOINTS)
        qp = self._pinocchio_q(q)
        model, data, geom, gdata = self._model, self._data, self._all_geom, self._all_gdata
        if fixed[0].size:
            cols, active, results = fixed
            gdata.setActiveCollisionPairs(geom, active)
            pin.computeDistances(model, data, geom, gdata, qp[0])
            out[:, cols] = [r.min_distance for r in results]
        if varying[0].size:
            cols, active, results = varying
            gdata.setActiveCollisionPairs(geom, active)
            rows = []
            for row in qp:
                pin.computeDistances(model, data, geom, gdata, row)
                rows.append([r.min_distance for r in results])
            out[:, cols] = rows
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
        q = self._checked(q)
        n, n_pairs = q.shape[0], len(self.pairs)
        sel = np.ones((n, n_pairs), dtype=bool) if select is None else np.asarray(select, dtype=bool)
        d = np.full((n, n_pairs), np.inf)
        g = np.zeros((n, n_pairs, N_JOINTS)) if gradient else None
        ht, hc = np.nonzero(sel)  # row-major: the hits of each configuration together
        if ht.size:
            d[ht, hc], gr = self._rows(q, ht, hc, gradient)
            if gradient:
                g[ht, hc] = gr
        return d, g

    def evaluate_rows(
        self, q: ArrayLike, config: ArrayLike, pair: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Distances and gradients of R (configuration, pair) rows: what :meth:`evaluate` gives at
        ``select[config, pair]``, without its (N, P) and (N, P, 12) arrays.

        Args:
            q: configurations, shape (N, 12) [rad].
            config: each row's configuration (index into q), shape (R,).
            pair: each row's pair (column of :attr:`pairs`), shape (R,); no (config, pair) twice.

        Returns:
            ``(d, g)``: shapes (R,) [m] and (R, 12) [m/rad].
        """
        q = self._checked(q)
        config, pair = np.asarray(config, dtype=np.intp), np.asarray(pair, dtype=np.intp)
        if config.size == 0:
            return np.zeros(0), np.zeros((0, N_JOINTS))
        # The queries in :meth:`evaluate`'s order (by configuration, then pair): Coal's per-pair solvers keep
        # state from one query to the next, so another order could differ in the last bits.
        order = np.lexsort((pair, config))
        d, g = self._rows(q, config[order], pair[order], True)
        out_d, out_g = np.empty_like(d), np.empty_like(g)
        out_d[order], out_g[order] = d, g
        return out_d, out_g

    def _checked(self, q: ArrayLike) -> NDArray[np.float64]:
        q = np.asarray(q, dtype=float)
        if q.ndim != 2 or q.shape[1] != N_JOINTS or not np.all(np.isfinite(q)):
            raise ValueError(f"q must be finite with shape (N, {N_JOINTS}), got {np.shape(q)}")
        return q

    def _rows(
        self, q: NDArray[np.float64], ht: NDArray[np.intp], hc: NDArray[np.intp], gradient: bool
    ) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
        """Distances (R,) and, with ``gradient``, gradients (R, 12) of the rows (configuration ``ht``, pair
        ``hc``), queried in the given order (those of one configuration together)."""
        model, data, geom, gdata = self._model, self._data, self._geom, self._gdata
        results = self._results
        qp = self._pinocchio_q(q)
        dist: list[float] = []
        points, row, jac, overlap = [], [], [], []
        last = -1
        for i, (t, k) in enumerate(zip(ht.tolist(), self._pair_index[hc].tolist(), strict=True)):
            if t != last:
                last = t
                if gradient:
                    # Space Jacobian (Pinocchio's [v; w] in frame 1) and the joint placements it computes.
                    jac.append(pin.computeJointJacobians(model, data, qp[t]).copy())
                    pin.updateGeometryPlacements(model, data, geom, gdata)
                else:
                    pin.updateGeometryPlacements(model, data, geom, gdata, qp[t])
            pin.computeDistance(geom, gdata, k)
            res = results[k]
            value = res.min_distance
            dist.append(value)
            if gradient:
                points.append(res.getNearestPoint1())
                points.append(res.getNearestPoint2())
                row.append(len(jac) - 1)
                if value <= _NORMAL_BELOW:
                    # A view of the result's memory: the next query of the same pair overwrites it.
                    overlap.append(i)
                    overlap.append(res.normal.copy())
        d = np.array(dist)
        if not gradient:
            return d, None
        xy = np.array(points).reshape(-1, 2, 3)
        if self._any_swap:
            xy = np.where(self._swap[hc][:, None, None], xy[:, ::-1], xy)
        x = xy[:, 0]
        diff = x - xy[:, 1]
        norm = np.sqrt(np.einsum("ka,ka->k", diff, diff))
        # Apart: d grows along x - y. Overlapping: Coal's normal points from the robot part to the
        # obstacle, so the penetration shrinks when the part moves against it.
        apart = (d > 0.0) & (norm > 1e-12)
        # m = (n, x x n): n . (w_j x x + v_j) = (x x n) . w_j + n . v_j = m . J_j for every joint j
        # (J_j = [v_j; w_j], Pinocchio's order), masked to the moving ones.
        m = np.empty((len(dist), 6))
        n_ = m[:, :3]
        n_[:] = diff / np.where(apart, norm, 1.0)[:, None]
        if not apart.all():
            normal = dict(zip(overlap[::2], overlap[1::2], strict=True))
            for i in np.flatnonzero(~apart).tolist():
                n_[i] = -normal[i]
        m[:, 3] = x[:, 1] * n_[:, 2] - x[:, 2] * n_[:, 1]
        m[:, 4] = x[:, 2] * n_[:, 0] - x[:, 0] * n_[:, 2]
        m[:, 5] = x[:, 0] * n_[:, 1] - x[:, 1] * n_[:, 0]
        J = np.array(jac)[row]
        if not self._q_identity:
            J = J[:, :, self._q_index]  # Jacobian columns in q12's order
        return d, np.einsum("ka,kaj->kj", m, J) * self._moving_mask[hc]
