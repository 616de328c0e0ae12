"""Benchmark PairDistances (exact Coal pair distances with joint-space gradients: the refinement's rows)
against its previous implementation, on the calls the planner makes.

The previous implementation (main at 50ef6ff: a Python loop over the selected pairs, then the gradients with
``Robot.joint_transforms`` and ``np.cross``; ``pin.computeDistances`` over every pair per configuration) is
kept here as a private copy. The script records the ``evaluate`` and ``all_distances`` calls of one bi-layer
plan of case 1 (seed 0), replays them with both implementations in alternating rounds (paired: both see the
same load of this shared machine, the one that goes first alternates), and prints the time per call of each,
the ratio (old / new: higher is faster), median and range over the rounds, by call pattern, and how far the
results differ (beside how far the old code differs from itself when the same rows come in reverse order:
Coal's per-pair solvers carry state from one query to the next). With ``--plans S`` it then plans the
bi-layer case 1 with seeds 0..S-1 with each implementation in turn (after a warm-up plan with each) and
prints the wall and CPU times and F. No assertion.

Usage: ``python scripts/bench_pair_distances.py [--rounds 5] [--plans 3]``
"""

from __future__ import annotations

import argparse
import os
import time

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

import taccs
import taccs.planning.workspace as workspace
from taccs.collision.pair_gradients import GJK_TOLERANCE, PairDistances
from taccs.description.joints import N_JOINTS


class _OldPairDistances:
    """PairDistances as it was at 50ef6ff (one Coal call per selected pair, gradients with np.cross).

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


def _load() -> str:
    return "load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())


def record(case, seed: int) -> list[tuple]:  # noqa: ANN001
    """The (kind, q, select) of every PairDistances call of one bi-layer plan."""
    calls: list[tuple] = []
    evaluate, all_distances = PairDistances.evaluate, PairDistances.all_distances

    def rec_evaluate(self, q, select=None, gradient=True):  # noqa: ANN001, ANN202
        calls.append(("evaluate", np.array(q), None if select is None else np.array(select)))
        return evaluate(self, q, select, gradient)

    def rec_all(self, q):  # noqa: ANN001, ANN202
        calls.append(("all", np.array(q), None))
        return all_distances(self, q)

    PairDistances.evaluate, PairDistances.all_distances = rec_evaluate, rec_all
    try:
        taccs.plan(case, seed=seed, method="bilayer")
    finally:
        PairDistances.evaluate, PairDistances.all_distances = evaluate, all_distances
    return calls


def pattern(kind: str, q: np.ndarray) -> str:
    """The planner's batches: samples of arm 1's motion (arm 2 fixed), of arm 2's (arm 1 fixed), one q."""
    if len(q) == 1:
        return f"{kind}, one configuration"
    if np.all(q[:, :6] == q[0, :6]):
        return f"{kind}, arm 2 moving"
    if np.all(q[:, 6:] == q[0, 6:]):
        return f"{kind}, arm 1 moving"
    return f"{kind}, other"


