"""Benchmark the planners: median wall and CPU time of the bi-layer (Algorithm A2) and single (Algorithm A1).

Runs both methods on both cases over ``--seeds`` seeds (after ``--warmup`` untimed runs per case, so caches
and lazy imports do not count), prints per case and method the median, min and max wall time, the median
process CPU time (``time.process_time``: all threads of this process; on a shared machine it is the steadier
number), the F distribution (min / median / max of Table 4's F = T + Path) and the layer-1 re-runs, then the
single / bi-layer ratio and the bi-layer's reduction (mu_s - mu_b) / mu_s of the medians, and the project's
floors:

- bi-layer median <= 1 s on the first case (case 1),
- single median <= 5 s on the first case,
- bi-layer at least 60 % faster than single on every case (median reduction >= 60 %; the paper's Table 3:
  72.43 %, 63.64 %).

Each floor prints PASS or FAIL for wall and for CPU time; the exit code is 0 regardless (a benchmark, not a
test). OpenBLAS may start threads that spin on small products; ``OPENBLAS_NUM_THREADS=1`` in the environment
often lowers the CPU time on a 2-core machine (the script prints the setting it ran with).

Example::

    python scripts/bench_plan.py --seeds 7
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

#: Floors: bi-layer and single medians on the first case [s]; least median reduction on every case [%].
BILAYER_FLOOR_S = 1.0
SINGLE_FLOOR_S = 5.0
REDUCTION_FLOOR_PCT = 60.0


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
    parser.add_argument("--seeds", type=int, default=7, help="timed seeds per case and method (default 7)")
    parser.add_argument("--seed", type=int, default=0, help="first seed")
    parser.add_argument("--warmup", type=int, default=1, help="untimed runs per case before timing")
    parser.add_argument("--out", type=Path, default=None, help="optional JSON of every timing")
    args = parser.parse_args(argv)

    cases = [load_case(p) for p in args.cases]
    print(f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', '(unset)')}")
    times: dict[tuple[str, str], list[float]] = {}
    cpu: dict[tuple[str, str], list[float]] = {}
    F: dict[tuple[str, str], list[float]] = {}
    restarts: dict[tuple[str, str], int] = {}
    for case in cases:
        for w in range(args.warmup):
            for method in METHODS:
                try:
                    _plan(case, method, 10_000 + w)
                except Exception as exc:  # noqa: BLE001 - a warm-up only has to touch the caches
                    print(f"{case.name} {method:8s} warm-up {w}: failed ({type(exc).__name__}); continuing")
        for method in METHODS:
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
    print("\nfloors:")
    for label, med in (("wall", medians), ("cpu", cpu_medians)):
        b1, s1 = med.get((first, "bilayer")), med.get((first, "single"))
        floors = [
            (
                f"{first} bi-layer median <= {BILAYER_FLOOR_S:g} s",
                b1,
                " s",
                b1 is not None and b1 <= BILAYER_FLOOR_S,
            ),
            (
                f"{first} single median <= {SINGLE_FLOOR_S:g} s",
                s1,
                " s",
                s1 is not None and s1 <= SINGLE_FLOOR_S,
            ),
        ]
        for case in cases:
            b, s = med.get((case.name, "bilayer")), med.get((case.name, "single"))
            red = None if (b is None or s is None) else reduction(s, b)
            floors.append(
                (
                    f"{case.name} bi-layer >= {REDUCTION_FLOOR_PCT:g} % faster than single",
                    red,
                    " %",
                    red is not None and red >= REDUCTION_FLOOR_PCT,
                )
            )
        for text, value, unit, ok in floors:
            shown = "no successful run" if value is None else f"{value:.3f}{unit}"
            print(f"  {'PASS' if ok else 'FAIL'}  [{label:4s}] {text}: {shown}")

    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(
            json.dumps(
                {
                    f"{c}/{m}": {"wall_time_s": t, "cpu_time_s": cpu[(c, m)], "F": F[(c, m)]}
                    for (c, m), t in times.items()
                },
                indent=2,
            )
            + "\n"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
