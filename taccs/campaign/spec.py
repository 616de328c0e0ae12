"""Campaign specs: which cases, methods, seeds and parameter points to run (issue 6).

A spec is YAML; override values are in the units the spec states, like a case file's::

    name: table3
    description: free text                        # optional
    units: {length: mm, angle: deg, time: s}      # units of the override values below
    cases: [../case1.yaml, ../case2.yaml]         # case files, relative to this spec file
    methods: [single, bilayer]                    # planner methods (taccs.planning.api.plan's ``method``)
    seeds: {start: 0, count: 30}                  # or a list: [0, 1, 2]
    overrides: {pso.layer1.max_iter: 200}         # optional: applied to every run
    grid:                                         # optional: the cartesian product gives the parameter points
      pso.layer1.w: [0.6, 0.8, 1.0]
      epsilon: [2, 5]
    best_known: ../../results/best_known.json     # optional: {"case1": F, "case2": F}, relative to the spec

Override keys and their units are :mod:`taccs.campaign.overrides`' (:data:`OVERRIDE_KEYS`, :data:`ALIASES`).
Values are converted to SI on load; unknown fields or keys, a key given twice (alias and canonical), or a
value of the wrong shape raise :class:`CampaignSpecError` naming the spec file and the key.
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from taccs.campaign.errors import CampaignSpecError
from taccs.campaign.overrides import (
    ALIASES,
    FEASIBLE_DEFAULTS,
    OVERRIDE_KEYS,
    _number,
    canonical_key,
    convert_overrides,
)
from taccs.case.schema import ANGLE_UNITS, LENGTH_UNITS, TIME_UNITS
from taccs.case.strict_yaml import YamlInputError, read_yaml
from taccs.data import find_spec
from taccs.settings import METHOD_NAMES

__all__ = [
    "ALIASES",
    "FEASIBLE_DEFAULTS",
    "OVERRIDE_KEYS",
    "CampaignSpec",
    "CampaignSpecError",
    "Point",
    "canonical_key",
    "convert_overrides",
    "load_spec",
]

#: Method names a spec may list (those of ``taccs.planning.api.plan``).
METHODS = METHOD_NAMES

#: Most seeds and runs a spec may ask for: beyond this a typing slip (count: 1e9) would fill the memory
#: with run records before the first run starts.
MAX_SEEDS = 100_000
MAX_RUNS = 1_000_000

_TOP_REQUIRED = ("name", "units", "cases", "methods", "seeds")
_TOP_OPTIONAL = ("description", "overrides", "grid", "best_known", "format")
SPEC_FORMAT = "taccs.campaign/1"


@dataclass(frozen=True)
class Point:
    """One parameter point of the grid.

    Attributes:
        given: grid key (canonical) -> value as written in the spec (spec units); empty for no grid.
        overrides: every override of the runs at this point (common + grid), canonical key -> SI value.
    """

    given: Mapping[str, Any]
    overrides: Mapping[str, Any]

    @property
    def label(self) -> str:
        """``"pso.layer1.w=0.8, distance.epsilon=5"``, or ``"default"`` for an empty grid."""
        if not self.given:
            return "default"
        return ", ".join(f"{k}={_fmt(v)}" for k, v in self.given.items())


@dataclass(frozen=True)
class CampaignSpec:
    """A loaded campaign spec (see the module docstring for the file format).

    Attributes:
        name: the campaign's name.
        path: the spec file (``None`` if built in code).
        cases: case files, absolute.
        methods: planner methods.
        seeds: the seeds, each run once per case x method x point.
        units: the units of the override values: ``{"length": .., "angle": .., "time": ..}``.
        overrides: common overrides, canonical key -> value in spec units.
        grid: grid key (canonical) -> list of values in spec units.
        best_known: the best-known-F JSON, absolute, or ``None``.
        description: free text.
    """

    name: str
    path: Path | None
    cases: tuple[Path, ...]
    methods: tuple[str, ...]
    seeds: tuple[int, ...]
    units: Mapping[str, str] = field(default_factory=lambda: {"length": "mm", "angle": "deg", "time": "s"})
    overrides: Mapping[str, Any] = field(default_factory=dict)
    grid: Mapping[str, Sequence[Any]] = field(default_factory=dict)
    best_known: Path | None = None
    description: str = ""

    def points(self) -> list[Point]:
        """The parameter points: the cartesian product of the grid, in the spec's key order, SI overrides."""
        keys = list(self.grid)
        common = convert_overrides(self.overrides, self.units, self.path)
        out = []
        for values in itertools.product(*(self.grid[k] for k in keys)):
            given = dict(zip(keys, values, strict=True))
            out.append(
                Point(given=given, overrides={**common, **convert_overrides(given, self.units, self.path)})
            )
        return out

    @property
    def n_runs(self) -> int:
        """cases x methods x points x seeds."""
        return (
            len(self.cases)
            * len(self.methods)
            * len(self.seeds)
            * math.prod(len(v) for v in self.grid.values())
        )


