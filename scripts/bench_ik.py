"""Benchmark the analytic screw IK (Section 2) against EAIK and Pinocchio's numerical CLIK, side by side.

On the same seeded poses (FK of uniform random configurations of one arm), in one run:
  * the batched analytic IK (``Arm.ik_batch``, the compiled numba kernel, 8 branch slots) and its numpy
    reference (``ik_batch_reference``),
  * the single-pose analytic IK (``Arm.ik``, one compiled call per pose) and its scalar Python reference,
    next to EAIK's single-pose call (``IK``, one call per pose) on the same ``--single-samples`` poses,
  * the 64-branch TACCS IK (``Robot.ik_batch`` over frame-2 poses, ``Robot.ik`` per pose) and their
    references, on FK of random 12-joint configurations, next to two EAIK calls per pose (one per arm),
  * EAIK (PyPI ``eaik``, C++ analytic IK by sub-problem decomposition), built from the same screw axes
    (H = axis directions, P = offsets between points on consecutive axes), batched on 1 and 2 threads,
  * Pinocchio's damped least-squares CLIK as in Pinocchio's documentation (random start, eps 1e-4,
    1000 iterations, DT 0.1, damping 1e-12) on a subset, with its success rate.
Prints poses per second, solutions found, worst pose error (checked with Pinocchio FK), the speed-ups over
EAIK side by side, and whether the floors hold (issue 11), on the median of paired rounds (ours, then EAIK,
interleaved, so that both see the same load): batched analytic >= 3x EAIK batched on 1 thread, single-pose
analytic at least as fast as EAIK's single call, the same solution sets as EAIK, and at least
1,000x faster per pose than CLIK. Timings are best-of-``--repeat`` wall times on this machine; the compiled
kernels are loaded (or compiled, on a cold numba cache: the time is printed) before any timing.

    python scripts/bench_ik.py                      # arm 1, 10,000 poses
    python scripts/bench_ik.py --arm arm2 -n 100000 --clik-samples 100 --out results/bench_ik
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from taccs.kinematics import _ik_kernels
from taccs.kinematics.ik import angle_distance, ik_batch_reference, wrap_angle
from taccs.kinematics.robot import FRAME2, FRAME3, Arm, Robot, load_robot

SET_TOL = 1e-6  # rad: two solutions are the same if every joint agrees to this (EAIK's own precision)
SINGLE_TOL = 1e-12  # rad: the single-pose (scalar) IK must reproduce the batched IK's solutions this well


def _best_time(fn, repeat: int) -> tuple[float, object]:
    best = np.inf
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def eaik_robot(arm: Arm):
    """EAIK robot from the arm's screw axes: H = directions, P = offsets between points on successive axes."""
    from eaik.IK_HP import HPRobot

    H = arm.screws[:, :3]
    on_axis = np.cross(H, arm.screws[:, 3:])
    prev = np.zeros(3)
    P = []
    for w, p in zip(H, on_axis, strict=True):
        x = p + ((prev - p) @ w) * w  # point of the axis closest to the previous one
        P.append(x - prev)
        prev = x
    P.append(arm.home[:3, 3] - prev)
    if not np.allclose(arm.home[:3, :3], np.eye(3)):
        raise ValueError("EAIK's HPRobot assumes the end frame has the base orientation at home")
    return HPRobot(H, np.array(P))


