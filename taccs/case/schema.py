"""What a case file may hold: its units, the keys of its settings, and the bounds of every value.

The campaign spec loader shares these (:mod:`taccs.campaign.spec`), so a spec's overrides are checked
against the same keys and bounds as a case file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

#: The repository root (of a clone).
REPO_ROOT = Path(__file__).resolve().parents[2]
#: ``robot:`` when the file does not say: the shipped URDF (a relative path not found beside the case file
#: is resolved against the shipped data folder, :data:`taccs.data.DATA_DIR`).
DEFAULT_ROBOT = "urdf/taccs.urdf"
#: Joints of the two arms (arm 1 J1-J6, arm 2 J1-J6).
N_JOINTS = 12
#: The layer-1 variables of Eq. 2, in the order of :attr:`Case.bounds`' rows: three lengths, three angles.
VARIABLE_NAMES = ("dx", "dy", "dz", "alpha", "beta", "gamma")
#: Whether each layer-1 variable is a length (else an angle): the unit its values are read in.
VARIABLE_IS_LENGTH = (True, True, True, False, False, False)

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


@dataclass(frozen=True)
class Limit:
    """An accepted range of a setting, in SI units, and why it is bounded (for the error message)."""

    lower: float
    upper: float
    why: str
    lower_inclusive: bool = True

    def refusal(self, value: float, scale: float, unit: str) -> str | None:
        """Why ``value`` (SI) is refused, or ``None`` if it is in range.

        Case files and campaign specs word the message alike, in the input's own units: ``scale`` SI per
        unit (``1e-3`` for mm), ``unit`` its name (``""`` for a plain number).
        """
        low_ok = value >= self.lower if self.lower_inclusive else value > self.lower
        if low_ok and value <= self.upper:
            return None
        bracket = "[" if self.lower_inclusive else "("
        unit_txt = f" {unit}" if unit else ""
        return (
            f"must lie in {bracket}{self.lower / scale:g}, {self.upper / scale:g}]{unit_txt}, got "
            f"{value / scale:g}{unit_txt} (bounded because {self.why})"
        )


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
