"""Tables 3 and 4 and the figure helpers of Section 5, on synthetic planner records."""

from __future__ import annotations

import csv
import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from taccs.results.figures import plot_clearance, plot_iteration_curves, plot_joint_curves, plot_point_clouds
from taccs.results.tables import (
    PAPER_TABLE3,
    PAPER_TABLE4,
    TABLE3_COLUMNS,
    TABLE4_COLUMNS,
    TABLE4_PARAMETERS,
    RunRecord,
    gap_to_best,
    markdown_table,
    population_stats,
    record_from_plan,
    reduction,
    table3_rows,
    table4_rows,
    write_csv,
    write_markdown,
)

#: Agreement with numpy's statistics (floating-point reordering only).
STAT_TOLERANCE = 1e-9

#: The paper's printed percentages are rounded to 0.01 % from rounded inputs.
PAPER_PERCENT_TOLERANCE = 0.05


def _record(case: str, method: str, seed: int, wall: float, iters: int, F: float = 14.0) -> RunRecord:
    return RunRecord(
        case=case,
        method=method,
        seed=seed,
        wall_time=wall,
        iterations=iters,
        F=F,
        T=F - 10.0,
        path=10.0,
        v_max=math.radians(80.0),
        a_max=math.radians(100.0),
        frame2_pose=np.array([2.0, 0.5, 2.1, math.radians(90.0), math.radians(45.0), 0.0]),
        min_clearance=0.06,
        history={"layer1": [3.0, 2.5, 2.5]},
    )


@pytest.fixture
def records() -> list[RunRecord]:
    rng = np.random.default_rng(1)
    out = []
    for case in ("case1", "case2"):
        for method, scale in (("single", 5.0), ("bilayer", 1.0)):
            for seed in range(7):
                out.append(
                    _record(
                        case,
                        method,
                        seed,
                        scale * rng.uniform(0.5, 1.5),
                        int(rng.integers(20, 90)),
                        F=14.0 + rng.uniform(0.0, 2.0),
                    )  # fmt: skip
                )
    return out


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(min_value=0.01, max_value=1e4), min_size=1, max_size=40))
def test_population_stats_match_numpy(values):
    s = population_stats(values)
    x = np.asarray(values)
    assert s.n == x.size
    assert s.mean == pytest.approx(np.mean(x), rel=STAT_TOLERANCE)
    assert s.std == pytest.approx(np.std(x, ddof=0), rel=STAT_TOLERANCE, abs=1e-12)
    assert s.cv == pytest.approx(100.0 * np.std(x) / np.mean(x), rel=1e-7, abs=1e-9)


def test_population_stats_on_known_data():
    """Population (1/n) sigma as the paper defines it, not the sample (1/(n-1)) one."""
    s = population_stats([2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0])
    assert (s.mean, s.std, s.cv) == (5.0, 2.0, 40.0)


def test_population_stats_reject_empty_and_nan():
    with pytest.raises(ValueError, match="no values"):
        population_stats([])
    with pytest.raises(ValueError, match="non-finite"):
        population_stats([1.0, math.nan])


def test_reduction_reproduces_the_papers_table3_differences():
    """(mu_s - mu_b) / mu_s: 72.43 % and 63.64 % (Section 5); sigma 79.52 %, 82.53 %; c_v 25.68 %, 51.90 %."""
    expected = {"case1": (72.43, 79.52, 25.68), "case2": (63.64, 82.53, 51.90)}
    for case, values in expected.items():
        s, b = PAPER_TABLE3[case]["single"], PAPER_TABLE3[case]["bilayer"]
        for k in range(3):
            assert reduction(s[k], b[k]) == pytest.approx(values[k], abs=PAPER_PERCENT_TOLERANCE)


def test_paper_table4_f_is_t_plus_path():
    for case in PAPER_TABLE4.values():
        for v in case.values():
            assert v["F"] == pytest.approx(v["T"] + v["Path"], abs=0.011)


def test_gap_to_best():
    assert gap_to_best(15.0, 12.0) == pytest.approx(25.0)
    assert gap_to_best(12.0, 12.0) == 0.0


def test_table3_rows_columns_and_values(records):
    rows = table3_rows(records)
    assert [r["method"] for r in rows] == ["Single", "Bi-layer", "Difference (%)"] * 2
    for r in rows:
        assert set(r) == set(TABLE3_COLUMNS)
    single = [r.wall_time for r in records if r.case == "case1" and r.method == "single"]
    bilayer = [r.wall_time for r in records if r.case == "case1" and r.method == "bilayer"]
    assert rows[0]["time_mu_s"] == pytest.approx(np.mean(single), rel=STAT_TOLERANCE)
    assert rows[0]["time_sigma_s"] == pytest.approx(np.std(single), rel=STAT_TOLERANCE)
    assert rows[1]["time_cv_pct"] == pytest.approx(100 * np.std(bilayer) / np.mean(bilayer), rel=1e-7)
    assert rows[2]["time_mu_s"] == pytest.approx(
        100 * (np.mean(single) - np.mean(bilayer)) / np.mean(single), rel=1e-7
    )
    assert rows[0]["paper_mu_s"] == 145.54
    assert rows[2]["paper_mu_s"] == pytest.approx(72.43, abs=PAPER_PERCENT_TOLERANCE)
    assert rows[0]["runs"] == 7 and rows[0]["failed"] == 0
    with_failures = table3_rows(records, {("case1", "single"): 2, ("case1", "bilayer"): 1})
    assert [r["failed"] for r in with_failures[:3]] == [2, 1, 3]


