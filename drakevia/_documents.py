"""Reading spec, plan, sweep and robot-config files: the parsed document of a YAML or JSON file.

A file that cannot be read (missing, unreadable, binary, over ``MAX_FILE_BYTES``,
malformed, a key given twice in one mapping) is refused with one clear error naming
the field, the path and what was expected. YAML and JSON parsers keep the last of two
equal keys silently (``tf_s: 1.5`` then ``tf_s: 2.0`` planned 2 s); here that is an error.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import yaml

from drakevia.errors import InputError, short_repr

__all__ = ["MAX_FILE_BYTES", "read_document"]

MAX_FILE_BYTES = 10_000_000


class _Duplicate(ValueError):
    """A key given twice in one mapping: ``where`` says where, when the parser knows."""

    def __init__(self, key: Any, where: str = "") -> None:
        super().__init__(key)
        self.key, self.where = key, where


class _UniqueKeyLoader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing a key given twice in one mapping (merge keys ``<<`` may be
    overridden, as YAML intends)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: dict[Any, str] = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=deep)
            mark = key_node.start_mark
            where = f"line {mark.line + 1}, column {mark.column + 1}"
            try:
                if key in seen:
                    raise _Duplicate(key, f"at {seen[key]} and {where}")
            except TypeError:  # an unhashable key: the base class says so
                break
            seen[key] = where
        return super().construct_mapping(node, deep=deep)


def _unique_pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """A JSON object's ``object_pairs_hook`` that refuses a key given twice."""
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _Duplicate(key)
        out[key] = value
    return out


def read_document(path: str | Path, field_name: str = "config", error: type[InputError] = InputError,
                  what: str = "") -> Any:
    """The parsed YAML or JSON document of a file (JSON for ``.json``, YAML otherwise), or a
    clear ``error`` naming ``field_name`` for a missing, unreadable, binary, huge or malformed file."""
    path = Path(path)
    kind = "JSON" if path.suffix.lower() == ".json" else "YAML"
    label = kind if kind == "JSON" else (path.suffix[1:] or kind)  # "valid yaml" for a .yaml file
    if not path.is_file():
        raise error(field_name, path, f"an existing {what or kind} file")
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise error(field_name, path, f"a readable file ({exc.strerror})") from None
    if len(raw) > MAX_FILE_BYTES:
        raise error(field_name, path, f"a file under {MAX_FILE_BYTES // 1_000_000} MB")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error(field_name, path,
                    f"a UTF-8 text {kind} file (byte {exc.start} is not text)") from None
    if "\x00" in text:
        raise error(field_name, path, f"a text {kind} file (it contains NUL bytes)")
    try:
        if kind == "JSON":
            return json.loads(text, object_pairs_hook=_unique_pairs)
        return yaml.load(text, Loader=_UniqueKeyLoader)  # a SafeLoader
    except _Duplicate as exc:
        raise error(field_name, path, f"each key once in a mapping ({short_repr(exc.key)} is given twice"
                    f"{' ' + exc.where if exc.where else ''})") from None
    except json.JSONDecodeError as exc:
        raise error(field_name, path, f"valid {label} ({exc.msg} at line {exc.lineno}, "
                    f"column {exc.colno})") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or type(exc).__name__
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        raise error(field_name, path, f"valid {label} ({problem}{where})") from None
    except (RecursionError, ValueError, OverflowError) as exc:
        raise error(field_name, path, f"valid {kind} ({type(exc).__name__})") from None
