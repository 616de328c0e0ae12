"""Benchmark of the via-point method: per scene, straight-only F, via-point F, wall time, success over seeds.

    OPENBLAS_NUM_THREADS=1 python scripts/bench_viapoints.py [--seeds 10] [--scenes viapoint_canopy ...]
    python scripts/bench_viapoints.py --show-blocked      # the scenes' claim: no free straight motion

Straight-only F is the default method's ("direct", quintic Eq. 9 timing; "none" when it raises PlanningError
on every seed). Via-point F is the method "viapoints" (Ruckig timing of certified edges). Times are wall
times of ``plan_problem`` on a 2-core machine; the script prints, it asserts nothing.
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
from taccs.data import CONFIGS_DIR  # noqa: E402
from taccs.errors import PlanningError  # noqa: E402
from taccs.planning import screening as sc  # noqa: E402
from taccs.planning.api import plan_problem  # noqa: E402
from taccs.planning.workspace import Workspace  # noqa: E402

SCENES = ("viapoint_canopy", "viapoint_low_canopy", "viapoint_wide_canopy")


def show_blocked(ws: Workspace, n: int) -> None:
    """Targets clear at the target and hand-over, and how many have sampled-clear straight motions."""
    p = ws.problem
    poses = sc.sample_poses(p.bounds, n, np.random.default_rng(0))
    table = sc.branch_table(ws, poses)
    values = sc.combo_values(ws, table, taccs.settings.ObjectiveSettings()).reshape(n, -1)
    rows, cols = np.nonzero(np.isfinite(values))
    q = table.targets(rows, cols // 8, cols % 8)
    q = q[sc.target_clear(ws, q)]
    q = q[ws.reference.distance_batch(q).distance >= p.clearance_threshold]
    mid = q.copy()
    mid[:, 6:] = p.q_start[6:]
    q = q[ws.reference.distance_batch(mid).distance >= p.clearance_threshold]
    free = sc.sampled_clear(ws, q, 17) if len(q) else np.zeros(0, bool)
    print(
        f"  {n} poses, {len(rows)} reachable targets, {len(q)} clear at target and hand-over, "
        f"{int(free.sum())} with sampled-clear straight motions (17 samples per segment)"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--scenes", nargs="*", default=list(SCENES))
    ap.add_argument("--show-blocked", action="store_true")
    ap.add_argument("--poses", type=int, default=1024, help="poses of --show-blocked")
    args = ap.parse_args()
    print(
        f"{'scene':24s} {'straight F':>10s} {'via F med':>9s} {'via F min':>9s} {'time med':>8s} "
        f"{'time max':>8s} {'success':>8s}"
    )
    for name in args.scenes:
        path = CONFIGS_DIR / "scenes" / f"{name}.yaml"
        case = taccs.load_case(path if path.is_file() else name)
        ws = Workspace.build(
            case.problem, case.robot, clearance=case.clearance_model, reference=case.reference_model
        )
        if args.show_blocked:
            print(name)
            show_blocked(ws, args.poses)
            continue
        cfg = case.planner_config
        # One screen round of 2048 poses: the default doubles up to 65536 where nothing is free (minutes).
        one_round = dataclasses.replace(cfg.search, samples=2048, max_samples=2048)
        straight = []
        for seed in range(min(args.seeds, 2)):
            try:
                straight.append(plan_problem(ws, cfg.replace(search=one_round), "direct", seed=seed).F)
            except PlanningError:
                pass
        fs, ts, ok = [], [], 0
        for seed in range(args.seeds):
            t0 = time.perf_counter()
            try:
                plan = plan_problem(ws, cfg, "viapoints", seed=seed)
            except PlanningError as exc:
                print(f"  seed {seed}: {exc.constraint}: {exc}")
                ts.append(time.perf_counter() - t0)
                continue
            ts.append(time.perf_counter() - t0)
            fs.append(plan.F)
            ok += 1
        sf = f"{min(straight):10.3f}" if straight else f"{'none':>10s}"
        vf = f"{statistics.median(fs):9.3f} {min(fs):9.3f}" if fs else f"{'-':>9s} {'-':>9s}"
        print(
            f"{name:24s} {sf} {vf} {statistics.median(ts):8.2f} {max(ts):8.2f} {ok:>4d}/{args.seeds:<3d}",
            flush=True,
        )


if __name__ == "__main__":
    main()
