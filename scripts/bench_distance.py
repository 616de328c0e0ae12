"""Benchmark the envelope clearance DI (Eq. 6) against Coal's exact distances through Pinocchio.

For each case, on the same configurations (planner-like: IK solutions of random layer-1 poses within Table 4's
bounds, points on the way to them from the start, and one joint-space motion of 300 samples), it times, per
configuration:

* the envelope DI called on one configuration at a time (``min_distance``),
* the envelope DI batched over a swarm of 15, over 1,000 configurations, and over the motion,
* the same batches with ``cap`` (distances above it reported as ">= cap"), as the planner calls it,
* Coal through Pinocchio (``pin.computeDistances`` on the same robot-obstacle pairs, one configuration at a
  time),

and prints the times and their ratios to Coal. The floor it checks: batched envelope DI costs no more per
configuration than the Coal reference. Results also go to ``OUT/bench_distance.json``.

Usage: ``python scripts/bench_distance.py [--seed 0] [--out results/] [--repeat 5] [--cap 0.1]``
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from taccs.case import load_case
from taccs.collision.clearance import clearance_model
from taccs.collision.reference import reference_model
from taccs.kinematics.pose import frame2_pose

ROOT = Path(__file__).resolve().parents[1]


def planner_configs(case, rng: np.random.Generator, n: int) -> np.ndarray:
    """IK solutions of random layer-1 poses and points on the joint-space way to them, (n, 12) [rad]."""
    x = rng.uniform(case.bounds[:, 0], case.bounds[:, 1], (200, 6))
    q_ik, valid = case.robot.ik_batch(frame2_pose(x), case.target)
    goal = q_ik[valid][rng.integers(valid.sum(), size=n)]
    s = rng.uniform(0.0, 1.0, (n, 1))
    return case.q_start + s * (goal - case.q_start)


def best_time(fn, repeat: int) -> float:
    """Least wall time of ``repeat`` calls [s] (the machine is shared; the minimum is the least disturbed)."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def bench_case(name: str, rng: np.random.Generator, repeat: int, cap: float) -> dict:
    case = load_case(ROOT / "configs" / f"{name}.yaml")
    model, ref = clearance_model(case), reference_model(case)
    q = planner_configs(case, rng, 1000)
    goal = planner_configs(case, rng, 1)[0]
    motion = case.q_start + np.linspace(0.0, 1.0, 300)[:, None] * (goal - case.q_start)
    model.distance_batch(q[:15])  # warm-up (first-call allocations)
    n_single = 100

    def coal_loop(qs):
        for row in qs:
            ref.distance(row)

    def single_loop(qs, c=None):
        for row in qs:
            model.distance(row, cap=c)

    rows = {}
    coal = best_time(lambda: coal_loop(q[:200]), max(1, repeat // 2)) / 200
    rows["coal (per-configuration loop)"] = coal
    rows["envelope single"] = best_time(lambda: single_loop(q[:n_single]), max(1, repeat // 2)) / n_single
    for label, qs in (("swarm 15", q[:15]), ("batch 1000", q), ("motion 300", motion)):
        rows[f"envelope {label}"] = best_time(lambda qs=qs: model.distance_batch(qs), repeat) / len(qs)
        rows[f"envelope {label}, cap {cap:g} m"] = best_time(
            lambda qs=qs: model.distance_batch(qs, cap=cap), repeat
        ) / len(qs)
    rows[f"envelope single, cap {cap:g} m"] = (
        best_time(lambda: single_loop(q[:n_single], cap), max(1, repeat // 2)) / n_single
    )
    di = model.distance_batch(q)
    return {
        "case": name,
        "per_config_s": rows,
        "coal_s": coal,
        "colliding_fraction": float(np.mean(di.distance == 0.0)),
        "batch_1000_whole_ms": rows["envelope batch 1000"] * 1000 * 1e3,
        "swarm_15_whole_ms": rows["envelope swarm 15"] * 15 * 1e3,
        "motion_300_whole_ms": rows["envelope motion 300"] * 300 * 1e3,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0, help="seed of the configurations")
    parser.add_argument("--out", type=Path, default=ROOT / "results", help="folder for bench_distance.json")
    parser.add_argument("--repeat", type=int, default=5, help="repetitions; the least time counts")
    parser.add_argument("--cap", type=float, default=0.1, help="cap [m] of the capped runs")
    parser.add_argument("--cases", nargs="+", default=["case1", "case2"])
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    results = []
    ok = True
    for name in args.cases:
        res = bench_case(name, rng, args.repeat, args.cap)
        results.append(res)
        coal = res["coal_s"]
        print(f"\n{name}: {res['colliding_fraction']:.0%} of the 1000 configurations in collision")
        print(f"  {'method':40s} {'us/config':>10s} {'x Coal':>8s}")
        for label, t in res["per_config_s"].items():
            print(f"  {label:40s} {t * 1e6:10.1f} {t / coal:8.3f}")
        print(
            f"  whole calls: swarm 15 {res['swarm_15_whole_ms']:.2f} ms, motion 300 "
            f"{res['motion_300_whole_ms']:.2f} ms, batch 1000 {res['batch_1000_whole_ms']:.1f} ms (no cap)"
        )
        batched = [t for label, t in res["per_config_s"].items() if "batch" in label or "swarm" in label]
        floor = max(batched) <= coal
        ok &= floor
        print(f"  floor (batched envelope <= Coal per configuration): {'met' if floor else 'NOT MET'}")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bench_distance.json").write_text(json.dumps(results, indent=2))
    print(f"\nwrote {args.out / 'bench_distance.json'}; floor {'met' if ok else 'NOT MET'} in every case")


if __name__ == "__main__":
    main()
