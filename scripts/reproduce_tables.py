"""Reproduce Section 5's Tables 3 and 4 and Figs. 11-14 (Xu et al. 2024) with seeded planner runs.

For each case and method (bi-layer, Algorithm A2; single, Algorithm A1), ``--runs`` seeded runs (the paper:
30; run i uses seed ``--seed + i``), then:

- Table 3: mean, population std and c_v of the wall (convergence) time and of the PSO iterations, beside the
  paper's, with the bi-layer's reduction over single, (mu_s - mu_b) / mu_s, from the same runs;
- Table 4: each method's least-F run (frame-2 variables in mm / deg, V_max deg/s, A_max deg/s^2, T s,
  Path rad, F), the means over the runs, and the paper's values; each method's gap to a best-known F
  (``--best-known``, written by ``scripts/best_known.py``);
- figures (PNG): iteration curves of the best runs (Fig. 12), the proportion study of Fig. 11 (layer-1 and
  single curves for frame-2 bounds from p = 50/70/90/100 % boxes of the feasible space), the clearance over
  time with DI_thred and the closest pairs (Fig. 13), joint angles / velocities / accelerations with their
  limits (Fig. 14).

The runs are a campaign (:func:`taccs.campaign.run_campaign`; ``configs/campaigns/table3.yaml`` is the same
spec for ``taccs campaign``) in ``--results`` (default ``<out>/runs``): a rerun reuses the runs already there,
so an interrupted call resumes, and a finished one only rebuilds the tables and figures. ``--workers N`` runs
N processes; the default 1 keeps the wall times comparable, as Table 3 needs: with several workers on this
2-core machine (or beside other jobs) the runs share the cores and their wall times are inflated. Before the
timed runs, while any are to do, ``--warmup`` untimed runs per case and method (seeds 10000+) build the
clearance model and caches in the worker (with one worker they run first in the same process; with several,
other workers' first runs still pay that setup). The Fig. 11 proportion study runs in this process.

Everything goes to ``--out``: ``runs.csv``, ``table3.{csv,md}``, ``table4.{csv,md}``, ``gaps.csv``,
``fig11_*.png``, ``fig12_*.png``, ``fig13_*.png``, ``fig14_*.png`` and the best plans as JSON; failed runs
are listed in ``failures.txt`` (and, with their tracebacks, in the campaign's ``failures.csv``).

Example (a quick look; the paper's protocol is ``--runs 30``)::

    python scripts/reproduce_tables.py --runs 5 --out out/tables --best-known out/best_known.json
    python scripts/reproduce_tables.py --runs 30 --workers 2 --out out/tables  # faster, inflated times
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from taccs.case import load_case
from taccs.results.figures import plot_clearance, plot_iteration_curves, plot_joint_curves
from taccs.results.tables import (
    METHODS,
    TABLE3_COLUMNS,
    TABLE4_COLUMNS,
    RunRecord,
    gap_to_best,
    table3_rows,
    table4_rows,
    write_csv,
    write_markdown,
)

_REPO = Path(__file__).resolve().parents[1]
_DEFAULT_CASES = [str(_REPO / "configs" / "case1.yaml"), str(_REPO / "configs" / "case2.yaml")]
_LABEL = {"bilayer": "bi-layer", "single": "single"}
_TO_PAPER = np.array([1e3, 1e3, 1e3, 180.0 / math.pi, 180.0 / math.pi, 180.0 / math.pi])
_NAMES = ("dx", "dy", "dz", "alpha", "beta", "gamma")
#: Seeds of the untimed warm-up runs (apart from the timed seeds).
_WARMUP_SEED = 10_000


def _plan(case: Any, method: str, seed: int) -> Any:
    from taccs.planning.api import plan

    return plan(case, method=method, seed=seed)


def _progress(text: str) -> None:
    print(text, flush=True)


def _spec(case_paths: list[str], methods: list[str], seeds: list[int]) -> dict[str, Any]:
    """The campaign spec of the runs (``configs/campaigns/table3.yaml`` for the paper's 30 seeds)."""
    return {
        "format": "taccs.campaign/1",
        "name": "reproduce_tables",
        "description": "scripts/reproduce_tables.py: Tables 3 and 4, Figs. 12-14",
        "units": {"length": "mm", "angle": "deg", "time": "s"},
        "cases": [str(Path(c).resolve()) for c in case_paths],
        "methods": list(methods),
        "seeds": list(seeds),
    }


def _warmup_seeds(spec: dict[str, Any], results: Path, timed: list[int], n: int) -> list[int]:
    """Seeds of ``n`` untimed runs per case and method that run before the timed ones (empty: none needed).

    The workers are fresh processes: a case's first run in a process builds the clearance model and fills
    the caches, which Table 3 must not time. Warm-up runs are listed first, so with one worker they run first
    in the same process. They are only needed while timed runs are still to do, and must not be reused from
    an earlier call (a reused run warms nothing): the first ``n`` warm-up seeds with no result yet.
    """
    from taccs.campaign import ResultStore, load_spec, plan_tasks

    store = ResultStore(results)
    if n < 1 or all(store.status(t.key) for t in plan_tasks(load_spec({**spec, "seeds": timed}))):
        return []
    k = _WARMUP_SEED
    while True:
        seeds = list(range(k, k + n))
        if not any(store.status(t.key) for t in plan_tasks(load_spec({**spec, "seeds": seeds}))):
            return seeds
        k += n


def _run_all(
    case_paths: list[str],
    methods: list[str],
    runs: int,
    seed: int,
    out: Path,
    results: Path,
    workers: int,
    warmup: int,
    best_known: Path | None,
) -> tuple[list, dict, dict]:
    """Run every (case, method, seed) as a campaign (resumable; ``workers`` processes) in ``results``.

    Returns the records of the ok timed runs, per (case, method) the least-F plan, and the failure counts.
    """
    from taccs.campaign import run_campaign

    timed = list(range(seed, seed + runs))
    spec = _spec(case_paths, methods, timed)
    warm = _warmup_seeds(spec, results, timed, warmup)
    spec["seeds"] = warm + timed
    bk = best_known if best_known is not None and best_known.is_file() else None
    res = run_campaign(spec, out=results, workers=workers, best_known=bk)
    _progress(f"campaign: {len(res.records)} runs ({res.executed} run now, {res.reused} reused) in {results}")
    warm_set = set(warm)
    records: list[RunRecord] = []
    best_rec: dict[tuple[str, str], Any] = {}
    n_failed: dict[tuple[str, str], int] = {}
    failures: list[str] = []
    for r in res.failures:
        msg = f"{r.case} {r.method} seed {r.seed}: {r.error.get('type')}: {r.error.get('message')}"
        if r.seed in warm_set:
            _progress(f"warm-up {msg}: failed; continuing")
            continue
        failures.append(msg)
        n_failed[(r.case, r.method)] = n_failed.get((r.case, r.method), 0) + 1
    for r in res.records:
        if r.seed in warm_set:
            continue
        tag = "reused" if r.reused else "run now"
        if not r.ok:
            _progress(f"{r.case} {r.method:8s} seed {r.seed}: FAILED ({r.error.get('message')}) [{tag}]")
            continue
        rec = r.to_run_record()
        records.append(rec)
        key = (r.case, r.method)
        if key not in best_rec or r.F < best_rec[key].F:
            best_rec[key] = r
        _progress(
            f"{r.case} {r.method:8s} seed {r.seed}: F {rec.F:.3f}  T {rec.T:.2f} s  Path {rec.path:.2f}  "
            f"clearance {1e3 * rec.min_clearance:.1f} mm  {rec.wall_time:.2f} s, {rec.iterations} it [{tag}]"
        )
    best = {key: r.load_plan() for key, r in best_rec.items()}
    for (case_name, method), p in best.items():
        p.to_json(out / f"best_{case_name}_{method}.json")
    if failures:
        (out / "failures.txt").write_text("\n".join(failures) + "\n")
        print(f"{len(failures)} run(s) failed; see {out / 'failures.txt'}", file=sys.stderr)
    elif (out / "failures.txt").is_file():  # from an earlier call whose failed runs were retried elsewhere
        (out / "failures.txt").unlink()
    return records, best, n_failed


def _gaps(records: list[RunRecord], best_known: dict[str, float] | None) -> list[dict[str, Any]]:
    rows = []
    groups: dict[tuple[str, str], list[RunRecord]] = {}
    for r in records:
        groups.setdefault((r.case, r.method), []).append(r)
    for (case, method), recs in groups.items():
        f = np.array([r.F for r in recs])
        bk = best_known.get(case, math.nan) if best_known else math.nan
        rows.append(
            {
                "case": case,
                "method": method,
                "runs": f.size,
                "F_best": f.min(),
                "F_mean": f.mean(),
                "F_worst": f.max(),
                "best_known_F": bk,
                "gap_best_pct": gap_to_best(f.min(), bk) if math.isfinite(bk) else math.nan,
                "gap_mean_pct": gap_to_best(f.mean(), bk) if math.isfinite(bk) else math.nan,
            }
        )
    return rows


def _read_best_known(path: Path | None) -> dict[str, float] | None:
    if path is None:
        print("no best-known file (--best-known); gaps to the best-known F are not reported")
        return None
    if not path.is_file():
        print(f"no best-known file at {path}; gaps to the best-known F are not reported")
        return None
    data = json.loads(path.read_text())
    return {case: float(entry["F"]) for case, entry in data.get("cases", {}).items()}


def _pair_label(pair: tuple[str, str] | None) -> str:
    """``("R2", "O1")`` -> ``"R2-O1"`` as Fig. 13 labels it; ``"-"`` when no pair was resolved."""
    return "-" if pair is None else f"{pair[0]}-{pair[1]}"


def _figures_best(cases: list[Any], best: dict[tuple[str, str], Any], out: Path, n_times: int) -> None:
    """Figs. 12 (iteration curves), 13 (clearance over time) and 14 (joint curves) of the best runs."""
    from taccs.collision.clearance import min_distance_batch

    for case in cases:
        curves: dict[str, list[float]] = {}
        clearance: dict[str, tuple] = {}
        for method in METHODS:
            p = best.get((case.name, method))
            if p is None:
                continue
            for layer, values in p.history.items():
                curves[f"{_LABEL[method]}: {layer}"] = list(values)
            t = np.linspace(0.0, p.T, n_times)
            res = min_distance_batch(case, p.sample(t))
            pairs = [_pair_label(res.pair(i)) for i in range(len(res))]
            clearance[f"{_LABEL[method]} (F = {p.F:.2f})"] = (
                t,
                np.asarray(res.distance),
                pairs,
                np.asarray(res.lower_bound),
            )
            m = p.sample_full(t)
            plot_joint_curves(
                t,
                m.q,
                m.v,
                m.a,
                float(np.min(case.v_max)),
                float(np.min(case.a_max)),
                out / f"fig14_{case.name}_{method}.png",
                title=f"Fig. 14: {case.name}, {_LABEL[method]}: joint angle / velocity / acceleration",
                joint_limits=(float(np.min(case.joint_lower)), float(np.max(case.joint_upper))),
            )
        if curves:
            plot_iteration_curves(
                curves, out / f"fig12_{case.name}.png", title=f"Fig. 12: {case.name}, best runs, per layer"
            )
        if clearance:
            plot_clearance(
                clearance,
                case.clearance_threshold,
                out / f"fig13_{case.name}.png",
                title=f"Fig. 13: {case.name}, shortest distance over time",
            )


def _proportion_study(
    cases: list[Any], proportions: list[float], samples: int, seed: int, out: Path
) -> list[dict[str, Any]]:
    """Fig. 11: layer-1 (bi-layer) and single iteration curves, bounds from p-boxes of the feasible space."""
    from taccs.planning.feasible_space import feasible_bounds, sample_feasible_space

    rows = []
    for case in cases:
        space = sample_feasible_space(
            case.robot,
            case.target,
            samples,
            seed=seed,
            joint_lower=case.joint_lower,
            joint_upper=case.joint_upper,
        )
        _progress(f"{case.name}: feasible space {int(space.valid.sum())} valid of {samples} samples")
        layer1: dict[str, list[float]] = {}
        single: dict[str, list[float]] = {}
        for p in proportions:
            bounds = feasible_bounds(space, p)
            c = case.with_settings(bounds=bounds)
            for method in METHODS:
                try:
                    plan = _plan(c, method, seed)
                except Exception as exc:  # noqa: BLE001 - one failed setting does not end the study
                    _progress(f"{case.name} p = {p:.2f} {method}: FAILED ({exc})")
                    continue
                label = f"p = {100 * p:.0f} %"
                if method == "bilayer":
                    layer1[label] = list(plan.history.get("layer1", []))
                else:
                    single[label] = list(plan.history.get("single", next(iter(plan.history.values()), [])))
                row = {
                    "case": case.name,
                    "proportion": p,
                    "method": method,
                    "F": plan.F,
                    "iterations": int(sum(plan.iterations.values())),
                    "wall_time_s": plan.wall_time,
                }
                row.update({f"{n}_min": bounds[i, 0] * _TO_PAPER[i] for i, n in enumerate(_NAMES[:3])})
                row.update({f"{n}_max": bounds[i, 1] * _TO_PAPER[i] for i, n in enumerate(_NAMES[:3])})
                rows.append(row)
                _progress(
                    f"{case.name} p = {100 * p:3.0f} % {method:8s}: F {plan.F:.3f}, "
                    f"{row['iterations']} it, {plan.wall_time:.2f} s"
                )
        plot_iteration_curves(
            layer1, out / f"fig11_{case.name}_layer1.png", title=f"Fig. 11: {case.name}, sub-optimisation 1"
        )
        plot_iteration_curves(
            single, out / f"fig11_{case.name}_single.png", title=f"Fig. 11: {case.name}, single optimisation"
        )
    return rows


def _print_table3(rows: list[dict[str, Any]]) -> None:
    print("\nTable 3: convergence time (population sigma), ours vs paper")
    print(f"{'case':6s} {'method':15s} {'runs':>4s} {'fail':>4s} {'mu/s':>8s} {'sigma/s':>8s} {'cv/%':>7s} "
          f"{'iter mu':>8s} | {'paper mu':>8s} {'sigma':>7s} {'cv':>6s}")  # fmt: skip
    for r in rows:
        print(
            f"{r['case']:6s} {r['method']:15s} {r['runs']:4d} {r['failed']:4d} "
            f"{r['time_mu_s']:8.3f} {r['time_sigma_s']:8.3f} "
            f"{r['time_cv_pct']:7.2f} {r['iter_mu']:8.1f} | {r['paper_mu_s']:8.2f} {r['paper_sigma_s']:7.2f} "
            f"{r['paper_cv_pct']:6.2f}"
        )


def _num(value: float, width: int) -> str:
    return f"{'-':>{width}s}" if math.isnan(value) else f"{value:{width}.2f}"


def _print_table4(rows: list[dict[str, Any]]) -> None:
    print("\nTable 4: least-F run of each method, ours vs paper")
    print(f"{'case':6s} {'param':7s} {'unit':8s} {'constraint':>16s} {'bi-layer':>9s} {'single':>9s} "
          f"{'diff1%':>7s} | {'paper bi':>9s} {'paper s':>9s}")  # fmt: skip
    for r in rows:
        d1 = "" if math.isnan(r["difference1_pct"]) else f"{r['difference1_pct']:.2f}"
        print(
            f"{r['case']:6s} {r['parameter']:7s} {r['unit']:8s} {r['constraint']:>16s} "
            f"{_num(r['bilayer'], 9)} "
            f"{_num(r['single'], 9)} {d1:>7s} | {_num(r['paper_bilayer'], 9)} {_num(r['paper_single'], 9)}"
        )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--cases", nargs="+", default=_DEFAULT_CASES, help="case files (default case 1, 2)")
    parser.add_argument("--methods", nargs="+", choices=METHODS, default=list(METHODS))
    parser.add_argument("--runs", type=int, default=30, help="seeded runs per case and method (paper: 30)")
    parser.add_argument("--seed", type=int, default=0, help="run i uses seed + i")
    parser.add_argument("--best-known", type=Path, default=None, help="JSON of scripts/best_known.py")
    parser.add_argument(
        "--proportions",
        type=float,
        nargs="*",
        default=[0.5, 0.7, 0.9, 1.0],
        help="Fig. 11 proportions p (none to skip the study)",
    )
    parser.add_argument(
        "--feasible-samples", type=int, default=200_000, help="Monte Carlo samples for Fig. 11"
    )
    parser.add_argument("--times", type=int, default=400, help="time samples of the Fig. 13/14 curves")
    parser.add_argument(
        "--warmup",
        type=int,
        default=1,
        help="untimed runs per case and method before the timed runs, when any are to do (default 1)",
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=1,
        help="worker processes of the campaign (default 1: comparable wall times, as Table 3; several "
        "workers on this 2-core machine inflate the wall times)",
    )
    parser.add_argument(
        "--results", type=Path, default=None, help="campaign results folder (default <out>/runs; resumable)"
    )
    parser.add_argument("--no-figures", action="store_true", help="tables only")
    parser.add_argument("--out", type=Path, default=Path("out/tables"))
    args = parser.parse_args(argv)
    if args.runs < 1:
        parser.error("--runs must be >= 1")
    if args.workers < 1:
        parser.error("--workers must be >= 1")
    if args.seed + args.runs > _WARMUP_SEED:
        parser.error(f"--seed + --runs must not exceed {_WARMUP_SEED} (the warm-up runs' seeds)")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    results = args.results if args.results is not None else out / "runs"
    records, best, n_failed = _run_all(
        args.cases,
        args.methods,
        args.runs,
        args.seed,
        out,
        results,
        args.workers,
        args.warmup,
        args.best_known,
    )
    cases = [load_case(path) for path in args.cases]
    if not records:
        print("every run failed; no tables", file=sys.stderr)
        return 1
    write_csv([r.to_dict() for r in records], out / "runs.csv")

    t3 = table3_rows(records, n_failed)
    write_csv(t3, out / "table3.csv", TABLE3_COLUMNS)
    write_markdown(
        t3,
        out / "table3.md",
        TABLE3_COLUMNS,
        title="Table 3: convergence time (wall time) and iterations",
        notes="sigma is the population standard deviation (1/n), c_v = sigma / mu x 100 %; the Difference "
        "row is (x_single - x_bilayer) / x_single x 100 %. Statistics over the successful runs; failed: runs "
        "that raised PlanningError (see failures.txt). paper_* columns: Table 3 of Xu et al. 2024.",
    )
    _print_table3(t3)

    bounds_mm_deg = {
        c.name: {n: tuple(c.bounds[i] * _TO_PAPER[i]) for i, n in enumerate(_NAMES)} for c in cases
    }
    t4 = table4_rows(records, bounds=bounds_mm_deg)
    write_csv(t4, out / "table4.csv", TABLE4_COLUMNS)
    write_markdown(
        t4,
        out / "table4.md",
        TABLE4_COLUMNS,
        title="Table 4: least-F run of each method",
        notes="difference1 = |p_s - p_b| / p_s x 100 % (T, Path, F). Path is in rad (printed 'deg' in the "
        "paper, docs/decisions.md, Energy term). *_mean columns: means over the runs.",
    )
    _print_table4(t4)

    gaps = _gaps(records, _read_best_known(args.best_known))
    write_csv(gaps, out / "gaps.csv")
    print("\nF per method (and gap to the best-known F):")
    for g in gaps:
        gap = "" if math.isnan(g["gap_best_pct"]) else (
            f"  best-known {g['best_known_F']:.3f}: gap best {g['gap_best_pct']:.2f} %, "
            f"mean {g['gap_mean_pct']:.2f} %"
        )  # fmt: skip
        print(f"  {g['case']} {g['method']:8s} best {g['F_best']:.3f} mean {g['F_mean']:.3f}{gap}")
        if g["gap_best_pct"] < -1e-4:  # below the best known by more than round-off
            print(
                f"    note: a {g['method']} run beat the best-known F of {g['case']}; the best-known search "
                "was too small (rerun scripts/best_known.py with more particles / restarts)"
            )

    if not args.no_figures:
        _figures_best(cases, best, out, args.times)
        if args.proportions:
            rows = _proportion_study(cases, args.proportions, args.feasible_samples, args.seed, out)
            write_csv(rows, out / "fig11_proportions.csv")
    print(f"\nwrote tables and figures to {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
