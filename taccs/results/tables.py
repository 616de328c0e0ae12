"""Tables of Section 5: Table 3 (convergence time) and Table 4 (optimal results), as rows, Markdown and CSV.

This module only formats; it runs nothing. The scripts ``scripts/reproduce_tables.py``,
``scripts/feasible_space.py`` and ``scripts/bench_plan.py`` feed it :class:`RunRecord` s (one per planner
run, :mod:`taccs.results.records`) built from :class:`taccs.planning.result.Plan` objects by
:func:`record_from_plan`, or any object with the same attributes (the tests use synthetic ones).

The statistics are :mod:`taccs.results.stats`' (the paper's definitions), the paper's own numbers
:mod:`taccs.results.paper_tables`'; both are re-exported here. The figures are :mod:`taccs.results.figures`.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from taccs.results.paper_tables import (
    PAPER_BOUNDS,
    PAPER_TABLE3,
    PAPER_TABLE4,
    TABLE4_CONSTRAINT_TEXT,
    TABLE4_PARAMETERS,
)
from taccs.results.records import RunRecord, record_from_plan
from taccs.results.stats import Stats, gap_to_best, population_stats, reduction

__all__ = [
    "METHODS",
    "PAPER_BOUNDS",
    "PAPER_TABLE3",
    "PAPER_TABLE4",
    "TABLE3_COLUMNS",
    "TABLE4_COLUMNS",
    "TABLE4_PARAMETERS",
    "RunRecord",
    "Stats",
    "gap_to_best",
    "markdown_table",
    "population_stats",
    "record_from_plan",
    "reduction",
    "table3_rows",
    "table4_rows",
    "write_csv",
    "write_markdown",
]

#: Planner methods, in the order the tables list them.
METHODS = ("single", "bilayer")
_METHOD_LABEL = {"single": "Single", "bilayer": "Bi-layer", "direct": "Direct"}

#: Columns of :func:`table3_rows`.
TABLE3_COLUMNS = (
    "case",
    "method",
    "runs",
    "failed",
    "time_mu_s",
    "time_sigma_s",
    "time_cv_pct",
    "iter_mu",
    "iter_sigma",
    "iter_cv_pct",
    "paper_mu_s",
    "paper_sigma_s",
    "paper_cv_pct",
)

#: Columns of :func:`table4_rows`.
TABLE4_COLUMNS = (
    "case",
    "parameter",
    "unit",
    "constraint",
    "bilayer",
    "single",
    "difference1_pct",
    "bilayer_mean",
    "single_mean",
    "paper_bilayer",
    "paper_single",
    "paper_difference1_pct",
)


def _group(records: Iterable[RunRecord]) -> dict[str, dict[str, list[RunRecord]]]:
    out: dict[str, dict[str, list[RunRecord]]] = {}
    for r in records:
        out.setdefault(r.case, {}).setdefault(r.method, []).append(r)
    return out


def _ordered_methods(methods: Iterable[str]) -> list[str]:
    methods = list(methods)
    return [m for m in METHODS if m in methods] + sorted(m for m in methods if m not in METHODS)


def table3_rows(
    records: Iterable[RunRecord], failed: Mapping[tuple[str, str], int] | None = None
) -> list[dict[str, Any]]:
    """Table 3: convergence time (and iterations) statistics per case and method, beside the paper's.

    One row per (case, method) with the columns of :data:`TABLE3_COLUMNS`, then, where both methods ran,
    a ``"Difference"`` row holding the bi-layer's reduction over single, (x_s - x_b) / x_s x 100 %, for each
    statistic (the paper's "Difference" row), with the paper's differences in the paper columns.
    Statistics are over the successful runs (``records``); ``failed`` maps (case, method) to the number of
    runs that raised (shown in the ``failed`` column, 0 where not given).
    """
    failed = failed or {}
    rows: list[dict[str, Any]] = []
    for case, by_method in _group(records).items():
        stats: dict[str, tuple[Stats, Stats]] = {}
        for method in _ordered_methods(by_method):
            recs = by_method[method]
            st = population_stats([r.wall_time for r in recs])
            si = population_stats([r.iterations for r in recs])
            stats[method] = (st, si)
            paper = PAPER_TABLE3.get(case, {}).get(method, (math.nan,) * 3)
            rows.append(
                {
                    "case": case,
                    "method": _METHOD_LABEL.get(method, method),
                    "runs": st.n,
                    "failed": int(failed.get((case, method), 0)),
                    "time_mu_s": st.mean,
                    "time_sigma_s": st.std,
                    "time_cv_pct": st.cv,
                    "iter_mu": si.mean,
                    "iter_sigma": si.std,
                    "iter_cv_pct": si.cv,
                    "paper_mu_s": paper[0],
                    "paper_sigma_s": paper[1],
                    "paper_cv_pct": paper[2],
                }
            )
        if "single" in stats and "bilayer" in stats:
            (ss, sis), (bs, bis) = stats["single"], stats["bilayer"]
            ps = PAPER_TABLE3.get(case, {}).get("single", (math.nan,) * 3)
            pb = PAPER_TABLE3.get(case, {}).get("bilayer", (math.nan,) * 3)
            rows.append(
                {
                    "case": case,
                    "method": "Difference (%)",
                    "runs": min(ss.n, bs.n),
                    "failed": int(failed.get((case, "single"), 0)) + int(failed.get((case, "bilayer"), 0)),
                    "time_mu_s": reduction(ss.mean, bs.mean),
                    "time_sigma_s": reduction(ss.std, bs.std),
                    "time_cv_pct": reduction(ss.cv, bs.cv),
                    "iter_mu": reduction(sis.mean, bis.mean),
                    "iter_sigma": reduction(sis.std, bis.std),
                    "iter_cv_pct": reduction(sis.cv, bis.cv),
                    "paper_mu_s": reduction(ps[0], pb[0]),
                    "paper_sigma_s": reduction(ps[1], pb[1]),
                    "paper_cv_pct": reduction(ps[2], pb[2]),
                }
            )
    return rows


def _constraint_text(
    case: str, parameter: str, bounds: Mapping[str, Mapping[str, Sequence[float]]] | None
) -> str:
    source = bounds if bounds is not None and case in bounds else PAPER_BOUNDS
    if parameter in source.get(case, {}):
        lo, hi = source[case][parameter]
        return f"[{lo:g}, {hi:g}]"
    return TABLE4_CONSTRAINT_TEXT.get(parameter, "-")


def _difference1(single: float, bilayer: float) -> float:
    """Table 4's "difference 1": |p_s - p_b| / p_s x 100 %."""
    return 100.0 * abs(single - bilayer) / abs(single) if single != 0.0 else math.nan


def table4_rows(
    records: Iterable[RunRecord],
    bounds: Mapping[str, Mapping[str, Sequence[float]]] | None = None,
) -> list[dict[str, Any]]:
    """Table 4: each method's best run (least F) per case, beside the paper's, with the columns of
    :data:`TABLE4_COLUMNS`.

    ``bilayer`` / ``single`` hold the least-F run's values, ``*_mean`` the mean over the runs;
    ``difference1_pct`` is |p_s - p_b| / p_s x 100 % for T, Path and F (as the paper prints it) of the best
    runs. ``bounds`` (case -> variable -> (min, max) in mm / deg) fills the constraint column; the paper's
    Table 4 constraints are used where it is not given.
    """
    rows: list[dict[str, Any]] = []
    for case, by_method in _group(records).items():
        best: dict[str, dict[str, float]] = {}
        mean: dict[str, dict[str, float]] = {}
        for method, recs in by_method.items():
            values = [r.table4_values() for r in recs]
            best[method] = min(values, key=lambda v: v["F"])
            mean[method] = {k: float(np.mean([v[k] for v in values])) for k in values[0]}
        for parameter, unit in TABLE4_PARAMETERS:
            b = best.get("bilayer", {}).get(parameter, math.nan)
            s = best.get("single", {}).get(parameter, math.nan)
            pb = PAPER_TABLE4.get(case, {}).get("bilayer", {}).get(parameter, math.nan)
            ps = PAPER_TABLE4.get(case, {}).get("single", {}).get(parameter, math.nan)
            with_diff = parameter in ("T", "Path", "F")
            rows.append(
                {
                    "case": case,
                    "parameter": parameter,
                    "unit": unit,
                    "constraint": _constraint_text(case, parameter, bounds),
                    "bilayer": b,
                    "single": s,
                    "difference1_pct": _difference1(s, b) if with_diff else math.nan,
                    "bilayer_mean": mean.get("bilayer", {}).get(parameter, math.nan),
                    "single_mean": mean.get("single", {}).get(parameter, math.nan),
                    "paper_bilayer": pb,
                    "paper_single": ps,
                    "paper_difference1_pct": _difference1(ps, pb) if with_diff else math.nan,
                }
            )
    return rows


def _cell(value: Any, digits: int) -> str:
    if isinstance(value, (float, np.floating)):
        return "-" if math.isnan(value) else f"{value:.{digits}f}"
    return str(value)


def markdown_table(rows: Sequence[Mapping[str, Any]], columns: Sequence[str], digits: int = 2) -> str:
    """A GitHub-flavoured Markdown table of ``rows`` with ``columns`` (floats to ``digits``, NaN as ``-``).

    Raises:
        KeyError: a row lacks one of the columns (names it).
    """
    lines = ["| " + " | ".join(columns) + " |", "|" + "|".join("---" for _ in columns) + "|"]
    for i, row in enumerate(rows):
        missing = [c for c in columns if c not in row]
        if missing:
            raise KeyError(f"markdown_table: row {i} has no column(s) {missing}")
        lines.append("| " + " | ".join(_cell(row[c], digits) for c in columns) + " |")
    return "\n".join(lines) + "\n"


def write_csv(
    rows: Sequence[Mapping[str, Any]], path: str | Path, columns: Sequence[str] | None = None
) -> Path:
    """Write ``rows`` as CSV with a header (``columns`` or the first row's keys); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    cols = list(columns) if columns is not None else (list(rows[0].keys()) if rows else [])
    with path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({c: row.get(c, "") for c in cols})
    return path


def write_markdown(
    rows: Sequence[Mapping[str, Any]],
    path: str | Path,
    columns: Sequence[str],
    title: str = "",
    digits: int = 2,
    notes: str = "",
) -> Path:
    """Write a Markdown file with an optional ``# title``, the table and ``notes`` below it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = (f"# {title}\n\n" if title else "") + markdown_table(rows, columns, digits)
    if notes:
        text += "\n" + notes.rstrip() + "\n"
    path.write_text(text)
    return path