def test_table4_rows_best_run_and_paper(records):
    rows = table4_rows(records)
    assert len(rows) == 2 * len(TABLE4_PARAMETERS)
    for r in rows:
        assert set(r) == set(TABLE4_COLUMNS)
    by = {(r["case"], r["parameter"]): r for r in rows}
    best_b = min(r.F for r in records if r.case == "case2" and r.method == "bilayer")
    best_s = min(r.F for r in records if r.case == "case2" and r.method == "single")
    assert by[("case2", "F")]["bilayer"] == pytest.approx(best_b)
    assert by[("case2", "F")]["difference1_pct"] == pytest.approx(100 * abs(best_s - best_b) / best_s)
    assert by[("case1", "dx")]["bilayer"] == pytest.approx(2000.0)
    assert by[("case1", "alpha")]["single"] == pytest.approx(90.0)
    assert by[("case1", "V_max")]["bilayer"] == pytest.approx(80.0)
    assert by[("case1", "dx")]["constraint"] == "[1500, 3000]"
    assert by[("case2", "dz")]["constraint"] == "[800, 1880]"
    assert by[("case1", "T")]["constraint"] == "<= 20"
    assert by[("case1", "F")]["paper_bilayer"] == 14.49
    assert by[("case1", "F")]["paper_difference1_pct"] == pytest.approx(3.21, abs=PAPER_PERCENT_TOLERANCE)
    assert math.isnan(by[("case1", "dx")]["difference1_pct"])
    own = table4_rows(records, bounds={"case1": {"dx": (1400.0, 3100.0)}})
    assert {(r["case"], r["parameter"]): r for r in own}[("case1", "dx")]["constraint"] == "[1400, 3100]"


def test_writers_round_trip(records, tmp_path):
    rows = table3_rows(records)
    path = write_csv(rows, tmp_path / "t3.csv", TABLE3_COLUMNS)
    with path.open() as fh:
        back = list(csv.DictReader(fh))
    assert list(back[0]) == list(TABLE3_COLUMNS)
    assert float(back[0]["time_mu_s"]) == pytest.approx(rows[0]["time_mu_s"])
    md = write_markdown(rows, tmp_path / "t3.md", TABLE3_COLUMNS, title="Table 3").read_text()
    lines = md.splitlines()
    assert lines[0] == "# Table 3"
    assert lines[2] == "| " + " | ".join(TABLE3_COLUMNS) + " |"
    assert len(lines) == 4 + len(rows)


def test_markdown_table_formats_and_names_missing_columns():
    text = markdown_table([{"a": 1.23456, "b": math.nan, "c": "x"}], ("a", "b", "c"), digits=3)
    assert text.splitlines()[2] == "| 1.235 | - | x |"
    with pytest.raises(KeyError, match="'b'"):
        markdown_table([{"a": 1.0}], ("a", "b"))


def test_record_from_plan_like_object():
    plan = SimpleNamespace(
        wall_time=0.8, iterations={"layer1": 30, "layer2_arm1": 20, "layer2_arm2": 18}, F=14.5, T=4.6,
        path_length=9.9, v_max=1.3, a_max=1.8, frame2_pose=np.zeros(6), min_clearance=0.07,
        history={"layer1": [2.0, 1.5]},
    )  # fmt: skip
    r = record_from_plan(plan, "case1", "bilayer", 4)
    assert r.iterations == 68 and r.F == 14.5 and r.path == 9.9 and r.seed == 4
    assert r.to_dict()["min_clearance_mm"] == pytest.approx(70.0)


def test_figures_are_written(tmp_path):
    t = np.linspace(0.0, 4.0, 50)
    p1 = plot_iteration_curves({"layer1": [3, 2, 2, 1.5], "single": [9, 8, 7]}, tmp_path / "it.png")
    d = 0.1 + 0.05 * np.sin(t)
    pairs = ["R2-O1"] * 25 + ["R12-O5"] * 25
    p2 = plot_clearance(
        {"bi-layer": (t, d, pairs, d - 0.01), "single": (t, d, [])}, 0.05, tmp_path / "cl.png"
    )
    q = np.outer(np.sin(t), np.ones(12))
    p3 = plot_joint_curves(t, q, q, q, 2.0, 3.0, tmp_path / "j.png", joint_limits=(-math.pi, math.pi))
    rng = np.random.default_rng(0)
    p4 = plot_point_clouds(
        rng.random((300, 3)), np.array([[0.1, 0.9]] * 3), tmp_path / "pc.png", ("x", "y", "z")
    )
    for p in (p1, p2, p3, p4):
        assert p.is_file() and p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
