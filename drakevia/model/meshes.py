"""Meshes that Drake cannot take as they are: collision meshes become boxes, visuals become OBJ.

Planning needs no meshes (its plant has no SceneGraph). The simulation and
``show`` do:

- a collision mesh that is not .obj/.vtk/.gltf (Drake's convex hulls take only
  those) is converted to OBJ with ``trimesh`` (Drake then uses its convex hull);
  failing that it is replaced by its bounding box; where the mesh cannot be
  read at all it is dropped, with one warning that counts them;
- a visual mesh in another format (STL, DAE) is converted to OBJ in a
  per-process temporary folder (a DAE's ``Y_UP`` axis is turned to Z up, as
  COLLADA asks); where that fails it is dropped, with a warning, and ``show``
  falls back on the collision shapes and the scene's simple shapes.

The robot's own files are never written.
"""

from __future__ import annotations

import hashlib
import tempfile
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["MeshFilter"]

DRAKE_COLLISION = (".obj", ".vtk", ".gltf")
DRAKE_VISUAL = (".obj", ".gltf", ".glb")
_CACHE: dict[str, Path] = {}


def _load(path: Path):
    """The mesh as one trimesh.Trimesh in the file's own axes (Z up), or None."""
    try:
        import trimesh
    except ImportError:
        return None
    try:
        mesh = trimesh.load(str(path), force="mesh")
    except Exception:  # noqa: BLE001 - trimesh raises many kinds (missing pycollada, bad files)
        return None
    if mesh is None or not hasattr(mesh, "vertices") or len(mesh.vertices) == 0:
        return None
    if path.suffix.lower() == ".dae" and b"<up_axis>Y_UP</up_axis>" in path.read_bytes()[:8192]:
        mesh.apply_transform(np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1.0]]))
    return mesh


def _scale(mesh_element: ET.Element) -> np.ndarray:
    try:
        values = [float(v) for v in mesh_element.get("scale", "1 1 1").split()]
    except ValueError:
        values = [1.0]
    return np.array(values * 3 if len(values) == 1 else values[:3], dtype=float)


def _rpy_matrix(rpy) -> np.ndarray:
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


@dataclass
class MeshFilter:
    """A ``mesh_filter`` for ``drake_urdf_text``; counts what it replaced, converted or dropped."""

    boxes: int = 0
    converted: int = 0
    dropped: list[str] = field(default_factory=list)

    def __call__(self, element: ET.Element, mesh: ET.Element, path: Path, kind: str) -> bool:
        """Whether to keep ``mesh`` (at ``path``) of a visual or collision ``element`` (``kind``)."""
        suffix = path.suffix.lower()
        if kind == "collision":
            if suffix in DRAKE_COLLISION and path.is_file():
                return True
            # Drake takes an OBJ's convex hull, much tighter than a bounding box.
            return self._convert(mesh, path, kind) or self._box(element, mesh, path)
        if suffix in DRAKE_VISUAL and path.is_file():
            return True
        return self._convert(mesh, path, kind)

    def _box(self, element: ET.Element, mesh_element: ET.Element, path: Path) -> bool:
        mesh = _load(path) if path.is_file() else None
        if mesh is None:
            self.dropped.append(f"collision {path.name}")
            return False
        scale = _scale(mesh_element)
        lo, hi = mesh.bounds[0] * scale, mesh.bounds[1] * scale
        lo, hi = np.minimum(lo, hi), np.maximum(lo, hi)  # a negative scale mirrors
        origin = element.find("origin")
        xyz = np.array(
            [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
        )
        rpy = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
        centre = xyz + _rpy_matrix(rpy) @ ((lo + hi) / 2)
        if origin is None:
            origin = ET.SubElement(element, "origin")
        origin.set("xyz", " ".join(f"{v:.9g}" for v in centre))
        origin.set("rpy", " ".join(f"{v:.9g}" for v in rpy))
        geometry = element.find("geometry")
        if geometry is None:  # the caller found the mesh inside <geometry>
            return False
        geometry.remove(mesh_element)
        ET.SubElement(geometry, "box", size=" ".join(f"{max(v, 1e-4):.9g}" for v in hi - lo))
        self.boxes += 1
        return True

    def _convert(self, mesh_element: ET.Element, path: Path, kind: str) -> bool:
        key = str(path)
        if key not in _CACHE:
            folder = Path(tempfile.gettempdir()) / "drakevia_meshes"
            stamp = f"{key}:{path.stat().st_mtime_ns if path.is_file() else 0}"
            out = folder / f"{path.stem}_{hashlib.sha1(stamp.encode()).hexdigest()[:10]}.obj"
            mesh = None if out.is_file() else (_load(path) if path.is_file() else None)
            if mesh is None and not out.is_file():
                if kind == "visual":
                    self.dropped.append(f"visual {path.name}")
                return False
            folder.mkdir(exist_ok=True)
            if not out.is_file():
                from trimesh.exchange.obj import export_obj

                tmp = out.with_suffix(f".{id(self)}.tmp")
                tmp.write_text(export_obj(mesh, include_normals=True, include_texture=False))
                tmp.replace(out)
            _CACHE[key] = out
        mesh_element.set("filename", "file://" + str(_CACHE[key]))
        self.converted += 1
        return True

    def warn(self, what: str) -> None:
        """One warning line if anything was dropped (boxes and conversions are expected, not warned)."""
        if self.dropped:
            warnings.warn(f"{what}: {len(self.dropped)} meshes could not be read and were left out "
                          f"(install trimesh and pycollada: pip install 'drakevia[robots]'): "
                          + ", ".join(self.dropped[:5]) + (" ..." if len(self.dropped) > 5 else ""),
                          stacklevel=3)
