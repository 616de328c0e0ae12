"""Benchmark the planners: median wall time of the bi-layer (Algorithm A2) and single (Algorithm A1) methods.

Runs both methods on both cases over ``--seeds`` seeds (after ``--warmup`` untimed runs per case, so caches
and lazy imports do not count), prints the median, min and max wall time per case and method, the
single / bi-layer ratio and the bi-layer's reduction (mu_s - mu_b) / mu_s, and the project's floors on case 1:

- bi-layer median <= 1 s,
- single median <= 5 s,
- bi-layer at least 60 % faster than single (median reduction >= 60 %; the paper's Table 3: 72.43 %, 63.64 %).

Each floor prints PASS or FAIL; the exit code is 0 regardless (a benchmark, not a test).

Example::

    python scripts/bench_plan.py --seeds 7
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path
from typing import Any

from taccs.case import load_case
from taccs.planning.report import METHODS, PAPER_TABLE3, reduction

_REPO = Path(__file__).resolve().parents[1]
_DEFAULT_CASES = [str(_REPO / "configs" / "case1.yaml"), str(_REPO / "configs" / "case2.yaml")]

#: Floors on the first case (case 1): bi-layer median [s], single median [s], least median reduction [%].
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
    times: dict[tuple[str, str], list[float]] = {}
    F: dict[tuple[str, str], list[float]] = {}
    for case in cases:
        for w in range(args.warmup):
            for method in METHODS:
                try:
                    _plan(case, method, 10_000 + w)
                except Exception as exc:  # noqa: BLE001 - a warm-up only has to touch the caches
                    print(f"{case.name} {method:8s} warm-up {w}: failed ({type(exc).__name__}); continuing")
        for method in METHODS:
            for s in range(args.seed, args.seed + args.seeds):
                t0 = time.perf_counter()
                try:
                    p = _plan(case, method, s)
                except Exception as exc:  # noqa: BLE001 - a failed run is reported, the bench goes on
                    print(
                        f"{case.name} {method:8s} seed {s}: FAILED ({type(exc).__name__}: {exc})", flush=True
                    )
                    continue
                wall = time.perf_counter() - t0
                times.setdefault((case.name, method), []).append(wall)
                F.setdefault((case.name, method), []).append(float(p.F))
                print(f"{case.name} {method:8s} seed {s}: {wall:7.3f} s  F {p.F:.3f}", flush=True)

    print(f"\nmedian wall time over {args.seeds} seeds (min .. max), F median")
    print(f"{'case':7s} {'method':9s} {'median/s':>9s} {'min':>8s} {'max':>8s} {'F':>8s}")
    medians: dict[tuple[str, str], float] = {}
    for (case_name, method), ts in times.items():
        medians[(case_name, method)] = statistics.median(ts)
        print(
            f"{case_name:7s} {method:9s} {statistics.median(ts):9.3f} {min(ts):8.3f} {max(ts):8.3f} "
            f"{statistics.median(F[(case_name, method)]):8.3f}"
        )
    print("\nsingle / bi-layer (median ratio, reduction (mu_s - mu_b) / mu_s; paper's from Table 3 means)")
    for case in cases:
        s, b = medians.get((case.name, "single")), medians.get((case.name, "bilayer"))
        if s is None or b is None:
            continue
        paper = PAPER_TABLE3.get(case.name)
        ref = (
            f"  paper: {paper['single'][0] / paper['bilayer'][0]:.2f}x, "
            f"{reduction(paper['single'][0], paper['bilayer'][0]):.2f} %"
            if paper
            else ""
        )
        print(f"{case.name:7s} {s / b:6.2f}x  {reduction(s, b):6.2f} %{ref}")

    first = cases[0].name
    b1, s1 = medians.get((first, "bilayer")), medians.get((first, "single"))
    print(f"\nfloors on {first}:")
    red1 = None if (b1 is None or s1 is None) else reduction(s1, b1)
    floors = [
        (f"bi-layer median <= {BILAYER_FLOOR_S:g} s", b1, " s", b1 is not None and b1 <= BILAYER_FLOOR_S),
        (f"single median <= {SINGLE_FLOOR_S:g} s", s1, " s", s1 is not None and s1 <= SINGLE_FLOOR_S),
        (
            f"bi-layer >= {REDUCTION_FLOOR_PCT:g} % faster than single",
            red1,
            " %",
            red1 is not None and red1 >= REDUCTION_FLOOR_PCT,
        ),
    ]
    for label, value, unit, ok in floors:
        shown = "no successful run" if value is None else f"{value:.3f}{unit}"
        print(f"  {'PASS' if ok else 'FAIL'}  {label}: {shown}")

    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(
            json.dumps(
                {f"{c}/{m}": {"wall_time_s": t, "F": F[(c, m)]} for (c, m), t in times.items()}, indent=2
            )
            + "\n"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
