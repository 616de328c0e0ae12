"""Tests of taccs.campaign: specs, run hashes, resume, failures, worker deaths, both back ends.

The run function is injected (``fake_run``): a cheap, deterministic stand-in for the planner returning a
Plan-shaped JSON dict, with switches (planner.* overrides) to raise, sleep or kill its process. One test runs
the real planner on case 1 (2 seeds x 1 method) through the process pool.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from taccs.campaign import (
    CampaignSpecError,
    ResultStore,
    apply_overrides,
    atomic_write_text,
    cli_main,
    format_table,
    load_records,
    load_spec,
    plan_tasks,
    run_campaign,
    summarize,
)
from taccs.case import load_case
from taccs.errors import CaseFileError, PlanningError

REPO = Path(__file__).resolve().parents[1]
CASE1 = REPO / "configs" / "case1.yaml"
CASE2 = REPO / "configs" / "case2.yaml"
#: Float tolerance of recomputed statistics.
STAT_TOL = 1e-12
#: How long the kill test waits for the first results of the child campaign [s].
KILL_WAIT_S = 60.0


# ----------------------------------------------------------------------------------------------------------
# The injected run function (module level: the process pool pickles it by reference)
# ----------------------------------------------------------------------------------------------------------
def fake_run(case, method, seed, *, raise_seeds=(), exit_seeds=(), block_seeds=(), block_file=None, log=None):  # noqa: ANN001, ANN201
    """A planner stand-in: F and times follow from the seed and the case's settings.

    ``raise_seeds`` raise a PlanningError, ``exit_seeds`` kill their process, ``block_seeds`` wait while
    ``block_file`` exists; ``log`` gets a line per started run.
    """
    if log:
        with open(log, "a") as fh:
            fh.write(f"{case.name} {method} {seed}\n")
    if seed in raise_seeds:
        raise PlanningError(f"fake: no collision-free motion for seed {seed}", constraint="clearance")
    if seed in exit_seeds:
        os._exit(3)  # a worker that dies: no exception, no result
    while seed in block_seeds and block_file and os.path.exists(block_file):
        time.sleep(0.05)
    return {
        "format": "taccs.plan/1",
        "case": {"name": case.name, "path": str(case.path), "sha256": None},
        "method": method,
        "seed": seed,
        "F": 14.0 + 0.1 * seed + 1e3 * case.epsilon + case.pso["layer1"]["w"],
        "T": 4.0,
        "path_length": 10.0,
        "v_max": 1.0,
        "a_max": 2.0,
        "frame2_pose": [2.0, 0.0, 1.5, 0.0, 0.0, 0.0],
        "min_clearance": 0.06,
        "iterations": {"layer1": 10 + seed, "layer2": 5},
        "history": {"layer1": [15.0, 14.5]},
        "wall_time": 1.0 + seed,
    }


def _spec(tmp_path: Path, **extra) -> dict:
    spec = {
        "name": "t",
        "units": {"length": "mm", "angle": "deg", "time": "s"},
        "cases": [str(CASE1)],
        "methods": ["bilayer"],
        "seeds": [0, 1, 2, 3],
    }
    spec.update(extra)
    return spec


def _run(tmp_path: Path, spec: dict, **kw):
    kw.setdefault("workers", 2)
    return run_campaign(spec, out=tmp_path / "out", run_fn=fake_run, progress=False, **kw)


# ----------------------------------------------------------------------------------------------------------
# Spec and overrides
# ----------------------------------------------------------------------------------------------------------
def test_spec_files_load():
    table3 = load_spec(REPO / "configs" / "campaigns" / "table3.yaml")
    assert table3.n_runs == 2 * 2 * 30
    assert table3.seeds == tuple(range(30))
    assert {p.name for p in table3.cases} == {"case1.yaml", "case2.yaml"}
    smoke = load_spec(REPO / "configs" / "campaigns" / "smoke.yaml")
    assert smoke.n_runs <= 4


def test_overrides_map_to_case_fields():
    spec = load_spec(
        {
            "name": "o",
            "units": {"length": "mm", "angle": "deg", "time": "s"},
            "cases": [str(CASE1)],
            "methods": ["bilayer"],
            "seeds": [0],
            "overrides": {"pso.layer1.N_p": 7, "threshold": 40, "T_max": 15, "bounds.dx": [1600, 2900]},
            "grid": {"pso.layer2.w": [1.0, 1.2], "epsilon": [2, 5], "limits.v_max": [90]},
        }
    )
    points = spec.points()
    assert len(points) == 4
    case = load_case(CASE1, load_robot=False)
    new, kwargs = apply_overrides(case, points[1].overrides)
    assert kwargs == {}
    assert new.pso["layer1"]["n_particles"] == 7
    assert new.pso["layer2"]["w"] == 1.0
    assert new.pso["layer1"]["w"] == case.pso["layer1"]["w"]
    assert math.isclose(new.epsilon, 0.005, abs_tol=STAT_TOL)
    assert math.isclose(new.clearance_threshold, 0.040, abs_tol=STAT_TOL)
    assert new.T_max == 15.0
    np.testing.assert_allclose(new.bounds[0], [1.6, 2.9], atol=STAT_TOL)
    np.testing.assert_allclose(new.bounds[1:], case.bounds[1:], atol=STAT_TOL)
    np.testing.assert_allclose(new.v_max, np.full(12, math.radians(90)), atol=STAT_TOL)
    assert points[1].label == "pso.layer2.w=1.0, distance.epsilon=5, limits.v_max=90"


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"grid": {"w": [0.8]}}, "name the layer, e.g. pso.layer1.w"),
        ({"grid": {"pso.layer9.w": [0.8]}}, "unknown override key 'pso.layer9.w'"),
        ({"overrides": {"epsilon": 2, "distance.epsilon": 3}}, "given twice"),
        ({"methods": ["fast"]}, "unknown method 'fast'"),
        ({"seeds": [1, 1]}, "seeds repeat"),
        ({"cases": ["nope.yaml"]}, "no case file"),
        ({"grid": {"epsilon": []}}, "non-empty list"),
        ({"grid": {"bounds.dx": [[3000, 1500]]}}, "min 3000 > max 1500"),
        ({"extra": 1}, "unknown field"),
    ],
)
def test_spec_errors_name_the_field(tmp_path, change, match):
    with pytest.raises(CampaignSpecError, match=match):
        load_spec(_spec(tmp_path, **change))


def test_case_refuses_bad_override_before_any_run(tmp_path):
    with pytest.raises(CaseFileError, match="pso.layer1.w"):
        _run(tmp_path, _spec(tmp_path, grid={"pso.layer1.w": [-1.0]}))
    assert not list((tmp_path / "out" / "runs").glob("*/plan.json"))


def test_unknown_planner_kwarg_is_refused(tmp_path):
    with pytest.raises(CampaignSpecError, match="no keyword argument"):
        _run(tmp_path, _spec(tmp_path, overrides={"planner.bogus": 1}))


def test_run_keys_are_stable_and_distinct(tmp_path):
    spec = load_spec(_spec(tmp_path, grid={"epsilon": [2, 5]}))
    a = plan_tasks(spec, fake_run)
    b = plan_tasks(spec, fake_run)
    assert [t.key for t in a] == [t.key for t in b]
    assert len({t.key for t in a}) == len(a) == 8
    # The same value in other units is the same run; another run function is another run.
    spec_m = load_spec(
        _spec(tmp_path, units={"length": "m", "angle": "rad", "time": "s"}, grid={"epsilon": [0.002, 0.005]})
    )
    assert {t.key for t in plan_tasks(spec_m, fake_run)} == {t.key for t in a}
    assert {t.key for t in plan_tasks(spec)}.isdisjoint(t.key for t in a)


# ----------------------------------------------------------------------------------------------------------
# Runs, failures and the summary
# ----------------------------------------------------------------------------------------------------------
def test_process_pool_campaign_failures_and_summary(tmp_path):
    spec = _spec(tmp_path, grid={"epsilon": [2, 5]}, overrides={"planner.raise_seeds": [1]})
    best = {"case1": 16.0}
    res = _run(tmp_path, spec, best_known=best)
    assert res.executed == 8 and res.reused == 0
    assert len(res.records) == 8
    failed = [r for r in res.records if not r.ok]
    assert [r.seed for r in failed] == [1, 1]
    err = failed[0].error
    assert err["type"] == "taccs.errors.PlanningError"
    assert err["constraint"] == "clearance"
    assert "no collision-free motion for seed 1" in err["message"]
    assert "Traceback" in err["traceback"]
    assert (failed[0].run_dir / "failure.json").is_file()

    rows = res.summary
    assert [(r["case"], r["method"], r["point"]) for r in rows] == [
        ("case1", "bilayer", "distance.epsilon=2"),
        ("case1", "bilayer", "distance.epsilon=5"),
    ]
    row = rows[1]
    assert (row["runs"], row["ok"], row["failed"]) == (4, 3, 1)
    assert row["success_rate_pct"] == 75.0
    assert row["distance.epsilon"] == 5
    walls = np.array([1.0, 3.0, 4.0])  # seeds 0, 2, 3
    assert math.isclose(row["wall_mean_s"], walls.mean(), abs_tol=STAT_TOL)
    assert math.isclose(row["wall_std_s"], walls.std(ddof=0), abs_tol=STAT_TOL)  # population, as the paper
    assert math.isclose(row["wall_cv_pct"], 100 * walls.std() / walls.mean(), abs_tol=1e-9)
    f = 14.0 + 0.1 * np.array([0, 2, 3]) + 5.0 + 0.8
    assert math.isclose(row["F_mean"], f.mean(), abs_tol=1e-9)
    assert math.isclose(row["F_best"], f.min(), abs_tol=1e-9)
    assert math.isclose(row["gap_best_pct"], 100 * (f.min() - 16.0) / 16.0, abs_tol=1e-9)
    assert row["failures"] == "PlanningError[clearance] x1"
    assert "PlanningError" in (tmp_path / "out" / "failures.csv").read_text()
    assert "distance.epsilon=5" in (tmp_path / "out" / "summary.csv").read_text()
    assert "t_mu[s]" in format_table(rows)

    # The records on disk say the same; a rerun skips everything (failures are results too) ...
    assert [r.key for r in load_records(tmp_path / "out")] == [r.key for r in res.records]
    again = _run(tmp_path, spec)
    assert again.executed == 0 and again.reused == 8
    # ... unless asked to retry them.
    retry = _run(tmp_path, spec, retry_failed=True)
    assert retry.executed == 2


def test_resume_runs_only_what_is_missing(tmp_path):
    spec = _spec(tmp_path)
    first = _run(tmp_path, spec)
    assert first.executed == 4
    store = ResultStore(tmp_path / "out")
    by_seed = {r.seed: r for r in first.records}
    (by_seed[1].run_dir / "plan.json").unlink()  # as if killed before the result was written
    for f in by_seed[3].run_dir.iterdir():
        f.unlink()
    by_seed[3].run_dir.rmdir()
    before = (by_seed[0].run_dir / "plan.json").stat().st_mtime_ns
    second = _run(tmp_path, spec)
    assert second.executed == 2
    assert sorted(r.seed for r in second.records if not r.reused) == [1, 3]
    assert all(store.status(r.key) == "ok" for r in second.records)
    assert (by_seed[0].run_dir / "plan.json").stat().st_mtime_ns == before


def test_atomic_write_leaves_no_partial_file(tmp_path, monkeypatch):
    target = tmp_path / "runs" / "k" / "plan.json"

    def boom(src, dst):  # noqa: ANN001, ANN202 - killed between writing and renaming
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(KeyboardInterrupt):
        atomic_write_text(target, '{"format": "taccs.plan/1"}')
    assert not target.exists()
    assert list(target.parent.iterdir()) == []


def test_killed_campaign_resumes(tmp_path):
    """Kill a campaign (and its workers) mid-way: finished runs stay, the killed ones left no result file."""
    log, block = tmp_path / "log.txt", tmp_path / "block"
    block.touch()
    overrides = {"planner.block_seeds": [2, 3], "planner.block_file": str(block), "planner.log": str(log)}
    spec = _spec(tmp_path, overrides=overrides)
    spec_file = tmp_path / "spec.json"
    spec_file.write_text(json.dumps(spec))
    out = tmp_path / "out"
    code = (
        f"import json, sys; sys.path.insert(0, {str(Path(__file__).parent)!r}); import test_campaign as t; "
        "from taccs.campaign import run_campaign; "
        f"run_campaign(json.load(open({str(spec_file)!r})), out={str(out)!r}, run_fn=t.fake_run, workers=2, "
        "progress=False)"
    )
    child = subprocess.Popen([sys.executable, "-c", code], start_new_session=True)
    try:
        deadline = time.monotonic() + KILL_WAIT_S
        while time.monotonic() < deadline:
            started = log.read_text().count("\n") if log.is_file() else 0
            if len(list(out.glob("runs/*/plan.json"))) == 2 and started == 4:
                break
            time.sleep(0.05)
        else:
            pytest.fail("the child campaign did not reach its blocked runs")
    finally:
        os.killpg(child.pid, signal.SIGKILL)  # the child, its pool and its forkserver: one session we started
        child.wait()
    store = ResultStore(out)
    settings = sorted(out.glob("runs/*/settings.json"))
    assert len(settings) == 4
    assert sorted(str(store.status(p.parent.name)) for p in settings) == ["None", "None", "ok", "ok"]
    assert not list(out.glob("runs/*/.*.tmp"))

    log.unlink()
    block.unlink()  # the same spec again, and the runs no longer block
    res = run_campaign(spec, out=out, run_fn=fake_run, workers=2, progress=False)
    assert res.executed == 2
    assert sorted(r.seed for r in res.records if not r.reused) == [2, 3]
    assert sorted(log.read_text().split()[2::3]) == ["2", "3"]
    assert all(r.ok for r in res.records)


def test_worker_that_dies_is_recorded_and_others_finish(tmp_path):
    spec = _spec(tmp_path, overrides={"planner.exit_seeds": [2]})
    res = _run(tmp_path, spec, workers=2)
    by_seed = {r.seed: r for r in res.records}
    assert [s for s, r in by_seed.items() if r.ok] == [0, 1, 3]
    err = by_seed[2].error
    assert err["killed_worker"] and err["kills"] == 2
    assert "BrokenProcessPool" in err["type"]
    assert "killed its worker process 2 time(s)" in err["reason"]
    assert res.summary[0]["failures"] == "BrokenProcessPool(killed worker) x1"


def test_dask_local_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    spec = _spec(tmp_path, seeds=[0, 1, 2], overrides={"planner.raise_seeds": [1]})
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
        ) as c,
        distributed.Client(c) as client,
    ):
        res = _run(tmp_path, spec, scheduler=client)
    assert res.executed == 3
    assert [r.ok for r in res.records] == [True, False, True]
    assert res.records[1].error["constraint"] == "clearance"
    # The same runs on the process pool are already done: the back end is not part of a run's identity.
    assert _run(tmp_path, spec).executed == 0


def test_cli_main_smoke(tmp_path, capsys, monkeypatch):
    import taccs.campaign.runner as runner

    monkeypatch.setattr(runner, "default_run", fake_run)  # keep the CLI test independent of the planner
    spec_file = tmp_path / "s.json"
    spec_file.write_text(json.dumps(_spec(tmp_path, seeds=[0, 1])))
    assert cli_main([str(spec_file), "--workers", "1", "--out", str(tmp_path / "o"), "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "case1" in out and "2 runs (2 run now, 0 reused), 0 failed" in out


def test_summarize_without_successes():
    class R:  # noqa: D401 - a minimal record
        case, method, point, point_label, ok, seed, key = "case1", "single", {}, "default", False, 0, "k"
        wall_time = iterations = F = math.nan
        error = {"type": "taccs.errors.PlanningError", "constraint": "T_max", "message": "m"}

    row = summarize([R()], {"case1": 15.0})[0]
    assert (
        row["success_rate_pct"] == 0.0 and math.isnan(row["wall_mean_s"]) and math.isnan(row["gap_best_pct"])
    )
    assert row["failures"] == "PlanningError[T_max] x1"


# ----------------------------------------------------------------------------------------------------------
# The real planner
# ----------------------------------------------------------------------------------------------------------
def test_real_planner_case1_two_seeds(tmp_path):
    pytest.importorskip("taccs.planning.api")
    spec = load_spec(REPO / "configs" / "campaigns" / "smoke.yaml")
    res = run_campaign(spec, out=tmp_path / "out", workers=2, progress=False)
    assert res.executed == len(res.records) == 2
    for r in res.records:
        assert r.ok, r.error
        plan = r.load_plan()
        assert plan.seed == r.seed and plan.method == r.method
        assert math.isclose(plan.F, r.F)
        assert r.to_run_record().F == r.F
    assert res.summary[0]["success_rate_pct"] == 100.0


def test_dask_local_cluster_worker_death(tmp_path):
    """``scheduler="local"``: a process LocalCluster; a run that kills its worker twice is KilledWorker."""
    pytest.importorskip("distributed")
    spec = _spec(tmp_path, seeds=[0, 1], overrides={"planner.exit_seeds": [1]})
    res = _run(tmp_path, spec, scheduler="local", workers=1)
    assert [r.ok for r in res.records] == [True, False]
    err = res.records[1].error
    assert err["killed_worker"] and "KilledWorker" in err["type"]


@pytest.mark.parametrize(
    "doc",
    [
        {"case1": 14.5, "case2": 15.5},
        {"format": "taccs.best_known/1", "search": {"n": 2}, "cases": {"case1": {"F": 14.5, "T": 4.0}}},
    ],
)
def test_load_best_known_formats(tmp_path, doc):
    from taccs.campaign import load_best_known

    path = tmp_path / "best.json"
    path.write_text(json.dumps(doc))
    assert load_best_known(path)["case1"] == 14.5


def test_proportion_override_uses_the_feasible_space_box():
    from taccs.planning.feasible_space import box_fraction, sample_feasible_space

    n, p = 5000, 0.7
    case = load_case(CASE1)
    new, _ = apply_overrides(case, {"feasible.proportion": p, "feasible.n_samples": n, "feasible.seed": 3})
    np.testing.assert_array_equal(new.bounds[3:], case.bounds[3:])  # the angles keep the case's ranges
    space = sample_feasible_space(
        case.robot, case.target, n, seed=3, joint_lower=case.joint_lower, joint_upper=case.joint_upper
    )
    assert box_fraction(space.points[:, :3], new.bounds[:3]) >= p
