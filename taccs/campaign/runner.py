"""Run a campaign: every case x method x parameter point x seed, resumable, on a process pool or Dask.

Each run is identified by the sha256 of a canonical JSON of its settings (:func:`run_settings`: case file
hash, robot URDF hash, method, seed, SI overrides, run function, taccs version); its result goes to
``out/runs/<key>/`` (:mod:`taccs.campaign.store`). A rerun skips runs already done, so an interrupted
campaign resumes where it stopped; ``retry_failed=True`` reruns the failed ones too.

Back ends (no scheduler of our own):

- ``concurrent.futures.ProcessPoolExecutor`` (default, ``workers`` processes). A worker that dies (the pool
  is then broken: ``BrokenProcessPool``) costs no finished result: the pool is restarted, the runs that were
  in flight are retried one at a time, and a run that kills its worker ``max_kills`` times (default 2) is
  recorded as failed with that reason.
- Dask distributed: an existing cluster (``scheduler="tcp://host:port"`` or a ``distributed.Client``) or a
  ``LocalCluster`` (``scheduler="local"``). Dask retries a task whose worker died and raises ``KilledWorker``
  after ``distributed.scheduler.allowed-failures`` + 1 deaths (for the LocalCluster we start, this is set to
  ``max_kills - 1``); the run is then recorded as failed.

A run that raises is recorded with the exception's type, message, ``constraint`` (of a
:class:`~taccs.errors.PlanningError`) and traceback; the campaign goes on.

The run function is injectable (``run_fn``): ``run_fn(case, method, seed, **planner_kwargs)`` returns a
:class:`taccs.planning.result.Plan` (or anything with ``to_dict()``, or a JSON mapping shaped like one). The
default, :func:`default_run`, calls ``taccs.planning.api.plan``. It must be picklable (a module-level
function) for the process pool.
"""

from __future__ import annotations

import json
import logging
import math
import os
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from taccs.campaign.backends import dask_client, run_dask, run_process_pool
from taccs.campaign.spec import CampaignSpec, CampaignSpecError, Point, load_spec
from taccs.campaign.store import (
    RUN_FORMAT,
    ResultStore,
    atomic_write_text,
    file_sha256,
    run_key,
)
from taccs.campaign.worker import (
    DEFAULT_RUNNER,
    RunFunction,
    RunTask,
    accepted_kwargs,
    apply_overrides,
    default_run,
    execute,
    runner_name,
)

__all__ = [
    "DEFAULT_MAX_KILLS",
    "CampaignRecord",
    "CampaignResult",
    "RunTask",
    "apply_overrides",
    "default_run",
    "execute",
    "load_records",
    "plan_tasks",
    "run_campaign",
    "run_settings",
]

log = logging.getLogger(__name__)

#: A run that kills its worker this many times is recorded as failed.
DEFAULT_MAX_KILLS = 2


def run_settings(
    case_sha256: str,
    robot_sha256: str | None,
    method: str,
    seed: int,
    overrides: Mapping[str, Any],
    runner: str = DEFAULT_RUNNER,
) -> dict[str, Any]:
    """The settings that identify a run; their canonical JSON's sha256 names its results folder.

    Args:
        case_sha256: sha256 of the case file's bytes.
        robot_sha256: sha256 of the robot URDF the case names (``None`` if absent).
        method: planner method.
        seed: planner seed.
        overrides: canonical key -> SI value.
        runner: ``module:function`` of the run function.
    """
    import taccs

    return {
        "format": RUN_FORMAT,
        "case_sha256": case_sha256,
        "robot_sha256": robot_sha256,
        "method": method,
        "seed": int(seed),
        "overrides": dict(overrides),
        "runner": runner,
        "taccs_version": taccs.__version__,
    }


