"""Clearance DI(q) of Eq. 6 over the hybrid envelope, with a certified lower bound, batched.

``DI = min { fun_CP(rho_i, tau_k), fun_PP(zeta_j, tau_k) }`` (Eq. 6): the least distance between the robot's
circle slices / end discs / box faces (:mod:`taccs.collision.robot_envelope`) and the obstacles' faces
(:mod:`taccs.collision.scene`), over every robot part x obstacle pair except R1 and R2 x capsule (they are
mounted on it, docs/decisions.md, The capsule). Containment counts as collision (distance 0): a robot
element whose
centre lies inside an obstacle polytope, or an obstacle vertex inside a robot part.

Certified lower bound (docs/decisions.md, The guarantee). Let C be a robot cylinder with actual slice
spacing h, O a
convex obstacle and P its envelope (O itself for a box, the circumscribed prism for a cylinder, so O is inside
P). Let x in C and y in O be a closest pair of the true shapes, d_true = |x - y|.

* If d_true > 0, x lies on the surface of C: on an end disc (part of the envelope), or on the side surface at
  an axial position within h/2 of a slice circle, so moving x along the axis reaches a slice point x' with
  |x - x'| <= h/2. As y is in P, ``DI_pair <= |x' - y| <= d_true + h/2``.
* If the true shapes touch or overlap (d_true = 0): if O meets the surface of C, the same argument gives
  DI_pair <= h/2. Otherwise O is inside C or C inside O. If C is inside O (inside P) every element centre is
  inside P (containment, DI_pair = 0). If O is inside C, either P pokes out of C and crosses its surface
  (DI_pair <= h/2, as before), or P lies inside C and its vertices are inside C (containment, 0).

So ``d_true >= DI_pair - h/2`` for every pair, and ``lower_bound = min over pairs max(0, DI_pair - h_pair/2)``
never exceeds the true distance (boxes' faces are exact: h = 0). The other way round, slices and discs are
subsets of C and every prism point lies within ``epsilon_actual <= epsilon`` of O, so ``DI >= d_true -
epsilon``: ``-epsilon <= DI - d_true <= h/2``. The tests check both against Coal on >= 10,000 configurations
per case.

Culling (conservative): a part x obstacle pair, an element x obstacle pair or an element x face pair is
skipped only when a lower bound of its envelope distance, minus the part's h/2, already exceeds ``U``: the
smaller of ``cap`` and an upper bound of DI (the distance between an envelope point and an obstacle-surface
point of the pair whose bounding capsules are closest). Skipped pairs then have envelope distance > U >= DI
and true distance > U >= lower_bound, so neither result changes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from taccs.collision import _kernel_choice, _pipeline
from taccs.collision.robot_envelope import N_JOINTS, RobotEnvelope
from taccs.collision.scene import Scene

#: Configurations evaluated together; larger batches are cut into chunks of this size.
_CHUNK = 256
_BATCH_ARRAYS = ("distance", "lower_bound", "part", "obstacle", "point_robot", "point_obstacle", "capped")

#: Parts mounted on the capsule and not checked against it (docs/decisions.md, The capsule).
MOUNTED_PARTS = ("R1", "R2")


@dataclass(frozen=True)
class ClearanceResult:
    """DI of one configuration.

    Attributes:
        distance: the envelope clearance DI (Eq. 6) [m]; equal to ``cap`` (meaning ">= cap") when ``capped``.
        lower_bound: a distance [m] that provably does not exceed the true robot-obstacle distance.
        pair: (robot part, obstacle) attaining ``distance``, e.g. ``("R22", "O5")``; when ``capped``, the pair
            of the least distance computed (>= cap), or ``None`` when every pair was culled.
        point_robot, point_obstacle: the closest points, shape (3,) [m] in frame 1 (NaN when ``pair`` is
        None).
        capped: True when the distance is only known to be >= ``cap``.
    """

    distance: float
    lower_bound: float
    pair: tuple[str, str] | None
    point_robot: NDArray[np.float64]
    point_obstacle: NDArray[np.float64]
    capped: bool = False


@dataclass(frozen=True)
class ClearanceBatch:
    """DI of N configurations (arrays with the batch first).

    Attributes:
        distance, lower_bound: shape (N,) [m] (see :class:`ClearanceResult`).
        part, obstacle: indices into ``part_names`` / ``obstacle_names``, shape (N,) (-1 when capped and
        culled).
        point_robot, point_obstacle: shape (N, 3) [m].
        capped: shape (N,) bool.
        part_names, obstacle_names: the names the indices refer to.
    """

    distance: NDArray[np.float64]
    lower_bound: NDArray[np.float64]
    part: NDArray[np.intp]
    obstacle: NDArray[np.intp]
    point_robot: NDArray[np.float64]
    point_obstacle: NDArray[np.float64]
    capped: NDArray[np.bool_]
    part_names: tuple[str, ...]
    obstacle_names: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.distance)

    def pair(self, i: int) -> tuple[str, str] | None:
        """(robot part, obstacle) of configuration ``i``."""
        if self.part[i] < 0:
            return None
        return self.part_names[self.part[i]], self.obstacle_names[self.obstacle[i]]

    def __getitem__(self, i: int) -> ClearanceResult:
        return ClearanceResult(
            float(self.distance[i]),
            float(self.lower_bound[i]),
            self.pair(i),
            self.point_robot[i].copy(),
            self.point_obstacle[i].copy(),
            bool(self.capped[i]),
        )


class ClearanceModel:
    """Precomputation of Eq. 6 for one robot and one scene: the robot envelope, the scene, element tables.
    Build once (it owns no global state), pass it down, reuse.

    Args:
        robot: a :class:`~taccs.kinematics.robot.Robot`, or the path of its URDF.
        obstacles: the obstacles (boxes and cylinders; the capsule excluded).
        capsule: the hull the robot is mounted on (a cylinder), or ``None``.
        epsilon: the envelope error of cylindrical obstacles [m] (Section 3).
        slice_spacing: the largest spacing ``h`` [m] between the circle slices of a robot cylinder.
    """

    def __init__(self, robot, obstacles, capsule, epsilon: float, slice_spacing: float) -> None:
        self.env = RobotEnvelope(robot, slice_spacing)
        self.scene = Scene(tuple(obstacles), capsule, epsilon)
        env, sc = self.env, self.scene
        n_parts, n_obs = len(env.parts), len(sc.polytopes)
        self.allowed = np.ones((n_parts, n_obs), dtype=bool)
        for name in MOUNTED_PARTS:
            if name in env.part_names:
                self.allowed[env.part_index(name), sc.is_capsule] = False
        # Round elements: interior slice circles and end discs (an end disc contains its end circle).
        keep = ~env.circle_is_end
        part = np.concatenate([env.circle_part[keep], env.disc_part])
        order = np.argsort(part, kind="stable")
        self.r_part = part[order]
        self.r_centre = np.concatenate([env.circle_centre[keep], env.disc_centre])[order]
        self.r_normal = np.concatenate([env.circle_normal[keep], env.disc_normal])[order]
        self.r_radius = np.concatenate([env.circle_radius[keep], env.disc_radius])[order]
        self.r_is_disc = np.concatenate([np.zeros(keep.sum(), bool), np.ones(len(env.disc_part), bool)])[
            order
        ]
        self.r_k = env.part_n_moving[self.r_part]
        self.r_start, self.r_count = _ranges(self.r_part, n_parts)
        # Face elements of robot boxes.
        order = np.argsort(env.face_part, kind="stable")
        self.f_part = env.face_part[order]
        self.f_verts = env.face_vertices[order]
        self.f_k = env.part_n_moving[self.f_part]
        self.f_start, self.f_count = _ranges(self.f_part, n_parts)
        # Per-part home frames (for the obstacle-vertex containment test) and the joints that move them.
        self.p_k = env.part_n_moving
        self.p_R0, self.p_o0 = env.part_R0, env.part_o0
        self.p_is_box = np.array([p.kind == "box" for p in env.parts])
        self.p_n_int = np.array(
            [round(p.length / p.spacing) if p.kind == "cylinder" else 0 for p in env.parts]
        )
        self.p_half = np.array(
            [p.size / 2 if p.kind == "box" else [p.radius, p.radius, p.length / 2] for p in env.parts]
        )
        # Squared radius of each part's bounding sphere about its centre, with a margin for round-off (the
        # compiled kernel's containment test skips obstacle vertices outside it).
        corner = np.where(
            self.p_is_box, np.linalg.norm(self.p_half, axis=1), np.hypot(self.p_half[:, 0], self.p_half[:, 2])
        )
        self.p_rad2 = (corner * (1.0 + 1e-9) + 1e-12) ** 2
        # Obstacles: face ranges, vertex ranges, an interior point from which to cast rays.
        self.o_fstart, self.o_fcount = _ranges(sc.face_obstacle, n_obs)
        self.o_vstart, self.o_vcount = _ranges(sc.vertex_obstacle, n_obs)
        self.o_centre = np.array([p.vertices.mean(axis=0) for p in sc.polytopes])
        # All faces plus one dummy face (normal 0, offset +inf: height -inf), and each obstacle's face columns
        # padded with the dummy, for the plane heights of the pipeline.
        self.face_normal_ext = np.vstack([sc.face_normal, np.zeros((1, 3))])
        self.face_offset_ext = np.append(sc.face_offset, np.inf)
        f_max = sc.obs_normals.shape[1]
        self.o_face_cols = np.full((n_obs, f_max), len(sc.face_offset), dtype=np.intp)
        for o in range(n_obs):
            self.o_face_cols[o, : self.o_fcount[o]] = self.o_fstart[o] + np.arange(self.o_fcount[o])
        self.o_seg_d = sc.seg_b - sc.seg_a
        self.o_seg_len2 = np.einsum("oi,oi->o", self.o_seg_d, self.o_seg_d)
        self.o_seg_inv_len2 = 1.0 / self.o_seg_len2
        self.o_seg_ad = np.einsum("oi,oi->o", sc.seg_a, self.o_seg_d)
        self.o_seg_aa = np.einsum("oi,oi->o", sc.seg_a, sc.seg_a)
        self.p_sphere_r = 0.5 * np.linalg.norm(env.part_seg_b - env.part_seg_a, axis=1) + env.part_seg_radius
        self.o_axis_inside = np.array([p.kind == "prism" for p in sc.polytopes])
        self.half_h = env.part_spacing / 2.0
        # The part x obstacle pairs that are checked (not the mounted parts against the capsule), flat.
        self.ap_p, self.ap_o = (a.astype(np.intp) for a in np.nonzero(self.allowed))
        self.ap_flat = self.ap_p * n_obs + self.ap_o
        self.ap_radii = env.part_seg_radius[self.ap_p] + sc.seg_radius[self.ap_o]
        self.ap_half_h = self.half_h[self.ap_p]
        self.part_names = env.part_names
        self.obstacle_names = sc.names
        self._swept: NDArray[np.float64] | None = None
        # The same tables in the argument order of the compiled kernel (taccs.collision._compiled).
        order = np.argsort(env.face_part, kind="stable")
        self._tables = tuple(
            # integer tables as intp: the kernel's explicit signature (taccs.collision._kernel_choice)
            np.ascontiguousarray(a, dtype=np.intp if a.dtype.kind in "iu" else None)
            for a in (
                *env.robot._poe_tables,
                env.part_n_moving,
                env.part_seg_a,
                env.part_seg_b,
                self.half_h,
                self.p_R0,
                self.p_o0,
                self.p_is_box,
                self.p_n_int.astype(np.intp),
                self.p_half,
                self.p_rad2,
                self.ap_p,
                self.ap_o,
                self.ap_radii,
                sc.seg_a,
                sc.seg_b,
                self.o_fstart,
                self.o_fcount,
                self.o_vstart,
                self.o_vcount,
                sc.vertices,
                sc.face_normal,
                sc.face_offset,
                sc.face_nverts,
                sc.face_verts,
                sc.face_edge_n,
                sc.face_edge_c,
                sc.face_edge_nu,
                sc.face_edge_cu,
                sc.face_edge_nbr,
                self.r_start,
                self.r_count,
                self.r_centre,
                self.r_normal,
                self.r_radius,
                self.r_is_disc,
                self.r_k,
                self.f_start,
                self.f_count,
                self.f_verts,
                self.f_k,
            )
        )
        # Start getting the compiled kernel now (a cache load, or on a cold cache a compile in a child
        # process), so that it is ready as early as possible.
        _kernel_choice.start()

    @classmethod
    def for_problem(cls, robot, problem) -> ClearanceModel:
        """The model of a problem: anything with ``obstacles``, ``capsule``, ``epsilon``, ``slice_spacing``
        (a :class:`~taccs.case.Case` or a ``taccs.problem.Problem``)."""
        return cls(robot, problem.obstacles, problem.capsule, problem.epsilon, problem.slice_spacing)

    # ------------------------------------------------------------------------------------------------ API
    @property
    def swept_radii(self) -> NDArray[np.float64]:
        """See :func:`swept_bound`; shape (12,) [m]."""
        if self._swept is None:
            self._swept = _swept_radii(self.env)
        return self._swept

    def distance(self, q12: ArrayLike, cap: float | None = None) -> ClearanceResult:
        """DI (Eq. 6) and its certified lower bound for one configuration ``q12`` (12,) [rad]."""
        q = np.asarray(q12, dtype=float)
        if q.shape != (N_JOINTS,):
            raise ValueError(f"q12 must have shape ({N_JOINTS},), got {q.shape}")
        kernel = _kernel_choice.kernel()
        # The compiled kernel directly (a planner calls this in loops: the batch path's checks and
        # containers cost about a third of the kernel's time); anything unusual goes the batch way.
        if kernel is None or not math.isfinite(q.sum()) or (cap is not None and not cap > 0):
            return self.distance_batch(q[None], cap)[0]
        c = math.inf if cap is None else float(cap)
        dist, lower, part, obst = np.empty(1), np.empty(1), np.empty(1, np.intp), np.empty(1, np.intp)
        xr, yo = np.empty((1, 3)), np.empty((1, 3))
        q1 = np.ascontiguousarray(q).reshape(1, N_JOINTS)
        kernel(q1, c, *self._tables, dist, lower, part, obst, xr, yo)
        d, pi = float(dist[0]), int(part[0])
        pair = None if pi < 0 else (self.part_names[pi], self.obstacle_names[int(obst[0])])
        return ClearanceResult(d, float(lower[0]), pair, xr[0], yo[0], d >= c)

    def reference_batch(self, q: ArrayLike, cap: float | None = None) -> ClearanceBatch:
        """:meth:`distance_batch` by the numpy pipeline (:mod:`taccs.collision._pipeline`), the reference
        the compiled kernel is tested against; slower, the same results to round-off."""
        return self.distance_batch(q, cap, _compiled=False)

    def distance_batch(
        self, q: ArrayLike, cap: float | None = None, *, _compiled: bool = True
    ) -> ClearanceBatch:
        """DI (Eq. 6) for a batch of configurations.

        Args:
            q: joint angles [rad], shape (N, 12).
            cap: report distances above ``cap`` [m] as ``cap`` (``capped``), to save work; ``None``: exact.

        Returns:
            a :class:`ClearanceBatch` of N results.
        """
        q = np.asarray(q, dtype=float)
        if q.ndim != 2 or q.shape[1] != N_JOINTS:
            raise ValueError(f"q must have shape (N, {N_JOINTS}), got {q.shape}")
        if not np.isfinite(q).all():
            raise ValueError(f"q contains NaN/inf (rows {np.flatnonzero(~np.isfinite(q).all(axis=1))[:5]})")
        if cap is not None and not cap > 0:
            raise ValueError(f"cap must be > 0 (m) or None, got {cap!r}")
        cap = np.inf if cap is None else float(cap)
        if not _compiled:
            return self._reference_chunks(q, cap)
        return self._fastest(q, cap)

    def _fastest(self, q: NDArray[np.float64], cap: float) -> ClearanceBatch:
        """The compiled kernel if it is ready. Else (a cold cache, while it compiles) the screen kernel if it
        is, for the configurations it decides, and the numpy pipeline for the rest, chunk by chunk, until the
        kernel is ready; all give the same results to round-off."""
        kernel = _kernel_choice.kernel()
        if kernel is not None:
            return self._compiled_batch(kernel, q, cap)
        screen = _kernel_choice.screen_kernel()
        if screen is not None:
            res, decided = self._screened_batch(screen, q, cap)
            rest = np.flatnonzero(~decided)
            if len(rest):
                sub = self._numpy_until_compiled(q[rest], cap)
                for f in _BATCH_ARRAYS:
                    getattr(res, f)[rest] = getattr(sub, f)
            return res
        return self._numpy_until_compiled(q, cap)

    def _numpy_until_compiled(self, q: NDArray[np.float64], cap: float) -> ClearanceBatch:
        done = []
        start = 0
        while True:
            done.append(_evaluate(self, q[start : start + _CHUNK], cap))
            start += _CHUNK
            if start >= len(q):
                break
            kernel = _kernel_choice.kernel()
            if kernel is not None:
                done.append(self._compiled_batch(kernel, q[start:], cap))
                break
        return done[0] if len(done) == 1 else self._concat(done)

    def _outputs(self, n: int) -> tuple[NDArray, ...]:
        return (np.empty(n), np.empty(n), np.empty(n, np.intp), np.empty(n, np.intp), np.empty((n, 3)))

    def _screened_batch(self, screen, q: NDArray[np.float64], cap: float):  # noqa: ANN001, ANN202
        n = q.shape[0]
        out, yo, decided = self._outputs(n), np.empty((n, 3)), np.zeros(n, dtype=bool)
        screen(np.ascontiguousarray(q), cap, *self._tables, *out, yo, decided)
        dist, lower, part, obst, xr = out
        res = ClearanceBatch(
            dist, lower, part, obst, xr, yo, dist >= cap, self.part_names, self.obstacle_names
        )
        return res, decided

    def _compiled_batch(self, kernel, q: NDArray[np.float64], cap: float) -> ClearanceBatch:  # noqa: ANN001
        n = q.shape[0]
        out, yo = self._outputs(n), np.empty((n, 3))
        kernel(np.ascontiguousarray(q), cap, *self._tables, *out, yo)
        dist, lower, part, obst, xr = out
        return ClearanceBatch(
            dist, lower, part, obst, xr, yo, dist >= cap, self.part_names, self.obstacle_names
        )

    def _reference_chunks(self, q: NDArray[np.float64], cap: float) -> ClearanceBatch:
        if len(q) <= _CHUNK:
            return _evaluate(self, q, cap)
        # Chunks keep the working arrays in cache; the results are the same.
        return self._concat([_evaluate(self, q[i : i + _CHUNK], cap) for i in range(0, len(q), _CHUNK)])

    def _concat(self, parts: list[ClearanceBatch]) -> ClearanceBatch:
        return ClearanceBatch(
            *(np.concatenate([getattr(b, f) for b in parts]) for f in _BATCH_ARRAYS),
            self.part_names,
            self.obstacle_names,
        )


def _swept_radii(env: RobotEnvelope) -> NDArray[np.float64]:
    """Per joint j, an upper bound r_j [m] on the distance from joint j's axis of any robot surface point it
    moves, valid for every configuration (see :func:`swept_bound`)."""
    origin, axis = env.joint_origin0, env.joint_axis0
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)

    def axis_distance(x: NDArray[np.float64], j: int) -> NDArray[np.float64]:
        w = np.atleast_2d(x) - origin[j]
        return np.linalg.norm(w - np.outer(w @ axis[j], axis[j]), axis=-1)

    radii = np.zeros(N_JOINTS)
    for part in env.parts:
        k = part.n_moving - 1  # the last joint that moves the part; it is rigid in that joint's body
        if k < 0:
            continue
        T = part.T_part_home
        if part.kind == "box":
            pts = corners * part.size / 2 @ T[:3, :3].T + T[:3, 3]
            far_from_ok = np.linalg.norm(pts - origin[k], axis=1).max()
            to_axis = axis_distance(pts, k).max()
        else:
            a = T[:3, 2]
            ends = T[:3, 3] + np.outer([-part.length / 2, part.length / 2], a)
            w = ends - origin[k]
            h = w @ a
            rho = np.linalg.norm(w - np.outer(h, a), axis=1)
            far_from_ok = np.sqrt(h**2 + (rho + part.radius) ** 2).max()  # farthest rim point from o_k
            to_axis = axis_distance(ends, k).max() + part.radius
        radii[k] = max(radii[k], to_axis)
        # Joints before k: distance of o_(j+1) from axis j, then the invariant chain o_(j+1) ... o_k.
        chain = far_from_ok
        for j in range(k - 1, -1, -1):
            radii[j] = max(radii[j], float(axis_distance(origin[j + 1], j)[0]) + chain)
            chain += np.linalg.norm(origin[j + 1] - origin[j])
    return radii


def _ranges(owner: NDArray[np.intp], n: int) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Start and count of each owner 0..n-1 in an array sorted by owner."""
    count = np.bincount(owner, minlength=n).astype(np.intp)
    return (np.cumsum(count) - count).astype(np.intp), count