def replay(impl, calls: list[tuple], repeat: int) -> float:  # noqa: ANN001
    """Seconds per call, the calls replayed ``repeat`` times in turn."""
    t0 = time.perf_counter()
    for _ in range(repeat):
        for kind, q, select in calls:
            if kind == "evaluate":
                impl.evaluate(q, select)
            else:
                impl.all_distances(q)
    return (time.perf_counter() - t0) / (repeat * len(calls))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--plans", type=int, default=0, help="also plan seeds 0..S-1 with each (bi-layer)")
    args = parser.parse_args()
    case = taccs.load_case("case1")
    print(_load())
    taccs.plan(case, seed=1, method="bilayer")  # numba kernels and caches warm
    calls = record(case, seed=0)
    ref, robot = case.reference_model, case.robot
    old, new = _OldPairDistances(ref, robot), PairDistances(ref, robot)
    groups: dict[str, list[tuple]] = {}
    for call in calls:
        groups.setdefault(pattern(call[0], call[1]), []).append(call)
    groups = {"evaluate, all calls": [c for c in calls if c[0] == "evaluate"], **groups}
    groups["all_distances, all calls"] = [c for c in calls if c[0] == "all"]
    print(f"recorded {len(calls)} calls of one bi-layer plan of case 1 (seed 0)")
    print(
        f"{'pattern':32s} {'calls':>5s} {'rows':>6s} {'hits':>6s} {'old ms/call':>11s} {'new ms/call':>11s} "
        f"{'ratio':>6s} {'(range)':>13s}"
    )
    for name, group in groups.items():
        times = {"old": [], "new": []}
        repeat = -(
            -200 // len(group)
        )  # at least 200 calls a round: a few calls are within the scheduler's noise
        for r in range(args.rounds):
            order = (("old", old), ("new", new)) if r % 2 == 0 else (("new", new), ("old", old))
            for label, impl in order:
                times[label].append(replay(impl, group, repeat) * 1e3)
        ratio = np.array(times["old"]) / np.array(times["new"])
        rows = sum(len(q) for _, q, _ in group)
        hits = sum(int(s.sum()) for _, _, s in group if s is not None)
        print(
            f"{name:32s} {len(group):5d} {rows:6d} {hits if hits else '':>6} {np.median(times['old']):11.3f} "
            f"{np.median(times['new']):11.3f} {np.median(ratio):6.2f} ({ratio.min():.2f}-{ratio.max():.2f})"
        )
    # Agreement, each from fresh objects in the plan's order.
    old, new, again = _OldPairDistances(ref, robot), PairDistances(ref, robot), _OldPairDistances(ref, robot)
    dd, dg, da, dself = [], [], [], []
    for kind, q, select in calls:
        if kind == "evaluate":
            (d0, g0), (d1, g1) = old.evaluate(q, select), new.evaluate(q, select)
            dd.append(np.abs(d1[select] - d0[select]))
            dg.append(np.abs(g1 - g0)[select].max(axis=-1))
        else:
            a0 = old.all_distances(q)
            da.append(np.abs(new.all_distances(q) - a0).ravel())
            dself.append(np.abs(again.all_distances(q[::-1])[::-1] - a0).ravel())
    for label, v in (
        ("evaluate distances, new - old [m]", dd),
        ("evaluate gradients, new - old [m/rad]", dg),
        ("all_distances, new - old [m]", da),
        ("all_distances, old (rows reversed) - old [m]", dself),
    ):
        v = np.concatenate(v)
        print(
            f"{label:46s} max {v.max():.1e}, > 1e-12: {np.mean(v > 1e-12):6.2%}, "
            f"> 1e-10: {np.mean(v > 1e-10):6.2%}"
        )
    print(_load())
    if args.plans:
        current = workspace.PairDistances
        results: dict[str, list] = {"old": [], "new": []}
        for cls in (_OldPairDistances, current):
            workspace.PairDistances = cls
            taccs.plan(case, seed=1, method="bilayer")  # warm-up
        for seed in range(args.plans):
            order = (("old", _OldPairDistances), ("new", current))
            for label, cls in order if seed % 2 == 0 else order[::-1]:
                workspace.PairDistances = cls
                t0, c0 = time.perf_counter(), time.process_time()
                plan = taccs.plan(case, seed=seed, method="bilayer")
                wall, cpu = time.perf_counter() - t0, time.process_time() - c0
                results[label].append((seed, wall, cpu, plan.F, plan.objectives["layer1"]))
        workspace.PairDistances = current
        for label, rows in results.items():
            for seed, wall, cpu, F, layer1 in rows:
                print(
                    f"bi-layer case 1 seed {seed} {label}: wall {wall:.2f} s (CPU {cpu:.2f} s)  "
                    f"F {F!r}  layer1 {layer1}"
                )
        cpus = {k: np.array([r[2] for r in v]) for k, v in results.items()}
        print(
            f"bi-layer CPU, median of {args.plans}: old {np.median(cpus['old']):.2f} s, "
            f"new {np.median(cpus['new']):.2f} s, paired ratio {np.median(cpus['old'] / cpus['new']):.2f}"
        )
        walls = {k: np.array([r[1] for r in v]) for k, v in results.items()}
        print(
            f"bi-layer wall, median of {args.plans}: old {np.median(walls['old']):.2f} s, "
            f"new {np.median(walls['new']):.2f} s, paired ratio {np.median(walls['old'] / walls['new']):.2f}"
        )
        print(_load())


if __name__ == "__main__":
    main()
