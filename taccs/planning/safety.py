"""Safety of a returned motion: clearance certified for the true shapes and the whole motion (issue 4 item 7).

The paper checks the clearance DI(t) at sampled times with a distance model that can over-estimate the true
distance (docs/decisions.md, The guarantee). A plan returned by :func:`taccs.plan` instead carries a
*certificate*:

* **Certified lower bound at a configuration.** ``taccs.collision.clearance.min_distance_batch`` gives
  ``lower_bound(q)``, never above the true distance between the true robot shapes and the true obstacles.
* **Between configurations.** Each arm moves along a straight joint-space segment
  ``q(sigma) = q_a + sigma (q_b - q_a)``, ``sigma`` in [0, 1] (Eq. 9 with one T per arm). The collision
  model's per-joint swept bound ``r_j`` bounds the distance of any robot point moved by joint j from joint j's
  axis, so when sigma changes by ``h`` every robot point moves at most ``B h`` with
  ``B = sum_j |q_b,j - q_a,j| r_j``. The true clearance is therefore ``B``-Lipschitz in sigma, and on [a, b]

      min d >= min( LB(a), LB(b), (LB(a) + LB(b) - B (b - a)) / 2 ).

  :func:`certify_path` bisects adaptively: an interval whose bound is below the threshold is split, until
  every interval is certified (success) or an interval shorter than ``min_width`` still fails (failure). It
  then keeps refining the intervals whose bound is more than ``report_tol`` below the least sampled value of
  the whole motion, so the reported certified minimum is close to the true one.
* **Self-collision** (not in the paper): Coal's exact distances between non-adjacent robot parts, certified
  the same way per pair: only the joints between the two parts move one relative to the other, so pair
  (a, b) changes by at most ``sum_{j between} |dq_j| r_j`` per unit sigma (:class:`_ChainModel`).
* **Exact re-check.** Before a plan is returned its motion is re-sampled densely and checked with Coal's exact
  distances (``exact_distance_batch``); a value below the threshold there would contradict the certificate
  and raises.

Inside the search loops the planners use the cheap :func:`motion_clear` / :func:`target_clearance` /
:func:`motion_clear_single_call` (lower bounds at a fixed number of path samples, not a certificate); only
candidates that would be returned are certified. :func:`certify_motion` evaluates its first sample grid once
(for the reported minimum and as the bisection's start).
"""

from __future__ import annotations

import logging
import weakref
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "MotionCertificate",
    "PathCertificate",
    "SafetySettings",
    "certify_motion",
    "certify_path",
    "exact_recheck",
    "motion_clear",
    "motion_clear_detail",
    "motion_clear_single_call",
    "motion_segments",
    "sampled_motion_clearance",
    "target_clearance",
    "target_clearance_detail",
]

logger = logging.getLogger(__name__)

#: lower_bound_fn(sigma (n,)) -> (lower bounds (n,) [m], labels (n,) or None).
LowerBoundFn = Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], list | None]]


@dataclass(frozen=True)
class SafetySettings:
    """How motions are checked and certified.

    Attributes:
        loop_samples: path samples per arm of the coarse stage of the in-loop check (not a certificate).
        loop_samples_fine: samples per arm of its second stage, run only for candidates that pass the first.
        search_margin: the searches ask for DI >= DI_thred + search_margin at their samples [m]. A
            solution with the clearance exactly at DI_thred at a sample (an active constraint) cannot be
            certified between samples; the margin leaves room for the certificate (which still only asks
            for >= DI_thred).
        initial_samples: samples per arm segment the bisection starts from.
        min_width: shortest sigma interval the bisection may create before it gives up.
        report_tol: the reported certified minimum is refined to within this of the sampled minimum [m].
        max_samples: cap on the samples of one certification (certification still holds when it stops).
        exact_samples: samples per arm of the final Coal re-check.
        self_threshold: least allowed distance between non-adjacent robot links [m] (not in the paper).
        self_samples: initial samples per arm of the self-collision certification (Coal, per configuration).
        check_self: whether self-collision is checked at all.
    """

    loop_samples: int = 9
    loop_samples_fine: int = 33
    search_margin: float = 0.005
    initial_samples: int = 33
    min_width: float = 1e-6
    report_tol: float = 5e-3
    max_samples: int = 4000
    exact_samples: int = 101
    self_threshold: float = 0.0
    self_samples: int = 17
    check_self: bool = True


