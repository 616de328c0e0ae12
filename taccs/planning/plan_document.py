"""A plan file as a JSON document: read strictly, then the type and finiteness of every field.

These are the checks ``file``, ``format`` and ``finite`` of :mod:`taccs.planning.verify`; the physical
checks that follow them need the :class:`~taccs.planning.result.Plan` built from the checked document.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from taccs._messages import short_repr
from taccs.errors import PlanFileError
from taccs.settings import METHOD_NAMES

__all__ = ["MAX_HISTORY", "read_document", "verify_document"]

#: Longest PSO history per layer accepted (a typing slip, not a real run, beyond this).
MAX_HISTORY = 1_000_000
_HEX = set("0123456789abcdef")
_METHODS = METHOD_NAMES


def _fail(source: str, check: str, message: str) -> None:
    raise PlanFileError(f"{source}: {message}", path=source, check=check)


# ---------------------------------------------------------------------------------------------- the file
def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise ValueError(f"key {k!r} is given twice in one object")
        out[k] = v
    return out


def read_document(path: str | Path) -> dict[str, Any]:
    """The plan file's JSON object, read strictly.

    Raises:
        PlanFileError: ``check="file"``: unreadable, too large, not UTF-8, not JSON, a duplicate key, too
            deep.
    """
    from taccs.case import MAX_FILE_BYTES

    p = Path(path)
    src = str(p)
    try:
        size = p.stat().st_size
        if size > MAX_FILE_BYTES:
            _fail(
                src,
                "file",
                f"the plan file is {size / 2**20:.0f} MiB; at most {MAX_FILE_BYTES / 2**20:.0f} MiB",
            )
        data = p.read_bytes()
    except OSError as exc:
        _fail(src, "file", f"cannot read the plan file: {exc.strerror or exc}")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        _fail(src, "file", f"not a text file: byte {exc.start} is not UTF-8 (is this a binary file?)")
    try:
        doc = json.loads(text, object_pairs_hook=_no_duplicates)
    except RecursionError:
        _fail(src, "file", "not valid JSON: nested too deeply")
    except json.JSONDecodeError as exc:
        _fail(src, "file", f"not valid JSON (line {exc.lineno}, column {exc.colno}): {exc.msg}")
    except ValueError as exc:  # duplicate key, or an integer too long to convert
        _fail(src, "file", f"not a valid plan: {exc}")
    if not isinstance(doc, dict):
        _fail(src, "format", f"expected a JSON object, got {type(doc).__name__}")
    return doc


# ------------------------------------------------------------------------------------------------ format
class _Doc:
    """Typed access to the document; every accessor fails with the field's path."""

    def __init__(self, doc: dict[str, Any], source: str) -> None:
        self.doc, self.source = doc, source

    def fail(self, field_path: str, message: str, check: str = "format") -> None:
        _fail(self.source, check, f"field {field_path}: {message}")

    def get(self, path: str, required: bool = True) -> Any:
        node: Any = self.doc
        for part in path.split("."):
            if not isinstance(node, dict):
                self.fail(path, f"expected an object above {part!r}, got {type(node).__name__}")
            if part not in node:
                if not required:
                    return None
                self.fail(path, "missing")
            node = node[part]
        return node

    def text(self, path: str, optional: bool = False) -> str | None:
        v = self.get(path)
        if v is None and optional:
            return None
        if not isinstance(v, str) or len(v) > 4096:
            self.fail(path, f"must be a string{' or null' if optional else ''}, got {short_repr(v)}")
        return v

    def number(self, path: str, finite: bool = True, allow_inf: bool = False) -> float:
        v = self.get(path)
        if isinstance(v, str) and v in ("inf", "-inf", "nan"):  # Plan.to_json writes non-finite as text
            v = float(v)
        if isinstance(v, bool) or not isinstance(v, int | float):
            self.fail(path, f"must be a number, got {short_repr(v)}")
        if isinstance(v, int) and abs(v) > 2**63:
            self.fail(path, f"must be a number of sensible size, got {v.bit_length()} bits")
        v = float(v)
        if finite and not (math.isfinite(v) or (allow_inf and v == math.inf)):
            self.fail(path, f"must be finite, got {v}", check="finite")
        return v

    def integer(self, path: str, optional: bool = False) -> int | None:
        v = self.get(path)
        if v is None and optional:
            return None
        if isinstance(v, bool) or not isinstance(v, int) or abs(v) > 2**63:
            self.fail(path, f"must be an integer, got {short_repr(v)}")
        return int(v)

    def array(self, path: str, shape: tuple[int, ...]) -> np.ndarray:
        v = self.get(path)
        try:
            ok = _nested_numbers(v, shape)
        except RecursionError:
            ok = False
        if not ok:
            self.fail(path, f"must be numbers of shape {shape}, got {short_repr(v)}")
        a = np.array(v, dtype=float)
        if not np.isfinite(a).all():
            self.fail(path, "must be finite (NaN or inf found)", check="finite")
        return a


def _nested_numbers(v: Any, shape: tuple[int, ...]) -> bool:
    if not shape:
        return (
            isinstance(v, int | float)
            and not isinstance(v, bool)
            and (not isinstance(v, int) or abs(v) < 2**63)
        )
    return isinstance(v, list) and len(v) == shape[0] and all(_nested_numbers(x, shape[1:]) for x in v)


