"""How close every method gets to the best-known optimum, over many seeds (issue 9's targets table).

For each case and method, ``--seeds`` seeded runs; prints per case and method the median and worst F (Table
4's T + Path) beside the best-known F of ``--best-known`` (docs/results/best_known.json, from an independent
search: ``scripts/best_known.py``), their gaps in %, the bi-layer's layer-1 objective (Eq. 11) beside its
best-known value under the motion constraints, the median wall time and the failures. A run below the best
known (every plan passed finalize's certificate and Coal's dense re-check) moves the bar: the worst gaps are
also printed against the lowest value seen, reference or run ("lowest"). Writes ``runs.csv``,
``summary.json`` (with seeds, settings and versions) and ``gaps.png`` (gap per run) to ``--out``.

Example::

    OPENBLAS_NUM_THREADS=1 python scripts/optimality.py --seeds 30 --out out/optimality
    python scripts/optimality.py --cases case1 --methods direct --seeds 5
    python scripts/optimality.py --seeds 15 --first-seed 15 --out out/b   # seeds 15-29, beside 0-14
    python scripts/optimality.py --runs out/a/runs.csv out/b/runs.csv --out out/ab   # summarise, plan nothing
"""

from __future__ import annotations

import argparse
import csv
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

_REPO = Path(__file__).resolve().parents[1]
_DEFAULT_CASES = [
    "case1",
    "case2",
    "sceneA_blocked_sweep",
    "sceneB_narrow_windows",
    "sceneC_under_shelf",
]


def _best_known(path: Path) -> dict[str, dict[str, float]]:
    if not path.is_file():
        return {}
    doc = json.loads(path.read_text())
    out = {}
    for name, entry in doc.get("cases", {}).items():
        objectives = entry.get("objectives", {})
        out[name] = {
            "F": float(entry["F"]),
            "fb1": float(objectives["fb1_motion"]["value"]) if "fb1_motion" in objectives else float("nan"),
        }
    return out


