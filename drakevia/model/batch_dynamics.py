"""BatchDynamics: DrakeGridDynamics.evaluate vectorised over samples, with exact derivatives.

The Drake plant of a ``HumanoidModel`` is read once (in double, at q = 0) into
a plain tree rooted at the support foot: bodies joined by welds are merged into
composite rigid bodies, and the tree is walked from the support foot over the
controlled joints. Each tree body gets a frame whose origin lies on its joint
axis and whose z axis is the world joint axis at q = 0, negated for a joint
traversed from its URDF child to its URDF parent (the support leg: the URDF is
rooted at the pelvis), so the child turns by Rz(q) about its own origin after a
constant offset, q being the URDF angle. The root frame is the world (= the
support sole frame at q = 0).

``evaluate`` then runs the recursive Newton-Euler algorithm in body
coordinates: in C one sample at a time (``rnea_compiled``, when the extension
was built), else with the K samples as a numpy axis (Python loops over bodies
only); ``passes`` chooses. Derivatives are forward mode: every spatial vector carries slot 0 = its
value and further slots = its tangents along each joint's (q, v, vd), joints in
depth-first order so that a body's arrays stop after its own subtree's slots.
Linear steps act on all slots at once; the one bilinear term v x* I v is
linearised at the value through a constant tensor per body. Joint damping and
reflected (rotor) inertia are included as Drake includes them. Forward
kinematics of the same tree gives the points and their q-Jacobians. Units: m,
rad, s, kg, N, N m.
"""

from __future__ import annotations

import weakref
from collections.abc import Sequence
from typing import TYPE_CHECKING, cast

import numpy as np
import numpy.typing as npt

from drakevia.errors import InputError, ModelError
from drakevia.model import passes
from drakevia.model.drake_dynamics import GridEvaluation
from drakevia.model.eigen import eigen
from drakevia.model.humanoid import HumanoidModel
from drakevia.model.passes import VALUES_PASS_MIN_SAMPLES
from drakevia.model.rnea_tangents import direction_seeds
from drakevia.model.spatial import Z1, ZC, ZS, crf, frame_with_z, motion_xform, shift, skew
from drakevia.model.tree_points import point_nodes

if TYPE_CHECKING:
    from pydrake.multibody.tree import RevoluteJoint
    from pydrake.systems.framework import Context

    from drakevia.model.dynamics_tree import DynamicsTree

__all__ = ["BatchDynamics", "VALUES_PASS_MIN_SAMPLES"]


_BUILT: weakref.WeakKeyDictionary[HumanoidModel, BatchDynamics] = weakref.WeakKeyDictionary()