def _evaluate(m: ClearanceModel, q: NDArray[np.float64], cap: float) -> ClearanceBatch:
    return _reduce(m, q.shape[0], _pipeline.evaluate(m, q, cap), cap)


def _reduce(m: ClearanceModel, n_cfg: int, cands: _pipeline.Candidates, cap: float) -> ClearanceBatch:
    n, pa, ob, d, hh, x, y = cands.cat()
    dist = np.full(n_cfg, np.inf)
    lower = np.full(n_cfg, np.inf)
    part = np.full(n_cfg, -1, dtype=np.intp)
    obst = np.full(n_cfg, -1, dtype=np.intp)
    xr = np.full((n_cfg, 3), np.nan)
    yo = np.full((n_cfg, 3), np.nan)
    if len(d):
        np.minimum.at(lower, n, np.maximum(d - hh, 0.0))
        order = np.lexsort((d, n))
        first = order[np.flatnonzero(np.r_[True, n[order][1:] != n[order][:-1]])]
        cfg = n[first]
        dist[cfg], part[cfg], obst[cfg] = d[first], pa[first], ob[first]
        xr[cfg], yo[cfg] = x[first], y[first]
    capped = dist >= cap
    dist = np.minimum(dist, cap)
    lower = np.minimum(lower, cap)
    return ClearanceBatch(dist, lower, part, obst, xr, yo, capped, m.part_names, m.obstacle_names)


