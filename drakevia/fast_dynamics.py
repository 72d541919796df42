"""BatchDynamics: HumanoidModel.evaluate_grid vectorised over samples, with exact derivatives.

The Drake plant of a ``HumanoidModel`` is read once (in double, at q = 0) into
a plain tree rooted at the support foot: bodies joined by welds are merged into
composite rigid bodies, and every controlled joint becomes a revolute joint
about the z axis of its child's frame. Each tree body gets a frame whose origin
lies on its joint axis, whose z axis is the joint axis (negated for a joint
traversed from its URDF child to its URDF parent) and which coincides in
orientation with the body's zero-configuration pose otherwise, so the joint
transform is a pure rotation Rz(q) after a constant offset. The root frame is
the world (= the support sole frame at q = 0).

``evaluate`` then runs the recursive Newton-Euler algorithm in body
coordinates with the K samples as a numpy axis (Python loops over bodies
only). Derivatives are forward mode: every spatial vector carries slot 0 = its
value and slots 1.. = its tangents along q (n), v (n) and, for accelerations
and forces, vd (n). Linear steps act on all slots at once; the one bilinear
term v x* I v is linearised at the value through a constant (6, 36) tensor per
body. Units: m, rad, s, kg, N, N m.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .errors import InputError, ModelError
from .robot import GridEvaluation, HumanoidModel

__all__ = ["BatchDynamics"]

_ZC = np.diag([1.0, 1.0, 0.0])  # Rz(q) = cos q * _ZC + sin q * _ZS + _Z1
_ZS = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
_Z1 = np.diag([0.0, 0.0, 1.0])
_CRM_EZ = ([0, 1, 3, 4], [1, 0, 4, 3], np.array([1.0, -1.0, 1.0, -1.0]))  # v x [e_z; 0] by components


def _skew(x: np.ndarray) -> np.ndarray:
    """(3, 3) matrix of the cross product x ×."""
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


def _motion_xform(et: np.ndarray, r: np.ndarray) -> np.ndarray:
    """(6, 6) motion transform parent -> child: child axes = parent axes @ et.T, child origin r (m)."""
    return np.block([[et, np.zeros((3, 3))], [-et @ _skew(r), et]])


def _crf(v: np.ndarray) -> np.ndarray:
    """(6, 6) spatial force cross product v ×* for v = [angular; linear]."""
    w, u = _skew(v[:3]), _skew(v[3:])
    return np.block([[w, u], [np.zeros((3, 3)), w]])


def _frame_with_z(z: np.ndarray) -> np.ndarray:
    """A rotation matrix whose third column is the unit vector z (first column near world x)."""
    z = z / np.linalg.norm(z)
    seed = np.eye(3)[int(np.argmin(np.abs(z)))] if abs(z[0]) > 0.9 else np.eye(3)[0]
    x = seed - z * (seed @ z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


class BatchDynamics:
    """Torques, floor wrench and points of a HumanoidModel on K samples at once.

    Attributes:
        model: the HumanoidModel read.
        n: number of controlled joints.
        parent: (n,) tree parent joint of each joint's child body (-1: the support-foot root).
        sign: (n,) +1 where the tree follows the URDF parent -> child direction, -1 where reversed.
    """

    def __init__(self, model: HumanoidModel) -> None:
        plant, n = model.plant, model.n
        self.model, self.n = model, n
        ctx = plant.CreateDefaultContext()
        plant.SetPositions(ctx, np.zeros(plant.num_positions()))
        plant.SetVelocities(ctx, np.zeros(plant.num_velocities()))
        world = int(plant.world_body().index())
        root_body = int(plant.GetFrameByName(model.config.support_sole_frame).body().index())
        index = {name: j for j, name in enumerate(model.joint_names)}
        from pydrake.multibody.tree import BodyIndex

        bodies = [plant.get_body(BodyIndex(i)) for i in range(plant.num_bodies())]
        group = {i: i for i in range(len(bodies))}

        def find(b: int) -> int:
            while group[b] != b:
                b = group[b]
            return b

        edges: dict[int, tuple[int, int]] = {}
        for ji in plant.GetJointIndices():
            joint = plant.get_joint(ji)
            pb, cb = int(joint.parent_body().index()), int(joint.child_body().index())
            if joint.name() in index:
                if joint.num_velocities() != 1 or not hasattr(joint, "revolute_axis"):
                    raise ModelError(f"controlled joint {joint.name()!r} is not revolute")
                edges[index[joint.name()]] = (pb, cb)
            elif joint.num_velocities() == 0:
                group[find(cb)] = find(pb)
            elif joint.index() != model._ground.index():
                raise ModelError(f"joint {joint.name()!r} is neither controlled, welded nor the ground joint")
        # Walk the composite bodies from the support foot over the controlled joints.
        root = find(root_body)
        node_of = {root: -1}
        self.parent, self.sign = np.full(n, -1), np.ones(n)
        order: list[int] = []
        frontier = [root]
        while frontier:
            here = frontier.pop(0)
            for j, (pb, cb) in sorted(edges.items()):
                ends = (find(pb), find(cb))
                if here not in ends or j in order:
                    continue
                other = ends[1] if ends[0] == here else ends[0]
                if other in node_of or other == here:
                    raise ModelError(f"joint {model.joint_names[j]!r} closes a kinematic loop")
                self.parent[j], self.sign[j] = node_of[here], 1.0 if other == ends[1] else -1.0
                node_of[other] = j
                order.append(j)
                frontier.append(other)
        missing = {find(b) for b in group} - set(node_of) - {find(world)}
        if len(order) != n or missing:
            raise ModelError("the controlled joints do not form a tree rooted at the support foot")
        self._order = order
        # Body frames at q = 0 (world coordinates): origin on the joint axis, z = signed axis.
        rot0, org0 = np.zeros((n, 3, 3)), np.zeros((n, 3))
        for j, name in enumerate(model.joint_names):
            joint = plant.GetJointByName(name)
            x_wf = joint.frame_on_parent().CalcPoseInWorld(ctx)
            rot0[j] = _frame_with_z(self.sign[j] * (x_wf.rotation().matrix() @ joint.revolute_axis()))
            org0[j] = x_wf.translation()
        pose0 = lambda k: (np.eye(3), np.zeros(3)) if k < 0 else (rot0[k], org0[k])  # noqa: E731
        self._rc, self._rs, self._r1 = np.zeros((3, n, 3, 3))
        self._r = np.zeros((n, 3))
        self._xc, self._xs, self._x1 = np.zeros((3, n, 6, 6))
        for j in range(n):
            rp, op = pose0(self.parent[j])
            rel, self._r[j] = rp.T @ rot0[j], rp.T @ (org0[j] - op)
            for e, xm, z in ((self._rc, self._xc, _ZC), (self._rs, self._xs, _ZS), (self._r1, self._x1, _Z1)):
                e[j] = rel @ z
                xm[j] = _motion_xform(e[j].T, self._r[j])
        # Composite spatial inertias about each body frame origin, in its axes.
        inertia = np.zeros((n + 1, 6, 6))  # row n: the root
        self._body_pose: dict[int, tuple[int, np.ndarray, np.ndarray]] = {}
        for bi, body in enumerate(bodies):
            if find(bi) == find(world):
                continue
            k = node_of[find(bi)]
            rk, ok = pose0(k)
            x_wb = body.EvalPoseInWorld(ctx)
            r_kb = rk.T @ x_wb.rotation().matrix()
            p_kb = rk.T @ (x_wb.translation() - ok)
            self._body_pose[bi] = (k, r_kb, p_kb)
            spatial = body.CalcSpatialInertiaInBodyFrame(ctx)
            mass, com_b = spatial.get_mass(), np.asarray(spatial.get_com())
            i_com = spatial.CalcRotationalInertia().CopyToFullMatrix3() - mass * (
                com_b @ com_b * np.eye(3) - np.outer(com_b, com_b))
            c, i_c = r_kb @ com_b + p_kb, r_kb @ i_com @ r_kb.T
            h = _skew(mass * c)
            inertia[k] += np.block([[i_c + mass * (c @ c * np.eye(3) - np.outer(c, c)), h],
                                    [h.T, mass * np.eye(3)]])
        self._inertia, self._root_inertia = inertia[:n], inertia[n]
        # L(v) = d(v x* I v)/dv = crf(v) I + B(I v), linear in v: L(v) = (v @ G).reshape(6, 6).
        basis = np.eye(6)
        self._g = np.zeros((n, 6, 36))
        for j in range(n):
            for c in range(6):
                f = self._inertia[j] @ basis[c]
                b = -np.block([[_skew(f[:3]), _skew(f[3:])], [_skew(f[3:]), np.zeros((3, 3))]])
                self._g[j, c] = (_crf(basis[c]) @ self._inertia[j] + b).reshape(36)
        self._a_root = np.concatenate([np.zeros(3), -np.asarray(plant.gravity_field().gravity_vector())])
        self._path = [self._ancestors(j) for j in range(n)]
        self._damping = np.array([plant.GetJointByName(j).default_damping() for j in model.joint_names])
        self._reflected = np.zeros(n)
        for ai in plant.GetJointActuatorIndices():
            actuator = plant.get_joint_actuator(ai)
            if actuator.joint().name() in index:
                self._reflected[index[actuator.joint().name()]] = actuator.default_reflected_inertia()

    def _ancestors(self, j: int) -> np.ndarray:
        """Joints from the root to joint j's child body, j included."""
        path = []
        while j >= 0:
            path.append(j)
            j = int(self.parent[j])
        return np.array(path[::-1], dtype=int)

    # ------------------------------------------------------------------ inputs
    def _batch(self, name: str, value: object) -> np.ndarray:
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise InputError(name, value, "a float array of shape (n,) or (K, n)") from None
        arr = arr[None] if arr.ndim == 1 else arr
        if arr.ndim != 2 or arr.shape[1] != self.n or len(arr) == 0:
            raise InputError(name, f"array of shape {np.shape(value)}", f"shape (n,) or (K, n) with n = {self.n}")
        if not np.all(np.isfinite(arr)):
            raise InputError(name, "non-finite entries", "finite joint values")
        return arr

    def _groups(self, points: Sequence[tuple[str, np.ndarray]]) -> list[tuple[int, np.ndarray]]:
        """(tree body, (P, 3) points in its frame) for each (frame name, points) group."""
        plant, out = self.model.plant, []
        for i, item in enumerate(points):
            try:
                name, pts = item
                pts = np.asarray(pts, dtype=float).reshape(-1, 3)
            except (TypeError, ValueError):
                raise InputError(f"points[{i}]", item, "(frame name, (P, 3) array in m)") from None
            if not isinstance(name, str) or not plant.HasFrameNamed(name) or not np.all(np.isfinite(pts)):
                raise InputError(f"points[{i}]", item, "a frame of the plant and finite (P, 3) points")
            frame = plant.GetFrameByName(name)
            if int(frame.body().index()) not in self._body_pose:
                raise InputError(f"points[{i}]", name, "a frame on a body of the robot")
            k, r_kb, p_kb = self._body_pose[int(frame.body().index())]
            x_bf = frame.GetFixedPoseInBodyFrame()
            out.append((k, (pts @ x_bf.rotation().matrix().T + x_bf.translation()) @ r_kb.T + p_kb))
        return out

    # ---------------------------------------------------------------- evaluate
    def evaluate(self, q: np.ndarray, v: np.ndarray, vd: np.ndarray,
                 points: Sequence[tuple[str, np.ndarray]] = (), gradient: bool = True) -> GridEvaluation:
        """Same contract and layout as ``HumanoidModel.evaluate_grid``.

        Args:
            q, v, vd: (K, n) or (n,) joint positions (rad), rates (rad/s), accelerations (rad/s^2).
            points: (frame name, (P_i, 3) points in that frame in m) groups.
            gradient: also return the Jacobians (K, r, 3n) with respect to [q, v, vd].

        Returns:
            GridEvaluation with values (K, n + 6 + 3P): torques (N m), the floor's wrench on
            the support sole [moment about its origin (N m); force (N)], world points (m).
        """
        qb, vb, ab = self._batch("q_rad", q), self._batch("v_rad_s", v), self._batch("vd_rad_s2", vd)
        if not len(qb) == len(vb) == len(ab):
            raise InputError("q, v, vd", (len(qb), len(vb), len(ab)), "the same number of samples")
        groups = self._groups(points)
        n, kk = self.n, len(qb)
        tv, ta = (1 + 2 * n, 1 + 3 * n) if gradient else (1, 1)
        cos, sin = np.cos(qb)[:, :, None, None], np.sin(qb)[:, :, None, None]
        xs = cos * self._xc + sin * self._xs + self._x1  # (K, n, 6, 6) parent -> child
        dxs = cos * self._xs - sin * self._xc
        vel, acc, force = {-1: np.zeros((kk, tv, 6))}, {-1: np.zeros((kk, ta, 6))}, {}
        acc[-1][:, 0] = self._a_root  # gravity as an upward acceleration of the root
        force[-1] = acc[-1] @ self._root_inertia.T
        idx, src, sgn = _CRM_EZ
        for j in self._order:
            p, x = int(self.parent[j]), xs[:, j]
            vj = vel[p] @ x.transpose(0, 2, 1)
            vj[:, 0, 2] += vb[:, j]
            aj = acc[p] @ x.transpose(0, 2, 1)
            aj[:, 0, 2] += ab[:, j]
            if gradient:
                vj[:, 1 + j] += np.einsum("kab,kb->ka", dxs[:, j], vel[p][:, 0])
                vj[:, 1 + n + j, 2] += 1.0
                aj[:, 1 + j] += np.einsum("kab,kb->ka", dxs[:, j], acc[p][:, 0])
                aj[:, 1 + 2 * n + j, 2] += 1.0
                aj[:, 1 + n + j, idx] += vj[:, 0, src] * sgn
            aj[:, :tv, idx] += (vb[:, j, None, None] * sgn) * vj[:, :, src]  # v x S qd
            fj = (aj.reshape(-1, 6) @ self._inertia[j].T).reshape(kk, ta, 6)
            lin = (vj[:, 0] @ self._g[j]).reshape(kk, 6, 6)
            vl = vj @ lin.transpose(0, 2, 1)
            fj[:, :tv] += vl
            fj[:, 0] -= 0.5 * vl[:, 0]
            vel[j], acc[j], force[j] = vj, aj, fj
        tau = np.zeros((kk, n, ta))
        for j in reversed(self._order):
            p, fj = int(self.parent[j]), force[j]
            tau[:, j] = fj[:, :, 2]
            force[p] += fj @ xs[:, j]
            if gradient:
                force[p][:, 1 + j] += np.einsum("kab,ka->kb", dxs[:, j], fj[:, 0])
        tau[:, :, 0] += self._damping * vb + self._reflected * ab
        if gradient:
            tau[:, np.arange(n), 1 + n + np.arange(n)] += self._damping
            tau[:, np.arange(n), 1 + 2 * n + np.arange(n)] += self._reflected
        n_pts = sum(len(pts) for _, pts in groups)
        values = np.zeros((kk, n + 6 + 3 * n_pts))
        jac = np.zeros((kk, n + 6 + 3 * n_pts, 3 * n)) if gradient else None
        values[:, :n], values[:, n:n + 6] = tau[:, :, 0], force[-1][:, 0]
        if gradient:
            jac[:, :n], jac[:, n:n + 6] = tau[:, :, 1:], force[-1][:, 1:].transpose(0, 2, 1)
        if groups:
            self._points(qb, groups, values, jac)
        return GridEvaluation(values, jac, n, n_pts)

    def _points(self, qb: np.ndarray, groups: list[tuple[int, np.ndarray]], values: np.ndarray,
                jac: np.ndarray | None) -> None:
        """Write world point positions (m) and their q-derivatives into values / jac in place."""
        n, kk = self.n, len(qb)
        cos, sin = np.cos(qb)[:, :, None, None], np.sin(qb)[:, :, None, None]
        rel = cos * self._rc + sin * self._rs + self._r1  # (K, n, 3, 3) child axes in parent axes
        rot, org = np.zeros((kk, n + 1, 3, 3)), np.zeros((kk, n + 1, 3))  # slot -1 = n: the root
        rot[:, n] = np.eye(3)
        for j in self._order:
            p = int(self.parent[j])
            org[:, j] = org[:, p] + rot[:, p] @ self._r[j]
            rot[:, j] = rot[:, p] @ rel[:, j]
        row = n + 6
        for k, pts in groups:
            world = org[:, k, None] + pts @ rot[:, k].transpose(0, 2, 1)  # (K, P, 3)
            values[:, row:row + 3 * len(pts)] = world.reshape(kk, -1)
            if jac is not None and k >= 0:
                path = self._path[k]
                axis, origin = rot[:, path][..., 2], org[:, path]  # (K, m, 3)
                d = np.cross(axis[:, None], world[:, :, None] - origin[:, None])  # (K, P, m, 3)
                block = np.zeros((kk, len(pts), 3, n))
                block[..., path] = d.transpose(0, 1, 3, 2)
                jac[:, row:row + 3 * len(pts), :n] = block.reshape(kk, -1, n)
            row += 3 * len(pts)
