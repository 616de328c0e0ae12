"""Case files: the environment, target, limits and solver settings of one planning problem.

A case file is YAML in the paper's units, stated in the file (``units: {length: mm, angle: deg, time: s}``);
:func:`load_case` validates it and returns a frozen :class:`Case` in SI (m, rad, s). The shipped cases are
``configs/case1.yaml`` and ``configs/case2.yaml`` (Table A1, Table 4 and the
decisions of docs/decisions.md).

Schema (every field required unless marked optional; lengths and angles in the file's units)::

    name: case1
    description: free text                              # optional
    units: {length: mm | m, angle: deg | rad, time: s}
    robot: urdf/taccs.urdf                              # optional (this default); relative to the repository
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

Unknown keys are refused, so a misspelt field cannot be silently ignored. Every error is a
:class:`~taccs.errors.CaseFileError` naming the file, the obstacle and the field.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from taccs.errors import CaseFileError
from taccs.obstacles import (
    DUPLICATE_TOL,
    BoxObstacle,
    CylinderObstacle,
    Obstacle,
    PolytopeDefect,
    validate_polytope,
)

#: The repository root; relative ``robot:`` paths are resolved against it.
REPO_ROOT = Path(__file__).resolve().parents[1]
#: ``robot:`` when the file does not say.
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
        for name in ("T_max", "clearance_threshold", "epsilon", "slice_spacing"):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and (value > 0 or (name == "clearance_threshold" and value == 0))):
                ctx.fail(f"must be > 0, got {value!r}", field=name)
            object.__setattr__(self, name, value)
        for name in ("v_max", "a_max"):
            if not (getattr(self, name) > 0).all():
                ctx.fail("must be > 0 for every joint", field=name)
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        object.__setattr__(self, "variable_names", tuple(self.variable_names))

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


def _mapping(
    ctx: _Context, value: Any, field: str, required: tuple[str, ...], optional: tuple[str, ...] = ()
) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        ctx.fail(f"must be a mapping, got {type(value).__name__}", field=field)
    for key in required:
        if key not in value:
            ctx.fail(f"missing field {key!r}", field=f"{field}.{key}" if field else key)
    unknown = [k for k in value if k not in required and k not in optional]
    if unknown:
        ctx.fail(
            f"unknown field {unknown[0]!r}; allowed: {', '.join(required + optional)}",
            field=f"{field}.{unknown[0]}" if field else str(unknown[0]),
        )
    return value


def _number(ctx: _Context, value: Any, field: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        hint = ""
        if isinstance(value, str):
            try:
                float(value)
                hint = " (YAML 1.1 reads exponents without a dot, like 1e-3, as text: write 1.0e-3)"
            except ValueError:
                pass
        ctx.fail(f"must be a finite number, got {value!r}{hint}", field=field)
    return float(value)


def _integer(ctx: _Context, value: Any, field: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        ctx.fail(f"must be an integer, got {value!r}", field=field)
    return int(value)


def _vector(ctx: _Context, value: Any, n: int, field: str) -> np.ndarray:
    if not isinstance(value, list | tuple) or len(value) != n:
        got = f"{len(value)} values" if isinstance(value, list | tuple) else repr(value)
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
        if units[key] not in known:
            ctx.fail(f"unknown {key} unit {units[key]!r}; known: {', '.join(known)}", field=f"units.{key}")
        factors.append(known[units[key]])
    return factors[0], factors[1], factors[2]


def _rotation(ctx: _Context, raw: Any, angle: float) -> np.ndarray:
    """Rotation matrix (3, 3) from ``{rpy: [roll, pitch, yaw]}`` or ``{axis_angle: {axis, angle}}``."""
    if not isinstance(raw, Mapping) or len(raw) != 1 or next(iter(raw)) not in ("rpy", "axis_angle"):
        ctx.fail(
            f"must be exactly one of {{rpy: [roll, pitch, yaw]}} or {{axis_angle: {{axis, angle}}}}, "
            f"got {raw!r}",
            field="target.rotation",
        )
    if "rpy" in raw:
        roll, pitch, yaw = _vector(ctx, raw["rpy"], 3, "target.rotation.rpy") * angle
        return _rz(yaw) @ _ry(pitch) @ _rx(roll)
    spec = _mapping(ctx, raw["axis_angle"], "target.rotation.axis_angle", ("axis", "angle"))
    axis = _vector(ctx, spec["axis"], 3, "target.rotation.axis_angle.axis")
    norm = np.linalg.norm(axis)
    if norm < 1e-12:
        ctx.fail("axis must be non-zero", field="target.rotation.axis_angle.axis")
    k = axis / norm
    theta = _number(ctx, spec["angle"], "target.rotation.axis_angle.angle") * angle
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
    radius = _positive(ctx, _number(ctx, raw["radius"], f"{field}radius"), f"{field}radius", unit) * length
    n_edges = None
    if "n_edges" in raw:
        n_edges = _integer(ctx, raw["n_edges"], f"{field}n_edges")
        if n_edges < 3:
            ctx.fail(f"must be >= 3, got {n_edges}", field=f"{field}n_edges")
    if np.linalg.norm(p2 - p1) < DUPLICATE_TOL:
        ctx.fail("coincides with p1 (zero-length axis)", field=f"{field}p2")
    return CylinderObstacle(name, p1, p2, radius, n_edges)


def _box(ctx: _Context, raw: Mapping[str, Any], name: str, length: float) -> BoxObstacle:
    verts = raw["vertices"]
    if not isinstance(verts, list | tuple) or len(verts) < 4:
        ctx.fail(f"must be a list of at least 4 points, got {verts!r}", field="vertices")
    vertices = np.array([_vector(ctx, v, 3, f"vertices[{i}]") for i, v in enumerate(verts)]) * length
    faces = None
    if "faces" in raw:
        if not isinstance(raw["faces"], list | tuple):
            ctx.fail(f"must be a list of 1-based vertex loops, got {raw['faces']!r}", field="faces")
        faces = []
        for k, loop in enumerate(raw["faces"]):
            if not isinstance(loop, list | tuple):
                ctx.fail(f"must be a list of 1-based vertex numbers, got {loop!r}", field=f"faces[{k}]")
            faces.append(np.array([_integer(ctx, i, f"faces[{k}]") for i in loop], dtype=np.int64) - 1)
    loops = None if faces is None else tuple(faces)
    try:
        validate_polytope(vertices, loops)
    except PolytopeDefect as defect:
        ctx.fail(defect.message, field=defect.field)
    return BoxObstacle(name, vertices, loops)


def _obstacles(ctx: _Context, raw: Any, length: float, unit: str) -> tuple[Obstacle, ...]:
    if not isinstance(raw, list | tuple):
        ctx.fail(f"must be a list of obstacles, got {type(raw).__name__}", field="obstacles")
    out: list[Obstacle] = []
    for i, entry in enumerate(raw):
        if not isinstance(entry, Mapping) or "name" not in entry:
            ctx.fail("missing field 'name'", field=f"obstacles[{i}].name")
        name = entry["name"]
        if not isinstance(name, str) or not name:
            ctx.fail(f"must be a non-empty string, got {name!r}", field=f"obstacles[{i}].name")
        octx = ctx.at(name)
        if name == "capsule" or any(o.name == name for o in out):
            octx.fail(f"name {name!r} is used twice or is the reserved name 'capsule'", field="name")
        kind = entry.get("kind")
        if kind is None:
            octx.fail("missing field 'kind'", field="kind")
        if kind == "box":
            _mapping(octx, entry, "", ("name", "kind", "vertices"), ("faces",))
            out.append(_box(octx, entry, name, length))
        elif kind == "cylinder":
            _mapping(octx, entry, "", ("name", "kind", "p1", "p2", "radius"), ("n_edges",))
            out.append(_cylinder(octx, entry, name, "", length, unit))
        else:
            octx.fail(f"unknown obstacle kind {kind!r}; known: box, cylinder", field="kind")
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
        value = _integer(ctx, settings[key], field) if kind is int else _number(ctx, settings[key], field)
        if value < low or (value == low and not inclusive):
            ctx.fail(f"must be {'>=' if inclusive else '>'} {low:g}, got {value:g}", field=field)
        out[key] = value
    return out


def _parse_objective(ctx: _Context, raw: Any) -> dict[str, Any]:
    obj = _mapping(ctx, raw, "objective", OBJECTIVE_KEYS)
    if not isinstance(obj["energy"], str) or not obj["energy"]:
        ctx.fail(
            f"must be the name of an energy term (e.g. 'path'), got {obj['energy']!r}",
            field="objective.energy",
        )
    from taccs.planning.objectives import get_energy  # lazy: the planning layer is not needed to read a file

    try:
        get_energy(obj["energy"])
    except ValueError as exc:
        ctx.fail(str(exc), field="objective.energy")
    out: dict[str, Any] = {"energy": obj["energy"]}
    for key in ("w1", "w2", "w_prime"):
        out[key] = _positive(
            ctx, _number(ctx, obj[key], f"objective.{key}"), f"objective.{key}", "", allow_zero=True
        )
    return out


def _resolve_robot(ctx: _Context, raw: Any) -> Path:
    if not isinstance(raw, str) or not raw:
        ctx.fail(f"must be a path to a URDF, got {raw!r}", field="robot")
    p = Path(raw)
    return p if p.is_absolute() else REPO_ROOT / p


def load_case(path: str | Path, *, robot: Any = None, load_robot: bool = True) -> Case:
    """Load and validate a case file; return it in SI units.

    Args:
        path: the YAML case file.
        robot: a robot model to use instead of loading the file's ``robot:`` URDF.
        load_robot: if False (and ``robot`` is None), do not load the URDF; ``Case.robot`` is then ``None``.

    Returns:
        The :class:`Case`; obstacles' vertices, the target and bounds in m and rad.

    Raises:
        CaseFileError: unreadable YAML, a missing or unknown field, an unknown unit, a malformed value, an
            invalid obstacle (duplicated vertex, non-planar or non-convex face, non-convex polytope,
            non-positive radius), bounds with min > max, or joint limits that do not contain the start.
    """
    path = Path(path)
    ctx = _Context(path)
    try:
        text = path.read_text()
    except OSError as exc:
        ctx.fail(f"cannot read the case file: {exc.strerror or exc}")
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        ctx.fail(f"not valid YAML: {exc}")
    top = _mapping(ctx, raw, "", _TOP_REQUIRED, _TOP_OPTIONAL)
    length, angle, time = _units(ctx, top["units"])
    lunit = top["units"]["length"]
    name = top["name"]
    if not isinstance(name, str) or not name:
        ctx.fail(f"must be a non-empty string, got {name!r}", field="name")

    obstacles = _obstacles(ctx, top["obstacles"], length, lunit)
    cap_raw = _mapping(ctx, top["capsule"], "capsule", ("p1", "p2", "radius"), ("n_edges",))
    capsule = _cylinder(ctx.at("capsule"), cap_raw, "capsule", "capsule.", length, lunit)

    tgt = _mapping(ctx, top["target"], "target", ("position", "rotation"))
    target = np.eye(4)
    target[:3, :3] = _rotation(ctx, tgt["rotation"], angle)
    target[:3, 3] = _vector(ctx, tgt["position"], 3, "target.position") * length

    start = _mapping(ctx, top["start"], "start", ("q",))
    q_start = _vector(ctx, start["q"], N_JOINTS, "start.q") * angle

    lim = _mapping(ctx, top["limits"], "limits", ("joint_lower", "joint_upper", "v_max", "a_max", "T_max"))
    joint_lower = _per_joint(ctx, lim["joint_lower"], "limits.joint_lower") * angle
    joint_upper = _per_joint(ctx, lim["joint_upper"], "limits.joint_upper") * angle
    v_max = _per_joint(ctx, lim["v_max"], "limits.v_max")
    a_max = _per_joint(ctx, lim["a_max"], "limits.a_max")
    for key, arr in (("v_max", v_max), ("a_max", a_max)):
        if (arr <= 0).any():
            ctx.fail(f"must be > 0 for every joint, got {arr.min():g}", field=f"limits.{key}")
    v_max = v_max * angle / time
    a_max = a_max * angle / time**2
    t_max = _positive(ctx, _number(ctx, lim["T_max"], "limits.T_max"), "limits.T_max", "s") * time
    _check_joint_limits(ctx, q_start, joint_lower, joint_upper)

    braw = _mapping(ctx, top["bounds"], "bounds", VARIABLE_NAMES)
    bounds = np.array(
        [
            _vector(ctx, braw[v], 2, f"bounds.{v}") * (length if is_len else angle)
            for v, is_len in zip(VARIABLE_NAMES, _VARIABLE_IS_LENGTH, strict=True)
        ]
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
    if not isinstance(description, str):
        ctx.fail(f"must be text, got {description!r}", field="description")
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
