"""Certification of a motion: the clearance holds for the true shapes at every instant, not only at samples.

* **A lower bound at a configuration.** The envelope model gives ``lower_bound(q) = max(0, DI - h/2)``, never
  above the true robot-obstacle distance (:mod:`taccs.collision.clearance`). Where that bound is within
  ``exact_near`` of the threshold, Coal's exact distance minus its tolerance is used instead: it is tighter by
  up to h/2, so a plan whose clearance constraint is active is certified within a millimetre of the threshold.
* **Between configurations.** Each segment is a straight joint-space line ``q(sigma) = q_a + sigma (q_b -
  q_a)``. A robot point moved by joint j stays within ``r_j`` of joint j's axis (``swept_radii``), so when
  sigma changes by ``h`` every robot point moves at most ``B h``, ``B = sum_j |q_b,j - q_a,j| r_j``, and on
  an interval [a, b]: ``min d >= min(LB(a), LB(b), (LB(a) + LB(b) - B (b - a)) / 2)``. :func:`certify_path`
  bisects the intervals whose bound is below the threshold until all are certified or one shorter than
  ``min_width`` still fails.
* **Self-distance** (not in the paper): Coal's distances between non-adjacent robot parts, certified the same
  way per pair, with only the joints between the two parts in the pair's ``B``.
* **Exact re-check.** Coal's exact distances at dense samples must agree (a value below the threshold there
  would contradict the certificate and is reported as a failure).

Nothing here depends on T_A1, T_A2: the geometry of a motion is its segments.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from taccs.planning.workspace import Workspace
from taccs.settings import CertificationSettings
from taccs.trajectory.motion import Motion, Segment

__all__ = [
    "MotionCertificate",
    "PathCertificate",
    "certify_motion",
    "certify_path",
    "certify_target",
    "exact_recheck",
]

#: lower_bound_fn(sigma (n,)) -> (lower bounds (n,) or per pair (n, P) [m], labels (n,) or None).
LowerBoundFn = Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], list | None]]


@dataclass(frozen=True)
class PathCertificate:
    """Certification of one segment.

    Attributes:
        ok: every point of the segment is certified at or above the threshold.
        bound: certified lower bound of the distance over the whole segment [m].
        sampled_min: least lower bound at the samples [m]; ``sigma_min`` and ``label`` say where and what.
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
    """Certification of a whole motion.

    Attributes:
        ok: all checks passed.
        min_clearance: certified lower bound of the robot-obstacle distance over the motion [m].
        min_clearance_pair: (robot part, obstacle) of the least sampled bound.
        min_self_distance: certified lower bound of the self distance (inf if not checked) [m].
        segments: the robot-obstacle certificate of each segment.
        constraint: the failed constraint (``"clearance"``, ``"self_collision"``), "" when ok.
        reason: readable reason when not ok; ``failed_segment`` / ``failed_sigma`` locate it.
    """

    ok: bool
    min_clearance: float
    min_clearance_pair: tuple[str, str] | None
    min_self_distance: float
    segments: tuple[PathCertificate, ...] = field(default_factory=tuple)
    constraint: str = ""
    reason: str = ""
    failed_segment: int = -1
    failed_sigma: float = float("nan")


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
    lipschitz: float | NDArray[np.float64],
    threshold: float,
    *,
    initial_samples: int = 33,
    min_width: float = 1e-6,
    report_tol: float = 5e-3,
    report_level: float = np.inf,
    max_samples: int = 20000,
) -> PathCertificate:
    """Certify ``d(sigma) >= threshold`` on [0, 1] for a ``lipschitz``-Lipschitz distance, by bisection.

    Args:
        lower_bound_fn: lower bounds of the true distance at sigma (n,), and labels; per pair (n, P) allowed.
        lipschitz: B [m per unit sigma], a scalar or per pair (P,).
        threshold: least allowed distance [m].
        initial_samples: evenly spaced samples to start from (>= 2).
        min_width: fail if an interval this short still cannot be certified.
        report_tol: refine until the certified bound is within this of min(least sample, report_level) [m].
        report_level: the least distance known elsewhere [m] (no need to bound this segment more tightly).
        max_samples: stop refining after this many samples (a failure if intervals are still uncertified).

    Returns:
        :class:`PathCertificate`.
    """
    sig = np.linspace(0.0, 1.0, max(int(initial_samples), 2))
    lb, labels = lower_bound_fn(sig)
    lb = np.asarray(lb, dtype=float)
    labels = list(labels) if labels is not None else [None] * sig.size
    lipschitz = np.maximum(np.asarray(lipschitz, dtype=float), 0.0)

    def least() -> NDArray:
        return lb.min(axis=1) if lb.ndim == 2 else lb

    def result(ok: bool, reason: str = "", at: float | None = None) -> PathCertificate:
        lst = least()
        i = int(np.argmin(lst))
        bnd = _interval_bounds(sig, lb, lipschitz)
        return PathCertificate(
            ok=ok,
            bound=float(bnd.min()) if bnd.size else float(lst[i]),
            sampled_min=float(lst[i]),
            sigma_min=float(sig[i] if at is None else at),
            label=labels[i],
            n_samples=int(sig.size),
            reason=reason,
        )

    while True:
        lst = least()
        i_min = int(np.argmin(lst))
        if lst[i_min] < threshold:
            return result(
                False,
                f"lower bound {lst[i_min]:.4g} m < threshold {threshold:.4g} m at sigma {sig[i_min]:.6g}",
            )
        bnd = _interval_bounds(sig, lb, lipschitz)
        failing = bnd < threshold
        need = max(threshold, min(float(lst[i_min]), report_level) - report_tol)
        refine = bnd < need
        if not np.any(refine):
            return result(True)
        h = np.diff(sig)
        too_short = failing & (h < min_width)
        if np.any(too_short):
            j = int(np.flatnonzero(too_short)[0])
            return result(
                False,
                f"cannot certify sigma [{sig[j]:.6g}, {sig[j + 1]:.6g}] above {threshold:.4g} m "
                f"(bound {bnd[j]:.4g} m) with intervals >= {min_width:g}",
                at=float(sig[j]),
            )
        refine &= h >= min_width
        if not np.any(failing) and (sig.size >= max_samples or not np.any(refine)):
            return result(True)
        if sig.size >= max_samples:
            j = int(np.flatnonzero(failing)[0])
            return result(False, f"not certified within {max_samples} samples", at=float(sig[j]))
        j = np.flatnonzero(refine)
        mids = 0.5 * (sig[j] + sig[j + 1])
        lb_new, lab_new = lower_bound_fn(mids)
        lab_new = list(lab_new) if lab_new is not None else [None] * mids.size
        order = np.argsort(np.concatenate([sig, mids]), kind="stable")
        sig = np.concatenate([sig, mids])[order]
        lb = np.concatenate([lb, np.asarray(lb_new, dtype=float)])[order]
        lab_all = labels + lab_new
        labels = [lab_all[k] for k in order]


