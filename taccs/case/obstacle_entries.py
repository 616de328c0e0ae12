"""The ``obstacles:`` list and the ``capsule:`` of a case file, as validated obstacles (SI units).

Boxes in Table A1's layout are checked in one vectorised pass; any other polytope, and a box that pass
refuses, is checked one by one, which names the defect (:mod:`taccs.obstacles`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from taccs._messages import short_repr
from taccs.case.fields import (
    _check_limit,
    _check_limits,
    _Context,
    _integer,
    _mapping,
    _number,
    _positive,
    _text,
    _vector,
)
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
        ctx.fail(f"must be a list of at least 4 points, got {short_repr(verts)}", field="vertices")
    _check_limit(ctx, len(verts), "n_vertices", "vertices", 1.0, "vertices")
    vertices = _points(ctx, verts, "vertices") * length
    _check_limits(ctx, vertices, "coordinate", "vertices", length, unit)
    faces = None
    if "faces" in raw:
        if not isinstance(raw["faces"], list | tuple):
            ctx.fail(f"must be a list of 1-based vertex loops, got {short_repr(raw['faces'])}", field="faces")
        _check_limit(ctx, len(raw["faces"]), "n_faces", "faces", 1.0, "faces")
        faces = []
        for k, loop in enumerate(raw["faces"]):
            if not isinstance(loop, list | tuple) or len(loop) > len(verts):
                ctx.fail(
                    f"must be a list of at most {len(verts)} 1-based vertex numbers, got {short_repr(loop)}",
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
            octx.fail(f"unknown obstacle kind {short_repr(kind)}; known: box, cylinder", field="kind")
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
