"""The error of a campaign spec that cannot be run."""

from __future__ import annotations

from pathlib import Path

from taccs.errors import TaccsError


class CampaignSpecError(TaccsError, ValueError):
    """A campaign spec with a missing or unknown field, an unknown override key or a malformed value.

    Attributes:
        path: the spec file (``None`` for a spec built in code).
        field: the field or override key at fault, or ``None``.
    """

    def __init__(self, message: str, path: str | Path | None = None, field: str | None = None) -> None:
        where = ", ".join(p for p in (f"file {path}" if path else "", f"field {field}" if field else "") if p)
        super().__init__(f"{where}: {message}" if where else message)
        self.path = None if path is None else str(path)
        self.field = field
