"""A best-known F (Table 4's T + Path) per case, from a much larger search than the paper's settings.

For each case, ``--restarts`` seeded runs of each method with large swarms (``--particles``, default N_p = 200
for the single PSO and for layer 1 of the bi-layer PSO; layer 2 has one variable per arm and keeps its
setting), a longer patience, and the planners' local polish (after the PSO, on by default; ``--polish-starts``
distinct starts for the single planner, ``--init-samples`` Monte-Carlo poses for the initial swarm).
The least F over all runs is the case's best-known value. ``scripts/reproduce_tables.py --best-known FILE``
reports each method's gap to it.

Writes ``--out`` (JSON: case -> F, T, Path, method, seed, frame-2 pose in mm / deg, the search settings) and,
beside it, the best plan of each case as ``<stem>_<case>.plan.json``.

Example (the defaults are slow: 2 cases x 2 methods x 20 restarts with 200 particles)::

    python scripts/best_known.py --out out/best_known.json
    python scripts/best_known.py --particles 60 --restarts 4 --out out/best_known.json   # a quicker look
    python scripts/best_known.py --methods single --particles 0 --restarts 20 --polish-starts 6 \\
        --init-samples 4096 --out out/best_known.json   # many paper-sized runs, wider polish
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import Any

from taccs.case import load_case
from taccs.planning.report import METHODS, PAPER_TABLE4

_REPO = Path(__file__).resolve().parents[1]
_DEFAULT_CASES = [str(_REPO / "configs" / "case1.yaml"), str(_REPO / "configs" / "case2.yaml")]
_NAMES = ("dx", "dy", "dz", "alpha", "beta", "gamma")
_TO_PAPER = (1e3, 1e3, 1e3, 180.0 / math.pi, 180.0 / math.pi, 180.0 / math.pi)


def _plan(case: Any, method: str, seed: int, settings: Any = None) -> Any:
    from taccs.planning.api import plan

    return plan(case, method=method, seed=seed, settings=settings)


def _big_case(case: Any, method: str, particles: int, patience: int, max_iter: int) -> Any:
    """The case with a large swarm for the pose-searching layer (``particles`` 0: the case file's N_p)."""
    layer = "single" if method == "single" else "layer1"
    if particles <= 0:
        return case.with_pso(layer, patience=patience, max_iter=max_iter)
    return case.with_pso(layer, n_particles=particles, patience=patience, max_iter=max_iter)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--cases", nargs="+", default=_DEFAULT_CASES)
    parser.add_argument("--methods", nargs="+", choices=METHODS, default=list(METHODS))
    parser.add_argument(
        "--particles", type=int, default=200, help="N_p of the pose-searching PSO (0: the case file's)"
    )
    parser.add_argument("--polish-starts", type=int, default=6, help="PlannerSettings.polish_starts")
    parser.add_argument(
        "--init-samples", type=int, default=4096, help="PlannerSettings.init_samples and single_init_samples"
    )
    parser.add_argument("--restarts", type=int, default=20, help="seeded runs per case and method")
    parser.add_argument("--patience", type=int, default=30, help="stop after this many flat iterations")
    parser.add_argument("--max-iter", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=1000, help="run i uses seed + i")
    parser.add_argument("--out", type=Path, default=Path("out/best_known.json"))
    args = parser.parse_args(argv)

    result: dict[str, Any] = {
        "format": "taccs.best_known/1",
        "search": {
            "methods": args.methods,
            "particles": args.particles,
            "restarts": args.restarts,
            "patience": args.patience,
            "max_iter": args.max_iter,
            "seed": args.seed,
            "polish": True,
            "polish_starts": args.polish_starts,
            "init_samples": args.init_samples,
        },
        "cases": {},
    }
    from taccs.planning.plan import PlannerSettings

    settings = PlannerSettings(
        polish_starts=args.polish_starts,
        init_samples=args.init_samples,
        single_init_samples=args.init_samples,
    )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    for path in args.cases:
        case = load_case(path)
        best = None
        best_method = ""
        n_ok = 0
        t_case = time.perf_counter()
        for method in args.methods:
            big = _big_case(case, method, args.particles, args.patience, args.max_iter)
            for i in range(args.restarts):
                seed = args.seed + i
                try:
                    p = _plan(big, method, seed, settings)
                except Exception as exc:  # noqa: BLE001 - a failed restart is reported, the search goes on
                    print(
                        f"{case.name} {method:8s} seed {seed}: FAILED ({type(exc).__name__}: {exc})",
                        flush=True,
                    )
                    continue
                n_ok += 1
                mark = ""
                if best is None or p.F < best.F:
                    best, best_method, mark = p, method, "  <- best so far"
                print(
                    f"{case.name} {method:8s} seed {seed}: F {p.F:.4f} (T {p.T:.3f} s, "
                    f"Path {p.path_length:.3f}) "
                    f"{p.wall_time:.1f} s{mark}",
                    flush=True,
                )
        if best is None:
            print(f"{case.name}: every run failed; no best-known value")
            continue
        plan_path = args.out.with_name(f"{args.out.stem}_{case.name}.plan.json")
        best.to_json(plan_path)
        paper = PAPER_TABLE4.get(case.name, {})
        result["cases"][case.name] = {
            "F": best.F,
            "T": best.T,
            "Path": best.path_length,
            "method": best_method,
            "seed": best.seed,
            "frame2_pose": {n: float(best.frame2_pose[i]) * _TO_PAPER[i] for i, n in enumerate(_NAMES)},
            "frame2_pose_units": "mm, deg",
            "runs": n_ok,
            "search_time_s": time.perf_counter() - t_case,
            "plan": plan_path.name,
            "paper_F": {m: v["F"] for m, v in paper.items()},
        }
        ref = ", ".join(f"{m} {v['F']:.2f}" for m, v in paper.items())
        print(f"{case.name}: best-known F {best.F:.4f} ({best_method}, seed {best.seed}); paper: {ref}")
        args.out.write_text(json.dumps(result, indent=2) + "\n")
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
