"""The ``taccs`` command: subcommands, summary in Table 4's units, exit codes and messages."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from taccs.cli import EXIT_BAD_INPUT, EXIT_OK, EXIT_PLANNING_FAILED, main
from taccs.planning.result import load_plan

REPO = Path(__file__).resolve().parents[1]
CASE1 = REPO / "configs" / "case1.yaml"


def test_plan_writes_json_and_summary(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "plan.json"
    code = main(["plan", str(CASE1), "--method", "bilayer", "--seed", "0", "--json", str(out)])
    captured = capsys.readouterr()
    assert code == EXIT_OK
    for unit in ("mm", "deg", "deg/s", "deg/s^2", " s"):
        assert unit in captured.out
    assert "layer1" in captured.err and "iteration" in captured.err  # progress display on stderr
    plan = load_plan(out)
    assert plan.method == "bilayer" and plan.seed == 0


def test_plan_html_calls_viewer(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import taccs.viz

    calls = []

    def fake_replay(plan, html=None, **kwargs):  # noqa: ANN001, ANN003, ANN202
        calls.append((plan, html))
        return str(html)

    monkeypatch.setattr(taccs.viz, "replay", fake_replay, raising=False)
    code = main(["plan", str(CASE1), "--seed", "0", "--quiet", "--html", str(tmp_path / "r.html")])
    assert code == EXIT_OK
    # the viewer writes a temporary file beside the output, which then replaces it atomically
    assert len(calls) == 1 and Path(calls[0][1]).parent == tmp_path and (tmp_path / "r.html").is_file()
    assert not list(tmp_path.glob(".r.html.*"))


def test_bad_case_file_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["plan", str(REPO / "tests" / "data" / "missing_field.yaml"), "--quiet"])
    assert code == EXIT_BAD_INPUT
    assert "missing_field.yaml" in capsys.readouterr().err


def test_missing_file_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan", str(tmp_path / "nope.yaml"), "--quiet"]) == EXIT_BAD_INPUT
    assert "nope.yaml" in capsys.readouterr().err
    assert main(["replay", str(tmp_path / "nope.json")]) == EXIT_BAD_INPUT


def test_infeasible_case_exits_3(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = CASE1.read_text().replace("clearance_threshold: 50", "clearance_threshold: 5000")
    assert "clearance_threshold: 5000" in text
    bad = tmp_path / "huge_threshold.yaml"
    bad.write_text(text)
    code = main(["plan", str(bad), "--quiet"])
    err = capsys.readouterr().err
    assert code == EXIT_PLANNING_FAILED
    assert "planning failed (constraint: target_clearance)" in err  # a pre-check (issue 10)


def test_replay_and_show_call_viewer(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import numpy as np

    import taccs.planning.api as api
    import taccs.viz

    plan_path = api.plan(CASE1, seed=0).to_json(tmp_path / "plan.json")
    seen = {}

    def fake_replay(plan, html=None, **kwargs):  # noqa: ANN001, ANN003, ANN202
        # The CLI hands the viewer the file itself, so that the viewer's own checks name it.
        seen["replay"] = (json.loads(Path(plan).read_text())["method"], html)
        return str(html)

    def fake_show(case, q=None, html=None, **kwargs):  # noqa: ANN001, ANN003, ANN202
        seen["show"] = (case.name, q, html)
        return str(html)

    monkeypatch.setattr(taccs.viz, "replay", fake_replay, raising=False)
    monkeypatch.setattr(taccs.viz, "show", fake_show, raising=False)
    assert main(["replay", str(plan_path), "--html", str(tmp_path / "r.html")]) == EXIT_OK
    assert seen["replay"][0] == "direct" and Path(seen["replay"][1]).parent == tmp_path
    assert (tmp_path / "r.html").is_file()
    q_deg = ["0", "30", "-40", "0", "60", "0", "0", "0", "0", "0", "0", "0"]
    assert main(["show", str(CASE1), "--q", *q_deg, "--html", str(tmp_path / "s.html")]) == EXIT_OK
    name, q, html = seen["show"]
    assert name == "case1" and Path(html).parent == tmp_path and (tmp_path / "s.html").is_file()
    np.testing.assert_allclose(q, np.radians([float(v) for v in q_deg]))


def test_bad_arguments_exit_2() -> None:
    with pytest.raises(SystemExit) as info:
        main(["plan", str(CASE1), "--method", "fastest"])
    assert info.value.code == EXIT_BAD_INPUT


def test_module_entry_point_runs() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "taccs.cli", "--help"], capture_output=True, text=True, check=False
    )
    assert out.returncode == 0 and "plan" in out.stdout and "replay" in out.stdout and "show" in out.stdout