def plan_tasks(spec: CampaignSpec, run_fn: RunFunction | None = None) -> list[RunTask]:
    """The runs of a spec, in order case, method, point, seed; each case and point validated once here.

    Raises:
        CaseFileError: a case file or an override the case refuses (the message names the field).
        CampaignSpecError: a ``planner.<name>`` override the run function does not accept.
    """
    from taccs.case import load_case

    run_fn = default_run if run_fn is None else run_fn
    runner = runner_name(run_fn)
    points = spec.points()
    _check_planner_kwargs(run_fn, points, spec)
    tasks = []
    for case_path in spec.cases:
        case = load_case(case_path, load_robot=False)
        case_sha = file_sha256(case_path)
        robot_sha = file_sha256(case.robot_path) if Path(case.robot_path).is_file() else None
        for point in points:
            # Fail before any run on an override the case refuses (feasible bounds need the robot: later).
            apply_overrides(case, {k: v for k, v in point.overrides.items() if not k.startswith("feasible.")})
            for method in spec.methods:
                for seed in spec.seeds:
                    settings = run_settings(case_sha, robot_sha, method, seed, point.overrides, runner)
                    tasks.append(
                        RunTask(
                            key=run_key(settings),
                            settings=settings,
                            case_path=str(case_path),
                            case_name=case.name,
                            method=method,
                            seed=int(seed),
                            overrides=dict(point.overrides),
                            point=dict(point.given),
                            point_label=point.label,
                        )
                    )
    return tasks


def _check_planner_kwargs(run_fn: RunFunction, points: list[Point], spec: CampaignSpec) -> None:
    names = sorted({k.split(".", 1)[1] for p in points for k in p.overrides if k.startswith("planner.")})
    accepted = accepted_kwargs(run_fn) if names else None
    if accepted is None:
        return
    bad = [n for n in names if n not in accepted]
    if bad:
        raise CampaignSpecError(
            f"the run function {runner_name(run_fn)} has no keyword argument(s) {', '.join(bad)}; "
            f"it takes {', '.join(sorted(accepted))}",
            spec.path,
            field=f"planner.{bad[0]}",
        )


# ----------------------------------------------------------------------------------------------------------
# Records
# ----------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class CampaignRecord:
    """The outcome of one run, as stored in the results folder.

    Attributes:
        key: the run's hash (its folder name).
        case: case name; case_path: the case file.
        method, seed: as run.
        point: grid values of its parameter point (spec units); point_label: ``Point.label``.
        status: ``"ok"`` or ``"failed"``.
        plan: the Plan JSON document (``None`` if failed).
        error: ``{"type", "message", "constraint", "reason", "traceback"}`` (``None`` if ok).
        run_dir: the run's folder.
        reused: True if the result was already on disk (not run by this call).
    """

    key: str
    case: str
    case_path: str
    method: str
    seed: int
    point: Mapping[str, Any]
    point_label: str
    status: str
    plan: Mapping[str, Any] | None
    error: Mapping[str, Any] | None
    run_dir: Path
    reused: bool = False

    @property
    def ok(self) -> bool:
        """True if the run produced a plan."""
        return self.status == "ok"

    @property
    def wall_time(self) -> float:
        """The planner's wall (convergence) time [s]; NaN if failed."""
        return float(self.plan["wall_time"]) if self.ok else math.nan

    @property
    def iterations(self) -> float:
        """PSO iterations summed over the layers; NaN if failed."""
        if not self.ok:
            return math.nan
        it = self.plan["iterations"]
        return float(sum(it.values())) if isinstance(it, Mapping) else float(it)

    @property
    def F(self) -> float:  # noqa: N802 - Table 4's symbol
        """Table 4's F = T + Path; NaN if failed."""
        return float(self.plan["F"]) if self.ok else math.nan

    def load_plan(self) -> Any:
        """The :class:`taccs.planning.result.Plan` (``Plan.from_json`` of ``plan.json``)."""
        if not self.ok:
            raise ValueError(f"run {self.key} ({self.case} {self.method} seed {self.seed}) failed: no plan")
        from taccs.planning.result import Plan

        return Plan.from_json(self.run_dir / "plan.json")

    def to_run_record(self) -> Any:
        """A :class:`taccs.results.tables.RunRecord` (for Tables 3 and 4)."""
        from taccs.planning.result import Plan
        from taccs.results.tables import record_from_plan

        if not self.ok:
            raise ValueError(f"run {self.key} ({self.case} {self.method} seed {self.seed}) failed: no record")
        try:
            plan: Any = Plan.from_dict(dict(self.plan), source=str(self.run_dir / "plan.json"))
        except (ValueError, KeyError, TypeError):  # a Plan-shaped mapping of an injected run function
            plan = _PlanView(self.plan)
        return record_from_plan(plan, self.case, self.method, self.seed)


