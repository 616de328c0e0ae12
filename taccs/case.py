"""Case files: the environment, target, limits and solver settings of one planning problem.

A case file is YAML in the paper's units, stated in the file (``units: {length: mm, angle: deg, time: s}``);
:func:`load_case` validates it and returns a frozen :class:`Case` in SI (m, rad, s). The shipped cases are
``configs/case1.yaml`` and ``configs/case2.yaml`` (Table A1, Table 4 and the
decisions of docs/decisions.md).

Schema (every field required unless marked optional; lengths and angles in the file's units)::

    name: case1
    description: free text                              # optional
    units: {length: mm | m, angle: deg | rad, time: s}
    robot: urdf/taccs.urdf                              # optional (this default); relative to the case file's
                                                        # folder, else to the shipped data (taccs/data)
    obstacles:                                          # list; names unique, "capsule" reserved
      - {name: O1, kind: box, vertices: [[x, y, z], ...]}          # 8 vertices in Table A1's order, or
      - {name: P, kind: box, vertices: [...], faces: [[1, 2, 3], ...]}  # any convex polytope, 1-based loops
      - {name: O3, kind: cylinder, p1: [x, y, z], p2: [x, y, z], radius: r, n_edges: 12}  # n_edges optional
    capsule: {p1: [x, y, z], p2: [x, y, z], radius: r}  # docs/decisions.md, The capsule
    target:
      position: [x, y, z]                               # frame 3 origin in frame 1
      rotation: {rpy: [roll, pitch, yaw]}               # R = Rz(yaw) Ry(pitch) Rx(roll), as Eq. 2, or
      # rotation: {axis_angle: {axis: [ax, ay, az], angle: a}}
    start: {q: [q1, ..., q12]}                          # arm 1 J1-J6 then arm 2 J1-J6
    limits:
      joint_lower: -180        # a number for all 12 joints, or a list of 12
      joint_upper: 180
      v_max: 120               # angle / time
      a_max: 200               # angle / time^2
      T_max: 20                # time; T_A1 + T_A2 <= T_max
    bounds:                    # the six layer-1 variables of Eq. 2, [min, max] each
      {dx: [..], dy: [..], dz: [..], alpha: [..], beta: [..], gamma: [..]}
    distance: {clearance_threshold: 50, epsilon: 5, slice_spacing: 50}   # lengths
    objective: {energy: path, w1: 0.5, w2: 0.5, w_prime: 1.0}  # Eqs. 8, 12, 13; energy: a name of
                                                               # taccs.planning.objectives.ENERGY_TERMS
    pso:                       # one mapping per layer: layer1, layer2, single
      layer1: {w: .., phi: .., n_particles: .., c1: .., c2: .., tol: .., patience: .., max_iter: ..}

The PSO and objective mappings are the keyword arguments of ``taccs.planning.pso.PSOSettings`` and
``taccs.planning.objectives.ObjectiveSettings``: ``PSOSettings(**case.pso["layer1"])``.

Unknown keys are refused, so a misspelt field cannot be silently ignored, and so is a key given twice in
one mapping (YAML would silently keep the last). Every value is type- and range-checked before use; NaN and
inf are refused; settings that drive memory or time are bounded (:data:`INPUT_LIMITS`, with the reason in
each message; docs/decisions.md, Input bounds). Every error is a :class:`~taccs.errors.CaseFileError` naming
the file, the obstacle and the field (and the line, for YAML-level faults).

``load_case("case1")`` loads a shipped example by name (:func:`taccs.data.find_case`).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from taccs.data import DATA_DIR, find_case
from taccs.errors import CaseFileError
from taccs.obstacles import (
    DUPLICATE_TOL,
    BoxObstacle,
    CylinderObstacle,
    Obstacle,
    PolytopeDefect,
    box_from_validated,
    validate_boxes_fast,
    validate_polytope,
)
from taccs.problem import Problem
from taccs.settings import ObjectiveSettings, PlannerConfig, PSOSettings
from taccs.trajectory.energy import get_energy

#: The repository root (of a clone).
REPO_ROOT = Path(__file__).resolve().parents[1]
#: ``robot:`` when the file does not say: the shipped URDF (a relative path not found beside the case file
#: is resolved against the shipped data folder, :data:`taccs.data.DATA_DIR`).
DEFAULT_ROBOT = "urdf/taccs.urdf"
#: Joints of the two arms (arm 1 J1-J6, arm 2 J1-J6).
N_JOINTS = 12
#: The layer-1 variables of Eq. 2, in the order of :attr:`Case.bounds`' rows: three lengths, three angles.
VARIABLE_NAMES = ("dx", "dy", "dz", "alpha", "beta", "gamma")
_VARIABLE_IS_LENGTH = (True, True, True, False, False, False)

#: Known units and their SI factors.
LENGTH_UNITS = {"mm": 1e-3, "m": 1.0}
ANGLE_UNITS = {"deg": math.pi / 180.0, "rad": 1.0}
TIME_UNITS = {"s": 1.0}

#: PSO settings of one layer: name -> (type, lower bound, whether the bound is inclusive).
PSO_KEYS: dict[str, tuple[type, float, bool]] = {
    "w": (float, 0.0, True),  # inertia weight
    "phi": (float, 0.0, False),  # v_max of a variable = phi x its range (Section 5)
    "n_particles": (int, 1, True),  # Np
    "c1": (float, 0.0, True),
    "c2": (float, 0.0, True),
    "tol": (float, 0.0, False),  # stop when the best F changed by less than tol ...
    "patience": (int, 1, True),  # ... over this many successive iterations
    "max_iter": (int, 1, True),  # hard cap on iterations
}
PSO_LAYERS = ("layer1", "layer2", "single")
OBJECTIVE_KEYS = ("energy", "w1", "w2", "w_prime")

_TOP_REQUIRED = (
    "name",
    "units",
    "obstacles",
    "capsule",
    "target",
    "start",
    "limits",
    "bounds",
    "distance",
    "objective",
    "pso",
)
_TOP_OPTIONAL = ("description", "robot")


@dataclass(frozen=True)
class Limit:
    """An accepted range of a setting, in SI units, and why it is bounded (for the error message)."""

    lower: float
    upper: float
    why: str
    lower_inclusive: bool = True


#: Ranges of the settings that drive memory or time, or that no real case can need (SI units). A value
#: outside is refused with the bound and the reason (docs/decisions.md, Input bounds).
INPUT_LIMITS: dict[str, Limit] = {
    "epsilon": Limit(
        1e-4,
        0.5,
        "a cylindrical obstacle's prism has ceil(pi / acos(R / (epsilon + R))) edges, so memory and time "
        "grow without bound as epsilon shrinks",
    ),
    "slice_spacing": Limit(
        1e-3,
        10.0,
        "each robot cylinder is cut into circle slices this far apart (about 7,000 slices for the robot at "
        "1 mm); memory and time grow as 1 / spacing",
    ),
    "clearance_threshold": Limit(0.0, 10.0, "a clearance of more than 10 m leaves no workspace"),
    "T_max": Limit(
        0.0, 3600.0, "a motion of over an hour is a unit slip, and replays sample T x fps frames", False
    ),
    "n_particles": Limit(1, 10_000, "each PSO iteration solves the IK of every particle (64 branch pairs)"),
    "max_iter": Limit(1, 100_000, "the PSO's iteration cap bounds the run time"),
    "patience": Limit(1, 100_000, "a patience above the iteration cap never stops a run early"),
    "n_obstacles": Limit(0, 20_000, "every obstacle is a broad-phase entry checked along every motion"),
    "n_vertices": Limit(4, 1_000, "a polytope's faces are checked against every robot slice"),
    "n_faces": Limit(4, 1_000, "a polytope's faces are checked against every robot slice"),
    "n_edges": Limit(3, 1_000, "it is for reference only; more edges than this is a typing slip"),
    "coordinate": Limit(-1e4, 1e4, "the robot reaches about 7 m; a coordinate beyond 10 km is a unit slip"),
    "angle": Limit(-1e3, 1e3, "an angle beyond 1000 rad is a unit slip and loses precision"),
    "rate": Limit(0.0, 1e6, "a joint rate limit above 1e6 per second is a unit slip", False),
    "pso_coefficient": Limit(0.0, 100.0, "PSO weights and factors of this size make the swarm diverge"),
    "weight": Limit(0.0, 1e6, "objective weights are of order 1"),
}
#: Largest case / spec / plan file read [bytes]: 10,000 boxes in Table A1's layout take about 4 MB.
MAX_FILE_BYTES = 64 * 1024 * 1024
#: Longest name / description accepted (characters).
MAX_NAME_CHARS = 200
MAX_DESCRIPTION_CHARS = 20_000


class YamlInputError(Exception):
    """Internal: a file that cannot be read as strict YAML; ``field`` is the key at fault, if any.

    Converted to :class:`~taccs.errors.CaseFileError` by :func:`load_case` and to ``CampaignSpecError`` by
    the campaign spec loader.
    """

    def __init__(self, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.field = field


_BaseLoader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml: fast, and bounds the nesting depth


class _StrictLoader(_BaseLoader):  # type: ignore[misc, valid-type]
    """YAML's safe loader that refuses a key given twice in one mapping (YAML keeps the last silently)."""

    def construct_mapping(self, node, deep=False):  # noqa: ANN001, ANN201
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=True)
            try:
                first = seen.get(key)
            except TypeError:
                raise yaml.constructor.ConstructorError(
                    None, None, f"a mapping key must be a plain value, got {key!r}", key_node.start_mark
                ) from None
            line = key_node.start_mark.line + 1
            if first is not None:
                raise YamlInputError(
                    f"key {key!r} is given twice in one mapping (lines {first} and {line}); "
                    "YAML would keep only the last",
                    field=str(key),
                )
            seen[key] = line
        return super().construct_mapping(node, deep=deep)