# ---------------------------------------------------------------------------------------------- module API
def clearance_model(source) -> ClearanceModel:
    """The :class:`ClearanceModel` of ``source``: the model itself, or a case's ``clearance_model`` (a
    :class:`~taccs.case.Case` builds it on first use and keeps it)."""
    if isinstance(source, ClearanceModel):
        return source
    model = getattr(source, "clearance_model", None)
    if not isinstance(model, ClearanceModel):
        raise TypeError(f"expected a ClearanceModel or a Case, got {type(source).__name__}")
    return model


def min_distance(case, q12: ArrayLike, cap: float | None = None) -> ClearanceResult:
    """Envelope clearance DI (Eq. 6) of one configuration, with its certified lower bound.

    Args:
        case: a :class:`ClearanceModel`, or a :class:`~taccs.case.Case` (its ``clearance_model``).
        q12: joint angles [rad], shape (12,) (arm 1 J1-J6, arm 2 J1-J6).
        cap: distances above ``cap`` [m] may be reported as ``cap`` (``capped``); ``None``: exact.

    Returns:
        :class:`ClearanceResult` with ``distance``, ``lower_bound``, ``pair``, ``point_robot``,
        ``point_obstacle``.
    """
    return clearance_model(case).distance(q12, cap)


def min_distance_batch(case, q: ArrayLike, cap: float | None = None) -> ClearanceBatch:
    """Envelope clearance DI (Eq. 6) of N configurations, shape (N, 12) [rad]; see :func:`min_distance`."""
    return clearance_model(case).distance_batch(q, cap)


def swept_bound(case) -> NDArray[np.float64]:
    """Per joint j, a radius r_j [m] bounding the distance from joint j's axis of every robot surface point
    that joint j moves, for every configuration; shape (12,).

    Along a joint-space segment from q_a to q_b, a robot point moves by at most ``sum_j |q_b,j - q_a,j| r_j``
    (its speed is ``|sum_j qdot_j a_j x (x - o_j)| <= sum_j |qdot_j| r_j``). With lower bounds ``d_a``,
    ``d_b`` of the clearance at the two ends, the clearance anywhere in between is at least
    ``(d_a + d_b - sum_j |dq_j| r_j) / 2`` (docs/decisions.md, The guarantee: a claim must hold between the
    samples).

    r_j is built from invariants of the chain: the distance of the next joint's axis point from axis j, the
    distances between successive joint origins (each pair fixed in one link), and the farthest point of each
    part from the origin of the last joint that moves it (each at home, where the URDF gives them).
    """
    return clearance_model(case).swept_radii.copy()
