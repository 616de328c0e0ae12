"""Summary of a campaign: one row per case x method x parameter point (Table 3's statistics and more).

Per group: the number of runs, how many succeeded, mean / population std (the paper's sigma, divide by n) /
c_v = sigma / mu x 100 % of the wall (convergence) time and of the PSO iterations, mean and best F, and the
gap of both to the best-known F of the case if one is given (``{"case1": F, "case2": F}``, the JSON of
``scripts/best_known.py``), ``gap = (F - F_best_known) / |F_best_known| x 100 %``. Statistics are over the
successful runs; ``failures`` says what failed and how often.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from taccs.campaign.store import atomic_write_text
from taccs.results.tables import gap_to_best, population_stats

__all__ = [
    "FAILURE_COLUMNS",
    "SUMMARY_COLUMNS",
    "failure_rows",
    "format_failures",
    "format_table",
    "load_best_known",
    "summarize",
    "write_csv",
]

#: Columns of :func:`summarize`'s rows, in order (grid keys come between ``point`` and ``runs``).
SUMMARY_COLUMNS = (
    "case",
    "method",
    "point",
    "runs",
    "ok",
    "failed",
    "success_rate_pct",
    "wall_mean_s",
    "wall_std_s",
    "wall_cv_pct",
    "iter_mean",
    "iter_std",
    "iter_cv_pct",
    "F_mean",
    "F_std",
    "F_best",
    "F_best_known",
    "gap_mean_pct",
    "gap_best_pct",
    "failures",
)
#: Columns of :func:`failure_rows`.
FAILURE_COLUMNS = ("case", "method", "point", "seed", "key", "type", "constraint", "reason")

_PRINTED = (
    ("case", "case", 0),
    ("method", "method", 0),
    ("point", "point", 0),
    ("runs", "n", 0),
    ("success_rate_pct", "ok%", 0),
    ("wall_mean_s", "t_mu[s]", 2),
    ("wall_std_s", "t_sig[s]", 2),
    ("wall_cv_pct", "t_cv%", 1),
    ("iter_mean", "it_mu", 1),
    ("iter_std", "it_sig", 1),
    ("F_mean", "F_mu", 3),
    ("F_best", "F_best", 3),
    ("gap_mean_pct", "gap_mu%", 2),
    ("gap_best_pct", "gap_best%", 2),
    ("failures", "failures", 0),
)


def load_best_known(path: str | Path) -> dict[str, float]:
    """Read a best-known-F JSON: ``{"case1": F, "case2": F}``, or ``scripts/best_known.py``'s
    ``{"format": "taccs.best_known/1", "cases": {"case1": {"F": F, ...}, ...}}``.

    Raises:
        ValueError: not JSON, not a mapping, or no numeric entry (names the file).
    """
    path = Path(path)
    try:
        raw = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"best-known file {path}: cannot read it as JSON: {exc}") from exc
    if not isinstance(raw, Mapping):
        raise ValueError(f"best-known file {path}: expected {{case: F}}, got {type(raw).__name__}")
    if isinstance(raw.get("cases"), Mapping):  # scripts/best_known.py: {"format", "search", "cases": {..}}
        raw = raw["cases"]
    out = {}
    for k, v in raw.items():
        if isinstance(v, Mapping) and isinstance(v.get("F"), int | float):
            v = v["F"]  # also accept {"case1": {"F": .., ...}}
        if isinstance(v, int | float) and not isinstance(v, bool):
            out[str(k)] = float(v)
    if not out:
        raise ValueError(f"best-known file {path}: no case has a numeric F")
    return out


def _stats(values: list[float]) -> tuple[float, float, float]:
    if not values:
        return math.nan, math.nan, math.nan
    s = population_stats(values)
    return s.mean, s.std, s.cv


def _failure_key(error: Mapping[str, Any] | None) -> str:
    if not error:
        return "unknown"
    name = str(error.get("type", "?")).rsplit(".", 1)[-1]
    constraint = error.get("constraint")
    if error.get("killed_worker"):
        name = f"{name}(killed worker)"
    return f"{name}[{constraint}]" if constraint else name


def summarize(records: Iterable[Any], best_known: Mapping[str, float] | None = None) -> list[dict[str, Any]]:
    """Per case x method x parameter point statistics of campaign records.

    Args:
        records: :class:`taccs.campaign.runner.CampaignRecord` s (or objects with ``case``, ``method``,
            ``point``, ``point_label``, ``ok``, ``wall_time``, ``iterations``, ``F``, ``error``).
        best_known: case name -> best-known F; gaps are NaN for cases not in it.

    Returns:
        Rows (dicts) with :data:`SUMMARY_COLUMNS` and one column per grid key (spec units), in the order the
        groups first appear. Times in s, rates and gaps in %.
    """
    groups: dict[tuple[str, str, str], list[Any]] = {}
    grid_keys: list[str] = []
    for r in records:
        groups.setdefault((r.case, r.method, r.point_label), []).append(r)
        grid_keys.extend(k for k in r.point if k not in grid_keys)
    rows = []
    for (case, method, label), rs in groups.items():
        ok = [r for r in rs if r.ok]
        wall = _stats([r.wall_time for r in ok])
        iters = _stats([r.iterations for r in ok])
        f_vals = [r.F for r in ok]
        f_mean, f_std, _ = _stats(f_vals)
        f_best = min(f_vals) if f_vals else math.nan
        best = math.nan if not best_known or case not in best_known else float(best_known[case])
        fails = Counter(_failure_key(r.error) for r in rs if not r.ok)
        row: dict[str, Any] = {"case": case, "method": method, "point": label}
        row.update({k: rs[0].point.get(k, "") for k in grid_keys})
        row.update(
            {
                "runs": len(rs),
                "ok": len(ok),
                "failed": len(rs) - len(ok),
                "success_rate_pct": 100.0 * len(ok) / len(rs),
                "wall_mean_s": wall[0],
                "wall_std_s": wall[1],
                "wall_cv_pct": wall[2],
                "iter_mean": iters[0],
                "iter_std": iters[1],
                "iter_cv_pct": iters[2],
                "F_mean": f_mean,
                "F_std": f_std,
                "F_best": f_best,
                "F_best_known": best,
                "gap_mean_pct": gap_to_best(f_mean, best) if math.isfinite(best) and ok else math.nan,
                "gap_best_pct": gap_to_best(f_best, best) if math.isfinite(best) and ok else math.nan,
                "failures": "; ".join(f"{k} x{n}" for k, n in fails.most_common()),
            }
        )
        rows.append(row)
    return rows


def failure_rows(records: Iterable[Any]) -> list[dict[str, Any]]:
    """One row per failed run: case, method, point, seed, key, exception type, constraint, reason."""
    rows = []
    for r in records:
        if r.ok:
            continue
        err = r.error or {}
        rows.append(
            {
                "case": r.case,
                "method": r.method,
                "point": r.point_label,
                "seed": r.seed,
                "key": r.key,
                "type": err.get("type", ""),
                "constraint": err.get("constraint") or "",
                "reason": err.get("reason") or err.get("message", ""),
            }
        )
    return rows


def _cell(value: Any, digits: int) -> str:
    if isinstance(value, float):
        return "-" if math.isnan(value) else f"{value:.{digits}f}"
    return str(value)


def format_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """The summary as an aligned text table (the printed form; the CSV has every column)."""
    header = [title for _, title, _ in _PRINTED]
    body = [[_cell(row.get(key, ""), digits) for key, _, digits in _PRINTED] for row in rows]
    widths = [max(len(h), *(len(b[i]) for b in body)) if body else len(h) for i, h in enumerate(header)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True))]
    lines.append("  ".join("-" * w for w in widths))
    lines.extend("  ".join(c.ljust(w) for c, w in zip(b, widths, strict=True)) for b in body)
    return "\n".join(line.rstrip() for line in lines)


def format_failures(records: Iterable[Any], limit: int = 20) -> str:
    """The failed runs, one line each (the first ``limit``): ``case method point seed: reason``."""
    rows = failure_rows(records)
    if not rows:
        return ""
    lines = [f"{len(rows)} failed run(s):"]
    for row in rows[:limit]:
        lines.append(f"  {row['case']} {row['method']} [{row['point']}] seed {row['seed']}: {row['reason']}")
    if len(rows) > limit:
        lines.append(f"  ... and {len(rows) - limit} more (see failures.csv)")
    return "\n".join(lines)


def write_csv(
    rows: Sequence[Mapping[str, Any]], path: str | Path, columns: Sequence[str] | None = None
) -> Path:
    """Write rows as CSV atomically (header: ``columns`` or the union of the rows' keys); returns the path."""
    cols = list(columns) if columns is not None else list(dict.fromkeys(k for row in rows for k in row))
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=cols, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({c: row.get(c, "") for c in cols})
    return atomic_write_text(path, buf.getvalue())
