"""Campaigns: many planner runs (cases x methods x seeds x parameter grid), resumable, in parallel (issue 6).

Python::

    from taccs.campaign import run_campaign, summarize, format_table
    result = run_campaign("configs/campaigns/table3.yaml", workers=2, out="results/table3")
    print(format_table(result.summary))

Command line (registered by ``taccs.cli``)::

    taccs campaign SPEC [--workers N] [--scheduler tcp://host:port | --dask] [--out DIR]
                        [--best-known FILE] [--retry-failed] [--no-progress]

Modules: :mod:`~taccs.campaign.spec` (the YAML spec), :mod:`~taccs.campaign.overrides` (its override keys),
:mod:`~taccs.campaign.errors` (``CampaignSpecError``), :mod:`~taccs.campaign.store`
(the results folder, atomic writes, run hashes), :mod:`~taccs.campaign.worker` (one run, in a worker),
:mod:`~taccs.campaign.backends` (process pool, Dask), :mod:`~taccs.campaign.runner` (the campaign and its
records), :mod:`~taccs.campaign.summary` (the per-group table).
"""

from __future__ import annotations

import argparse
import logging
from collections.abc import Sequence
from typing import Any

from taccs.campaign.runner import (
    CampaignRecord,
    CampaignResult,
    RunTask,
    apply_overrides,
    default_run,
    execute,
    load_records,
    plan_tasks,
    run_campaign,
    run_settings,
)
from taccs.campaign.spec import CampaignSpec, CampaignSpecError, Point, load_spec
from taccs.campaign.store import ResultStore, atomic_write_text, run_key
from taccs.campaign.summary import (
    failure_rows,
    format_failures,
    format_table,
    load_best_known,
    summarize,
    write_csv,
)

__all__ = [
    "CampaignRecord",
    "CampaignResult",
    "CampaignSpec",
    "CampaignSpecError",
    "Point",
    "ResultStore",
    "RunTask",
    "add_subparser",
    "apply_overrides",
    "atomic_write_text",
    "cli_main",
    "configure_parser",
    "default_run",
    "execute",
    "failure_rows",
    "format_failures",
    "format_table",
    "load_best_known",
    "load_records",
    "load_spec",
    "main_from_args",
    "plan_tasks",
    "run_campaign",
    "run_key",
    "run_settings",
    "summarize",
    "write_csv",
]


def configure_parser(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the arguments of ``taccs campaign`` to ``parser``; returns it."""
    parser.add_argument("spec", help="campaign spec (YAML), e.g. configs/campaigns/table3.yaml")
    parser.add_argument("--workers", type=int, default=None, help="worker processes (default: CPU count)")
    backend = parser.add_mutually_exclusive_group()
    backend.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="run on an existing Dask cluster (tcp://host:port)",
    )
    backend.add_argument(
        "--dask", action="store_true", help="run on a Dask LocalCluster of --workers processes"
    )
    parser.add_argument("--out", default=None, help="results folder (default: results/campaigns/<spec name>)")
    parser.add_argument("--best-known", default=None, help='JSON {"case1": F, ...} for the gap column')
    parser.add_argument("--retry-failed", action="store_true", help="rerun runs recorded as failed")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(func=main_from_args)
    return parser


def add_subparser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``campaign`` on an ``argparse`` sub-parser set (``parser.add_subparsers()``).

    The parser's default ``func`` is a callable ``func(args) -> int`` (the exit code).
    """
    parser = subparsers.add_parser(
        "campaign",
        help="run a campaign of planner runs (resumable; process pool or Dask)",
        description="Run every case x method x parameter point x seed of a campaign spec; skip runs already "
        "in the results folder; write summary.csv and failures.csv.",
    )
    return configure_parser(parser)


def main_from_args(args: argparse.Namespace) -> int:
    """Run ``taccs campaign`` from the arguments parsed by :func:`configure_parser`; returns the exit code."""
    result = run_campaign(
        args.spec,
        out=args.out,
        workers=args.workers,
        scheduler="local" if args.dask else args.scheduler,
        retry_failed=args.retry_failed,
        best_known=args.best_known,
        progress=not args.no_progress,
        echo=True,
    )
    print(
        f"{len(result.records)} runs ({result.executed} run now, {result.reused} reused), "
        f"{len(result.failures)} failed; results in {result.out}"
    )
    return 0


def cli_main(argv: Sequence[str] | None = None) -> int:
    """``taccs campaign`` as a function: ``cli_main(["configs/campaigns/smoke.yaml", "--workers", "2"])``.

    Returns the exit code: 0 when the campaign ran (failed runs are results, reported in the summary).
    Invalid specs raise :class:`CampaignSpecError` / :class:`~taccs.errors.CaseFileError`.
    """
    logging.basicConfig(level=logging.WARNING)
    parser = configure_parser(argparse.ArgumentParser(prog="taccs campaign"))
    return main_from_args(parser.parse_args(argv))
