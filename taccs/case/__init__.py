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

Modules: :mod:`~taccs.case.schema` (units, setting keys, input bounds), :mod:`~taccs.case.strict_yaml`
(reading the file), :mod:`~taccs.case.fields` (typed field readers), :mod:`~taccs.case.sections` (target,
limits, PSO, objective, robot), :mod:`~taccs.case.obstacle_entries` (obstacles and capsule),
:mod:`~taccs.case.case` (the :class:`Case`), :mod:`~taccs.case.loader` (:func:`load_case`).

``load_case("case1")`` loads a shipped example by name (:func:`taccs.data.find_case`).
"""

from __future__ import annotations

from taccs.case.case import Case
from taccs.case.loader import load_case
from taccs.case.schema import (
    ANGLE_UNITS,
    DEFAULT_ROBOT,
    INPUT_LIMITS,
    LENGTH_UNITS,
    MAX_DESCRIPTION_CHARS,
    MAX_FILE_BYTES,
    MAX_NAME_CHARS,
    N_JOINTS,
    OBJECTIVE_KEYS,
    PSO_KEYS,
    PSO_LAYERS,
    REPO_ROOT,
    TIME_UNITS,
    VARIABLE_NAMES,
    Limit,
)
from taccs.case.strict_yaml import YamlInputError, read_yaml

__all__ = [
    "ANGLE_UNITS",
    "Case",
    "DEFAULT_ROBOT",
    "INPUT_LIMITS",
    "LENGTH_UNITS",
    "Limit",
    "MAX_DESCRIPTION_CHARS",
    "MAX_FILE_BYTES",
    "MAX_NAME_CHARS",
    "N_JOINTS",
    "OBJECTIVE_KEYS",
    "PSO_KEYS",
    "PSO_LAYERS",
    "REPO_ROOT",
    "TIME_UNITS",
    "VARIABLE_NAMES",
    "YamlInputError",
    "load_case",
    "read_yaml",
]
