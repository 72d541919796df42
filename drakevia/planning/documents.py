"""A spec's robot reference: None for HOAP-3, a shipped robot's name, or a config's absolute path.

Files are read by ``drakevia._documents.read_document`` (re-exported here for the planning layer).
"""

from __future__ import annotations

from pathlib import Path

from drakevia._documents import MAX_FILE_BYTES, read_document

__all__ = ["MAX_FILE_BYTES", "read_document", "resolve_robot"]


def resolve_robot(ref: str | None, base_dir: Path | None) -> str | None:
    """A spec's ``robot`` as a stable reference: None for HOAP-3, a shipped robot's name, or the
    absolute path of a config (a relative path is read from ``base_dir``, the folder of the file
    that names it)."""
    from drakevia.model.config import default_robot_config_path
    from drakevia.model.loading import resolve_robot as resolve_path
    from drakevia.model.loading import robot_reference

    if ref is None:
        return None
    path = resolve_path(ref, base_dir)
    if path.resolve() == default_robot_config_path().resolve():
        return None
    return robot_reference(path)