def _gap(value: float, best: float) -> float:
    return 100.0 * (value - best) / best


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--cases", nargs="+", default=_DEFAULT_CASES, help="case files or shipped names")
    parser.add_argument("--methods", nargs="+", default=["direct", "single", "bilayer"])
    parser.add_argument("--seeds", type=int, default=10, help="N seeds per case and method")
    parser.add_argument(
        "--first-seed", type=int, default=0, help="the seeds are first .. first + N - 1 (to split a campaign)"
    )
    parser.add_argument("--best-known", type=Path, default=_REPO / "docs" / "results" / "best_known.json")
    parser.add_argument("--out", type=Path, default=Path("out/optimality"))
    parser.add_argument(
        "--runs",
        nargs="+",
        type=Path,
        help="plan nothing: summarise these runs.csv files (of earlier runs) against --best-known",
    )
    args = parser.parse_args(argv)

    best = _best_known(args.best_known)
    args.out.mkdir(parents=True, exist_ok=True)
    rows = _read_runs(args.runs) if args.runs else _run(args)
    with (args.out / "runs.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=sorted({k for r in rows for k in r}))
        w.writeheader()
        w.writerows(rows)
    _summarise(rows, best, args)
    return 0


def _read_runs(paths: list[Path]) -> list[dict[str, Any]]:
    rows = []
    for path in paths:
        if not path.is_file():
            raise SystemExit(f"--runs: {path} is not a file")
        with path.open(newline="") as f:
            for r in csv.DictReader(f):
                row: dict[str, Any] = {**r, "seed": int(r["seed"]), "ok": r["ok"] == "True"}
                for key in ("F", "fb1", "wall", "min_clearance_exact_mm"):
                    if r.get(key) not in (None, ""):
                        row[key] = float(r[key])
                rows.append(row)
    return rows


def _run(args: argparse.Namespace) -> list[dict[str, Any]]:
    import taccs
    from taccs.errors import PlanningError
    from taccs.planning.api import plan

    rows: list[dict[str, Any]] = []
    for spec in args.cases:
        case = taccs.load_case(spec)
        plan(case, seed=10_000)  # warm-up: imports and compiled kernels do not count
        for method in args.methods:
            for seed in range(args.first_seed, args.first_seed + args.seeds):
                t0 = time.perf_counter()
                try:
                    p = plan(case, method=method, seed=seed)
                except PlanningError as exc:
                    rows.append(
                        {"case": case.name, "method": method, "seed": seed, "ok": False, "error": str(exc)}
                    )
                    print(f"{case.name} {method} seed {seed}: FAILED {exc}", file=sys.stderr, flush=True)
                    continue
                layer1 = p.objectives.get("layer1", {}).get("refined", float("nan"))
                rows.append(
                    {
                        "case": case.name,
                        "method": method,
                        "seed": seed,
                        "ok": True,
                        "F": p.F,
                        "fb1": layer1,
                        "wall": time.perf_counter() - t0,
                        "min_clearance_exact_mm": 1e3 * p.min_clearance_exact,
                    }
                )
                print(
                    f"{case.name} {method:8s} seed {seed:3d}: F {p.F:.5f}  wall {rows[-1]['wall']:.2f} s",
                    file=sys.stderr,
                    flush=True,
                )
    return rows


def _summarise(
    rows: list[dict[str, Any]], best: dict[str, dict[str, float]], args: argparse.Namespace
) -> None:
    from taccs.planning.result import software_versions

    summary = []
    # A run below the independent best known (verified by finalize: certificate and Coal's dense re-check)
    # moves the bar: gaps are also given against the lowest value seen, reference or run.
    lowest = {}
    for r in rows:
        if r["ok"]:
            ref = best.get(r["case"], {})
            lo = lowest.setdefault(r["case"], {"F": ref.get("F", np.inf), "fb1": ref.get("fb1", np.inf)})
            lo["F"] = min(lo["F"], r["F"])
            if r["method"] == "bilayer" and r["fb1"] == r["fb1"]:
                lo["fb1"] = min(lo["fb1"], r["fb1"])
    print(
        f"\n{'case':24s} {'method':8s} {'best F':>9s} {'med F':>9s} {'worst F':>9s} {'med %':>7s} "
        f"{'worst %':>8s} {'lowest':>9s} {'worst %':>8s} "
        f"{'f_b1 best':>9s} {'med f_b1':>9s} {'worst %':>8s} {'lowest':>9s} {'worst %':>8s} "
        f"{'wall/s':>7s} {'fail':>4s}"
    )
    for spec in dict.fromkeys((r["case"], r["method"]) for r in rows):
        runs = [r for r in rows if (r["case"], r["method"]) == spec and r["ok"]]
        fails = sum(1 for r in rows if (r["case"], r["method"]) == spec and not r["ok"])
        ref = best.get(spec[0], {})
        if not runs:
            print(f"{spec[0]:24s} {spec[1]:8s} all {fails} runs failed")
            continue
        F = [r["F"] for r in runs]
        fb1 = [r["fb1"] for r in runs]
        item = {
            "case": spec[0],
            "method": spec[1],
            "runs": len(runs),
            "failures": fails,
            "F_median": statistics.median(F),
            "F_worst": max(F),
            "F_best_known": ref.get("F"),
            "wall_median": statistics.median(r["wall"] for r in runs),
        }
        best_f = ref.get("F", float("nan"))
        line = f"{spec[0]:24s} {spec[1]:8s} {best_f:9.4f} {item['F_median']:9.4f} {item['F_worst']:9.4f}"
        lo = lowest[spec[0]]
        item["F_lowest_seen"] = lo["F"]
        item["F_gap_worst_vs_lowest_pct"] = _gap(item["F_worst"], lo["F"])
        if "F" in ref:
            item["F_gap_median_pct"] = _gap(item["F_median"], ref["F"])
            item["F_gap_worst_pct"] = _gap(item["F_worst"], ref["F"])
            line += f" {item['F_gap_median_pct']:7.3f} {item['F_gap_worst_pct']:8.3f}"
        else:
            line += f" {'':7s} {'':8s}"
        line += f" {lo['F']:9.4f} {item['F_gap_worst_vs_lowest_pct']:8.3f}"
        if spec[1] == "bilayer" and fb1:
            item["fb1_median"], item["fb1_worst"] = statistics.median(fb1), max(fb1)
            item["fb1_best_known"] = ref.get("fb1")
            # No reference (a case without a best-known entry, or a NaN one): no gap.
            ref_fb1 = ref.get("fb1", float("nan"))
            gap = _gap(item["fb1_worst"], ref_fb1) if ref_fb1 == ref_fb1 else float("nan")
            item["fb1_gap_worst_pct"] = gap
            item["fb1_lowest_seen"] = lo["fb1"]
            item["fb1_gap_worst_vs_lowest_pct"] = _gap(item["fb1_worst"], lo["fb1"])
            line += f" {ref.get('fb1', float('nan')):9.4f} {item['fb1_median']:9.4f} {gap:8.3f}"
            line += f" {lo['fb1']:9.4f} {item['fb1_gap_worst_vs_lowest_pct']:8.3f}"
        else:
            line += f" {'':9s} {'':9s} {'':8s} {'':9s} {'':8s}"
        line += f" {item['wall_median']:7.2f} {fails:4d}"
        print(line)
        summary.append(item)
    (args.out / "summary.json").write_text(
        json.dumps(
            {
                "seeds": sorted({r["seed"] for r in rows}),
                "cases": list(dict.fromkeys(r["case"] for r in rows)),
                "best_known": str(args.best_known),
                "runs_from": [str(p) for p in args.runs] if args.runs else None,
                "summary": summary,
                "versions": software_versions(),
            },
            indent=2,
        )
        + "\n"
    )
    _plot(rows, best, args.out / "gaps.png")
    print(f"\nwritten: {args.out / 'runs.csv'}, {args.out / 'summary.json'}, {args.out / 'gaps.png'}")


def _plot(rows: list[dict[str, Any]], best: dict[str, dict[str, float]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = list(dict.fromkeys((r["case"], r["method"]) for r in rows if r["ok"] and r["case"] in best))
    if not groups:
        return
    fig, ax = plt.subplots(figsize=(max(6, 0.6 * len(groups)), 4))
    data = [
        [_gap(r["F"], best[c]["F"]) for r in rows if r["ok"] and (r["case"], r["method"]) == (c, m)]
        for c, m in groups
    ]
    ax.boxplot(data)
    ax.set_xticks(range(1, len(groups) + 1), [f"{c}\n{m}" for c, m in groups], rotation=60, fontsize=7)
    ax.axhline(0.5, color="tab:orange", ls="--", lw=1, label="+0.5 %")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_ylabel("F above the best known [%]")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