def _obstacle_bounds(ws: Workspace, st: CertificationSettings) -> Callable:
    """Lower bounds of the robot-obstacle distance at configurations (n, 12), with their pair labels."""
    thr = ws.problem.clearance_threshold

    def fn(q: NDArray[np.float64]) -> tuple[NDArray[np.float64], list]:
        res = ws.clearance.distance_batch(q)
        lb = np.asarray(res.lower_bound, dtype=float).copy()
        labels = [res.pair(i) for i in range(len(lb))]
        near = np.flatnonzero(lb < thr + st.exact_near)
        if near.size:
            exact = ws.reference.distance_batch(q[near])
            better = exact.distance - st.exact_tolerance
            for k, i in enumerate(near):
                if better[k] > lb[i]:
                    lb[i] = better[k]
                    labels[i] = exact.pair(k)
        return lb, labels

    return fn


def _on_segment(fn: Callable, seg: Segment) -> LowerBoundFn:
    return lambda sigma: fn(seg.at(sigma))


def certify_motion(ws: Workspace, motion: Motion, settings: CertificationSettings) -> MotionCertificate:
    """Certify the robot-obstacle clearance (and the self distance) over every segment of ``motion``.

    Returns:
        :class:`MotionCertificate`; ``ok`` False with ``constraint``, ``reason`` and where it failed.
    """
    st = settings
    r = ws.clearance.swept_radii
    thr = ws.problem.clearance_threshold
    obstacle_fn = _obstacle_bounds(ws, st)
    # The reported minimum only needs to be tight where the motion comes closest.
    sig0 = np.linspace(0.0, 1.0, max(int(st.initial_samples), 2))
    level = min(float(obstacle_fn(seg.at(sig0))[0].min()) for seg in motion.segments)
    certs = []
    for k, seg in enumerate(motion.segments):
        cert = certify_path(
            _on_segment(obstacle_fn, seg),
            float(np.sum(np.abs(seg.stroke) * r)),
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
                False, cert.bound, cert.label, np.inf, tuple(certs), "clearance",
                f"clearance along segment {k + 1}: {cert.reason}", k, cert.sigma_min,
            )  # fmt: skip
    best = min(certs, key=lambda c: c.bound)
    self_min = np.inf
    if st.check_self:
        ref = ws.reference
        moving = ref.self_pair_moving
        pairs = ref.self_pairs

        def self_fn(q: NDArray[np.float64]) -> tuple[NDArray[np.float64], list]:
            d = ref.self_distance_pairs(q)
            return d, [pairs[i] for i in np.argmin(d, axis=1)]

        for k, seg in enumerate(motion.segments):
            w = np.concatenate([[0.0], np.cumsum(np.abs(seg.stroke) * r)])
            cert = certify_path(
                _on_segment(self_fn, seg),
                w[moving[:, 1]] - w[moving[:, 0]],
                st.self_threshold,
                initial_samples=st.self_samples,
                min_width=st.min_width,
                report_tol=np.inf,
                max_samples=st.max_samples,
            )
            if not cert.ok:
                return MotionCertificate(
                    False, best.bound, best.label, cert.bound, tuple(certs), "self_collision",
                    f"self distance along segment {k + 1}: {cert.reason}", k, cert.sigma_min,
                )  # fmt: skip
            self_min = min(self_min, cert.bound)
    return MotionCertificate(True, best.bound, best.label, float(self_min), tuple(certs))


def certify_target(
    ws: Workspace, q_target: NDArray[np.float64], times: NDArray[np.float64], settings: CertificationSettings
) -> MotionCertificate:
    """:func:`certify_motion` of the two straight motions (arm 1, then arm 2) from the problem's start to
    ``q_target`` (12,) [rad] in ``times`` (T_A1, T_A2) [s]."""
    return certify_motion(ws, Motion.two_arm(ws.problem.q_start, q_target, *times), settings)


def exact_recheck(ws: Workspace, motion: Motion, n_per_segment: int) -> tuple[float, tuple[str, str] | None]:
    """Coal's least exact robot-obstacle distance at ``n_per_segment`` samples of each segment, and its
    pair."""
    q, _ = motion.path_samples(n_per_segment)
    res = ws.reference.distance_batch(q)
    i = int(np.argmin(res.distance))
    return float(res.distance[i]), res.pair(i)