def read_yaml(path: Path, what: str = "file") -> Any:
    """Read a YAML file strictly: UTF-8 text of at most :data:`MAX_FILE_BYTES`, no duplicate keys.

    Args:
        path: the file.
        what: what the file is, for messages (``"case file"``).

    Returns:
        The parsed document (plain dicts, lists, strings, numbers).

    Raises:
        YamlInputError: unreadable, too large, not UTF-8 text, not valid YAML (with the line), a duplicate
            key (naming the key and both lines), or nested too deeply.
    """
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise YamlInputError(
                f"the {what} is {size / 2**20:.0f} MiB; at most {MAX_FILE_BYTES / 2**20:.0f} MiB is read "
                "(a YAML file of that size is not a hand-written input)"
            )
        data = path.read_bytes()
    except OSError as exc:
        raise YamlInputError(f"cannot read the {what}: {exc.strerror or exc}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise YamlInputError(
            f"not a text file: byte {exc.start} is not UTF-8 (is this a binary file?)"
        ) from None
    if "\x00" in text:
        raise YamlInputError(f"not a text file: it holds a NUL character at offset {text.index(chr(0))}")
    try:
        return yaml.load(text, Loader=_StrictLoader)  # noqa: S506 - a SafeLoader subclass
    except YamlInputError:
        raise
    except RecursionError:
        raise YamlInputError("not valid YAML: nested too deeply") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise YamlInputError(f"not valid YAML{where}: {problem}") from None
    except (ValueError, TypeError, OverflowError) as exc:  # e.g. a timestamp out of range
        raise YamlInputError(f"not valid YAML: {exc}") from None


