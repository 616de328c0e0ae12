"""Tables of Section 5: Table 3 (convergence time), Table 4 (optimal results), and their statistics.

This module only formats; it runs nothing (the figures are :mod:`taccs.results.figures`). The scripts
``scripts/reproduce_tables.py``,
``scripts/feasible_space.py`` and ``scripts/bench_plan.py`` feed it :class:`RunRecord` s (one per planner run)
built from :class:`taccs.planning.result.Plan` objects by :func:`record_from_plan`, or any object with the
same
attributes (the tests use synthetic ones).

Statistics follow the paper's definitions (Section 5, Table 3): ``sigma`` is the *population* standard
deviation (divide by n, not n - 1), ``c_v = sigma / mu x 100 %``, and a method's reduction over another is
``(mu_s - mu_b) / mu_s x 100 %``.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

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

#: Table 3 of the paper: case -> method -> (mu [s], sigma [s], c_v [%]) of the convergence time over 30 runs.
PAPER_TABLE3: dict[str, dict[str, tuple[float, float, float]]] = {
    "case1": {"single": (145.54, 51.67, 35.51), "bilayer": (40.12, 10.58, 26.39)},
    "case2": {"single": (52.48, 18.66, 35.55), "bilayer": (19.08, 3.26, 17.10)},
}

#: Table 4's parameter rows, in order, with their units as the paper prints them.
TABLE4_PARAMETERS: tuple[tuple[str, str], ...] = (
    ("dx", "mm"),
    ("dy", "mm"),
    ("dz", "mm"),
    ("alpha", "deg"),
    ("beta", "deg"),
    ("gamma", "deg"),
    ("V_max", "deg/s"),
    ("A_max", "deg/s^2"),
    ("T", "s"),
    ("Path", "rad"),
    ("F", "-"),
)

#: Table 4 of the paper: case -> method -> parameter -> value (units of :data:`TABLE4_PARAMETERS`;
#: Path is printed as "deg" in the paper but is in rad, docs/decisions.md, Energy term).
PAPER_TABLE4: dict[str, dict[str, dict[str, float]]] = {
    case: {
        method: dict(zip((name for name, _ in TABLE4_PARAMETERS), values, strict=True))
        for method, values in by_method.items()
    }
    for case, by_method in {
        "case1": {
            "bilayer": (2016.08, 604.94, 2148.84, 92.66, 76.65, 86.73, 77.71, 103.80, 4.67, 9.82, 14.49),
            "single": (1628.35, 675.01, 1797.81, -24.45, 64.71, 2.64, 64.51, 95.67, 4.98, 9.06, 14.04),
        },
        "case2": {
            "bilayer": (1871.38, 1102.91, 1394.95, 22.37, 72.61, 17.02, 95.97, 136.82, 4.21, 11.37, 15.58),
            "single": (1652.65, 1246.74, 1521.54, -77.82, 25.74, -72.95, 96.94, 138.06, 4.37, 11.42, 15.79),
        },
    }.items()
}

#: Table 4's "Constraints" column for the frame-2 variables: case -> variable -> [min, max] (mm / deg).
PAPER_BOUNDS: dict[str, dict[str, tuple[float, float]]] = {
    "case1": {
        "dx": (1500.0, 3000.0),
        "dy": (-1000.0, 1000.0),
        "dz": (820.0, 2200.0),
        "alpha": (-180.0, 180.0),
        "beta": (-90.0, 90.0),
        "gamma": (-180.0, 180.0),
    },
    "case2": {
        "dx": (1500.0, 2800.0),
        "dy": (-200.0, 1800.0),
        "dz": (800.0, 1880.0),
        "alpha": (-180.0, 180.0),
        "beta": (-90.0, 90.0),
        "gamma": (-180.0, 180.0),
    },
}

_TABLE4_CONSTRAINT_TEXT = {"V_max": "<= 120", "A_max": "<= 200", "T": "<= 20", "Path": "-", "F": "-"}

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


# ----------------------------------------------------------------------------------------------------------
# Records and statistics
# ----------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RunRecord:
    """The numbers one planner run contributes to Tables 3 and 4.

    Attributes:
        case: case name (``"case1"``).
        method: ``"bilayer"`` or ``"single"``.
        seed: the run's seed.
        wall_time: convergence (wall) time [s].
        iterations: PSO iterations summed over the layers.
        F: T + Path (Table 4) [-].
        T: T_A1 + T_A2 [s].
        path: joint path length [rad].
        v_max: largest joint speed [rad/s].
        a_max: largest joint acceleration [rad/s^2].
        frame2_pose: (dx, dy, dz, alpha, beta, gamma), shape (6,) [m, m, m, rad, rad, rad].
        min_clearance: least robot-obstacle distance over the motion [m].
        history: layer -> best objective value per iteration.
    """

    case: str
    method: str
    seed: int
    wall_time: float
    iterations: int
    F: float
    T: float
    path: float
    v_max: float
    a_max: float
    frame2_pose: NDArray[np.float64]
    min_clearance: float = math.nan
    history: Mapping[str, Sequence[float]] = field(default_factory=dict)

    def table4_values(self) -> dict[str, float]:
        """This run's Table 4 column, in the paper's units (:data:`TABLE4_PARAMETERS`)."""
        p = np.asarray(self.frame2_pose, dtype=float)
        return {
            "dx": 1e3 * p[0],
            "dy": 1e3 * p[1],
            "dz": 1e3 * p[2],
            "alpha": math.degrees(p[3]),
            "beta": math.degrees(p[4]),
            "gamma": math.degrees(p[5]),
            "V_max": math.degrees(self.v_max),
            "A_max": math.degrees(self.a_max),
            "T": self.T,
            "Path": self.path,
            "F": self.F,
        }

    def to_dict(self) -> dict[str, Any]:
        """Flat dict for a CSV row (frame-2 pose in the paper's mm / deg)."""
        row: dict[str, Any] = {
            "case": self.case,
            "method": self.method,
            "seed": self.seed,
            "wall_time_s": self.wall_time,
            "iterations": self.iterations,
            "min_clearance_mm": 1e3 * self.min_clearance,
        }
        row.update(self.table4_values())
        return row


def record_from_plan(plan: Any, case: str, method: str, seed: int) -> RunRecord:
    """A :class:`RunRecord` from a :class:`taccs.planning.api.Plan` (or any object with its attributes)."""
    iterations = plan.iterations
    n_iter = int(sum(iterations.values())) if isinstance(iterations, Mapping) else int(iterations)
    return RunRecord(
        case=case,
        method=method,
        seed=int(seed),
        wall_time=float(plan.wall_time),
        iterations=n_iter,
        F=float(plan.F),
        T=float(plan.T),
        path=float(plan.path_length),
        v_max=float(plan.v_max),
        a_max=float(plan.a_max),
        frame2_pose=np.asarray(plan.frame2_pose, dtype=float),
        min_clearance=float(getattr(plan, "min_clearance", math.nan)),
        history={k: list(v) for k, v in dict(getattr(plan, "history", {}) or {}).items()},
    )


@dataclass(frozen=True)
class Stats:
    """Mean, population standard deviation and coefficient of variation (Section 5, Table 3).

    Attributes:
        n: number of values.
        mean: mu.
        std: sigma = sqrt(sum (t_i - mu)^2 / n) (population, as the paper defines it).
        cv: c_v = sigma / mu x 100 [%] (NaN if mu = 0).
    """

    n: int
    mean: float
    std: float
    cv: float


def population_stats(values: ArrayLike) -> Stats:
    """mu, sigma (population, ddof = 0) and c_v [%] of a 1-D sample, as Table 3 defines them.

    Raises:
        ValueError: empty or non-finite input.
    """
    x = np.asarray(values, dtype=float).ravel()
    if x.size == 0:
        raise ValueError("population_stats: no values")
    if not np.isfinite(x).all():
        raise ValueError(f"population_stats: non-finite values {x[~np.isfinite(x)].tolist()}")
    mu = float(x.mean())
    sigma = float(np.sqrt(np.mean((x - mu) ** 2)))
    cv = 100.0 * sigma / mu if mu != 0.0 else math.nan
    return Stats(n=int(x.size), mean=mu, std=sigma, cv=cv)


def reduction(reference: float, other: float) -> float:
    """(reference - other) / reference x 100 [%], e.g. Table 3's (mu_s - mu_b) / mu_s; NaN at reference 0."""
    return 100.0 * (reference - other) / reference if reference != 0.0 else math.nan


def gap_to_best(value: float, best: float) -> float:
    """(value - best) / |best| x 100 [%]: how far a method's F is above the best-known F."""
    return 100.0 * (value - best) / abs(best) if best != 0.0 else math.nan


def _group(records: Iterable[RunRecord]) -> dict[str, dict[str, list[RunRecord]]]:
    out: dict[str, dict[str, list[RunRecord]]] = {}
    for r in records:
        out.setdefault(r.case, {}).setdefault(r.method, []).append(r)
    return out


def _ordered_methods(methods: Iterable[str]) -> list[str]:
    methods = list(methods)
    return [m for m in METHODS if m in methods] + sorted(m for m in methods if m not in METHODS)


# ----------------------------------------------------------------------------------------------------------
# Tables
# ----------------------------------------------------------------------------------------------------------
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
    return _TABLE4_CONSTRAINT_TEXT.get(parameter, "-")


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


# ----------------------------------------------------------------------------------------------------------
# Figures (matplotlib, Agg)
# ----------------------------------------------------------------------------------------------------------
