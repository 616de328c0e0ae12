"""Validate the analytic screw IK of both arms and of the TACCS (Section 2, Eqs. 3-5) against Pinocchio.

N random 12-joint configurations (seeded, uniform in the joint limits) -> Pinocchio FK on the URDF
(forwardKinematics + updateFramePlacements) -> frame-2 pose T_2_in_1 and task pose T_3_in_1 -> screw IK
(arm 1 on T_2_in_1, arm 2 on T_3_in_2 = T_2_in_1^-1 T_3_in_1, all combinations) -> Pinocchio FK of every
solution. Prints, per arm and for the combined TACCS IK: the fraction of samples whose sampled q is among
the solutions (angles compared modulo 2 pi), the worst position and rotation error of any solution, the
histogram of solution counts, and the agreement of the screw (PoE) FK with Pinocchio's.

Exits with status 1 if any solution is off by more than --tol (default 1e-9 m / 1e-9 rad) or any sampled q
is missing from its solutions (to --q-tol, 1e-9 rad). Near a singularity a pose fixes q only to
(pose round-off) / sigma_min(J): the FK's own round-off (~3e-16 m) moves the exact IK preimage more than
1e-9 rad away from the sampled q once sigma_min of the space Jacobian is below ~3e-7 (about 1 sample in
10^5). With --allow-ill-conditioned such a sample counts as "ill-conditioned", not missing, if its nearest
solution is within 1e-13 / sigma_min (a ~100x margin over the round-off); the table lists how many there were
and their smallest sigma_min. By default the check is strict, as the issue asks.

    python scripts/validate_ik.py                  # 10,000 samples, seed 0
    python scripts/validate_ik.py -n 2000 --seed 3 --out results/validate_ik
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from taccs.kinematics.ik import angle_distance
from taccs.kinematics.robot import FRAME1, FRAME2, FRAME3, Robot, load_robot
from taccs.kinematics.screws import inverse_transform, space_jacobian

#: Pose round-off allowance [m / rad] for the conditioning test: 100x the ~1e-15 the FK comparison shows.
POSE_ROUNDOFF = 1e-13


def pinocchio_poses(robot: Robot, q12: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """T_2_in_1 and T_3_in_1 of each row of q12 (N, 12) by Pinocchio, each (N, 4, 4)."""
    model = robot.model
    data = model.createData()
    f1, f2, f3 = (model.getFrameId(name) for name in (FRAME1, FRAME2, FRAME3))
    q_pin = robot.to_pinocchio_q(q12)
    T2 = np.empty((len(q12), 4, 4))
    T3 = np.empty((len(q12), 4, 4))
    for i, q in enumerate(q_pin):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        oM1 = data.oMf[f1]
        T2[i] = oM1.actInv(data.oMf[f2]).homogeneous
        T3[i] = oM1.actInv(data.oMf[f3]).homogeneous
    return T2, T3


def pose_errors(Ta: np.ndarray, Tb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position error [m] and rotation angle error [rad] per pose, (N, 4, 4) x2 -> (N,) x2.

    The angle is ``2 asin(|Ra - Rb|_F / (2 sqrt 2))``, exact for small angles (unlike ``acos`` of the trace).
    """
    dp = np.linalg.norm(Ta[:, :3, 3] - Tb[:, :3, 3], axis=1)
    fro = np.linalg.norm((Ta[:, :3, :3] - Tb[:, :3, :3]).reshape(len(Ta), 9), axis=1)
    return dp, 2.0 * np.arcsin(np.clip(fro / (2.0 * np.sqrt(2.0)), 0.0, 1.0))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("-n", "--samples", type=int, default=10_000, help="random configurations (10,000)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (0)")
    parser.add_argument("--urdf", type=Path, default=None, help="URDF (default urdf/taccs.urdf)")
    parser.add_argument("--tol", type=float, default=1e-9, help="max position [m] / rotation [rad] error")
    parser.add_argument(
        "--q-tol", type=float, default=1e-9, help="sampled q must be among solutions to this [rad]"
    )
    parser.add_argument(
        "--allow-ill-conditioned",
        dest="strict_q",
        action="store_false",
        help="count a sampled q within 1e-13/sigma_min of a solution as found (near-singular samples)",
    )
    parser.add_argument("--out", type=Path, default=None, help="folder for validate_ik.json")
    args = parser.parse_args(argv)

    robot = load_robot(args.urdf)
    rng = np.random.default_rng(args.seed)
    n = args.samples
    q12 = rng.uniform(robot.lower, robot.upper, (n, 12))

    t0 = time.perf_counter()
    T2_pin, T3_pin = pinocchio_poses(robot, q12)
    T2_screw, T3_screw = robot.fk(q12)
    fk_agreement = float(max(np.abs(T2_screw - T2_pin).max(), np.abs(T3_screw - T3_pin).max()))
    T_3_in_2 = inverse_transform(T2_pin) @ T3_pin

    rows = []
    ok = True
    # per arm, against Pinocchio FK of each solution (the other arm at its sampled q)
    targets = {"arm1": T2_pin, "arm2": T_3_in_2}
    for name, arm, cols in (("arm1", robot.arm1, slice(0, 6)), ("arm2", robot.arm2, slice(6, 12))):
        q_sol, valid = arm.ik_batch(targets[name])
        dist = np.where(valid, angle_distance(q_sol, q12[:, None, cols]).max(axis=-1), np.inf).min(axis=1)
        found, ill = _found(dist, args, arm.screws, q12[:, cols])
        idx = np.nonzero(valid)
        q_full = q12[idx[0]].copy()
        q_full[:, cols] = q_sol[idx]
        T2_s, T3_s = pinocchio_poses(robot, q_full)
        T_s = T2_s if name == "arm1" else inverse_transform(T2_s) @ T3_s
        dp, dr = pose_errors(T_s, targets[name][idx[0]])
        rows.append(_row(name, n, found, ill, dp, dr, valid.sum(axis=1), 8))

    # combined TACCS IK (Eq. 3), every one of up to 64 solutions through Pinocchio
    q_sol, valid = robot.ik_batch(T2_pin, T3_pin)
    dist = np.where(valid, angle_distance(q_sol, q12[:, None, :]).max(axis=-1), np.inf).min(axis=1)
    found, ill = _found_taccs(dist, args, robot, q12)
    idx = np.nonzero(valid)
    T2_s, T3_s = pinocchio_poses(robot, q_sol[idx])
    dp2, dr2 = pose_errors(T2_s, T2_pin[idx[0]])
    dp3, dr3 = pose_errors(T3_s, T3_pin[idx[0]])
    rows.append(
        _row("TACCS", n, found, ill, np.maximum(dp2, dp3), np.maximum(dr2, dr3), valid.sum(axis=1), 64)
    )
    elapsed = time.perf_counter() - t0

    print(f"validate_ik: {n} samples, seed {args.seed}, URDF {robot.urdf_path}")
    print(f"screw FK vs Pinocchio FK (frames 2 and 3): max |dT| = {fk_agreement:.2e}")
    header = (
        f"{'':6} {'samples':>8} {'q found':>9} {'missing':>8} {'ill-cond.':>9} {'min sigma':>10} "
        f"{'max pos err [m]':>16} {'max rot err [rad]':>18}"
    )
    print(header)
    print("-" * len(header))
    for r in rows:
        print(
            f"{r['name']:6} {r['samples']:>8} {r['found_fraction']:>9.5f} {r['missing']:>8} "
            f"{r['ill_conditioned']:>9} {_fmt(r['ill_conditioned_min_sigma']):>10} "
            f"{r['max_position_error_m']:>16.2e} {r['max_rotation_error_rad']:>18.2e}"
        )
        ok &= (
            r["missing"] == 0
            and r["max_position_error_m"] <= args.tol
            and r["max_rotation_error_rad"] <= args.tol
        )
    print("\nsolution counts (number of samples with k solutions):")
    for r in rows:
        hist = {k: v for k, v in r["solution_count_histogram"].items() if v}
        print(f"  {r['name']:6} " + ", ".join(f"{k}: {v}" for k, v in hist.items()))
    ok &= fk_agreement <= args.tol
    verdict = "PASS" if ok else "FAIL"
    print(f"\n{verdict}: tolerance {args.tol:g} m / rad, q tolerance {args.q_tol:g} rad ({elapsed:.1f} s)")

    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        report = {
            "samples": n,
            "seed": args.seed,
            "urdf": str(robot.urdf_path),
            "tolerance": args.tol,
            "q_tolerance": args.q_tol,
            "fk_agreement": fk_agreement,
            "rows": rows,
            "pass": bool(ok),
        }
        (args.out / "validate_ik.json").write_text(json.dumps(report, indent=2))
    return 0 if ok else 1