@dataclass(frozen=True, eq=False)
class Case:
    """One planning problem, in SI units. Build it with :func:`load_case`; vary it with :meth:`with_settings`.

    Attributes:
        name: the case's name (``"case1"``).
        path: the case file it was loaded from (``None`` if built in code).
        robot: the robot model from ``taccs.kinematics.robot.load_robot`` (``None`` if not loaded).
        robot_path: the URDF, absolute.
        obstacles: the obstacles (the capsule excluded).
        capsule: the hull the robot is mounted on (docs/decisions.md, The capsule), a cylinder named
        ``"capsule"``.
        target: T_frame3_in_frame1, shape (4, 4) [m].
        q_start: start configuration, shape (12,) [rad].
        bounds: [min, max] of the layer-1 variables, shape (6, 2) [m, m, m, rad, rad, rad].
        variable_names: names of the rows of ``bounds`` (``dx, dy, dz, alpha, beta, gamma``).
        joint_lower, joint_upper: joint ranges D, shape (12,) [rad].
        v_max: joint speed limits, shape (12,) [rad/s].
        a_max: joint acceleration limits, shape (12,) [rad/s^2].
        T_max: limit on T_A1 + T_A2 [s].
        clearance_threshold: DI_thred, the least allowed robot-obstacle distance [m].
        epsilon: largest envelope error of a cylindrical obstacle (Section 3) [m].
        slice_spacing: distance between the circle slices of a robot cylinder [m].
        pso: layer (``layer1``, ``layer2``, ``single``) -> settings dict (keys of :data:`PSO_KEYS`).
        objective: ``energy`` (name of the energy term) and the weights ``w1``, ``w2``, ``w_prime``.
        description: free text from the file.
    """

    name: str
    path: Path | None
    robot: Any
    robot_path: Path
    obstacles: tuple[Obstacle, ...]
    capsule: CylinderObstacle
    target: np.ndarray
    q_start: np.ndarray
    bounds: np.ndarray
    variable_names: tuple[str, ...]
    joint_lower: np.ndarray
    joint_upper: np.ndarray
    v_max: np.ndarray
    a_max: np.ndarray
    T_max: float
    clearance_threshold: float
    epsilon: float
    slice_spacing: float
    pso: dict[str, dict[str, float | int]]
    objective: dict[str, Any]
    description: str = ""

    def __post_init__(self) -> None:
        ctx = _Context(self.path)
        shapes = {
            "target": (4, 4),
            "q_start": (N_JOINTS,),
            "bounds": (len(self.variable_names), 2),
            "joint_lower": (N_JOINTS,),
            "joint_upper": (N_JOINTS,),
            "v_max": (N_JOINTS,),
            "a_max": (N_JOINTS,),
        }
        for name, shape in shapes.items():
            arr = np.array(getattr(self, name), dtype=float)
            if arr.shape != shape or not np.isfinite(arr).all():
                ctx.fail(f"must be finite with shape {shape}, got shape {arr.shape}", field=name)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        _check_bounds_order(ctx, self.bounds, self.variable_names)
        _check_joint_limits(ctx, self.q_start, self.joint_lower, self.joint_upper)
        units = {"T_max": "s"}
        for name in ("T_max", "clearance_threshold", "epsilon", "slice_spacing"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
                ctx.fail(f"must be a number, got {value!r}", field=name)
            value = float(value)
            if not (math.isfinite(value) and (value > 0 or (name == "clearance_threshold" and value == 0))):
                ctx.fail(f"must be {'>= 0' if name == 'clearance_threshold' else '> 0'}, got {value!r}", name)
            _check_limit(ctx, value, name, name, 1.0, units.get(name, "m"))
            object.__setattr__(self, name, value)
        for name in ("v_max", "a_max"):
            _check_limits(ctx, getattr(self, name), "rate", name, 1.0, "per s")
        for name in ("q_start", "joint_lower", "joint_upper"):
            _check_limits(ctx, getattr(self, name), "angle", name, 1.0, "rad")
        _check_limits(ctx, self.target[:3, 3], "coordinate", "target", 1.0, "m")
        obstacles = tuple(self.obstacles)
        _check_limit(ctx, len(obstacles), "n_obstacles", "obstacles", 1.0, "obstacles")
        for i, obs in enumerate(obstacles):
            if not isinstance(obs, BoxObstacle | CylinderObstacle):
                ctx.fail(
                    f"must be a BoxObstacle or CylinderObstacle, got {type(obs).__name__}", f"obstacles[{i}]"
                )
        if not isinstance(self.capsule, CylinderObstacle):
            ctx.fail(f"must be a CylinderObstacle, got {type(self.capsule).__name__}", field="capsule")
        if not isinstance(self.pso, Mapping) or set(self.pso) != set(PSO_LAYERS):
            ctx.fail(f"must map each of {', '.join(PSO_LAYERS)} to its settings", field="pso")
        object.__setattr__(
            self, "pso", {layer: _parse_pso_layer(ctx, self.pso[layer], layer) for layer in PSO_LAYERS}
        )
        object.__setattr__(self, "objective", _parse_objective(ctx, self.objective))
        object.__setattr__(self, "obstacles", obstacles)
        object.__setattr__(self, "variable_names", tuple(self.variable_names))

    @functools.cached_property
    def clearance_model(self) -> Any:
        """The case's :class:`~taccs.collision.clearance.ClearanceModel`, built on first use and kept."""
        from taccs.collision.clearance import ClearanceModel  # lazy: collision is a layer above cases

        return ClearanceModel.for_problem(self.robot if self.robot is not None else self.robot_path, self)

    @functools.cached_property
    def reference_model(self) -> Any:
        """The case's :class:`~taccs.collision.reference.ReferenceModel` (Coal), built on first use."""
        from taccs.collision.reference import ReferenceModel  # lazy: collision is a layer above cases

        return ReferenceModel.for_problem(self.robot if self.robot is not None else self.robot_path, self)

    def with_settings(self, **overrides: Any) -> Case:
        """A copy with the given fields replaced (``dataclasses.replace``), validated again.

        Example: ``case.with_settings(epsilon=0.002, T_max=15.0)``.
        """
        return dataclasses.replace(self, **overrides)

    def with_pso(self, layer: str, **settings: float | int) -> Case:
        """A copy with some PSO settings of one layer replaced, e.g. ``case.with_pso("layer1", w=0.6)``."""
        ctx = _Context(self.path)
        if layer not in self.pso:
            ctx.fail(f"unknown PSO layer {layer!r}; known: {', '.join(self.pso)}", field="pso")
        merged = {**self.pso[layer], **settings}
        pso = {**{k: dict(v) for k, v in self.pso.items()}, layer: _parse_pso_layer(ctx, merged, layer)}
        return dataclasses.replace(self, pso=pso)

    def with_objective(self, **settings: Any) -> Case:
        """A copy with some objective settings replaced, e.g. ``case.with_objective(w1=0.3, w2=0.7)``."""
        return dataclasses.replace(
            self, objective=_parse_objective(_Context(self.path), {**self.objective, **settings})
        )

    @cached_property
    def problem(self) -> Problem:
        """The planning problem of this case (typed, immutable, SI), built once."""
        return Problem(
            name=self.name,
            obstacles=self.obstacles,
            capsule=self.capsule,
            target=self.target,
            q_start=self.q_start,
            bounds=self.bounds,
            joint_lower=self.joint_lower,
            joint_upper=self.joint_upper,
            v_max=self.v_max,
            a_max=self.a_max,
            T_max=self.T_max,
            clearance_threshold=self.clearance_threshold,
            epsilon=self.epsilon,
            slice_spacing=self.slice_spacing,
        )

    @cached_property
    def planner_config(self) -> PlannerConfig:
        """The planner configuration of this case: its PSO layers and objective, defaults for the rest."""
        return PlannerConfig(
            pso={layer: PSOSettings(**values) for layer, values in self.pso.items()},
            objective=ObjectiveSettings(**self.objective),
        )

    def obstacle(self, name: str) -> Obstacle:
        """The obstacle called ``name`` (``"capsule"`` included)."""
        for obs in (*self.obstacles, self.capsule):
            if obs.name == name:
                return obs
        raise KeyError(
            f"case {self.name} has no obstacle {name!r}; it has "
            f"{', '.join(o.name for o in self.obstacles)}, capsule"
        )


class _Context:
    """Where we are in the file, for error messages."""

    def __init__(self, path: Path | None, obstacle: str | None = None) -> None:
        self.path = path
        self.obstacle = obstacle

    def fail(self, message: str, field: str | None = None) -> None:
        raise CaseFileError(
            message, path=str(self.path) if self.path else None, obstacle=self.obstacle, field=field
        )

    def at(self, obstacle: str) -> _Context:
        return _Context(self.path, obstacle)


def _check_limit(ctx: _Context, value: float, key: str, field: str, scale: float, unit: str) -> None:
    """Refuse ``value`` (SI) outside ``INPUT_LIMITS[key]``; the message is in the file's units (``scale``)."""
    lim = INPUT_LIMITS[key]
    low_ok = value >= lim.lower if lim.lower_inclusive else value > lim.lower
    if not (low_ok and value <= lim.upper):
        bracket = "[" if lim.lower_inclusive else "("
        unit_txt = f" {unit}" if unit else ""
        ctx.fail(
            f"must lie in {bracket}{lim.lower / scale:g}, {lim.upper / scale:g}]{unit_txt}, got "
            f"{value / scale:g}{unit_txt} (bounded because {lim.why})",
            field=field,
        )


def _check_limits(ctx: _Context, values: np.ndarray, key: str, field: str, scale: float, unit: str) -> None:
    """:func:`_check_limit` for every element of an array (SI); names the first element at fault."""
    values = np.asarray(values, dtype=float)
    lim = INPUT_LIMITS[key]
    low_ok = values >= lim.lower if lim.lower_inclusive else values > lim.lower
    bad = np.flatnonzero(~(low_ok & (values <= lim.upper)))
    if bad.size:
        i = int(bad[0])
        index = (
            ""
            if values.ndim == 0
            else f"[{i}]"
            if values.ndim == 1
            else f"[{np.unravel_index(i, values.shape)}]"
        )
        _check_limit(ctx, float(values.flat[i]), key, f"{field}{index}", scale, unit)


def _text(ctx: _Context, value: Any, field: str, limit: int = MAX_NAME_CHARS) -> str:
    """A non-empty one-line string of at most ``limit`` characters (names end up in messages and folders)."""
    if not isinstance(value, str) or not value:
        ctx.fail(f"must be a non-empty string, got {_short(value)}", field=field)
    if len(value) > limit:
        ctx.fail(f"must be at most {limit} characters, got {len(value)}", field=field)
    if any(ord(c) < 32 or ord(c) == 127 for c in value):
        ctx.fail(f"must not hold control characters (newline, tab, ...), got {_short(value)}", field=field)
    return value


def _short(value: Any, limit: int = 80) -> str:
    """``repr(value)``, cut to ``limit`` characters (a message stays one readable line)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _mapping(
    ctx: _Context, value: Any, field: str, required: tuple[str, ...], optional: tuple[str, ...] = ()
) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        ctx.fail(f"must be a mapping, got {type(value).__name__}", field=field or None)
    for key in required:
        if key not in value:
            ctx.fail(f"missing field {key!r}", field=f"{field}.{key}" if field else key)
    unknown = [k for k in value if k not in required and k not in optional]
    if unknown:
        ctx.fail(
            f"unknown field {_short(unknown[0])}; allowed: {', '.join(required + optional)}",
            field=f"{field}.{unknown[0]}" if field else str(unknown[0]),
        )
    return value


#: Integers beyond this are refused before any conversion (float() of a 400-digit integer overflows).
_MAX_INT = 2**63


def _number(ctx: _Context, value: Any, field: str) -> float:
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > _MAX_INT:
        ctx.fail(
            f"must be a finite number of sensible size, got an integer of {value.bit_length()} bits", field
        )
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        hint = ""
        if isinstance(value, str):
            try:
                float(value)
                hint = " (YAML 1.1 reads exponents without a dot, like 1e-3, as text: write 1.0e-3)"
            except ValueError:
                pass
        ctx.fail(f"must be a finite number, got {_short(value)}{hint}", field=field)
    return float(value)


def _integer(ctx: _Context, value: Any, field: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        ctx.fail(f"must be an integer, got {_short(value)}", field=field)
    if abs(value) > _MAX_INT:
        ctx.fail(f"must be an integer of sensible size, got one of {value.bit_length()} bits", field=field)
    return int(value)


def _vector(ctx: _Context, value: Any, n: int, field: str) -> np.ndarray:
    if not isinstance(value, list | tuple) or len(value) != n:
        got = f"{len(value)} values" if isinstance(value, list | tuple) else _short(value)
        ctx.fail(f"must be a list of {n} numbers, got {got}", field=field)
    return np.array([_number(ctx, v, f"{field}[{i}]") for i, v in enumerate(value)])


def _per_joint(ctx: _Context, value: Any, field: str) -> np.ndarray:
    if isinstance(value, list | tuple):
        return _vector(ctx, value, N_JOINTS, field)
    return np.full(N_JOINTS, _number(ctx, value, field))


def _units(ctx: _Context, raw: Any) -> tuple[float, float, float]:
    units = _mapping(ctx, raw, "units", ("length", "angle", "time"))
    factors = []
    for key, known in (("length", LENGTH_UNITS), ("angle", ANGLE_UNITS), ("time", TIME_UNITS)):
        if not isinstance(units[key], str) or units[key] not in known:
            ctx.fail(
                f"unknown {key} unit {_short(units[key])}; known: {', '.join(known)}", field=f"units.{key}"
            )
        factors.append(known[units[key]])
    return factors[0], factors[1], factors[2]


def _rotation(ctx: _Context, raw: Any, angle: float) -> np.ndarray:
    """Rotation matrix (3, 3) from ``{rpy: [roll, pitch, yaw]}`` or ``{axis_angle: {axis, angle}}``."""
    if not isinstance(raw, Mapping) or len(raw) != 1 or next(iter(raw)) not in ("rpy", "axis_angle"):
        ctx.fail(
            f"must be exactly one of {{rpy: [roll, pitch, yaw]}} or {{axis_angle: {{axis, angle}}}}, "
            f"got {_short(raw)}",
            field="target.rotation",
        )
    if "rpy" in raw:
        rpy = _vector(ctx, raw["rpy"], 3, "target.rotation.rpy") * angle
        _check_limits(ctx, rpy, "angle", "target.rotation.rpy", angle, "")
        roll, pitch, yaw = rpy
        return _rz(yaw) @ _ry(pitch) @ _rx(roll)
    spec = _mapping(ctx, raw["axis_angle"], "target.rotation.axis_angle", ("axis", "angle"))
    axis = _vector(ctx, spec["axis"], 3, "target.rotation.axis_angle.axis")
    norm = float(np.linalg.norm(axis))
    if not (1e-12 <= norm <= 1e12):
        ctx.fail(
            f"axis must be non-zero and finite, got length {norm:g}", field="target.rotation.axis_angle.axis"
        )
    k = axis / norm
    theta = _number(ctx, spec["angle"], "target.rotation.axis_angle.angle") * angle
    _check_limit(ctx, theta, "angle", "target.rotation.axis_angle.angle", angle, "")
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(theta) * kx + (1.0 - math.cos(theta)) * kx @ kx  # Rodrigues


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _positive(ctx: _Context, value: float, field: str, unit: str, allow_zero: bool = False) -> float:
    if value < 0 or (value == 0 and not allow_zero):
        ctx.fail(f"must be {'>= 0' if allow_zero else '> 0'}, got {value:g} {unit}", field=field)
    return value


def _cylinder(
    ctx: _Context, raw: Mapping[str, Any], name: str, field: str, length: float, unit: str
) -> CylinderObstacle:
    p1 = _vector(ctx, raw["p1"], 3, f"{field}p1") * length
    p2 = _vector(ctx, raw["p2"], 3, f"{field}p2") * length
    _check_limits(ctx, p1, "coordinate", f"{field}p1", length, unit)
    _check_limits(ctx, p2, "coordinate", f"{field}p2", length, unit)
    radius = _positive(ctx, _number(ctx, raw["radius"], f"{field}radius"), f"{field}radius", unit) * length
    _check_limit(ctx, radius, "coordinate", f"{field}radius", length, unit)
    n_edges = None
    if "n_edges" in raw:
        n_edges = _integer(ctx, raw["n_edges"], f"{field}n_edges")
        _check_limit(ctx, n_edges, "n_edges", f"{field}n_edges", 1.0, "")
    if np.linalg.norm(p2 - p1) < DUPLICATE_TOL:
        ctx.fail("coincides with p1 (zero-length axis)", field=f"{field}p2")
    return CylinderObstacle(name, p1, p2, radius, n_edges)


def _box(
    ctx: _Context, raw: Mapping[str, Any], name: str, length: float, unit: str
) -> BoxObstacle | np.ndarray:
    """A box obstacle, or its (8, 3) vertices [m] when it has Table A1's layout (checked later in a batch)."""
    verts = raw["vertices"]
    if not isinstance(verts, list | tuple) or len(verts) < 4:
        ctx.fail(f"must be a list of at least 4 points, got {_short(verts)}", field="vertices")
    _check_limit(ctx, len(verts), "n_vertices", "vertices", 1.0, "vertices")
    vertices = _points(ctx, verts, "vertices") * length
    _check_limits(ctx, vertices, "coordinate", "vertices", length, unit)
    faces = None
    if "faces" in raw:
        if not isinstance(raw["faces"], list | tuple):
            ctx.fail(f"must be a list of 1-based vertex loops, got {_short(raw['faces'])}", field="faces")
        _check_limit(ctx, len(raw["faces"]), "n_faces", "faces", 1.0, "faces")
        faces = []
        for k, loop in enumerate(raw["faces"]):
            if not isinstance(loop, list | tuple) or len(loop) > len(verts):
                ctx.fail(
                    f"must be a list of at most {len(verts)} 1-based vertex numbers, got {_short(loop)}",
                    field=f"faces[{k}]",
                )
            faces.append(np.array([_integer(ctx, i, f"faces[{k}]") for i in loop], dtype=np.int64) - 1)
    if faces is None and vertices.shape == (8, 3):
        return vertices  # Table A1's layout: validated in one batch by _obstacles
    return _validated_box(ctx, name, vertices, None if faces is None else tuple(faces))


def _validated_box(
    ctx: _Context, name: str, vertices: np.ndarray, loops: tuple[np.ndarray, ...] | None
) -> BoxObstacle:
    """The box checked one by one (:func:`taccs.obstacles.validate_polytope`), its defect worded."""
    try:
        validate_polytope(vertices, loops)
    except PolytopeDefect as defect:
        ctx.fail(defect.message, field=defect.field)
    return BoxObstacle(name, vertices, loops)


def _points(ctx: _Context, value: list | tuple, field: str) -> np.ndarray:
    """A list of [x, y, z] points as an (n, 3) array, checked in one pass (fast for many obstacles)."""
    ok = all(
        isinstance(v, list | tuple)
        and len(v) == 3
        and all(isinstance(c, int | float) and not isinstance(c, bool) for c in v)
        for v in value
    )
    if ok:
        arr = np.array(value, dtype=float)
        if np.isfinite(arr).all():
            return arr
    # Something is wrong: find it with the point-by-point checks, which name the element.
    return np.array([_vector(ctx, v, 3, f"{field}[{i}]") for i, v in enumerate(value)])


def _obstacles(ctx: _Context, raw: Any, length: float, unit: str) -> tuple[Obstacle, ...]:
    if not isinstance(raw, list | tuple):
        ctx.fail(f"must be a list of obstacles, got {type(raw).__name__}", field="obstacles")
    _check_limit(ctx, len(raw), "n_obstacles", "obstacles", 1.0, "obstacles")
    out: list[Any] = []
    names: set[str] = {"capsule"}
    for i, entry in enumerate(raw):
        if not isinstance(entry, Mapping) or "name" not in entry:
            ctx.fail("missing field 'name'", field=f"obstacles[{i}].name")
        name = _text(ctx, entry["name"], f"obstacles[{i}].name")
        octx = ctx.at(name)
        if name in names:
            octx.fail(f"name {name!r} is used twice or is the reserved name 'capsule'", field="name")
        names.add(name)
        kind = entry.get("kind")
        if kind is None:
            octx.fail("missing field 'kind'", field="kind")
        if kind == "box":
            _mapping(octx, entry, "", ("name", "kind", "vertices"), ("faces",))
            out.append(_box(octx, entry, name, length, unit))
        elif kind == "cylinder":
            _mapping(octx, entry, "", ("name", "kind", "p1", "p2", "radius"), ("n_edges",))
            out.append(_cylinder(octx, entry, name, "", length, unit))
        else:
            octx.fail(f"unknown obstacle kind {_short(kind)}; known: box, cylinder", field="kind")
    # Boxes in Table A1's layout are checked in one vectorised pass (10,000 boxes in a fraction of a second);
    # a box it does not accept is checked again one by one, which names the defect.
    pending = [i for i, o in enumerate(out) if isinstance(o, np.ndarray)]
    if pending:
        ok, flips, normals, offsets = validate_boxes_fast(np.array([out[i] for i in pending]))
        for j, i in enumerate(pending):
            name = raw[i]["name"]
            if ok[j]:
                out[i] = box_from_validated(name, out[i], flips[j], normals[j], offsets[j])
            else:
                out[i] = _validated_box(ctx.at(name), name, out[i], None)
    return tuple(out)


def _check_bounds_order(ctx: _Context, bounds: np.ndarray, names: tuple[str, ...]) -> None:
    bad = np.flatnonzero(bounds[:, 0] > bounds[:, 1])
    if bad.size:
        i = int(bad[0])
        unit = "m" if i < len(_VARIABLE_IS_LENGTH) and _VARIABLE_IS_LENGTH[i] else "rad"
        ctx.fail(f"min > max: [{bounds[i, 0]:g}, {bounds[i, 1]:g}] {unit}", field=f"bounds.{names[i]}")


def _check_joint_limits(ctx: _Context, q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> None:
    bad = np.flatnonzero(lower >= upper)
    if bad.size:
        ctx.fail(
            f"joint {bad[0] + 1}: lower {lower[bad[0]]:g} rad >= upper {upper[bad[0]]:g} rad",
            field="limits.joint_lower",
        )
    bad = np.flatnonzero((q < lower) | (q > upper))
    if bad.size:
        ctx.fail(
            f"joint {bad[0] + 1} starts at {q[bad[0]]:g} rad, outside "
            f"[{lower[bad[0]]:g}, {upper[bad[0]]:g}] rad",
            field=f"start.q[{bad[0]}]",
        )


def _parse_pso_layer(ctx: _Context, raw: Any, layer: str) -> dict[str, float | int]:
    settings = _mapping(ctx, raw, f"pso.{layer}", tuple(PSO_KEYS))
    out: dict[str, float | int] = {}
    for key, (kind, low, inclusive) in PSO_KEYS.items():
        field = f"pso.{layer}.{key}"
        raw_value = settings[key]
        if kind is float and isinstance(raw_value, np.floating | np.integer):
            raw_value = float(raw_value)  # numpy scalars from code (with_pso), not from a file
        if kind is int and isinstance(raw_value, np.integer):
            raw_value = int(raw_value)
        value = _integer(ctx, raw_value, field) if kind is int else _number(ctx, raw_value, field)
        if value < low or (value == low and not inclusive):
            ctx.fail(f"must be {'>=' if inclusive else '>'} {low:g}, got {value:g}", field=field)
        if key in ("n_particles", "max_iter", "patience"):
            _check_limit(ctx, value, key, field, 1.0, "")
        elif key == "tol":
            _check_limit(ctx, value, "weight", field, 1.0, "")
        else:
            _check_limit(ctx, value, "pso_coefficient", field, 1.0, "")
        out[key] = value
    return out


def _parse_objective(ctx: _Context, raw: Any) -> dict[str, Any]:
    obj = _mapping(ctx, raw, "objective", OBJECTIVE_KEYS)
    if not isinstance(obj["energy"], str) or not obj["energy"] or len(obj["energy"]) > MAX_NAME_CHARS:
        ctx.fail(
            f"must be the name of an energy term (e.g. 'path'), got {_short(obj['energy'])}",
            field="objective.energy",
        )
    try:
        get_energy(obj["energy"])
    except ValueError as exc:
        ctx.fail(str(exc), field="objective.energy")
    out: dict[str, Any] = {"energy": obj["energy"]}
    for key in ("w1", "w2", "w_prime"):
        value = obj[key]
        if isinstance(value, np.floating | np.integer):
            value = float(value)
        out[key] = _positive(
            ctx, _number(ctx, value, f"objective.{key}"), f"objective.{key}", "", allow_zero=True
        )
        _check_limit(ctx, out[key], "weight", f"objective.{key}", 1.0, "")
    if out["w1"] == 0 and out["w2"] * out["w_prime"] == 0:
        ctx.fail(
            f"w1 = {out['w1']:g} and w2 x w_prime = {out['w2'] * out['w_prime']:g}: the objective would be 0 "
            "for every motion, so any plan would be optimal; give the time or the energy a positive weight",
            field="objective.w1",
        )
    return out


def _resolve_robot(ctx: _Context, raw: Any) -> Path:
    """The URDF: absolute as given; relative, beside the case file if there, else in the shipped data."""
    if not isinstance(raw, str) or not raw or len(raw) > 4096 or "\x00" in raw:
        ctx.fail(f"must be a path to a URDF, got {_short(raw)}", field="robot")
    p = Path(raw)
    if p.is_absolute():
        return p
    if ctx.path is not None:
        beside = Path(ctx.path).parent / p
        if beside.is_file():
            return beside.resolve()
    return (DATA_DIR / p).resolve()


def load_case(path: str | Path, *, robot: Any = None, load_robot: bool = True) -> Case:
    """Load and validate a case file; return it in SI units.

    Args:
        path: the YAML case file, or the name of a shipped example (``"case1"``, ``"case2"``;
            :func:`taccs.data.find_case`).
        robot: a robot model to use instead of loading the file's ``robot:`` URDF.
        load_robot: if False (and ``robot`` is None), do not load the URDF; ``Case.robot`` is then ``None``.

    Returns:
        The :class:`Case`; obstacles' vertices, the target and bounds in m and rad.

    Raises:
        CaseFileError: unreadable, binary or too large a file, invalid YAML, a key given twice, a missing or
            unknown field, an unknown unit, a malformed or out-of-range value (:data:`INPUT_LIMITS`), NaN or
            inf, an invalid obstacle (duplicated vertex, non-planar or non-convex face, non-convex polytope,
            non-positive radius), bounds with min > max, joint limits that do not contain the start, or both
            objective weights 0.
    """
    if not isinstance(path, str | Path):
        raise CaseFileError(f"a case is a file path or a shipped example's name, got {_short(path)}")
    path = find_case(path)
    ctx = _Context(path)
    try:
        raw = read_yaml(path, "case file")
    except YamlInputError as exc:
        hint = ""
        if not path.exists() and "/" not in str(path) and "\\" not in str(path):
            from taccs.data import example_cases

            hint = f" (shipped examples, loadable by name: {', '.join(example_cases())})"
        ctx.fail(exc.message + hint, field=exc.field)
    top = _mapping(ctx, raw, "", _TOP_REQUIRED, _TOP_OPTIONAL)
    length, angle, time = _units(ctx, top["units"])
    lunit = top["units"]["length"]
    aunit = top["units"]["angle"]
    name = _text(ctx, top["name"], "name")

    obstacles = _obstacles(ctx, top["obstacles"], length, lunit)
    cap_raw = _mapping(ctx, top["capsule"], "capsule", ("p1", "p2", "radius"), ("n_edges",))
    capsule = _cylinder(ctx.at("capsule"), cap_raw, "capsule", "capsule.", length, lunit)

    tgt = _mapping(ctx, top["target"], "target", ("position", "rotation"))
    target = np.eye(4)
    target[:3, :3] = _rotation(ctx, tgt["rotation"], angle)
    target[:3, 3] = _vector(ctx, tgt["position"], 3, "target.position") * length
    _check_limits(ctx, target[:3, 3], "coordinate", "target.position", length, lunit)

    start = _mapping(ctx, top["start"], "start", ("q",))
    q_start = _vector(ctx, start["q"], N_JOINTS, "start.q") * angle
    _check_limits(ctx, q_start, "angle", "start.q", angle, aunit)

    lim = _mapping(ctx, top["limits"], "limits", ("joint_lower", "joint_upper", "v_max", "a_max", "T_max"))
    joint_lower = _per_joint(ctx, lim["joint_lower"], "limits.joint_lower") * angle
    joint_upper = _per_joint(ctx, lim["joint_upper"], "limits.joint_upper") * angle
    _check_limits(ctx, joint_lower, "angle", "limits.joint_lower", angle, aunit)
    _check_limits(ctx, joint_upper, "angle", "limits.joint_upper", angle, aunit)
    v_max = _per_joint(ctx, lim["v_max"], "limits.v_max")
    a_max = _per_joint(ctx, lim["a_max"], "limits.a_max")
    for key, arr in (("v_max", v_max), ("a_max", a_max)):
        if (arr <= 0).any():
            ctx.fail(f"must be > 0 for every joint, got {arr.min():g}", field=f"limits.{key}")
    v_max = v_max * angle / time
    a_max = a_max * angle / time**2
    _check_limits(ctx, v_max, "rate", "limits.v_max", angle / time, f"{aunit}/s")
    _check_limits(ctx, a_max, "rate", "limits.a_max", angle / time**2, f"{aunit}/s^2")
    t_max = _positive(ctx, _number(ctx, lim["T_max"], "limits.T_max"), "limits.T_max", "s") * time
    _check_limit(ctx, t_max, "T_max", "limits.T_max", time, "s")
    _check_joint_limits(ctx, q_start, joint_lower, joint_upper)

    braw = _mapping(ctx, top["bounds"], "bounds", VARIABLE_NAMES)
    bounds = np.array(
        [
            _vector(ctx, braw[v], 2, f"bounds.{v}") * (length if is_len else angle)
            for v, is_len in zip(VARIABLE_NAMES, _VARIABLE_IS_LENGTH, strict=True)
        ]
    )
    for i, (v, is_len) in enumerate(zip(VARIABLE_NAMES, _VARIABLE_IS_LENGTH, strict=True)):
        scale = length if is_len else angle
        _check_limits(
            ctx,
            bounds[i],
            "coordinate" if is_len else "angle",
            f"bounds.{v}",
            scale,
            lunit if is_len else aunit,
        )
    _check_bounds_order(ctx, bounds, VARIABLE_NAMES)

    dist = _mapping(ctx, top["distance"], "distance", ("clearance_threshold", "epsilon", "slice_spacing"))
    clearance, epsilon, spacing = (
        _positive(
            ctx,
            _number(ctx, dist[key], f"distance.{key}"),
            f"distance.{key}",
            lunit,
            allow_zero=key == "clearance_threshold",
        )
        * length
        for key in ("clearance_threshold", "epsilon", "slice_spacing")
    )
    for key, value in (("clearance_threshold", clearance), ("epsilon", epsilon), ("slice_spacing", spacing)):
        _check_limit(ctx, value, key, f"distance.{key}", length, lunit)

    objective = _parse_objective(ctx, top["objective"])
    pso_raw = _mapping(ctx, top["pso"], "pso", PSO_LAYERS)
    pso = {layer: _parse_pso_layer(ctx, pso_raw[layer], layer) for layer in PSO_LAYERS}

    robot_path = _resolve_robot(ctx, top.get("robot", DEFAULT_ROBOT))
    if robot is None and load_robot:
        if not robot_path.is_file():
            ctx.fail(f"no URDF at {robot_path}", field="robot")
        from taccs.kinematics.robot import load_robot as _load_robot  # lazy: heavy, and optional for tests

        robot = _load_robot(robot_path)

    description = top.get("description", "")
    if not isinstance(description, str) or len(description) > MAX_DESCRIPTION_CHARS:
        ctx.fail(
            f"must be text of at most {MAX_DESCRIPTION_CHARS} characters, got {_short(description)}",
            field="description",
        )
    return Case(
        name=name,
        path=path,
        robot=robot,
        robot_path=robot_path,
        obstacles=obstacles,
        capsule=capsule,
        target=target,
        q_start=q_start,
        bounds=bounds,
        variable_names=VARIABLE_NAMES,
        joint_lower=joint_lower,
        joint_upper=joint_upper,
        v_max=v_max,
        a_max=a_max,
        T_max=t_max,
        clearance_threshold=clearance,
        epsilon=epsilon,
        slice_spacing=spacing,
        pso=pso,
        objective=objective,
        description=description.strip(),
    )