class _PlanView:
    """Attribute access to a Plan JSON document (what ``record_from_plan`` reads)."""

    def __init__(self, doc: Mapping[str, Any]) -> None:
        self._doc = doc

    def __getattr__(self, name: str) -> Any:
        try:
            value = self._doc[name]
        except KeyError as exc:
            raise AttributeError(name) from exc
        return float(value) if value in ("inf", "-inf", "nan") else value


def _record(store: ResultStore, task: RunTask, reused: bool) -> CampaignRecord:
    doc = store.read(task.key)
    return CampaignRecord(
        key=task.key,
        case=task.case_name,
        case_path=task.case_path,
        method=task.method,
        seed=task.seed,
        point=task.point,
        point_label=task.point_label,
        status=doc["status"],
        plan=doc["plan"],
        error=doc["error"],
        run_dir=store.run_dir(task.key),
        reused=reused,
    )


def load_records(out: str | Path) -> list[CampaignRecord]:
    """The records of a results folder (in ``campaign.json``'s order; runs not done are left out).

    Raises:
        FileNotFoundError: no ``campaign.json`` in ``out``.
    """
    out = Path(out)
    manifest = json.loads((out / "campaign.json").read_text())
    store = ResultStore(out)
    records = []
    for key in manifest["runs"]:
        if store.status(key) is None:
            continue
        doc = store.read(key)
        d = doc["settings"]
        records.append(
            CampaignRecord(
                key=key,
                case=d["case"],
                case_path=d["case_path"],
                method=d["method"],
                seed=int(d["seed"]),
                point=d["point"],
                point_label=d["point_label"],
                status=doc["status"],
                plan=doc["plan"],
                error=doc["error"],
                run_dir=store.run_dir(key),
                reused=True,
            )
        )
    return records


# ----------------------------------------------------------------------------------------------------------
# The campaign
# ----------------------------------------------------------------------------------------------------------
@dataclass
class CampaignResult:
    """What :func:`run_campaign` did.

    Attributes:
        spec: the loaded spec.
        out: the results folder.
        records: one :class:`CampaignRecord` per run of the spec, in spec order (case, method, point, seed).
        summary: the rows of :func:`taccs.campaign.summary.summarize`.
        executed: runs executed by this call; reused: runs already on disk.
    """

    spec: CampaignSpec
    out: Path
    records: list[CampaignRecord]
    summary: list[dict[str, Any]] = field(default_factory=list)
    executed: int = 0
    reused: int = 0

    @property
    def failures(self) -> list[CampaignRecord]:
        """The failed runs."""
        return [r for r in self.records if not r.ok]


def _write_manifest(spec: CampaignSpec, tasks: list[RunTask], out: Path) -> None:
    spec_doc = {
        "name": spec.name,
        "path": None if spec.path is None else str(spec.path),
        "cases": [str(c) for c in spec.cases],
        "methods": list(spec.methods),
        "seeds": list(spec.seeds),
        "units": dict(spec.units),
        "overrides": dict(spec.overrides),
        "grid": {k: list(v) for k, v in spec.grid.items()},
        "best_known": None if spec.best_known is None else str(spec.best_known),
        "description": spec.description,
    }
    doc = {"format": "taccs.campaign/1", "spec": spec_doc, "runs": [t.key for t in tasks]}
    atomic_write_text(out / "campaign.json", json.dumps(doc, indent=1) + "\n")