class ArmPinocchio:
    """Pinocchio model of one arm (the other arm locked at 0) and the pose of its base frame in the world."""

    def __init__(self, robot: Robot, name: str) -> None:
        other = robot.arm2 if name == "arm1" else robot.arm1
        lock = [robot.model.getJointId(j) for j in other.joint_names]
        q_full = pin.neutral(robot.model)
        self.model = pin.buildReducedModel(robot.model, lock, q_full)
        self.data = self.model.createData()
        self.q_index = [
            self.model.joints[self.model.getJointId(j)].idx_q for j in getattr(robot, name).joint_names
        ]
        self.frame = self.model.getFrameId(FRAME2 if name == "arm1" else FRAME3)
        base = self.model.getFrameId("base" if name == "arm1" else FRAME2)
        pin.framesForwardKinematics(self.model, self.data, pin.neutral(self.model))
        self.oM_base = self.data.oMf[base].copy()

    def _q(self, q6: np.ndarray) -> np.ndarray:
        q = pin.neutral(self.model)
        q[self.q_index] = q6
        return q

    def fk(self, q6: np.ndarray) -> np.ndarray:
        """End-frame poses in the arm's base frame, (N, 6) -> (N, 4, 4)."""
        out = np.empty((len(q6), 4, 4))
        for i, q in enumerate(q6):
            pin.framesForwardKinematics(self.model, self.data, self._q(q))
            out[i] = self.oM_base.actInv(self.data.oMf[self.frame]).homogeneous
        return out

    def clik(self, T: np.ndarray, q0: np.ndarray, eps: float, it_max: int, dt: float, damp: float):
        """Damped least-squares CLIK of Pinocchio's documentation, on the frame instead of the joint."""
        model, data, fid = self.model, self.data, self.frame
        oMdes = self.oM_base * pin.SE3(T)
        q = self._q(q0)
        for _ in range(it_max):
            pin.forwardKinematics(model, data, q)
            pin.updateFramePlacement(model, data, fid)
            iMd = data.oMf[fid].actInv(oMdes)
            err = pin.log(iMd).vector
            if np.linalg.norm(err) < eps:
                return q[self.q_index], True
            J = pin.computeFrameJacobian(model, data, q, fid)  # LOCAL frame
            J = -pin.Jlog6(iMd.inverse()) @ J
            v = -J.T @ np.linalg.solve(J @ J.T + damp * np.eye(6), err)
            q = pin.integrate(model, q, v * dt)
        return q[self.q_index], False


def pose_errors(Ta: np.ndarray, Tb: np.ndarray) -> tuple[float, float]:
    """Worst position [m] and rotation [rad] error over a batch (rotation by 2 asin(|dR|_F / 2 sqrt 2))."""
    if len(Ta) == 0:
        return 0.0, 0.0
    dp = np.linalg.norm(Ta[:, :3, 3] - Tb[:, :3, 3], axis=1)
    fro = np.linalg.norm((Ta[:, :3, :3] - Tb[:, :3, :3]).reshape(len(Ta), 9), axis=1)
    return float(dp.max()), float((2.0 * np.arcsin(np.clip(fro / (2.0 * np.sqrt(2.0)), 0.0, 1.0))).max())


