"""The paper's published numbers (Section 5): Tables 3 and 4 and Table 4's constraints, for comparison."""

from __future__ import annotations

#: Table 3 of the paper: case -> method -> (mu [s], sigma [s], c_v [%]) of the convergence time over 30 runs.
PAPER_TABLE3: dict[str, dict[str, tuple[float, float, float]]] = {
    "case1": {"single": (145.54, 51.67, 35.51), "bilayer": (40.12, 10.58, 26.39)},
    "case2": {"single": (52.48, 18.66, 35.55), "bilayer": (19.08, 3.26, 17.10)},
}

#: Table 4's parameter rows, in order, with their units as the paper prints them.
TABLE4_PARAMETERS: tuple[tuple[str, str], ...] = (
    ("dx", "mm"),
    ("dy", "mm"),
    ("dz", "mm"),
    ("alpha", "deg"),
    ("beta", "deg"),
    ("gamma", "deg"),
    ("V_max", "deg/s"),
    ("A_max", "deg/s^2"),
    ("T", "s"),
    ("Path", "rad"),
    ("F", "-"),
)

#: Table 4 of the paper: case -> method -> parameter -> value (units of :data:`TABLE4_PARAMETERS`;
#: Path is printed as "deg" in the paper but is in rad, docs/decisions.md, Energy term).
PAPER_TABLE4: dict[str, dict[str, dict[str, float]]] = {
    case: {
        method: dict(zip((name for name, _ in TABLE4_PARAMETERS), values, strict=True))
        for method, values in by_method.items()
    }
    for case, by_method in {
        "case1": {
            "bilayer": (2016.08, 604.94, 2148.84, 92.66, 76.65, 86.73, 77.71, 103.80, 4.67, 9.82, 14.49),
            "single": (1628.35, 675.01, 1797.81, -24.45, 64.71, 2.64, 64.51, 95.67, 4.98, 9.06, 14.04),
        },
        "case2": {
            "bilayer": (1871.38, 1102.91, 1394.95, 22.37, 72.61, 17.02, 95.97, 136.82, 4.21, 11.37, 15.58),
            "single": (1652.65, 1246.74, 1521.54, -77.82, 25.74, -72.95, 96.94, 138.06, 4.37, 11.42, 15.79),
        },
    }.items()
}

#: Table 4's "Constraints" column for the frame-2 variables: case -> variable -> [min, max] (mm / deg).
PAPER_BOUNDS: dict[str, dict[str, tuple[float, float]]] = {
    "case1": {
        "dx": (1500.0, 3000.0),
        "dy": (-1000.0, 1000.0),
        "dz": (820.0, 2200.0),
        "alpha": (-180.0, 180.0),
        "beta": (-90.0, 90.0),
        "gamma": (-180.0, 180.0),
    },
    "case2": {
        "dx": (1500.0, 2800.0),
        "dy": (-200.0, 1800.0),
        "dz": (800.0, 1880.0),
        "alpha": (-180.0, 180.0),
        "beta": (-90.0, 90.0),
        "gamma": (-180.0, 180.0),
    },
}

#: Table 4's "Constraints" column for the other parameters, as the paper prints it.
TABLE4_CONSTRAINT_TEXT = {"V_max": "<= 120", "A_max": "<= 200", "T": "<= 20", "Path": "-", "F": "-"}
