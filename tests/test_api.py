"""The public API of ``taccs`` resolves, is documented, and ``import taccs`` stays light."""

from __future__ import annotations

import subprocess
import sys

import pytest

import taccs


@pytest.mark.parametrize("name", sorted(set(taccs.__all__) - {"__version__"}))
def test_public_name_resolves_and_is_documented(name: str) -> None:
    value = getattr(taccs, name)
    assert (value.__doc__ or "").strip(), f"taccs.{name} has no docstring"


def test_unknown_name_raises_attribute_error() -> None:
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        taccs.nonexistent  # noqa: B018


def test_import_is_light() -> None:
    code = "import sys, taccs; print(any(m in sys.modules for m in ('pinocchio', 'coal', 'meshcat')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