def same_set(a: np.ndarray, b: np.ndarray, tol: float) -> tuple[bool, float]:
    """Whether two solution sets (k, 6) agree modulo 2 pi; also the worst nearest-neighbour distance."""
    if len(a) == 0 or len(b) == 0:
        return len(a) == len(b), 0.0
    d = angle_distance(a[:, None, :], b[None, :, :]).max(axis=-1)
    worst = max(d.min(axis=1).max(), d.min(axis=0).max())
    return bool(worst < tol and len(a) == len(b)), float(worst)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--arm", choices=("arm1", "arm2"), default="arm1")
    parser.add_argument("-n", "--samples", type=int, default=10_000, help="poses (10,000)")
    parser.add_argument("--single-samples", type=int, default=2_000, help="poses for the single-pose IK loop")
    parser.add_argument("--clik-samples", type=int, default=200, help="poses for CLIK (slow)")
    parser.add_argument(
        "--clik-eps", type=float, default=1e-4, help="CLIK stop tolerance on |log6| (docs: 1e-4)"
    )
    parser.add_argument("--repeat", type=int, default=5, help="best of this many timings")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--urdf", type=Path, default=None)
    parser.add_argument("--out", type=Path, default=None, help="folder for bench_ik.json")
    parser.add_argument("--strict", action="store_true", help="exit 1 if a floor is missed")
    args = parser.parse_args(argv)

    t0 = time.perf_counter()
    compiled = _ik_kernels.wait_all()
    t_jit = time.perf_counter() - t0
    robot = load_robot(args.urdf)
    arm: Arm = getattr(robot, args.arm)
    rng = np.random.default_rng(args.seed)
    q_true = rng.uniform(arm.lower, arm.upper, (args.samples, 6))
    pin_arm = ArmPinocchio(robot, args.arm)
    T = arm.fk(q_true)
    n = len(T)
    results: dict[str, dict] = {}

    # batched analytic
    arm.ik_batch(T[:100])  # warm-up
    t, (qb, valid) = _best_time(lambda: arm.ik_batch(T), args.repeat)
    idx = np.nonzero(valid)
    err = pose_errors(pin_arm.fk(qb[idx]), T[idx[0]])
    results["analytic batched"] = _res(t, n, valid.sum(), err, 1.0)
    ours = [qb[i][valid[i]] for i in range(n)]
    geom, lo, hi = arm.geometry, arm.lower, arm.upper
    ik_batch_reference(geom, T[:100], lo, hi)
    t, (qr, vr) = _best_time(lambda: ik_batch_reference(geom, T, lo, hi), args.repeat)
    results["batched (numpy ref)"] = _res(t, n, vr.sum(), err, 1.0)
    batch_match = bool((vr == valid).all() and np.abs(qr[vr] - qb[valid]).max() <= SINGLE_TOL)

    # single-pose analytic (scalar code), then EAIK's single-pose call on the same poses
    m = min(args.single_samples, n)
    singles = list(T[:m])
    t, sols = _best_time(lambda: [arm.ik(x) for x in singles], args.repeat)
    flat = np.concatenate(sols)
    err = pose_errors(pin_arm.fk(flat), np.repeat(T[:m], [len(s) for s in sols], axis=0))
    results["analytic single"] = _res(t, m, len(flat), err, 1.0)
    single_match = all(
        sols[i].shape == ours[i].shape
        and (len(sols[i]) == 0 or np.abs(sols[i] - ours[i]).max() <= SINGLE_TOL)
        for i in range(m)
    )
    t, sols_ref = _best_time(lambda: [arm._ik_reference(x) for x in singles], args.repeat)
    results["single (Python ref)"] = _res(t, m, sum(len(s) for s in sols_ref), err, 1.0)
    single_match &= all(np.array_equal(a, b) for a, b in zip(sols, sols_ref, strict=True))

    # the 64-branch TACCS IK on FK of random 12-joint configurations
    q12 = rng.uniform(robot.lower, robot.upper, (n, 12))
    T2, T3 = robot.fk(q12)
    robot.ik_batch(T2[:100], T3[:100])
    t, (qt, vt) = _best_time(lambda: robot.ik_batch(T2, T3), args.repeat)
    results["TACCS batched (64)"] = _res(t, n, vt.sum(), (np.nan, np.nan), 1.0)
    t, (qtr, vtr) = _best_time(lambda: robot._ik_batch_reference(T2, T3), args.repeat)
    results["TACCS batched (ref)"] = _res(t, n, vtr.sum(), (np.nan, np.nan), 1.0)
    pairs = list(zip(T2[:m], T3[:m], strict=True))
    t, st = _best_time(lambda: [robot.ik(a, b) for a, b in pairs], args.repeat)
    results["TACCS single (64)"] = _res(t, m, sum(len(s) for s in st), (np.nan, np.nan), 1.0)
    t, str_ = _best_time(lambda: [robot._ik_reference(a, b) for a, b in pairs], args.repeat)
    results["TACCS single (ref)"] = _res(t, m, sum(len(s) for s in str_), (np.nan, np.nan), 1.0)
    taccs_match = bool((vt == vtr).all() and np.abs(qt[vt] - qtr[vtr]).max() <= SINGLE_TOL)
    taccs_match &= all(
        a.shape == b.shape and (len(a) == 0 or np.abs(a - b).max() <= SINGLE_TOL)
        for a, b in zip(st, str_, strict=True)
    )

    # EAIK
    set_match = None
    paired: dict[str, list[float]] = {}
    try:
        eaik = eaik_robot(arm)
    except ImportError:
        eaik = None
        print("eaik not installed (pip install eaik): EAIK column skipped")
    if eaik is not None:
        t, out = _best_time(lambda: [eaik.IK(x) for x in singles], args.repeat)
        eq = [wrap_angle(np.asarray(s.Q)[~np.asarray(s.is_LS, dtype=bool)]).reshape(-1, 6) for s in out]
        flat_e = np.concatenate(eq)
        err = pose_errors(pin_arm.fk(flat_e), np.repeat(T[:m], [len(s) for s in eq], axis=0))
        results["EAIK single"] = _res(t, m, len(flat_e), err, 1.0)
        poses = [x for x in T]
        for threads in (1, 2):
            t, out = _best_time(lambda th=threads: eaik.IK_batched(poses, th), args.repeat)
            eq = [wrap_angle(np.asarray(s.Q)[~np.asarray(s.is_LS, dtype=bool)]).reshape(-1, 6) for s in out]
            flat_e = np.concatenate(eq)
            err = pose_errors(pin_arm.fk(flat_e), np.repeat(T, [len(s) for s in eq], axis=0))
            results[f"EAIK batched {threads} thr"] = _res(t, n, len(flat_e), err, 1.0)
        # Paired, interleaved: ours then EAIK in each round, so that both see the same load of this shared
        # machine; the floors read the median of the rounds' ratios.
        paired = {"batched": [], "single": []}
        for _ in range(max(args.repeat, 5)):
            t_ours, _ = _best_time(lambda: arm.ik_batch(T), 1)
            t_eaik, _ = _best_time(lambda: eaik.IK_batched(poses, 1), 1)
            paired["batched"].append(t_eaik / t_ours)
            t_ours, _ = _best_time(lambda: [arm.ik(x) for x in singles], 1)
            t_eaik, _ = _best_time(lambda: [eaik.IK(x) for x in singles], 1)
            paired["single"].append(t_eaik / t_ours)
        matches = [same_set(ours[i], eq[i], SET_TOL) for i in range(n)]
        set_match = {
            "poses_same_set": int(sum(mm for mm, _ in matches)),
            "poses": n,
            "worst_distance_rad": float(max(d for _, d in matches)),
        }

    # Pinocchio CLIK
    k = min(args.clik_samples, n)
    q0 = rng.uniform(arm.lower, arm.upper, (k, 6))
    t0 = time.perf_counter()
    clik = [pin_arm.clik(T[i], q0[i], args.clik_eps, 1000, 1e-1, 1e-12) for i in range(k)]
    t = time.perf_counter() - t0
    ok = np.array([s for _, s in clik])
    q_clik = np.array([q for q, _ in clik])
    err = pose_errors(pin_arm.fk(q_clik[ok]), T[:k][ok])
    results["Pinocchio CLIK"] = _res(t, k, int(ok.sum()), err, float(ok.mean()))

    base = results["analytic batched"]["us_per_pose"]
    for r in results.values():
        r["ratio_to_batched"] = r["us_per_pose"] / base
    print(f"bench_ik: {args.arm}, {n} poses (seed {args.seed}), best of {args.repeat}")
    print(
        f"compiled IK kernels: {'loaded' if compiled else 'UNAVAILABLE (references timed twice)'} "
        f"in {t_jit:.2f} s (numba import included; a cold cache compiles here)"
    )
    header = (
        f"{'method':22} {'poses':>7} {'us/pose':>10} {'poses/s':>11} {'sol/pose':>9} {'success':>8} "
        f"{'max pos err':>12} {'max rot err':>12} {'x batched':>10}"
    )
    print(header)
    print("-" * len(header))
    for name, r in results.items():
        print(
            f"{name:22} {r['poses']:>7} {r['us_per_pose']:>10.3f} {r['poses_per_s']:>11.0f} "
            f"{r['solutions_per_pose']:>9.3f} {r['success_rate']:>8.3f} {r['max_position_error_m']:>12.2e} "
            f"{r['max_rotation_error_rad']:>12.2e} {r['ratio_to_batched']:>10.1f}"
        )
    print(f"\nsingle-pose IK == batched IK (to {SINGLE_TOL:g} rad) on {m} poses: {single_match}")
    print(f"compiled == references (to {SINGLE_TOL:g} rad): arm batched {batch_match}, TACCS {taccs_match}")
    floors = {}
    if "EAIK single" in results:
        us = {k_: r["us_per_pose"] for k_, r in results.items()}
        e1, es = us["EAIK batched 1 thr"], us["EAIK single"]
        print("speed-up over EAIK (EAIK time / ours, same run; TACCS against two EAIK calls, one per arm):")
        for label, ours_key, ref_key, eaik_us in (
            ("arm, batched", "analytic batched", "batched (numpy ref)", e1),
            ("arm, single pose", "analytic single", "single (Python ref)", es),
            ("TACCS 64, batched", "TACCS batched (64)", "TACCS batched (ref)", 2.0 * e1),
            ("TACCS 64, single pose", "TACCS single (64)", "TACCS single (ref)", 2.0 * es),
        ):
            print(
                f"  {label:22} {us[ours_key]:8.3f} us = {eaik_us / us[ours_key]:5.2f}x EAIK "
                f"({eaik_us:.3f} us); reference {us[ref_key]:8.3f} us = {eaik_us / us[ref_key]:5.2f}x"
            )
        pb, ps = (float(np.median(paired[k_])) for k_ in ("batched", "single"))
        print(
            f"  paired rounds (ours, then EAIK; median of {len(paired['batched'])}): arm batched {pb:.2f}x "
            f"(range {min(paired['batched']):.2f}-{max(paired['batched']):.2f}), arm single pose {ps:.2f}x "
            f"(range {min(paired['single']):.2f}-{max(paired['single']):.2f})"
        )
        floors["batched >= 3x EAIK (1 thread) per pose (paired median)"] = pb >= 3.0
        floors["single pose at least as fast as EAIK's single call (paired median)"] = ps >= 1.0
    if set_match is not None:
        print(
            f"same solution sets as EAIK (to {SET_TOL:g} rad): {set_match['poses_same_set']}/{n} poses, "
            f"worst distance {set_match['worst_distance_rad']:.2e} rad"
        )
        floors["same solution sets as EAIK"] = set_match["poses_same_set"] == n
    floors[">= 1000x faster than CLIK"] = results["Pinocchio CLIK"]["us_per_pose"] >= 1000.0 * base
    for name, passed in floors.items():
        print(f"floor {'PASS' if passed else 'FAIL'}: {name}")

    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        report = {
            "arm": args.arm,
            "seed": args.seed,
            "results": results,
            "eaik_sets": set_match,
            "paired_speedup_over_eaik": paired,
            "floors": {k_: bool(v) for k_, v in floors.items()},
            "single_equals_batched": single_match,
            "compiled_equals_references": {"arm_batched": batch_match, "taccs": taccs_match},
            "compiled_kernels": {"available": compiled, "load_or_compile_s": t_jit},
        }
        (args.out / f"bench_ik_{args.arm}.json").write_text(json.dumps(report, indent=2))
    return 1 if args.strict and not all(floors.values()) else 0


def _res(t: float, n: int, n_solutions: int, err: tuple[float, float], success: float) -> dict:
    return {
        "poses": n,
        "seconds": t,
        "us_per_pose": t / n * 1e6,
        "poses_per_s": n / t,
        "solutions_per_pose": n_solutions / n,
        "success_rate": success,
        "max_position_error_m": err[0],
        "max_rotation_error_rad": err[1],
    }


if __name__ == "__main__":
    sys.exit(main())
