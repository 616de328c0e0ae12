"""Strict YAML reading: UTF-8 text of bounded size, no key given twice (case files and campaign specs)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from taccs.case.schema import MAX_FILE_BYTES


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
