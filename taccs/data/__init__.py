"""Files shipped inside the package: the robot's URDFs, the example cases and the campaign specs.

They are package data (found with :mod:`importlib.resources`), so they are there after a non-editable
``pip install``; in a clone the repository's ``urdf/`` and ``configs/`` are links to these folders::

    taccs/data/urdf/taccs.urdf              # the whole system (arm1.urdf, arm2.urdf, docking_link.urdf)
    taccs/data/configs/case1.yaml, case2.yaml
    taccs/data/configs/campaigns/smoke.yaml, table3.yaml

Shipped examples are found by name: ``example_case("case1")``, ``example_spec("table3")``;
``taccs.load_case("case1")`` and ``taccs plan case1`` use :func:`find_case`.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

__all__ = [
    "CONFIGS_DIR",
    "DATA_DIR",
    "URDF_DIR",
    "example_case",
    "example_cases",
    "example_spec",
    "example_specs",
    "find_case",
    "find_spec",
    "urdf_path",
]

#: The folder of the shipped files (a real folder: taccs is never installed zipped).
DATA_DIR = Path(str(files(__name__)))
URDF_DIR = DATA_DIR / "urdf"
CONFIGS_DIR = DATA_DIR / "configs"
_SPECS_DIR = CONFIGS_DIR / "campaigns"


def urdf_path(name: str = "taccs.urdf") -> Path:
    """A shipped URDF: ``taccs.urdf`` (default), ``arm1.urdf``, ``arm2.urdf`` or ``docking_link.urdf``."""
    return URDF_DIR / name


def _case_files() -> dict[str, Path]:
    """Shipped case files by name: the paper's cases, then the test scenes (``configs/scenes``)."""
    files = {p.stem: p for p in sorted((CONFIGS_DIR / "scenes").glob("*.yaml"))}
    files.update({p.stem: p for p in sorted(CONFIGS_DIR.glob("*.yaml"))})
    return files


def example_cases() -> tuple[str, ...]:
    """Names of the shipped example cases (``case1``, ``case2``) and test scenes (``configs/scenes``)."""
    return tuple(sorted(_case_files()))


def example_specs() -> tuple[str, ...]:
    """Names of the shipped campaign specs (``smoke``, ``table3``)."""
    return tuple(sorted(p.stem for p in _SPECS_DIR.glob("*.yaml")))


def example_case(name: str) -> Path:
    """The file of a shipped example case, e.g. ``example_case("case1")``.

    Raises:
        KeyError: no shipped case of that name (the message lists them).
    """
    files = _case_files()
    if name not in files:
        raise KeyError(f"no shipped example case {name!r}; shipped: {', '.join(sorted(files))}")
    return files[name]


def example_spec(name: str) -> Path:
    """The file of a shipped campaign spec, e.g. ``example_spec("table3")``.

    Raises:
        KeyError: no shipped spec of that name (the message lists them).
    """
    if name not in example_specs():
        raise KeyError(f"no shipped campaign spec {name!r}; shipped: {', '.join(example_specs())}")
    return _SPECS_DIR / f"{name}.yaml"


def _is_bare_name(text: str) -> bool:
    return bool(text) and "/" not in text and "\\" not in text and not text.endswith((".yaml", ".yml"))


def find_case(path_or_name: str | Path) -> Path:
    """A case file: the path itself if it exists or names a file, else the shipped example of that name.

    ``"case1"`` gives the shipped case 1 unless a file ``./case1`` exists; ``"configs/case1.yaml"`` is a
    path and is returned as given (the loader then names it if it does not exist).
    """
    p = Path(path_or_name)
    files = _case_files()
    if p.exists() or not _is_bare_name(str(path_or_name)) or p.name not in files:
        return p
    return files[p.name]


def find_spec(path_or_name: str | Path) -> Path:
    """A campaign spec: the path if it exists or names a file, else the shipped spec of that name."""
    p = Path(path_or_name)
    if p.exists() or not _is_bare_name(str(path_or_name)) or p.name not in example_specs():
        return p
    return _SPECS_DIR / f"{p.name}.yaml"
