"""Plan a fixed set of (case, method, seed) runs and compare their targets with an earlier set: whether a
change that should not change behaviour (a speed-up, a refactor) plans the same motions, to the bit.

Writes the runs (F, q_target, wall time) to ``--out`` as JSON; with ``--against FILE`` (an earlier ``--out``)
prints, per run, both F, the largest difference of q_target and both times, and the number of runs whose F
differs by more than 1e-9. The default set: the default method on cases 1-2 and scenes A-B (seeds 0-3),
single on cases 1-2 (seeds 0-1), the bi-layer on cases 1-2 (seed 0): 22 plans. No assertion.

Example (two worktrees, or before and after a change)::

    OPENBLAS_NUM_THREADS=1 python scripts/compare_plans.py --out before.json
    OPENBLAS_NUM_THREADS=1 python scripts/compare_plans.py --out after.json --against before.json
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import taccs

_DIRECT_CASES = ["case1", "case2", "sceneA_blocked_sweep", "sceneB_narrow_windows"]
RUNS = (
    [(c, "direct", s) for c in _DIRECT_CASES for s in range(4)]
    + [(c, "single", s) for c in ("case1", "case2") for s in range(2)]
    + [(c, "bilayer", 0) for c in ("case1", "case2")]
)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--out", type=Path, required=True, help="JSON of this set's runs")
    parser.add_argument("--against", type=Path, default=None, help="an earlier --out to compare with")
    parser.add_argument("--no-bilayer", action="store_true", help="leave the bi-layer runs out (quicker)")
    args = parser.parse_args(argv)

    runs = [r for r in RUNS if not (args.no_bilayer and r[1] == "bilayer")]
    cases: dict[str, object] = {}
    out = []
    for name, method, seed in runs:
        if name not in cases:
            cases[name] = taccs.load_case(name)
            taccs.plan(cases[name], seed=10_000)  # warm-up: imports and compiled kernels do not count
        t0 = time.perf_counter()
        p = taccs.plan(cases[name], method=method, seed=seed)
        wall = time.perf_counter() - t0
        out.append(
            {"case": name, "method": method, "seed": seed, "F": p.F, "q": p.q_target.tolist(), "t": wall}
        )
        print(f"{name:22s} {method:8s} {seed}  F {p.F:.9f}  {wall:6.3f} s", flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"versions": taccs.__version__, "runs": out}, indent=1) + "\n")

    if args.against is not None:
        earlier = {
            (r["case"], r["method"], r["seed"]): r for r in json.loads(args.against.read_text())["runs"]
        }
        differ = 0
        print(
            f"\n{'case':22s} {'method':8s} seed {'F earlier':>13s} {'F now':>13s} {'max |dq|':>9s} "
            f"{'t earlier':>9s} {'t now':>7s}"
        )
        for r in out:
            e = earlier.get((r["case"], r["method"], r["seed"]))
            if e is None:
                print(f"{r['case']:22s} {r['method']:8s} {r['seed']:4d}  (not in {args.against})")
                continue
            dq = float(np.max(np.abs(np.array(r["q"]) - np.array(e["q"]))))
            differ += abs(r["F"] - e["F"]) > 1e-9
            print(
                f"{r['case']:22s} {r['method']:8s} {r['seed']:4d} {e['F']:13.9f} {r['F']:13.9f} {dq:9.1e} "
                f"{e['t']:9.3f} {r['t']:7.3f}"
            )
        print(f"\n{differ} of {len(out)} runs differ in F by more than 1e-9")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
