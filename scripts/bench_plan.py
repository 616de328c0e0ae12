"""Benchmark the planners: median wall and CPU time of the default method, single (A1) and bi-layer (A2).

Runs ``--methods`` (default: direct, single, bilayer) on the cases over ``--seeds`` seeds (after ``--warmup``
untimed runs per case, so caches and lazy imports do not count), prints per case and method the median, min
and max wall time, the median process CPU time (``time.process_time``: all threads of this process; on a
shared machine it is the steadier number) and the F distribution (min / median / max of Table 4's F = T +
Path), then the single / bi-layer ratio beside the paper's Table 3 (information: the polished bi-layer
refines its layer 1 to the Eq. 11 optimum and is not faster than single), and the time targets of the
planner-core issue on the first case: default <= 0.5 s, single <= 1 s, bi-layer <= 0.3 s (median).

The machine is calibrated first: Coal's bare ``pin.computeDistances`` loop over case 1's 196 robot-obstacle
pairs, measured as ``scripts/bench_distance.py`` does (its planner-like configurations, the least of five
rounds), beside :data:`REFERENCE_COAL_US` (the machine the README's times were measured on). The medians
scaled by that ratio are printed beside the targets as an estimate of what the reference machine would take
(C++ speed is a fair but not an exact proxy: the planner is mostly Python).

Each target prints PASS or FAIL for wall and for CPU time; the exit code is 0 regardless (a benchmark, not a
test). OpenBLAS may start threads that spin on small products; ``OPENBLAS_NUM_THREADS=1`` in the environment
often lowers the CPU time on a 2-core machine (the script prints the setting it ran with).

Example::

    OPENBLAS_NUM_THREADS=1 python scripts/bench_plan.py --cases configs/case1.yaml --seeds 10
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from pathlib import Path
from typing import Any

from taccs.case import load_case
from taccs.planning.api import METHODS
from taccs.results.tables import PAPER_TABLE3, reduction

_REPO = Path(__file__).resolve().parents[1]
_DEFAULT_CASES = [str(_REPO / "configs" / "case1.yaml"), str(_REPO / "configs" / "case2.yaml")]

#: The planner-core issue's median wall-time targets on the first case (case 1) [s].
TARGETS_S = {"direct": 0.5, "single": 1.0, "bilayer": 0.3}
#: Coal's bare pin.computeDistances loop on case 1's 196 pairs on the README's machine [us per configuration].
REFERENCE_COAL_US = 99.5


def _coal_us_per_config(repeat: int = 5) -> float:
    """Coal's bare loop on case 1's 196 pairs, as ``scripts/bench_distance.py`` measures it (its 300
    planner-like configurations, the least of ``repeat`` rounds) [us per configuration]: comparable with
    :data:`REFERENCE_COAL_US`."""
    import numpy as np
    import pinocchio as pin
    from bench_distance import best_time, planner_configs  # the same measurement, not a copy of it

    from taccs.collision.reference import reference_model

    case = load_case(_REPO / "configs" / "case1.yaml")
    ref = reference_model(case)
    q = planner_configs(case, np.random.default_rng(0), 300)
    model, data, geom, gdata = ref.model, ref.data, ref._obs_geom, ref._obs_gdata

    def loop() -> None:
        for row in q:
            pin.computeDistances(model, data, geom, gdata, row)

    return best_time(loop, repeat) / len(q) * 1e6


def _plan(case: Any, method: str, seed: int) -> Any:
    from taccs.planning.api import plan

    return plan(case, method=method, seed=seed)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--cases", nargs="+", default=_DEFAULT_CASES, help="case files; floors apply to the first"
    )
    parser.add_argument(
        "--methods", nargs="+", default=list(TARGETS_S), choices=list(METHODS), help="methods to time"
    )
    parser.add_argument("--seeds", type=int, default=7, help="timed seeds per case and method (default 7)")
    parser.add_argument("--seed", type=int, default=0, help="first seed")
    parser.add_argument("--warmup", type=int, default=1, help="untimed runs per case before timing")
    parser.add_argument("--out", type=Path, default=None, help="optional JSON of every timing")
    args = parser.parse_args(argv)

    cases = [load_case(p) for p in args.cases]
    print(f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', '(unset)')}")
    coal_us = _coal_us_per_config()
    scale = REFERENCE_COAL_US / coal_us
    print(
        f"calibration: Coal's bare loop {coal_us:.1f} us per configuration (reference machine "
        f"{REFERENCE_COAL_US:g} us): this machine runs C++ at {scale:.2f}x the reference's speed"
    )
    times: dict[tuple[str, str], list[float]] = {}
    cpu: dict[tuple[str, str], list[float]] = {}
    F: dict[tuple[str, str], list[float]] = {}
    restarts: dict[tuple[str, str], int] = {}
    for case in cases:
        for w in range(args.warmup):
            for method in args.methods:
                try:
                    _plan(case, method, 10_000 + w)
                except Exception as exc:  # noqa: BLE001 - a warm-up only has to touch the caches
                    print(f"{case.name} {method:8s} warm-up {w}: failed ({type(exc).__name__}); continuing")
        for method in args.methods:
            key = (case.name, method)
            for s in range(args.seed, args.seed + args.seeds):
                t0, c0 = time.perf_counter(), time.process_time()
                try:
                    p = _plan(case, method, s)
                except Exception as exc:  # noqa: BLE001 - a failed run is reported, the bench goes on
                    print(
                        f"{case.name} {method:8s} seed {s}: FAILED ({type(exc).__name__}: {exc})", flush=True
                    )
                    continue
                wall, c = time.perf_counter() - t0, time.process_time() - c0
                times.setdefault(key, []).append(wall)
                cpu.setdefault(key, []).append(c)
                F.setdefault(key, []).append(float(p.F))
                restarts[key] = restarts.get(key, 0) + int(p.restarts)
                print(
                    f"{case.name} {method:8s} seed {s}: wall {wall:7.3f} s  cpu {c:7.3f} s  F {p.F:.3f}"
                    f"  restarts {p.restarts}",
                    flush=True,
                )

    print(f"\nmedian over {args.seeds} seeds: wall (min .. max), CPU; F min / median / max; layer-1 re-runs")
    print(
        f"{'case':7s} {'method':9s} {'wall/s':>8s} {'min':>7s} {'max':>7s} {'cpu/s':>7s} "
        f"{'F min':>7s} {'F med':>7s} {'F max':>7s} {'re-runs':>7s}"
    )
    medians: dict[tuple[str, str], float] = {}
    cpu_medians: dict[tuple[str, str], float] = {}
    for key, ts in times.items():
        case_name, method = key
        medians[key] = statistics.median(ts)
        cpu_medians[key] = statistics.median(cpu[key])
        f = F[key]
        print(
            f"{case_name:7s} {method:9s} {medians[key]:8.3f} {min(ts):7.3f} {max(ts):7.3f} "
            f"{cpu_medians[key]:7.3f} {min(f):7.3f} {statistics.median(f):7.3f} {max(f):7.3f} "
            f"{restarts.get(key, 0):7d}"
        )
    print("\nsingle / bi-layer (median ratio, reduction (mu_s - mu_b) / mu_s; paper's from Table 3 means)")
    for case in cases:
        for label, med in (("wall", medians), ("cpu ", cpu_medians)):
            s, b = med.get((case.name, "single")), med.get((case.name, "bilayer"))
            if s is None or b is None:
                continue
            paper = PAPER_TABLE3.get(case.name)
            ref = (
                f"  paper: {paper['single'][0] / paper['bilayer'][0]:.2f}x, "
                f"{reduction(paper['single'][0], paper['bilayer'][0]):.2f} %"
                if paper
                else ""
            )
            print(f"{case.name:7s} {label} {s / b:6.2f}x  {reduction(s, b):6.2f} %{ref}")

    first = cases[0].name
    print(f"\ntargets on {first} (median; 'scaled': times the calibration ratio {scale:.2f})")
    for label, med in (("wall", medians), ("cpu", cpu_medians)):
        for method, target in TARGETS_S.items():
            if method not in args.methods:
                continue
            value = med.get((first, method))
            shown = "no successful run" if value is None else f"{value:.3f} s (scaled {value * scale:.3f} s)"
            ok = value is not None and value <= target
            print(f"  {'PASS' if ok else 'FAIL'}  [{label:4s}] {method} <= {target:g} s: {shown}")

    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(
            json.dumps(
                {
                    "coal_us_per_config": coal_us,
                    "reference_coal_us_per_config": REFERENCE_COAL_US,
                    "runs": {
                        f"{c}/{m}": {"wall_time_s": t, "cpu_time_s": cpu[(c, m)], "F": F[(c, m)]}
                        for (c, m), t in times.items()
                    },
                },
                indent=2,
            )
            + "\n"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
