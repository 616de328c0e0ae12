"""Loading a case file: read it strictly, check every section, convert to SI, build the :class:`Case`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from taccs._messages import short_repr
from taccs.case.case import Case
from taccs.case.fields import (
    _check_limit,
    _check_limits,
    _Context,
    _mapping,
    _number,
    _per_joint,
    _positive,
    _text,
    _units,
    _vector,
)
from taccs.case.obstacle_entries import _cylinder, _obstacles
from taccs.case.schema import (
    DEFAULT_ROBOT,
    MAX_DESCRIPTION_CHARS,
    N_JOINTS,
    PSO_LAYERS,
    VARIABLE_IS_LENGTH,
    VARIABLE_NAMES,
)
from taccs.case.sections import (
    _check_bounds_order,
    _check_joint_limits,
    _parse_objective,
    _parse_pso_layer,
    _resolve_robot,
    _rotation,
)
from taccs.case.strict_yaml import YamlInputError, read_yaml
from taccs.data import find_case
from taccs.errors import CaseFileError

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
        raise CaseFileError(f"a case is a file path or a shipped example's name, got {short_repr(path)}")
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
            for v, is_len in zip(VARIABLE_NAMES, VARIABLE_IS_LENGTH, strict=True)
        ]
    )
    for i, (v, is_len) in enumerate(zip(VARIABLE_NAMES, VARIABLE_IS_LENGTH, strict=True)):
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
            f"must be text of at most {MAX_DESCRIPTION_CHARS} characters, got {short_repr(description)}",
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