def _sigma_min(screws: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Smallest singular value of the space Jacobian, (N, 6) -> (N,)."""
    return np.linalg.svd(space_jacobian(screws, q), compute_uv=False)[:, -1]


def _found(dist: np.ndarray, args: argparse.Namespace, screws: np.ndarray, q: np.ndarray):
    """Sampled q found (strict) and, among the rest, explained by conditioning; each (N,), and min sigma."""
    found = dist < args.q_tol
    ill = np.zeros_like(found)
    sigma = np.full(len(dist), np.inf)
    rest = np.flatnonzero(~found)
    if len(rest) and not args.strict_q:
        sigma[rest] = _sigma_min(screws, q[rest])
        ill[rest] = dist[rest] <= POSE_ROUNDOFF / sigma[rest]
    return found, (ill, sigma)


def _found_taccs(dist: np.ndarray, args: argparse.Namespace, robot: Robot, q12: np.ndarray):
    """As :func:`_found` for q12: the worse-conditioned arm decides."""
    found = dist < args.q_tol
    ill = np.zeros_like(found)
    sigma = np.full(len(dist), np.inf)
    rest = np.flatnonzero(~found)
    if len(rest) and not args.strict_q:
        sigma[rest] = np.minimum(
            _sigma_min(robot.arm1.screws, q12[rest, :6]), _sigma_min(robot.arm2.screws, q12[rest, 6:])
        )
        ill[rest] = dist[rest] <= POSE_ROUNDOFF / sigma[rest]
    return found, (ill, sigma)


def _fmt(x: float | None) -> str:
    return "-" if x is None else f"{x:.1e}"


def _row(
    name: str,
    n: int,
    found: np.ndarray,
    ill_sigma,
    dp: np.ndarray,
    dr: np.ndarray,
    counts: np.ndarray,
    k: int,
) -> dict:
    ill, sigma = ill_sigma
    hist = np.bincount(counts, minlength=k + 1)
    return {
        "name": name,
        "samples": n,
        "found_fraction": float(found.mean()),
        "missing": int((~found & ~ill).sum()),
        "ill_conditioned": int(ill.sum()),
        "ill_conditioned_min_sigma": float(sigma[ill].min()) if ill.any() else None,
        "max_position_error_m": float(dp.max(initial=0.0)),
        "max_rotation_error_rad": float(dr.max(initial=0.0)),
        "solution_count_histogram": {str(i): int(c) for i, c in enumerate(hist)},
    }


if __name__ == "__main__":
    sys.exit(main())