def _fmt(value: Any) -> str:
    return json.dumps(value, separators=(",", ":")) if isinstance(value, list | dict) else f"{value}"


def _fail(message: str, path: Any, field: str | None = None) -> None:
    raise CampaignSpecError(message, path, field)


def _seeds(raw: Any, path: Any) -> tuple[int, ...]:
    if isinstance(raw, Mapping):
        if set(raw) != {"start", "count"}:
            _fail(
                f"must be a list of integers or {{start: .., count: ..}}, got keys {sorted(raw)}",
                path,
                "seeds",
            )
        start = _number(raw["start"], "seeds.start", path, integer=True)
        count = _number(raw["count"], "seeds.count", path, integer=True)
        if not 1 <= count <= MAX_SEEDS:
            _fail(
                f"must lie in [1, {MAX_SEEDS}] (each seed is a run record in memory), got {count}",
                path,
                "seeds.count",
            )
        if start < 0:
            _fail(f"must be >= 0, got {start}", path, "seeds.start")
        seeds = tuple(range(int(start), int(start) + int(count)))
    elif isinstance(raw, list) and raw:
        if len(raw) > MAX_SEEDS:
            _fail(f"at most {MAX_SEEDS} seeds, got {len(raw)}", path, "seeds")
        seeds = tuple(int(_number(s, f"seeds[{i}]", path, integer=True)) for i, s in enumerate(raw))
        if any(s < 0 for s in seeds):
            _fail(f"seeds must be >= 0, got {min(seeds)}", path, "seeds")
    else:
        _fail(f"must be a non-empty list of integers or {{start: .., count: ..}}, got {raw!r}", path, "seeds")
    if len(set(seeds)) != len(seeds):
        _fail(f"seeds repeat: {list(seeds)}", path, "seeds")
    return seeds


def _units(raw: Any, path: Any) -> dict[str, str]:
    known = {"length": LENGTH_UNITS, "angle": ANGLE_UNITS, "time": TIME_UNITS}
    if not isinstance(raw, Mapping) or set(raw) != set(known):
        _fail(f"must be {{length: .., angle: .., time: ..}}, got {raw!r}", path, "units")
    for kind, table in known.items():
        if not isinstance(raw[kind], str) or raw[kind] not in table:
            _fail(f"unknown {kind} unit {raw[kind]!r}; known: {', '.join(table)}", path, f"units.{kind}")
    return {k: str(raw[k]) for k in known}