def run_campaign(
    spec: str | Path | Mapping[str, Any] | CampaignSpec,
    *,
    out: str | Path | None = None,
    workers: int | None = None,
    scheduler: Any = None,
    run_fn: RunFunction | None = None,
    retry_failed: bool = False,
    best_known: str | Path | Mapping[str, float] | None = None,
    progress: bool = True,
    max_kills: int = DEFAULT_MAX_KILLS,
    mp_context: str | None = None,
    echo: bool = False,
) -> CampaignResult:
    """Run (or resume) a campaign and write its results and summary.

    Args:
        spec: a spec file, its parsed mapping, or a :class:`CampaignSpec`.
        out: results folder; default ``results/campaigns/<spec name>`` under the current directory.
        workers: processes (process pool, ``scheduler="local"``); default ``os.cpu_count()``.
        scheduler: ``None`` for the process pool; ``"tcp://host:port"`` (an existing Dask scheduler),
            ``"local"`` (a Dask LocalCluster of ``workers`` processes), or a ``distributed.Client`` / cluster.
        run_fn: ``run_fn(case, method, seed, **planner_kwargs) -> Plan | mapping``; default
            :func:`default_run`. It is part of each run's identity (hash).
        retry_failed: also rerun runs recorded as failed.
        best_known: ``{"case1": F, ...}`` or a JSON file of it, for the summary's gap; default the spec's.
        progress: show a tqdm progress bar (on stderr).
        max_kills: a run that kills its worker this many times is recorded as failed.
        mp_context: multiprocessing start method of the pool (default forkserver where available).
        echo: print the summary table and the failures to stdout.

    Returns:
        The :class:`CampaignResult` (records in spec order, summary rows, counts).

    Raises:
        CampaignSpecError, CaseFileError: an invalid spec, case file or override (before any run).
        ValueError: workers < 1 or max_kills < 1.
    """
    from tqdm.auto import tqdm

    from taccs.campaign.summary import (
        FAILURE_COLUMNS,
        failure_rows,
        format_failures,
        format_table,
        load_best_known,
        summarize,
    )
    from taccs.campaign.summary import write_csv as _write_csv

    spec = spec if isinstance(spec, CampaignSpec) else load_spec(spec)
    run_fn = default_run if run_fn is None else run_fn
    workers = (os.cpu_count() or 1) if workers is None else int(workers)
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if max_kills < 1:
        raise ValueError(f"max_kills must be >= 1, got {max_kills}")
    best = best_known if best_known is not None else spec.best_known
    if isinstance(best, str | Path) and not Path(best).is_file():  # fail now, not after hours of runs
        raise FileNotFoundError(f"best-known file {best} does not exist (scripts/best_known.py writes it)")
    out = Path(out) if out is not None else Path("results") / "campaigns" / spec.name
    store = ResultStore(out)
    tasks = plan_tasks(spec, run_fn)
    if len({t.key for t in tasks}) != len(tasks):  # pragma: no cover - the spec checks prevent it
        raise CampaignSpecError("two runs of the spec have the same settings", spec.path)
    _write_manifest(spec, tasks, out)

    def done(t: RunTask) -> bool:
        status = store.status(t.key)
        return status == "ok" or (status == "failed" and not retry_failed)

    todo = [t for t in tasks if not done(t)]
    for t in todo:
        store.write_settings(t.key, t.settings, t.description())
    log.info("campaign %s: %d runs, %d to do, results in %s", spec.name, len(tasks), len(todo), out)

    bar = tqdm(total=len(todo), desc=spec.name, unit="run", disable=not progress or not todo, file=sys.stderr)
    n_failed = 0

    def on_result(task: RunTask, result: dict[str, Any]) -> None:
        nonlocal n_failed
        if store.write_result(task.key, result) == "failed":
            n_failed += 1
            bar.set_postfix(failed=n_failed)
        bar.update(1)

    try:
        if todo and scheduler is None:
            run_process_pool(todo, run_fn, min(workers, len(todo)), on_result, max_kills, mp_context)
        elif todo:
            client, closers = dask_client(scheduler, workers, max_kills)
            try:
                run_dask(todo, run_fn, client, on_result)
            finally:
                for c in closers:
                    c.close()
    finally:
        bar.close()

    todo_keys = {t.key for t in todo}
    records = [_record(store, t, reused=t.key not in todo_keys) for t in tasks]
    best_map = load_best_known(best) if isinstance(best, str | Path) else (dict(best) if best else None)
    rows = summarize(records, best_map)
    _write_csv(rows, out / "summary.csv")
    _write_csv(failure_rows(records), out / "failures.csv", FAILURE_COLUMNS)
    if echo:
        print(format_table(rows))
        text = format_failures(records)
        if text:
            print(text)
    return CampaignResult(
        spec=spec, out=out, records=records, summary=rows, executed=len(todo), reused=len(tasks) - len(todo)
    )