class BatchDynamics:
    """Torques, floor wrench and points of a HumanoidModel on K samples at once.

    Attributes:
        model: the HumanoidModel read.
        n: number of controlled joints.
        parent: (n,) tree parent joint of each joint's child body (-1: the support-foot root).
        sign: (n,) +1 where the tree follows the URDF parent -> child direction, -1 where reversed.
    """

    @classmethod
    def of(cls, model: HumanoidModel) -> BatchDynamics:
        """The model's BatchDynamics, built once per model (the tree walk and inertias cost
        ~30 ms, a tenth of a re-plan) and shared like the model's own Drake contexts: not
        re-entrant, one thread at a time."""
        found = _BUILT.get(model)
        if found is None:
            found = _BUILT[model] = cls(model)
        return found

    def __init__(self, model: HumanoidModel) -> None:
        from pydrake.multibody.tree import BodyIndex

        plant, n = model.plant, model.n
        self.model, self.n = model, n
        ctx = plant.CreateDefaultContext()
        plant.SetPositions(ctx, eigen(np.zeros(plant.num_positions())))  # every controlled joint at 0
        bodies = [plant.get_body(BodyIndex(i)) for i in range(plant.num_bodies())]
        comp = self._tree(model, len(bodies))
        self._frames(model, ctx)
        self._inertias(bodies, comp, ctx)
        self._a_root = np.concatenate([np.zeros(3), -np.asarray(plant.gravity_field().gravity_vector())])
        joints = [cast("RevoluteJoint", plant.GetJointByName(j)) for j in model.joint_names]  # see _tree
        self._damping = np.array([joint.default_damping() for joint in joints])
        self._reflected = np.zeros(n)
        self._work: dict[int, tuple] = {}
        self._nodes: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
        for ai in plant.GetJointActuatorIndices():
            actuator = plant.get_joint_actuator(ai)
            if actuator.joint().name() in model.joint_names:
                self._reflected[model.joint_names.index(actuator.joint().name())] = (
                    actuator.default_reflected_inertia())

    def _tree(self, model: HumanoidModel, n_bodies: int) -> dict[int, int]:
        """Merge welded bodies, walk the controlled joints from the support foot; body -> tree node."""
        plant, n = model.plant, model.n
        group = list(range(n_bodies))

        def find(b: int) -> int:
            while group[b] != b:
                b = group[b]
            return b

        edges: dict[int, tuple[int, int]] = {}
        for ji in plant.GetJointIndices():
            joint = plant.get_joint(ji)
            pb, cb = int(joint.parent_body().index()), int(joint.child_body().index())
            if joint.name() in model.joint_names:
                if joint.num_velocities() != 1 or not hasattr(joint, "revolute_axis"):
                    raise ModelError(f"controlled joint {joint.name()!r} is not revolute")
                edges[model.joint_names.index(joint.name())] = (pb, cb)
            elif joint.num_velocities() == 0:
                group[find(cb)] = find(pb)
            elif joint.index() != model.ground_joint.index():
                raise ModelError(f"joint {joint.name()!r} is neither controlled, welded nor the ground joint")
        root = find(int(plant.GetFrameByName(model.config.support_sole_frame).body().index()))
        node_of, frontier, order = {root: -1}, [root], []
        self.parent, self.sign = np.full(n, -1), np.ones(n)
        while frontier:  # breadth first over composite bodies
            here = frontier.pop(0)
            for j, (pb, cb) in edges.items():
                ends = (find(pb), find(cb))
                if here not in ends or j in order:
                    continue
                other = ends[1] if ends[0] == here else ends[0]
                if other in node_of:
                    raise ModelError(f"joint {model.joint_names[j]!r} closes a kinematic loop")
                self.parent[j], self.sign[j] = node_of[here], 1.0 if other == ends[1] else -1.0
                node_of[other] = j
                order.append(j)
                frontier.append(other)
        world = find(int(plant.world_body().index()))
        if len(order) != n or {find(b) for b in group} - set(node_of) - {world}:
            raise ModelError("the controlled joints do not form a tree rooted at the support foot")
        # Depth-first preorder, small subtrees first: a body's ancestors then precede it and its
        # subtree is contiguous, so its tangents live in a prefix of the slots (see evaluate).
        size = np.ones(n, dtype=int)
        for j in reversed(order):
            if self.parent[j] >= 0:
                size[self.parent[j]] += size[j]
        self._order, stack = [], [-1]
        while stack:
            k = stack.pop()
            self._order += [k] if k >= 0 else []
            stack += sorted((j for j in order if self.parent[j] == k), key=lambda j: -size[j])
        pos = np.empty(n, dtype=int)
        pos[self._order] = np.arange(n)
        # With S tangent directions per joint, joint j's are slots 1 + S pos[j] + s (slot 0: the
        # value), its motion's tangents stop at 1 + S (pos[j] + 1) and its force's at
        # 1 + S (pos[j] + size[j]).
        self._pos, self._size = pos, size
        self._mask = np.zeros((n + 1, n))  # row k: joints between the root and body k (row n: root)
        for j in range(n):
            k = j
            while k >= 0:
                self._mask[j, k] = 1.0
                k = int(self.parent[k])
        return {b: node_of[find(b)] for b in range(n_bodies) if find(b) != world}

    def _frames(self, model: HumanoidModel, ctx: Context) -> None:
        """Body frames at q = 0: origin on the joint axis, z the signed axis; joint transforms."""
        n = self.n
        self._rot0, self._org0 = np.zeros((n + 1, 3, 3)), np.zeros((n + 1, 3))  # row n: root = world
        self._rot0[n] = np.eye(3)
        for j, name in enumerate(model.joint_names):
            # __init__ admitted only one-dof joints with a revolute axis
            joint = cast("RevoluteJoint", model.plant.GetJointByName(name))
            x_wf = joint.frame_on_parent().CalcPoseInWorld(ctx)
            axis = np.asarray(joint.revolute_axis())
            self._rot0[j] = frame_with_z(self.sign[j] * (x_wf.rotation().matrix() @ axis))
            self._org0[j] = x_wf.translation()
        # X(q) = cos q Xc + sin q Xs + X1 (and the same for the rotation): bases (n, [c, s, 1], ...).
        xb, rb, self._r = np.zeros((n, 3, 6, 6)), np.zeros((n, 3, 3, 3)), np.zeros((n, 3))
        for j in range(n):
            rp, op = self._rot0[self.parent[j]], self._org0[self.parent[j]]
            rel, self._r[j] = rp.T @ self._rot0[j], rp.T @ (self._org0[j] - op)  # child in parent
            for c, z in enumerate((ZC, ZS, Z1)):
                rb[j, c] = rel @ z
                xb[j, c] = motion_xform(rb[j, c].T, self._r[j])
        self._xbasis, self._rbasis = xb.reshape(n, 3, 36), rb.reshape(n, 3, 9)

    def _inertias(self, bodies: list, comp: dict[int, int], ctx: Context) -> None:
        """Composite spatial inertias (kg, kg m, kg m^2) about each body frame origin, in its axes."""
        n = self.n
        inertia = np.zeros((n + 1, 6, 6))  # row n: the root
        self._body_pose: dict[int, tuple[int, np.ndarray, np.ndarray]] = {}
        for b, k in comp.items():
            rk, ok = self._rot0[k], self._org0[k]
            x_wb = bodies[b].EvalPoseInWorld(ctx)
            r_kb, p_kb = rk.T @ x_wb.rotation().matrix(), rk.T @ (x_wb.translation() - ok)
            self._body_pose[b] = (k, r_kb, p_kb)
            spatial = bodies[b].CalcSpatialInertiaInBodyFrame(ctx)
            mass, com_b = spatial.get_mass(), np.asarray(spatial.get_com())
            i_com = spatial.CalcRotationalInertia().CopyToFullMatrix3() - mass * shift(com_b)
            c, i_c = r_kb @ com_b + p_kb, r_kb @ i_com @ r_kb.T
            h = skew(mass * c)
            inertia[k] += np.block([[i_c + mass * shift(c), h], [h.T, mass * np.eye(3)]])
        self._inertia, self._root_inertia = inertia[:n], inertia[n]
        # L(v) = d(v x* I v)/dv = crf(v) I + B(I v) with B(f) a = a x* f is linear in v, and
        # v x* I v = L(v) v / 2: [L(v) | I] = (v @ G).reshape(6, 12) + [0 | I], G constant.
        self._g: np.ndarray = np.zeros((n, 6, 6, 12))
        self._li0 = np.zeros((n, 6, 12))
        for j in range(n):
            self._li0[j, :, 6:] = self._inertia[j]
            for col, e in enumerate(np.eye(6)):
                f = self._inertia[j] @ e
                cross = -np.block([[skew(f[:3]), skew(f[3:])], [skew(f[3:]), np.zeros((3, 3))]])
                self._g[j, col, :, :6] = crf(e) @ self._inertia[j] + cross
        self._g = self._g.reshape(n, 6, 72)

    @property
    def tree(self) -> DynamicsTree:
        """The tree and inertias read from the plant: a public read-only view (model.dynamics_tree)."""
        from drakevia.model.dynamics_tree import DynamicsTree

        return DynamicsTree.of(self)

    # ------------------------------------------------------------------ inputs
    def _batch(self, name: str, value: npt.ArrayLike) -> np.ndarray:
        """Value as a finite float (K, n) array; a single (n,) sample becomes K = 1."""
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise InputError(name, value, "a float array of shape (n,) or (K, n)") from None
        arr = arr[None] if arr.ndim == 1 else arr
        if arr.ndim != 2 or arr.shape[1] != self.n or len(arr) == 0:
            raise InputError(name, f"array of shape {np.shape(value)}",
                             f"shape (n,) or (K, n) with n = {self.n} and K >= 1")
        if not np.all(np.isfinite(arr)):
            raise InputError(name, "non-finite entries", "finite joint values")
        return arr

    def _groups(self, points: Sequence[tuple[str, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
        """Tree body (P,) and position (P, 3) in its frame (m) of every requested point, in order
        (memoised per request: the grid asks for the same points on every evaluation)."""
        try:
            key = tuple((name, np.asarray(pts, dtype=float).tobytes()) for name, pts in points)
        except (TypeError, ValueError):
            return point_nodes(self, points)  # point_nodes names what is wrong
        found = self._nodes.get(key)
        if found is None:
            found = self._nodes[key] = point_nodes(self, points)
        return found

    def _workspace(self, kk: int, slots: int) -> tuple[dict, dict, np.ndarray, np.ndarray]:
        """(K, ...) views of reused scratch arrays: motions, forces, the step matrix, torques.

        ``slots``: tangents per joint (0: values only). evaluate writes the same entries on
        every call with the same ``slots`` and never the others, which stay zero. Reuse keeps
        the ~5 MB that a K = 60 gradient pass touches mapped (fresh arrays cost some 1000 page
        faults, a fifth of the run time), so an instance is not re-entrant, like the Drake
        contexts of a HumanoidModel.
        """
        n, ws = self.n, self._work.get(slots)
        if ws is None or len(ws[2]) < kk:
            cap, one = max(kk, 0 if ws is None else len(ws[2])), np.ones(n + 1, dtype=int)
            pos = self._pos
            fwd = np.append(1 + slots * (pos + 1), 1) if slots else one  # index -1: the root
            full = np.append(1 + slots * (pos + self._size), 1 + slots * n) if slots else one
            ws = ({k: np.zeros((cap, 12, fwd[k])) for k in range(-1, n)},
                  {k: np.zeros((cap, 6, full[k])) for k in range(-1, n)},
                  np.zeros((cap, 12, 12)), np.zeros((cap, n, full[-1])))
            self._work[slots] = ws
        motion, force = {k: a[:kk] for k, a in ws[0].items()}, {k: a[:kk] for k, a in ws[1].items()}
        force[-1].fill(0.0)  # the root accumulates every joint's force
        return motion, force, ws[2][:kk], ws[3][:kk]

    # ---------------------------------------------------------------- evaluate
    def evaluate(self, q: np.ndarray, v: np.ndarray, vd: np.ndarray,
                 points: Sequence[tuple[str, np.ndarray]] = (), gradient: bool = True,
                 seeds: Sequence[np.ndarray] | None = None) -> GridEvaluation:
        """Same contract and layout as ``DrakeGridDynamics.evaluate`` (drakevia.model.drake_dynamics).

        Args:
            q: (K, n) or (n,) joint positions (rad).
            v: (K, n) or (n,) joint rates (rad/s).
            vd: (K, n) or (n,) joint accelerations (rad/s^2).
            points: (frame name, (P_i, 3) points in that frame in m) groups.
            gradient: also return the Jacobians (K, r, 3n) with respect to [q, v, vd].
            seeds: with ``gradient``, derivatives along S directions per joint instead: three
                (K, S) arrays (w_q, w_v, w_vd); direction s of joint j moves (q_j, v_j, vd_j) by
                (w_q[k, s], w_v[k, s], w_vd[k, s]) at sample k. The Jacobians are then (K, r, S n),
                column s n + j: for a shared-basis parameterisation (q^(d) = fixed + W_d X.reshape(p, n))
                the W_d themselves give d/dX directly, with no chain rule afterwards.

        Returns:
            GridEvaluation with values (K, n + 6 + 3P): torques (N m), the floor's wrench on
            the support sole [moment about its origin (N m); force (N)], world points (m).
        """
        qb, vb, ab = self._batch("q_rad", q), self._batch("v_rad_s", v), self._batch("vd_rad_s2", vd)
        if not len(qb) == len(vb) == len(ab):
            raise InputError("q, v, vd", (len(qb), len(vb), len(ab)), "the same number of samples")
        w = direction_seeds(seeds, len(qb)) if gradient else None
        nodes, local = self._groups(points)
        n, kk = self.n, len(qb)
        trig = passes.trig_table(qb)
        n_pts = len(nodes)
        values = np.zeros((kk, n + 6 + 3 * n_pts))
        tau, force = passes.torques(self, qb, vb, ab, w, trig)
        values[:, :n], values[:, n:n + 6] = tau[:, :, 0], force[:, :, 0]
        jac = None
        if w is not None:
            width = w[0].shape[1]
            pos = self._pos[None, :] * width + np.arange(width)[:, None]  # (S, n): slot - 1 of (s, j)
            cols = 1 + pos.ravel()  # column s n + j of the result
            jac = np.zeros((kk, n + 6 + 3 * n_pts, width * n))
            jac[:, :n], jac[:, n:n + 6] = tau[:, :, cols], force[:, :, cols]
        if n_pts:
            jq = None if jac is None else np.zeros((kk, n + 6 + 3 * n_pts, n))
            passes.points(self, trig, nodes, local, values, jq)
            if jac is not None and jq is not None and w is not None:  # d/dq_j along each direction
                rows = jq[:, n + 6:]
                jac[:, n + 6:] = (rows[:, :, None, :] * w[0][:, None, :, None]).reshape(kk, len(rows[0]), -1)
        return GridEvaluation(values, jac, n, n_pts)

    def com(self, q: npt.ArrayLike) -> np.ndarray:
        """Whole-body centre of mass (K, 3) in m, for q (K, n) or (n,): the mass-weighted world
        centres of the tree's composite bodies (HumanoidModel.com computes it with Drake)."""
        qb = self._batch("q_rad", q)
        mass = np.append(self._inertia[:, 5, 5], self._root_inertia[5, 5])  # tree bodies, then the root
        inertia = np.concatenate([self._inertia, self._root_inertia[None]])
        first = inertia[:, :3, 3:]  # skew(m c) (kg m)
        moment = np.stack([first[:, 2, 1], first[:, 0, 2], first[:, 1, 0]], axis=1)
        heavy = mass > 0.0
        nodes = np.append(np.arange(self.n), -1)[heavy]
        local = moment[heavy] / mass[heavy, None]
        values = np.zeros((len(qb), self.n + 6 + 3 * len(nodes)))
        passes.points(self, passes.trig_table(qb), nodes, local, values, None)
        world = values[:, self.n + 6:].reshape(len(qb), len(nodes), 3)
        return np.einsum("p,kpc->kc", mass[heavy], world) / mass.sum()