def load_spec(source: str | Path | Mapping[str, Any], *, base: str | Path | None = None) -> CampaignSpec:
    """Load and validate a campaign spec.

    Args:
        source: a YAML file, or the parsed mapping of one.
        base: folder that relative case / best-known paths are resolved against; default the spec file's
            folder (the current directory for a mapping).

    Returns:
        The :class:`CampaignSpec` (case paths absolute; every override key checked and converted once).

    Raises:
        CampaignSpecError: unreadable YAML, a missing or unknown field, a missing case file, an unknown
            method or override key, repeated seeds, an empty grid axis.
    """
    path: Path | None = None
    if isinstance(source, Mapping):
        raw: Any = source
    else:
        if not isinstance(source, str | Path):
            raise CampaignSpecError(
                f"a campaign spec is a file, a shipped spec's name or a mapping, got {source!r}"
            )
        path = find_spec(source)
        try:
            raw = read_yaml(path, "campaign spec")
        except YamlInputError as exc:
            raise CampaignSpecError(exc.message, path, exc.field) from None
    root = Path(base) if base is not None else (path.parent if path is not None else Path.cwd())
    if not isinstance(raw, Mapping):
        _fail(f"must be a mapping, got {type(raw).__name__}", path)
    missing = [k for k in _TOP_REQUIRED if k not in raw]
    if missing:
        _fail(f"missing field(s) {', '.join(missing)}", path, missing[0])
    unknown = [k for k in raw if k not in _TOP_REQUIRED + _TOP_OPTIONAL]
    if unknown:
        _fail(f"unknown field(s) {', '.join(map(str, unknown))}", path, str(unknown[0]))
    if raw.get("format", SPEC_FORMAT) != SPEC_FORMAT:
        _fail(f"unknown format {raw['format']!r}; this taccs reads {SPEC_FORMAT!r}", path, "format")
    name = raw["name"]
    if not isinstance(name, str) or not name:
        _fail(f"must be a non-empty string, got {name!r}", path, "name")
    units = _units(raw["units"], path)

    if not isinstance(raw["cases"], list) or not raw["cases"]:
        _fail(f"must be a non-empty list of case files, got {raw['cases']!r}", path, "cases")
    cases = []
    for i, c in enumerate(raw["cases"]):
        if not isinstance(c, str) or not c or "\x00" in c:
            _fail(f"must be the path of a case file, got {c!r}", path, f"cases[{i}]")
        p = (root / c).resolve()
        if not p.is_file():
            _fail(f"no case file at {p}", path, f"cases[{i}]")
        cases.append(p)
    if len(set(cases)) != len(cases):
        _fail("a case file is listed twice", path, "cases")

    methods = raw["methods"]
    if not isinstance(methods, list) or not methods:
        _fail(f"must be a non-empty list, got {methods!r}", path, "methods")
    for i, m in enumerate(methods):
        if not isinstance(m, str) or m not in METHODS:
            _fail(f"unknown method {m!r}; known: {', '.join(METHODS)}", path, f"methods[{i}]")
    if len(set(methods)) != len(methods):
        _fail(f"a method is listed twice: {methods}", path, "methods")

    overrides = raw.get("overrides") or {}
    grid = raw.get("grid") or {}
    for fld, value in (("overrides", overrides), ("grid", grid)):
        if not isinstance(value, Mapping):
            _fail(f"must be a mapping of override keys, got {value!r}", path, fld)
    grid_c: dict[str, list[Any]] = {}
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            _fail(f"must be a non-empty list of values, got {values!r}", path, f"grid.{key}")
        ckey = canonical_key(key, path)
        if ckey in grid_c:
            _fail("given twice (as an alias and its canonical key)", path, f"grid.{ckey}")
        grid_c[ckey] = list(values)
        for v in values:  # each value checked now, not at run time
            convert_overrides({ckey: v}, units, path)
    over_c = {canonical_key(k, path): v for k, v in overrides.items()}
    if len(over_c) != len(overrides):
        _fail("an override is given twice (as an alias and its canonical key)", path, "overrides")
    both = sorted(set(over_c) & set(grid_c))
    if both:
        _fail(f"{', '.join(both)} is both a common override and a grid axis", path, both[0])
    convert_overrides(over_c, units, path)

    best = raw.get("best_known")
    if best is not None and (not isinstance(best, str) or not best or "\x00" in best):
        _fail(f"must be the path of a JSON file, got {best!r}", path, "best_known")
    best_path = None if best is None else (root / best).resolve()
    description = raw.get("description", "")
    if not isinstance(description, str):
        _fail(f"must be text, got {description!r}", path, "description")
    n_points = math.prod(len(v) for v in grid_c.values())
    n_runs = len(cases) * len(methods) * n_points * len(_seeds(raw["seeds"], path))
    if n_runs > MAX_RUNS:
        _fail(
            f"{n_runs} runs; at most {MAX_RUNS} (each run is a record in memory and a folder)", path, "grid"
        )
    return CampaignSpec(
        name=name,
        path=None if path is None else path.resolve(),
        cases=tuple(cases),
        methods=tuple(methods),
        seeds=_seeds(raw["seeds"], path),
        units=units,
        overrides=over_c,
        grid=grid_c,
        best_known=best_path,
        description=str(description).strip(),
    )
