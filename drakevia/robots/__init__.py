"""Robot configs shipped with drakevia: ``drakevia robots`` lists them, ``--robot NAME`` uses one.

Each ``<name>.yaml`` here points at the unmodified robot files of the
``example-robot-data`` wheel (``pip install 'drakevia[robots]'``), found through
the installed package; HOAP-3 (``hoap3``) ships in ``models/hoap3_urdf``.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["SHIPPED_DIR", "shipped_robots"]

SHIPPED_DIR = Path(__file__).resolve().parent


def shipped_robots() -> dict[str, Path]:
    """Shipped config name -> config path (HOAP-3 first, then the others by name)."""
    from drakevia.model.config import default_robot_config_path

    out = {"hoap3": default_robot_config_path()}
    out.update({p.stem: p for p in sorted(SHIPPED_DIR.glob("*.yaml"))})
    return out
