"""The results folder of a campaign: one sub-folder per run, named by the hash of the run's settings.

Layout (``out`` is the folder given to :func:`taccs.campaign.run_campaign`)::

    out/campaign.json              the spec as loaded and the keys of its runs, in order
    out/summary.csv                one row per case x method x parameter point (taccs.campaign.summary)
    out/failures.csv               one row per failed run: type, constraint, message
    out/runs/<key>/settings.json   what identifies the run (hashed into <key>) and what describes it
    out/runs/<key>/run.json        where and how long it ran (written before the result)
    out/runs/<key>/plan.json       the Plan JSON (``taccs.planning.api.Plan.from_json`` reads it), or
    out/runs/<key>/failure.json    the failure: exception type, message, constraint, traceback

A run is *done* when ``plan.json`` or ``failure.json`` exists. Every file is written to a temporary file in
the same folder and moved into place with ``os.replace`` (atomic on POSIX and Windows), so a killed process
leaves either the whole file or none, and a rerun redoes exactly the runs without a result.
"""

from __future__ import annotations

import hashlib
import json
import os
import uuid
from collections.abc import Mapping
from pathlib import Path
from typing import Any

__all__ = [
    "FAILURE_FILE",
    "PLAN_FILE",
    "RUN_FORMAT",
    "ResultStore",
    "atomic_write_text",
    "canonical_json",
    "file_sha256",
    "run_key",
]

#: ``format`` of ``settings.json``; part of every run's hash.
RUN_FORMAT = "taccs.campaign.run/1"
PLAN_FILE = "plan.json"
FAILURE_FILE = "failure.json"
SETTINGS_FILE = "settings.json"
RUN_FILE = "run.json"


def canonical_json(obj: Any) -> str:
    """JSON with sorted keys, no whitespace and no NaN: the same settings always give the same text.

    Raises:
        ValueError: NaN or infinity in ``obj``; TypeError: a value JSON cannot hold.
    """
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False, ensure_ascii=True)


def run_key(settings: Mapping[str, Any]) -> str:
    """sha256 (64 hex digits) of the canonical JSON of a run's settings: its results folder's name."""
    return hashlib.sha256(canonical_json(settings).encode()).hexdigest()


def file_sha256(path: str | Path) -> str:
    """sha256 of a file's bytes (hex)."""
    h = hashlib.sha256()
    with Path(path).open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically: a temporary file beside it, fsync, then ``os.replace``.

    A process killed at any point leaves ``path`` either absent (or its old content) or complete, never
    half written; a leftover temporary file starts with ``.`` and ends with ``.tmp``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    try:
        with tmp.open("w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def _write_json(path: Path, obj: Any) -> Path:
    return atomic_write_text(path, json.dumps(obj, indent=1, sort_keys=False) + "\n")


class ResultStore:
    """The ``runs/`` folder of a campaign (see the module docstring).

    Args:
        out: the campaign's results folder (created if missing).
    """

    def __init__(self, out: str | Path) -> None:
        self.out = Path(out)
        self.runs = self.out / "runs"
        self.runs.mkdir(parents=True, exist_ok=True)

    def run_dir(self, key: str) -> Path:
        """The folder of run ``key``."""
        return self.runs / key

    def status(self, key: str) -> str | None:
        """``"ok"`` (a plan), ``"failed"`` (a failure and no plan) or ``None`` (not done)."""
        d = self.run_dir(key)
        if (d / PLAN_FILE).is_file():
            return "ok"
        if (d / FAILURE_FILE).is_file():
            return "failed"
        return None

    def write_settings(self, key: str, settings: Mapping[str, Any], description: Mapping[str, Any]) -> None:
        """``settings.json``: the hashed ``settings`` and a ``description`` (case name, point, ...)."""
        _write_json(self.run_dir(key) / SETTINGS_FILE, {"key": key, "settings": settings, **description})

    def write_result(self, key: str, result: Mapping[str, Any]) -> str:
        """Store a worker's result: ``run.json``, then ``plan.json`` or ``failure.json``. Returns the status.

        ``result`` is the dict of :func:`taccs.campaign.runner.execute`: ``status`` ``"ok"`` with ``plan``,
        or ``"failed"`` with ``error``; the other keys go to ``run.json``.
        """
        d = self.run_dir(key)
        meta = {k: v for k, v in result.items() if k not in ("plan", "error")}
        _write_json(d / RUN_FILE, meta)
        if result["status"] == "ok":
            _write_json(d / PLAN_FILE, result["plan"])
            # A plan from a retry supersedes an older failure; the plan is in place first.
            (d / FAILURE_FILE).unlink(missing_ok=True)
            return "ok"
        _write_json(d / FAILURE_FILE, {"key": key, **meta, "error": result["error"]})
        return "failed"

    def read(self, key: str) -> dict[str, Any]:
        """``{"settings": .., "status": .., "plan": dict | None, "error": dict | None, "run": dict | None}``.

        Raises:
            FileNotFoundError: no ``settings.json`` for ``key``.
        """
        d = self.run_dir(key)
        out: dict[str, Any] = {"settings": json.loads((d / SETTINGS_FILE).read_text())}
        status = self.status(key)
        out["status"] = status
        out["plan"] = json.loads((d / PLAN_FILE).read_text()) if status == "ok" else None
        out["error"] = json.loads((d / FAILURE_FILE).read_text())["error"] if status == "failed" else None
        run = d / RUN_FILE
        out["run"] = json.loads(run.read_text()) if run.is_file() else None
        return out
