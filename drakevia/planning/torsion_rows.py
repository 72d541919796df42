"""The support sole's torsional friction as a constraint family (``limits.torsion_coefficient_m``).

The floor holds the support sole against spinning about the vertical only up to a yaw moment
that grows with the normal force: |n_z^P| <= mu_t f_z, with n_z^P the floor's yaw moment about
the ZMP P = (p_x, p_y, 0), n_z^P = n_z - (p_x f_y - p_y f_x), and mu_t (m) a torsional friction
coefficient (for a rigid rectangular sole under Coulomb friction mu it is mu times a length of
the order of a third of the sole's half-diagonal). One row per sample, n_z^P / f_z in m, bounded
by +-mu_t; its Jacobian follows exactly from the wrench's and the ZMP's (no finite differences).
"""

from __future__ import annotations

import numpy as np

__all__ = ["FAMILY", "torsion_rows"]

FAMILY = "torsion_m"


def torsion_rows(wrench: np.ndarray, zmp: np.ndarray, jw: np.ndarray | None,
                 djz: np.ndarray | None) -> tuple[np.ndarray, np.ndarray | None]:
    """The rows' values (K, 1) in m and, given the wrench's (K, 6, D) and the ZMP's (K, 2, D) Jacobians,
    theirs (K, 1, D).

    Args:
        wrench: (K, 6) floor wrenches [moment about the sole origin; force], world axes.
        zmp: (K, 2) the ZMPs (``zmp_from_wrench``).
        jw: (K, 6, D) d wrench / d[q, qd, qdd], or None.
        djz: (K, 2, D) d zmp / d[q, qd, qdd], or None.
    """
    fx, fy, fz, nz = wrench[:, 3], wrench[:, 4], wrench[:, 5], wrench[:, 2]
    px, py = zmp[:, 0], zmp[:, 1]
    value = (nz - (px * fy - py * fx)) / fz
    if jw is None or djz is None:
        return value[:, None], None
    d = (jw[:, 2] - djz[:, 0] * fy[:, None] - px[:, None] * jw[:, 4] + djz[:, 1] * fx[:, None]
         + py[:, None] * jw[:, 3]) / fz[:, None] - value[:, None] * jw[:, 5] / fz[:, None]
    return value[:, None], d[:, None, :]