@dataclass(frozen=True)
class PathCertificate:
    """Certification of one straight joint-space segment.

    Attributes:
        ok: every point of the segment is certified at or above the threshold.
        bound: certified lower bound of the clearance over the whole segment [m] (meaningful when ok).
        sampled_min: least lower bound at the samples [m].
        sigma_min: path parameter of that sample.
        label: label (e.g. the (part, obstacle) pair) of that sample, or None.
        n_samples: samples evaluated.
        reason: why certification failed ("" when ok).
    """

    ok: bool
    bound: float
    sampled_min: float
    sigma_min: float
    label: object
    n_samples: int
    reason: str = ""


@dataclass(frozen=True)
class MotionCertificate:
    """Certification of the whole two-arm motion (arm 1 segment, then arm 2 segment).

    Attributes:
        ok: all checks passed.
        min_clearance: certified lower bound of the robot-obstacle clearance over the motion [m].
        min_clearance_pair: (robot part, obstacle) where the sampled minimum occurs.
        min_self_distance: certified lower bound of the self distance (inf if not checked) [m].
        segments: the obstacle certificates of arm 1's and arm 2's segments.
        constraint: the failed constraint ("clearance", "self_collision"), or "" when ok.
        reason: a readable reason when not ok.
    """

    ok: bool
    min_clearance: float
    min_clearance_pair: tuple[str, str] | None
    min_self_distance: float
    segments: tuple[PathCertificate, ...] = field(default_factory=tuple)
    constraint: str = ""
    reason: str = ""


# ----------------------------------------------------------------------------------------------------------
# Adapters onto taccs.collision.clearance
# ----------------------------------------------------------------------------------------------------------
def _clearance_module():
    from taccs.collision import clearance

    return clearance


def _lower_bounds(
    case,
    q: NDArray[np.float64],
    labels: bool = True,
    cap: float | None = None,  # noqa: ANN001
) -> tuple[NDArray[np.float64], list | None]:
    """Certified lower bounds (n,) [m] of configurations q (n, 12), and their (part, obstacle) labels.

    With ``cap``, values above it are reported as ``cap`` (still a valid lower bound), which saves work
    when only ``>= cap`` matters.
    """
    res = _clearance_module().min_distance_batch(case, q, cap=cap)
    lb = np.asarray(res.lower_bound, dtype=float).reshape(-1)
    return lb, ([res.pair(i) for i in range(lb.size)] if labels else None)


def _pairs(res, n: int) -> list:  # noqa: ANN001
    pair = getattr(res, "pair", None)
    if pair is None:
        return [None] * n
    if callable(pair):
        return [pair(i) for i in range(n)]
    return [tuple(p) if p is not None else None for p in pair]


def _reference_module():
    from taccs.collision import reference

    return reference


