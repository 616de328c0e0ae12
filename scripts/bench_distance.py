"""Benchmark the envelope clearance DI (Eq. 6) against Coal's exact distances through Pinocchio.

For each case it times, per configuration: Coal as a bare ``pin.computeDistances`` loop on the same geometry
model and the same 196 robot x obstacle pairs (the baseline), ``exact_distance`` (the same Coal call plus
reading the closest pair), the envelope DI on one configuration at a time (``min_distance``), over swarms of
15, and over batches of 1,000 (planner-like: IK solutions of random layer-1 poses and points on the way to
them; uniformly random in the joint ranges; and 1,000 samples along one joint-space motion), once with
``cap``, and the numpy reference pipeline; it prints each time and its speed as a multiple of Coal's
(higher is faster; best-of-``--repeat`` times, and the median of paired rounds in which Coal and the method
run one after the other, so that both see the same load of this shared machine). The compiled kernel is
compiled (or loaded from numba's cache) before timing. Results also go to ``OUT/bench_distance.json``. No
assertion: the issue's goals are read off the printed ratios.

Usage: ``python scripts/bench_distance.py [--seed 0] [--out results/] [--repeat 5] [--cap 0.1]``
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from taccs.case import load_case
from taccs.collision._kernel_choice import wait_compiled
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
    q_random = rng.uniform(case.joint_lower, case.joint_upper, (1000, 12))
    goal = planner_configs(case, rng, 1)[0]
    motion = case.q_start + np.linspace(0.0, 1.0, 1000)[:, None] * (goal - case.q_start)
    out = [np.empty(1), np.empty(1), np.empty(1, np.intp), np.empty(1, np.intp), np.empty((1, 3))]
    compiled = wait_compiled((q[:1], 1.0, *model._tables, *out, np.empty((1, 3)))) is not None
    model.distance_batch(q[:15])  # warm-up (first-call allocations)
    n_single = 200
    # The Coal baseline: a bare pin.computeDistances loop on the same geometry model and the same 196 robot x
    # obstacle pairs (not the mounted parts against the capsule), nothing read back.
    pmodel, pdata, geom, gdata = ref.model, ref.data, ref._obs_geom, ref._obs_gdata
    n_pairs = len(geom.collisionPairs)

    def coal_bare(qs):
        for row in qs:
            pin.computeDistances(pmodel, pdata, geom, gdata, row)

    def single_loop(qs, c=None):
        for row in qs:
            model.distance(row, cap=c)

    def exact_loop(qs):
        for row in qs:
            ref.distance(row)

    swarms = [q[i : i + 15] for i in range(0, 990, 15)]
    # (label, call, configurations per call, repeats)
    methods = [
        ("exact_distance (Coal, per configuration)", lambda: exact_loop(q[:300]), 300, repeat),
        ("envelope single", lambda: single_loop(q[:n_single]), n_single, repeat),
        ("envelope swarm 15", lambda: [model.distance_batch(s) for s in swarms], 990, repeat),
        ("envelope batch 1000 planner-like", lambda: model.distance_batch(q), len(q), repeat),
        ("envelope batch 1000 random", lambda: model.distance_batch(q_random), len(q), repeat),
        ("envelope batch 1000 motion", lambda: model.distance_batch(motion), len(q), repeat),
        (f"envelope batch 1000 planner-like, cap {cap:g} m", lambda: model.distance_batch(q, cap=cap), len(q),
         repeat),
        ("numpy reference, batch 1000 planner-like", lambda: model.reference_batch(q), len(q), 1),
    ]  # fmt: skip
    rows = {}
    paired = {}
    coal = best_time(lambda: coal_bare(q[:300]), repeat) / 300
    rows["Coal pin.computeDistances (bare loop)"] = coal
    paired["Coal pin.computeDistances (bare loop)"] = 1.0
    for label, call, n_cfg, reps in methods:
        rows[label] = best_time(call, reps) / n_cfg
        # Paired rounds, Coal then the method, so that both see the same load of this shared machine.
        ratios = []
        for _ in range(reps):
            t_coal = best_time(lambda: coal_bare(q[:300]), 1) / 300
            ratios.append(t_coal / (best_time(call, 1) / n_cfg))
        paired[label] = float(np.median(ratios))
    di = model.distance_batch(q)
    return {
        "case": name,
        "compiled": compiled,
        "coal_pairs": n_pairs,
        "per_config_s": rows,
        "paired_speed_x_coal": paired,
        "coal_s": coal,
        "colliding_fraction": float(np.mean(di.distance == 0.0)),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0, help="seed of the configurations")
    parser.add_argument("--out", type=Path, default=ROOT / "results", help="folder for bench_distance.json")
    parser.add_argument("--repeat", type=int, default=5, help="repetitions; the least time counts")
    parser.add_argument("--cap", type=float, default=0.1, help="cap [m] of the capped run")
    parser.add_argument("--cases", nargs="+", default=["case1", "case2"])
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    results = []
    for name in args.cases:
        res = bench_case(name, rng, args.repeat, args.cap)
        results.append(res)
        coal = res["coal_s"]
        print(
            f"\n{name}: {res['colliding_fraction']:.0%} of 1000 planner-like configurations in collision; "
            f"compiled kernel {'on' if res['compiled'] else 'OFF (numpy)'}; Coal on {res['coal_pairs']} pairs"
        )
        print(f"  {'method':48s} {'us/config':>10s} {'speed x Coal':>13s} {'paired median':>14s}")
        for label, t in res["per_config_s"].items():
            print(f"  {label:48s} {t * 1e6:10.1f} {coal / t:13.2f} {res['paired_speed_x_coal'][label]:14.2f}")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bench_distance.json").write_text(json.dumps(results, indent=2))
    print(f"\nwrote {args.out / 'bench_distance.json'}")


if __name__ == "__main__":
    main()