def verify_document(doc: dict[str, Any], source: str = "<plan>") -> dict[str, Any]:
    """Check the format and the type of every field of a plan document; return it normalised.

    The normalised document has the shape :meth:`Plan.from_dict` reads (non-finite clearances as floats).

    Raises:
        PlanFileError: ``check="format"`` or ``"finite"``, naming the field.
    """
    from taccs.planning.result import FORMAT_MOTION, FORMATS, FRAME2_POSE_NAMES
    from taccs.trajectory.motion import Motion

    d = _Doc(doc, source)
    fmt = doc.get("format")
    if fmt not in FORMATS:
        _fail(
            source,
            "format",
            f"not a taccs plan (format {short_repr(fmt)}, expected one of {', '.join(FORMATS)})",
        )
    out: dict[str, Any] = {"format": fmt}
    if fmt == FORMAT_MOTION:
        try:
            motion = Motion.from_dict(d.get("motion"))
        except (ValueError, TypeError) as exc:
            d.fail("motion", str(exc))
        if not all(np.all(np.isfinite(s.q_from)) and np.isfinite(s.duration) for s in motion.segments):
            d.fail("motion", "every segment must be finite", check="finite")
        out["motion"] = doc["motion"]
    out["robot"] = {
        "name": d.text("robot.name"),
        "urdf": d.text("robot.urdf", optional=True),
        "sha256": d.text("robot.sha256", optional=True),
    }
    out["case"] = {
        "name": d.text("case.name"),
        "path": d.text("case.path", optional=True),
        "sha256": d.text("case.sha256", optional=True),
    }
    for key in ("robot.sha256", "case.sha256"):
        sha = d.get(key)
        if sha is not None and (len(sha) != 64 or not set(sha) <= _HEX):
            d.fail(key, f"must be 64 hexadecimal digits, got {short_repr(sha)}")
    method = d.text("method")
    if method not in _METHODS:
        d.fail("method", f"must be one of {', '.join(_METHODS)}, got {short_repr(method)}")
    out["method"] = method
    seed = d.integer("seed", optional=True)
    if seed is not None and seed < 0:
        d.fail("seed", f"must be >= 0 or null, got {seed}")
    out["seed"] = seed
    out["q_start"] = d.array("q_start", (12,)).tolist()
    out["q_target"] = d.array("q_target", (12,)).tolist()
    for key in ("T_A1", "T_A2"):
        out[key] = d.number(key)
        if out[key] < 0:
            d.fail(key, f"must be >= 0 s, got {out[key]:g}")
    for key in ("objective", "F", "path_length", "v_max", "a_max", "wall_time"):
        out[key] = d.number(key)
    out["min_clearance"] = d.number("min_clearance")
    out["min_clearance_exact"] = d.number("min_clearance_exact")
    out["min_self_distance"] = d.number("min_self_distance", allow_inf=True)
    for key in ("min_clearance_pair", "min_clearance_exact_pair"):
        v = d.get(key)
        if v is not None and not (isinstance(v, list) and len(v) == 2 and all(isinstance(s, str) for s in v)):
            d.fail(key, f"must be null or two names [part, obstacle], got {short_repr(v)}")
        out[key] = v
    out["frame2_pose"] = d.array("frame2_pose", (6,)).tolist()
    names = d.get("frame2_pose_names")
    if names != list(FRAME2_POSE_NAMES):
        d.fail("frame2_pose_names", f"must be {list(FRAME2_POSE_NAMES)}, got {short_repr(names)}")
    out["frame2_pose_names"] = names
    branch = d.get("branch")
    if not (
        isinstance(branch, list) and len(branch) == 2 and all(_is_int(b) and 0 <= b < 64 for b in branch)
    ):
        d.fail("branch", f"must be two IK branch slots, got {short_repr(branch)}")
    out["branch"] = branch
    for key in ("objectives", "history", "iterations", "settings", "versions"):
        if not isinstance(d.get(key), dict):
            d.fail(key, f"must be an object, got {short_repr(d.get(key))}")
    objectives = {}
    for layer, terms in doc["objectives"].items():
        if not isinstance(terms, dict):
            d.fail(f"objectives.{layer}", f"must be an object, got {short_repr(terms)}")
        objectives[layer] = {k: d.number(f"objectives.{layer}.{k}", finite=False) for k in terms}
    out["objectives"] = objectives
    history = {}
    for layer, values in doc["history"].items():
        if not isinstance(values, list) or len(values) > MAX_HISTORY:
            d.fail(f"history.{layer}", f"must be a list of at most {MAX_HISTORY} values")
        vals = []
        for i, x in enumerate(values):
            if isinstance(x, str) and x in ("inf", "-inf", "nan"):
                x = float(x)
            if (
                isinstance(x, bool)
                or not isinstance(x, int | float)
                or (isinstance(x, int) and abs(x) > 2**63)
            ):
                d.fail(f"history.{layer}[{i}]", f"must be a number, got {short_repr(x)}")
            vals.append(float(x))
        history[layer] = vals
    out["history"] = history
    iterations = {}
    for layer in doc["iterations"]:
        iterations[layer] = d.integer(f"iterations.{layer}")
    out["iterations"] = iterations
    out["restarts"] = d.integer("restarts")
    out["versions"] = doc["versions"]
    # The recorded case settings the physical checks need (make_plan always writes them).
    s = {
        "target_T_3_in_1": d.array("settings.case.target_T_3_in_1", (4, 4)),
        "joint_lower": d.array("settings.case.joint_lower", (12,)),
        "joint_upper": d.array("settings.case.joint_upper", (12,)),
        "v_max": d.array("settings.case.v_max", (12,)),
        "a_max": d.array("settings.case.a_max", (12,)),
        "T_max": d.number("settings.case.T_max"),
        "clearance_threshold": d.number("settings.case.clearance_threshold"),
    }
    out["settings"] = doc["settings"]
    out["_checked_settings"] = s
    return out


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)
