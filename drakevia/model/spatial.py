"""Spatial-algebra helpers of the vectorised Newton-Euler pass (Featherstone's notation):
cross-product matrices, motion transforms, the z-axis rotation basis."""

from __future__ import annotations

import numpy as np

__all__ = ["CRM_Z", "Z1", "ZC", "ZS", "crf", "frame_with_z", "motion_xform", "shift", "skew"]

ZC = np.diag([1.0, 1.0, 0.0])  # Rz(q) = cos q * ZC + sin q * ZS + Z1
ZS = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
Z1 = np.diag([0.0, 0.0, 1.0])
CRM_Z = np.zeros((6, 6))  # v x [e_z; 0] = CRM_Z @ v = (w_y, -w_x, 0, u_y, -u_x, 0)
CRM_Z[[0, 1, 3, 4], [1, 0, 4, 3]] = [1.0, -1.0, 1.0, -1.0]


def skew(x: np.ndarray) -> np.ndarray:
    """(3, 3) matrix of the cross product x cross (.)."""
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


def motion_xform(et: np.ndarray, r: np.ndarray) -> np.ndarray:
    """(6, 6) motion transform parent -> child coordinates.

    et: (3, 3) parent -> child coordinate rotation (the transpose of the child's axes in the
    parent); r: child origin in the parent frame (m). Linear in et.
    """
    return np.block([[et, np.zeros((3, 3))], [-et @ skew(r), et]])


def crf(v: np.ndarray) -> np.ndarray:
    """(6, 6) spatial force cross product v ×* for v = [angular; linear]."""
    w, u = skew(v[:3]), skew(v[3:])
    return np.block([[w, u], [np.zeros((3, 3)), w]])


def shift(c: np.ndarray) -> np.ndarray:
    """(3, 3) parallel-axis term |c|^2 I - c c^T per unit mass (m^2)."""
    return c @ c * np.eye(3) - np.outer(c, c)


def frame_with_z(z: np.ndarray) -> np.ndarray:
    """A rotation matrix whose third column is z / |z| (first column world x made orthogonal,
    or the least aligned world axis when z is near x)."""
    z = z / np.linalg.norm(z)
    seed = np.eye(3)[int(np.argmin(np.abs(z)))] if abs(z[0]) > 0.9 else np.eye(3)[0]
    x = seed - z * (seed @ z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])
