"""Benchmark of the via-point method: per scene, straight-only F, via-point F, time, success over seeds.

    OPENBLAS_NUM_THREADS=1 python scripts/bench_viapoints.py [--seeds 10] [--scenes viapoint_deck ...]
    python scripts/bench_viapoints.py --show-blocked   # the screen's view: clear targets, free straight ones

Straight-only F is the default method's ("direct", quintic Eq. 9 timing) with one screen round of
``--straight-samples`` poses, seed 0 ("none" when it raises PlanningError; the blocked scenes' files say how
the full default method and Coal sampling were shown to find nothing). Via-point F is the method
"viapoints" (rest-to-rest Ruckig timing of certified edges). With its default ``straight="auto"`` it plans
the default method's straight motion first and returns it when the clearance costs <= ``via_above``;
otherwise it also searches via-points and returns the better. "straight" counts the seeds whose plan is the
straight motion (no via-point but the hand-over). "gain" is 1 - via F / straight F of the medians.
Times are wall and CPU (process) times of ``plan_problem``, one process, after a warm-up plan; the machine is
shared, so the CPU time is the steadier number. "unsafe" counts plans whose Coal exact distance at
``--dense`` samples of the timed motion falls below the threshold. The script prints, it asserts nothing.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import taccs  # noqa: E402
from taccs.collision.reference import exact_distance_batch  # noqa: E402
from taccs.data import CONFIGS_DIR  # noqa: E402
from taccs.errors import PlanningError  # noqa: E402
from taccs.planning.api import plan_problem  # noqa: E402
from taccs.planning.branches import branch_table, combo_values, sample_poses  # noqa: E402
from taccs.planning.sampled_clearance import sampled_clear, target_clear  # noqa: E402
from taccs.planning.workspace import Workspace  # noqa: E402

SCENES = (
    "viapoint_deck",
    "viapoint_deck_wall",
    "viapoint_tunnel",
    "viapoint_canopy_backwall",
    "viapoint_high_deck",
    "viapoint_canopy",
)


def show_blocked(ws: Workspace, n: int) -> None:
    """Targets clear at the target and hand-over, and how many have sampled-clear straight motions."""
    p = ws.problem
    poses = sample_poses(p.bounds, n, np.random.default_rng(0))
    table = branch_table(ws, poses)
    values = combo_values(ws, table, taccs.settings.ObjectiveSettings()).reshape(n, -1)
    rows, cols = np.nonzero(np.isfinite(values))
    q = table.targets(rows, cols // 8, cols % 8)
    q = q[target_clear(ws, q)]
    q = q[ws.reference.distance_batch(q).distance >= p.clearance_threshold]
    mid = q.copy()
    mid[:, 6:] = p.q_start[6:]
    q = q[ws.reference.distance_batch(mid).distance >= p.clearance_threshold]
    free = sampled_clear(ws, q, 17) if len(q) else np.zeros(0, bool)
    print(
        f"  {n} poses, {len(rows)} reachable targets, {len(q)} clear at target and hand-over, "
        f"{int(free.sum())} with sampled-clear straight motions (17 samples per segment)"
    )


def _load(name: str):
    path = CONFIGS_DIR / "scenes" / f"{name}.yaml"
    case = taccs.load_case(path if path.is_file() else name)
    ws = Workspace.build(
        case.problem, case.robot, clearance=case.clearance_model, reference=case.reference_model
    )
    return case, ws


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--scenes", nargs="*", default=list(SCENES))
    ap.add_argument("--straight-samples", type=int, default=2048, help="poses of the straight-only run")
    ap.add_argument("--show-blocked", action="store_true")
    ap.add_argument("--poses", type=int, default=1024, help="poses of --show-blocked")
    ap.add_argument(
        "--straight", default=None, help="ViaPointSettings.straight of the runs (default: the case's)"
    )
    ap.add_argument("--dense", type=int, default=2000, help="Coal samples per plan for the unsafe count")
    ap.add_argument("-v", "--verbose", action="store_true", help="one line per seed")
    args = ap.parse_args()
    if not args.show_blocked:
        print(
            f"{'scene':25s} {'straight F':>10s} {'via F med':>9s} {'via F min':>9s} {'gain':>6s} "
            f"{'wall med':>8s} {'wall max':>8s} {'cpu med':>7s} {'success':>8s} {'straight':>8s} "
            f"{'unsafe':>6s}"
        )
    for name in args.scenes:
        case, ws = _load(name)
        if args.show_blocked:
            print(name)
            show_blocked(ws, args.poses)
            continue
        cfg = case.planner_config
        if args.straight is not None:
            cfg = cfg.replace(viapoints=dataclasses.replace(cfg.viapoints, straight=args.straight))
        one_round = dataclasses.replace(
            cfg.search, samples=args.straight_samples, max_samples=args.straight_samples
        )
        try:
            straight = plan_problem(ws, cfg.replace(search=one_round), "direct", seed=0).F
        except PlanningError:
            straight = None
        try:  # warm-up: compiled kernels and OMPL loaded before the timed runs
            plan_problem(ws, cfg, "viapoints", seed=10_000)
        except PlanningError:
            pass
        fs, walls, cpus, ok, unsafe, straight_plans = [], [], [], 0, 0, 0
        for seed in range(args.seeds):
            t0, c0 = time.perf_counter(), time.process_time()
            try:
                plan = plan_problem(ws, cfg, "viapoints", seed=seed)
            except PlanningError as exc:
                walls.append(time.perf_counter() - t0)
                cpus.append(time.process_time() - c0)
                if args.verbose:
                    print(f"  seed {seed}: {exc.constraint}: {exc}", flush=True)
                continue
            walls.append(time.perf_counter() - t0)
            cpus.append(time.process_time() - c0)
            fs.append(plan.F)
            ok += 1
            straight_plans += int(plan.via_points.shape[0] <= 1)
            # Coal's exact distance at dense samples of the timed motion (outside the timing).
            q = plan.sample(np.linspace(0.0, plan.T, args.dense))
            unsafe += int(exact_distance_batch(case, q).distance.min() < ws.problem.clearance_threshold)
            if args.verbose:
                print(
                    f"  seed {seed}: F {plan.F:.3f}, {plan.via_points.shape[0]} via-points, "
                    f"{walls[-1]:.2f} s wall, {cpus[-1]:.2f} s cpu, {plan.objectives}",
                    flush=True,
                )
        sf = f"{straight:10.3f}" if straight is not None else f"{'none':>10s}"
        vf = f"{statistics.median(fs):9.3f} {min(fs):9.3f}" if fs else f"{'-':>9s} {'-':>9s}"
        gain = f"{1 - statistics.median(fs) / straight:6.1%}" if fs and straight else f"{'-':>6s}"
        print(
            f"{name:25s} {sf} {vf} {gain} {statistics.median(walls):8.2f} {max(walls):8.2f} "
            f"{statistics.median(cpus):7.2f} {ok:>4d}/{args.seeds:<3d} {straight_plans:>8d} {unsafe:>6d}",
            flush=True,
        )


if __name__ == "__main__":
    main()
