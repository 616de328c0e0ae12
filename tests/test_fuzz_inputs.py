"""Property: a mutated case file, campaign spec or plan file gives a valid object or taccs' own error.

Hypothesis mutates valid files at random (a value replaced by junk of any type, a key deleted or added, a
list truncated or nested, bytes flipped in the text) and asserts that loading either succeeds or raises a
:class:`taccs.errors.TaccsError`, never another exception, within a per-example deadline.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from taccs.campaign.spec import load_spec
from taccs.case import Case, load_case
from taccs.errors import TaccsError
from taccs.planning.result import Plan, load_plan

ROOT = Path(__file__).resolve().parents[1]
CASE1 = ROOT / "configs" / "case1.yaml"
PLAN = ROOT / "tests" / "data" / "hostile" / "plan_valid.json"
SPEC = ROOT / "configs" / "campaigns" / "smoke.yaml"
CASE_DOC = yaml.safe_load(CASE1.read_text())
PLAN_DOC = json.loads(PLAN.read_text())
SPEC_DOC = yaml.safe_load(SPEC.read_text())
SPEC_DOC["cases"] = [str(CASE1)]

FUZZ = settings(
    max_examples=120,
    deadline=3000,  # ms per example: a load must never hang or grind
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
    derandomize=True,  # the same examples on every run (CI-stable); the corpus grows with max_examples
)

junk = st.recursive(
    st.one_of(
        st.none(),
        st.booleans(),
        st.integers(min_value=-(10**30), max_value=10**30),
        st.floats(allow_nan=True, allow_infinity=True),
        st.sampled_from([0, -1, 1e-12, 1e12, 2**64, "mm", "deg", "", "nan", "1e-3", "box", "cylinder"]),
        st.text(max_size=12),
    ),
    lambda inner: st.one_of(
        st.lists(inner, max_size=14), st.dictionaries(st.text(max_size=6), inner, max_size=4)
    ),
    max_leaves=20,
)


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    out = [prefix]
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, (*prefix, i))
    return out


def _parent(doc: Any, path: tuple) -> Any:
    for key in path[:-1]:
        doc = doc[key]
    return doc


@st.composite
def mutated(draw: st.DrawFn, original: Any) -> Any:
    doc = copy.deepcopy(original)
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p in _paths(doc) if p]
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent, key = _parent(doc, path), path[-1]
        op = draw(st.sampled_from(["replace", "delete", "add", "wrap", "truncate", "scale"]))
        value = parent[key]
        if op == "replace":
            parent[key] = draw(junk)
        elif op == "delete":
            del parent[key]
        elif op == "add" and isinstance(parent, dict):
            parent[draw(st.text(min_size=1, max_size=8))] = draw(junk)
        elif op == "wrap":
            parent[key] = [value]
        elif op == "truncate" and isinstance(value, list):
            parent[key] = value[: draw(st.integers(0, max(0, len(value) - 1)))]
        elif op == "scale" and isinstance(value, int | float) and not isinstance(value, bool):
            parent[key] = value * draw(st.sampled_from([-1.0, 0.0, 1e-9, 1e9, math.inf, math.nan]))
    return doc


@pytest.fixture(scope="module")
def workdir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


@pytest.fixture(scope="module")
def case1() -> Case:
    return load_case(CASE1)


@FUZZ
@given(doc=mutated(CASE_DOC))
def test_mutated_case_files_load_or_raise_taccs_errors(workdir: Path, doc: Any) -> None:
    path = workdir / "case.yaml"
    try:
        path.write_text(yaml.safe_dump(doc, allow_unicode=True))
    except yaml.YAMLError:
        return  # not representable as YAML: nothing to load
    try:
        case = load_case(path, load_robot=False)
    except TaccsError:
        return
    assert isinstance(case, Case) and len(case.q_start) == 12


@FUZZ
@given(data=st.data())
def test_byte_level_mutations_of_case_text_load_or_raise_taccs_errors(
    workdir: Path, data: st.DataObject
) -> None:
    text = bytearray(CASE1.read_bytes())
    for _ in range(data.draw(st.integers(1, 4))):
        i = data.draw(st.integers(0, len(text) - 1))
        op = data.draw(st.sampled_from(["flip", "insert", "delete"]))
        byte = data.draw(st.sampled_from([*b"{}[]:-,&*!|>'\"#\t\n 0123456789.e", 0x00, 0xFF, 0xC3]))
        if op == "flip":
            text[i] = byte
        elif op == "insert":
            text.insert(i, byte)
        else:
            del text[i]
    path = workdir / "case_bytes.yaml"
    path.write_bytes(bytes(text))
    try:
        assert isinstance(load_case(path, load_robot=False), Case)
    except TaccsError:
        pass


@settings(FUZZ, max_examples=60)
@given(doc=mutated(SPEC_DOC))
def test_mutated_campaign_specs_load_or_raise_taccs_errors(workdir: Path, doc: Any) -> None:
    path = workdir / "spec.yaml"
    try:
        path.write_text(yaml.safe_dump(doc, allow_unicode=True))
    except yaml.YAMLError:
        return
    try:
        spec = load_spec(path)
        spec.points()
    except TaccsError:
        pass


@settings(FUZZ, max_examples=80)
@given(doc=mutated(PLAN_DOC))
def test_mutated_plan_files_load_or_raise_taccs_errors(workdir: Path, case1: Case, doc: Any) -> None:
    path = workdir / "plan.json"
    try:
        path.write_text(json.dumps(doc))
    except (TypeError, ValueError):
        return
    try:
        plan = load_plan(path, case=case1)
    except TaccsError:
        return
    assert isinstance(plan, Plan) and plan.verification.verified