class _ChainModel:
    """Swept radii r_j and per-pair self distances from the case's Pinocchio / Coal model (cached per case).

    r_j (Pinocchio joints 1..12 = the 12 chain joints in order): a point p of the body of joint k >= j has
    dist(p, axis_j) <= |p - o_j| <= sum_{i=j}^{k-1} |o_{i+1} - o_i| + |p - o_k|, with o_i the origin of joint
    i's frame (on its axis); |o_{i+1} - o_i| is the constant translation of joint i+1's placement and
    max |p - o_k| over body k's collision primitives is bounded by their size. So
    r_j = max_{k >= j} (sum_{i=j}^{k-1} L_i + e_k).

    Self pairs (a, b) with a on joint ka <= kb: only joints ka+1..kb move b relative to a, so the pair's
    distance changes by at most sum_{j=ka+1}^{kb} |dq_j| r_j per unit path parameter.
    """

    def __init__(self, case) -> None:  # noqa: ANN001
        import pinocchio as pin

        ref = _reference_module().reference_model(case)
        self.model = ref.model
        self.data = self.model.createData()
        n_robot = len(ref.part_names)
        objs = list(ref.geom.geometryObjects)[:n_robot]
        njoints = self.model.njoints - 1
        if njoints != 12:
            raise ValueError(f"expected a 12-joint chain in {case.robot_path}, got {njoints} joints")
        extent = np.zeros(njoints + 1)
        for g in objs:
            extent[g.parentJoint] = max(extent[g.parentJoint], _primitive_reach(g))
        link = np.array(
            [np.linalg.norm(self.model.jointPlacements[i + 1].translation) for i in range(njoints)]
        )
        r = np.zeros(njoints)
        for j in range(1, njoints + 1):
            best, acc = 0.0, 0.0
            for k in range(j, njoints + 1):
                best = max(best, acc + extent[k])
                if k < njoints:
                    acc += link[k]  # |o_{k+1} - o_k| = joint k+1's placement (array index k)
            r[j - 1] = best
        self.radii = r
        geom = pin.GeometryModel()
        for g in objs:
            geom.addGeometryObject(g)
        index = {name: i for i, name in enumerate(ref.part_names)}
        self.pairs = tuple(ref.self_pairs)
        self.pair_joints = np.zeros((len(self.pairs), 2), dtype=np.intp)
        for k, (a, b) in enumerate(self.pairs):
            ia, ib = index[a], index[b]
            geom.addCollisionPair(pin.CollisionPair(ia, ib))
            ja, jb = sorted((objs[ia].parentJoint, objs[ib].parentJoint))
            self.pair_joints[k] = (ja, jb)
        self.geom = geom
        self.gdata = pin.GeometryData(geom)
        self.q_index = np.asarray(case.robot.q_index)
        #: robot parts moved by arm 1's joints only (or fixed): their poses depend on arm 1 alone.
        self.arm1_parts = frozenset(ref.part_names[i] for i, g in enumerate(objs) if g.parentJoint <= 6)
        self._pin = pin

    def pair_lipschitz(self, dq: NDArray[np.float64]) -> NDArray[np.float64]:
        """Per self pair, its distance change per unit path parameter for joint strokes dq (12,) [m]."""
        w = np.concatenate([[0.0], np.cumsum(np.abs(dq) * self.radii)])  # w[k] = sum_{j<=k}
        return w[self.pair_joints[:, 1]] - w[self.pair_joints[:, 0]]

    def pair_distances(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """Coal distances of every self pair for configurations q (n, 12); (n, P) [m], 0 when overlapping."""
        pin = self._pin
        out = np.empty((q.shape[0], len(self.pairs)))
        qp = np.zeros(self.model.nq)
        for i, qi in enumerate(q):
            qp[self.q_index] = qi
            pin.computeDistances(self.model, self.data, self.geom, self.gdata, qp)
            out[i] = [max(res.min_distance, 0.0) for res in self.gdata.distanceResults]
        return out


def _primitive_reach(g) -> float:  # noqa: ANN001
    """Largest distance from the joint frame origin of a collision primitive's points [m]."""
    import coal

    c = np.asarray(g.placement.translation)
    shape = g.geometry
    if isinstance(shape, coal.Box):
        h = np.asarray(shape.halfSide)
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
        return float(np.max(np.linalg.norm(corners @ np.asarray(g.placement.rotation).T + c, axis=1)))
    if isinstance(shape, coal.Cylinder):
        return float(np.linalg.norm(c) + np.hypot(shape.radius, shape.halfLength))
    if isinstance(shape, coal.Sphere):
        return float(np.linalg.norm(c) + shape.radius)
    raise ValueError(f"unsupported collision primitive {type(shape).__name__} ({g.name})")


_CHAIN_MODELS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _chain(case) -> _ChainModel:  # noqa: ANN001
    m = _CHAIN_MODELS.get(case)
    if m is None:
        m = _ChainModel(case)
        _CHAIN_MODELS[case] = m
    return m


def _swept_radii(case) -> NDArray[np.float64]:  # noqa: ANN001
    """r_j of the 12 joints [m]: a bound on the distance of any point moved by joint j from joint j's axis.

    The collision model's ``swept_bound`` if it has one, else :class:`_ChainModel`'s.
    """
    fn = getattr(_clearance_module(), "swept_bound", None)
    if fn is not None:
        return np.asarray(fn(case), dtype=float).reshape(12)
    return _chain(case).radii


def _exact(case, q: NDArray[np.float64]) -> tuple[NDArray[np.float64], list]:  # noqa: ANN001
    """Coal's exact robot-obstacle distance (n,) [m] and (part, obstacle) of configurations q (n, 12)."""
    res = _reference_module().exact_distance_batch(case, q)
    return np.asarray(res.distance, dtype=float).reshape(-1), _pairs(res, q.shape[0])


# ----------------------------------------------------------------------------------------------------------
# Geometry of the motion
# ----------------------------------------------------------------------------------------------------------
def motion_segments(q_start: ArrayLike, q_target: ArrayLike) -> tuple[tuple[NDArray, NDArray], ...]:
    """The two straight joint-space segments of the TACCS motion (Section 4: arm 1 first, then arm 2).

    Args:
        q_start, q_target: 12-joint configurations, shape (12,) [rad].

    Returns:
        ((q_a, q_b) of arm 1's motion, (q_a, q_b) of arm 2's motion), each (12,).
    """
    qs = np.asarray(q_start, dtype=float)
    qt = np.asarray(q_target, dtype=float)
    mid = np.concatenate([qt[:6], qs[6:]])
    return (qs, mid), (mid, qt)


def sampled_motion_clearance(
    case,  # noqa: ANN001
    q_start: ArrayLike,
    q_targets: ArrayLike,
    n_per_arm: int,
    start_bound: float | None = None,
    cap: float | None = None,
) -> NDArray[np.float64]:
    """Least certified lower bound at ``n_per_arm`` path samples per arm (NOT a certificate between samples).

    Args:
        case: the case.
        q_start: start configuration, shape (12,) [rad].
        q_targets: candidate target configurations, shape (k, 12) [rad].
        n_per_arm: samples per arm segment, >= 2, end points included.
        start_bound: the lower bound at ``q_start`` if already known (it is the same for every candidate).
        cap: values above ``cap`` [m] may be reported as ``cap`` (enough to compare with a threshold; faster).

    Returns:
        Shape (k,) [m].
    """
    qs = np.asarray(q_start, dtype=float)
    qt = np.atleast_2d(np.asarray(q_targets, dtype=float))
    k = qt.shape[0]
    if k == 0:
        return np.empty(0)
    sig = np.linspace(0.0, 1.0, int(n_per_arm))[1:]  # sigma = 0 of arm 1 is q_start, shared
    m = sig.shape[0]
    qa = np.empty((k, 2 * m, 12))
    d1 = qt[:, :6] - qs[:6]
    qa[:, :m, :6] = qs[:6] + sig[None, :, None] * d1[:, None, :]
    qa[:, :m, 6:] = qs[6:]
    qa[:, m:, :6] = qt[:, None, :6]
    d2 = qt[:, 6:] - qs[6:]
    qa[:, m:, 6:] = qs[6:] + sig[None, :, None] * d2[:, None, :]
    lb, _ = _lower_bounds(case, qa.reshape(-1, 12), labels=False, cap=_cap(cap))
    out = lb.reshape(k, 2 * m).min(axis=1)
    if start_bound is None:
        start_bound = float(_lower_bounds(case, qs[None], labels=False)[0][0])
    return np.minimum(out, start_bound)


def _cap(cap: float | None) -> float | None:
    return cap if cap is not None and cap > 0 else None


def _segment_clear(
    case,  # noqa: ANN001
    qa: NDArray[np.float64],
    qb: NDArray[np.float64],
    threshold: float,
    settings: SafetySettings,
    stages: tuple[int, ...] | None = None,
) -> NDArray[np.bool_]:
    """Lower bound >= threshold at the interior samples of segments qa -> qb (k, 12): coarse, then fine.

    ``stages``: samples per segment of each stage (default ``(loop_samples, loop_samples_fine)``); a stage
    only checks the segments that passed the previous ones.
    """
    ok = np.ones(qa.shape[0], dtype=bool)
    d = qb - qa
    for n in stages if stages is not None else (settings.loop_samples, settings.loop_samples_fine):
        idx = np.flatnonzero(ok)
        if idx.size == 0 or n < 3:
            continue
        sig = np.linspace(0.0, 1.0, int(n))[1:-1]
        q = qa[idx, None, :] + sig[None, :, None] * d[idx, None, :]
        lb, _ = _lower_bounds(case, q.reshape(-1, 12), labels=False, cap=_cap(threshold))
        ok[idx] = lb.reshape(idx.size, sig.size).min(axis=1) >= threshold
    return ok


def motion_clear_detail(
    case,  # noqa: ANN001
    q_start: ArrayLike,
    q_targets: ArrayLike,
    threshold: float,
    settings: SafetySettings,
    stages: tuple[int, ...] | None = None,
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """In-loop check of the clearance at the target and along the motion (NOT a certificate), staged.

    1. DI_E at the target (:func:`target_clearance_detail`);
    2. arm 1's segment (arm 2 at its start configuration), once per distinct arm-1 target: it depends on the
       arm-1 joints alone;
    3. arm 2's segment.

    Each segment is sampled at ``loop_samples`` per arm, then at ``loop_samples_fine`` for the survivors, with
    capped lower bounds (only ``>= threshold`` matters). The start configuration is not re-checked (the
    planners check it once).

    Args:
        q_start: shape (12,); q_targets: candidates, shape (k, 12) [rad]; threshold [m].
        stages: samples per arm of each stage (default ``(loop_samples, loop_samples_fine)``; e.g.
            ``(loop_samples,)`` for the coarse stage alone).

    Returns:
        ``ok`` (k,): the lower bound is >= threshold at every sample; ``arm1_fails`` (k,): the failure is due
        to arm 1 alone (an arm-1 part at the target, or arm 1's segment), so every IK combination with the
        same arm-1 solution fails too.
    """
    qs = np.asarray(q_start, dtype=float)
    qt = np.atleast_2d(np.asarray(q_targets, dtype=float))
    k = qt.shape[0]
    if k == 0:
        return np.zeros(0, dtype=bool), np.zeros(0, dtype=bool)
    lb, arm1_fails = target_clearance_detail(case, qt, threshold)
    ok = lb >= threshold
    idx = np.flatnonzero(ok)
    if idx.size:
        ends, inverse = np.unique(qt[idx, :6], axis=0, return_inverse=True)
        mid = np.concatenate([ends, np.broadcast_to(qs[6:], (ends.shape[0], 6))], axis=1)
        seg_a = _segment_clear(case, np.broadcast_to(qs, mid.shape).copy(), mid, threshold, settings, stages)
        # sigma = 1 of arm 1's segment is the configuration (q1_target, q2_start): check it with the segment.
        seg_a &= target_clearance(case, mid, cap=threshold) >= threshold
        a_ok = seg_a[inverse.reshape(-1)]
        ok[idx] = a_ok
        arm1_fails[idx[~a_ok]] = True
    idx = np.flatnonzero(ok)
    if idx.size:
        mid = np.concatenate([qt[idx, :6], np.broadcast_to(qs[6:], (idx.size, 6))], axis=1)
        ok[idx] = _segment_clear(case, mid, qt[idx], threshold, settings, stages)
    return ok, arm1_fails


def motion_clear_single_call(
    case,  # noqa: ANN001
    q_start: ArrayLike,
    q_targets: ArrayLike,
    threshold: float,
    n_per_arm: int,
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Sampled clearance along the motions to targets whose DI_E is known to pass, in ONE batched call.

    The samples are the interior and end points of arm 1's segment (arm 2 at its start) and the interior
    points of arm 2's segment, ``n_per_arm`` per arm; the start and the targets are not re-sampled (the
    planners check them separately). Not a certificate: a cheap screen (e.g. layer 1's global-best gate).

    Args:
        q_start: shape (12,); q_targets: shape (k, 12) [rad]; threshold [m]; n_per_arm >= 2.

    Returns:
        ``ok`` (k,): every sample's lower bound >= threshold; ``arm1_fails`` (k,): a sample of arm 1's
        segment failed (then every IK combination with the same arm-1 solution fails too).
    """
    qs = np.asarray(q_start, dtype=float)
    qt = np.atleast_2d(np.asarray(q_targets, dtype=float))
    k = qt.shape[0]
    if k == 0:
        return np.zeros(0, dtype=bool), np.zeros(0, dtype=bool)
    sig = np.linspace(0.0, 1.0, max(int(n_per_arm), 2))
    s1, s2 = sig[1:], sig[1:-1]
    m1, m2 = s1.size, s2.size
    q = np.empty((k, m1 + m2, 12))
    q[:, :m1, :6] = qs[:6] + s1[None, :, None] * (qt[:, None, :6] - qs[:6])
    q[:, :m1, 6:] = qs[6:]
    q[:, m1:, :6] = qt[:, None, :6]
    q[:, m1:, 6:] = qs[6:] + s2[None, :, None] * (qt[:, None, 6:] - qs[6:])
    lb, _ = _lower_bounds(case, q.reshape(-1, 12), labels=False, cap=_cap(threshold))
    lb = lb.reshape(k, m1 + m2)
    arm1_fails = lb[:, :m1].min(axis=1) < threshold
    ok = ~arm1_fails & (lb[:, m1:].min(axis=1, initial=np.inf) >= threshold)
    return ok, arm1_fails


def motion_clear(
    case,  # noqa: ANN001
    q_start: ArrayLike,
    q_targets: ArrayLike,
    threshold: float,
    settings: SafetySettings,
    start_bound: float | None = None,
) -> NDArray[np.bool_]:
    """``ok`` of :func:`motion_clear_detail` (``start_bound`` is accepted for symmetry and not used)."""
    return motion_clear_detail(case, q_start, q_targets, threshold, settings)[0]


def target_clearance_detail(
    case,  # noqa: ANN001
    q: ArrayLike,
    threshold: float,
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """DI_E lower bounds of configurations q (k, 12), and whether arm 1 alone is shown to fail the check.

    ``arm1_fails[i]``: the closest pair of configuration i involves a part that only arm 1 moves, with
    envelope distance DI_pair < threshold, so that pair's lower bound (<= DI_pair) is below the threshold for
    EVERY configuration with the same arm-1 joints: every IK combination sharing that arm-1 solution fails
    the check ``lower_bound >= threshold`` too.

    Returns:
        (lower bounds (k,) [m], capped at ``threshold``; arm1_fails (k,) bool).
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    if q.shape[0] == 0:
        return np.empty(0), np.zeros(0, dtype=bool)
    res = _clearance_module().min_distance_batch(case, q, cap=_cap(threshold))
    lb = np.asarray(res.lower_bound, dtype=float)
    arm1 = _chain(case).arm1_parts
    is_arm1 = np.array([name in arm1 for name in res.part_names] + [False])  # index -1: no pair
    part = np.asarray(res.part)
    fails = (np.asarray(res.distance) < threshold) & ~np.asarray(res.capped) & is_arm1[part]
    return lb, fails


def target_clearance(case, q: ArrayLike, cap: float | None = None) -> NDArray[np.float64]:  # noqa: ANN001
    """DI_E of Eq. 14: certified lower bound of the clearance at configurations q (k, 12); shape (k,) [m].

    With ``cap``, values above it may be reported as ``cap``.
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    if q.shape[0] == 0:
        return np.empty(0)
    return _lower_bounds(case, q, labels=False, cap=_cap(cap))[0]


# ----------------------------------------------------------------------------------------------------------
# Certification by adaptive bisection
# ----------------------------------------------------------------------------------------------------------
def _interval_bounds(sig: NDArray, lb: NDArray, lipschitz: float | NDArray) -> NDArray:
    """Certified bound on each interval between consecutive samples; lb (n,) or per pair (n, P)."""
    la, lb_ = lb[:-1], lb[1:]
    h = np.diff(sig)
    if lb.ndim == 2:
        h = h[:, None]
    bnd = np.minimum(np.minimum(la, lb_), 0.5 * (la + lb_ - lipschitz * h))
    return bnd.min(axis=1) if bnd.ndim == 2 else bnd


def certify_path(
    lower_bound_fn: LowerBoundFn,
    lipschitz: float | ArrayLike,
    threshold: float,
    *,
    initial_samples: int = 33,
    min_width: float = 1e-6,
    report_tol: float = 2e-3,
    report_level: float = np.inf,
    max_samples: int = 20000,
) -> PathCertificate:
    """Certify ``d(sigma) >= threshold`` for all sigma in [0, 1] of a ``lipschitz``-Lipschitz distance.

    Args:
        lower_bound_fn: lower bounds of the true distance at path parameters sigma (n,), and labels; the
            bounds may be per pair, shape (n, P), the distance being their minimum.
        lipschitz: B, a bound on |d(s) - d(s')| / |s - s'| [m per unit sigma]; per pair, shape (P,), with
            per-pair bounds.
        threshold: least allowed distance [m].
        initial_samples: evenly spaced samples to start from (>= 2).
        min_width: certification fails if an interval this short still cannot be certified.
        report_tol: refine until the certified bound is within this of min(least sample, report_level) [m].
        report_level: the least distance known elsewhere (e.g. on the motion's other segment) [m]: a segment
            whose distances all lie well above it need not be bounded tightly.
        max_samples: stop refining the reported bound after this many samples (the certificate still holds).

    Returns:
        :class:`PathCertificate`.
    """
    sig = np.linspace(0.0, 1.0, max(int(initial_samples), 2))
    lb, labels = lower_bound_fn(sig)
    lb = np.asarray(lb, dtype=float)
    labels = list(labels) if labels is not None else [None] * sig.size
    lipschitz = np.maximum(np.asarray(lipschitz, dtype=float), 0.0)

    def _least() -> NDArray:
        return lb.min(axis=1) if lb.ndim == 2 else lb

    def _result(ok: bool, reason: str = "") -> PathCertificate:
        least = _least()
        i = int(np.argmin(least))
        bnd = _interval_bounds(sig, lb, lipschitz)
        return PathCertificate(
            ok=ok,
            bound=float(bnd.min()) if bnd.size else float(least[i]),
            sampled_min=float(least[i]),
            sigma_min=float(sig[i]),
            label=labels[i],
            n_samples=int(sig.size),
            reason=reason,
        )

    while True:
        least = _least()
        i_min = int(np.argmin(least))
        if least[i_min] < threshold:
            return _result(
                False,
                f"lower bound {least[i_min]:.4g} m < threshold {threshold:.4g} m at sigma {sig[i_min]:.6g}",
            )
        bnd = _interval_bounds(sig, lb, lipschitz)
        failing = bnd < threshold
        need = max(threshold, min(float(least[i_min]), report_level) - report_tol)
        refine = bnd < need
        if not np.any(refine):
            return _result(True)
        h = np.diff(sig)
        too_short = failing & (h < min_width)
        if np.any(too_short):
            j = int(np.flatnonzero(too_short)[0])
            return _result(
                False,
                f"cannot certify the interval sigma [{sig[j]:.6g}, {sig[j + 1]:.6g}] above {threshold:.4g} m "
                f"(bound {bnd[j]:.4g} m) with intervals >= {min_width:g}",
            )
        refine &= h >= min_width
        if not np.any(failing) and (sig.size >= max_samples or not np.any(refine)):
            return _result(True)
        if sig.size >= max_samples:
            return _result(False, f"not certified within {max_samples} samples")
        j = np.flatnonzero(refine)
        mids = 0.5 * (sig[j] + sig[j + 1])
        lb_new, lab_new = lower_bound_fn(mids)
        lab_new = list(lab_new) if lab_new is not None else [None] * mids.size
        sig_all = np.concatenate([sig, mids])
        order = np.argsort(sig_all, kind="stable")
        sig = sig_all[order]
        lb = np.concatenate([lb, np.asarray(lb_new, dtype=float)])[order]
        lab_all = labels + lab_new
        labels = [lab_all[k] for k in order]


def _segment_fn(
    distance_fn: Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], list | None]],
    qa: NDArray[np.float64],
    qb: NDArray[np.float64],
) -> LowerBoundFn:
    d = qb - qa

    def fn(sigma: NDArray[np.float64]) -> tuple[NDArray[np.float64], list | None]:
        return distance_fn(qa + sigma[:, None] * d)

    return fn


def _primed(
    fn: LowerBoundFn, sigma0: NDArray[np.float64], lb0: NDArray[np.float64], labels0: list | None
) -> LowerBoundFn:
    """``fn`` that answers a call at exactly ``sigma0`` from the values already computed there."""

    def primed(sigma: NDArray[np.float64]) -> tuple[NDArray[np.float64], list | None]:
        if sigma.shape == sigma0.shape and np.array_equal(sigma, sigma0):
            return lb0.copy(), (None if labels0 is None else list(labels0))
        return fn(sigma)

    return primed


def certify_motion(
    case,  # noqa: ANN001
    q_start: ArrayLike,
    q_target: ArrayLike,
    settings: SafetySettings | None = None,
) -> MotionCertificate:
    """Certify the robot-obstacle clearance (and the self distance) over the whole two-arm motion.

    The motion is arm 1's segment then arm 2's (:func:`motion_segments`); its geometry does not depend on
    T_A1, T_A2 (Eq. 9), so neither does the certificate.

    Args:
        case: the case (threshold ``case.clearance_threshold``).
        q_start, q_target: shape (12,) [rad].
        settings: certification settings.

    Returns:
        :class:`MotionCertificate`; ``ok`` False with ``constraint`` and ``reason`` when it fails.
    """
    st = settings or SafetySettings()
    r = _swept_radii(case)
    thr = float(case.clearance_threshold)
    segs = motion_segments(q_start, q_target)
    # The reported minimum is refined only where it matters: the least initial sample over both segments.
    sig0 = np.linspace(0.0, 1.0, max(int(st.initial_samples), 2))
    q0 = np.concatenate([qa + sig0[:, None] * (qb - qa) for qa, qb in segs])
    lb0, lab0 = _lower_bounds(case, q0)
    level = float(lb0.min())
    m0 = sig0.size
    certs = []
    for k, (qa, qb) in enumerate(segs):
        lip = float(np.sum(np.abs(qb - qa) * r))
        # The bisection starts from the same samples: hand it the values computed for ``level``.
        cert = certify_path(
            _primed(
                _segment_fn(lambda q: _lower_bounds(case, q), qa, qb),
                sig0,
                lb0[k * m0 : (k + 1) * m0],
                lab0[k * m0 : (k + 1) * m0],
            ),
            lip,
            thr,
            initial_samples=st.initial_samples,
            min_width=st.min_width,
            report_tol=st.report_tol,
            report_level=level,
            max_samples=st.max_samples,
        )
        certs.append(cert)
        if not cert.ok:
            return MotionCertificate(
                ok=False,
                min_clearance=cert.bound,
                min_clearance_pair=cert.label,
                min_self_distance=np.inf,
                segments=tuple(certs),
                constraint="clearance",
                reason=f"clearance along arm {k + 1}'s motion: {cert.reason}",
            )
    best = min(certs, key=lambda c: c.bound)
    self_min = np.inf
    if st.check_self:
        chain = _chain(case)

        def self_fn(q: NDArray[np.float64]) -> tuple[NDArray[np.float64], list]:
            d = chain.pair_distances(q)
            return d, [chain.pairs[i] for i in np.argmin(d, axis=1)]

        for k, (qa, qb) in enumerate(segs):
            cert = certify_path(
                _segment_fn(self_fn, qa, qb),
                chain.pair_lipschitz(qb - qa),
                st.self_threshold,
                initial_samples=st.self_samples,
                min_width=st.min_width,
                report_tol=np.inf,
                max_samples=st.max_samples,
            )
            if not cert.ok:
                return MotionCertificate(
                    ok=False,
                    min_clearance=best.bound,
                    min_clearance_pair=best.label,
                    min_self_distance=cert.bound,
                    segments=tuple(certs),
                    constraint="self_collision",
                    reason=f"self distance along arm {k + 1}'s motion: {cert.reason}",
                )
            self_min = min(self_min, cert.bound)
    return MotionCertificate(
        ok=True,
        min_clearance=best.bound,
        min_clearance_pair=best.label,
        min_self_distance=float(self_min),
        segments=tuple(certs),
    )


def exact_recheck(
    case,  # noqa: ANN001
    q_start: ArrayLike,
    q_target: ArrayLike,
    n_per_arm: int = 101,
) -> tuple[float, tuple[str, str] | None]:
    """Coal's exact robot-obstacle distance at ``n_per_arm`` evenly spaced samples of each arm's segment.

    Returns:
        (least exact distance [m], its (part, obstacle) pair).
    """
    sig = np.linspace(0.0, 1.0, int(n_per_arm))
    qs = []
    for qa, qb in motion_segments(q_start, q_target):
        qs.append(qa + sig[:, None] * (qb - qa))
    q = np.concatenate(qs)
    d, pairs = _exact(case, q)
    i = int(np.argmin(d))
    return float(d[i]), pairs[i]
