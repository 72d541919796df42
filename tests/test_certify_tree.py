"""DynamicsTree: BatchDynamics' tree as a public read-only view, and the certificate's pass over it."""

from __future__ import annotations

import numpy as np
import pytest

from drakevia.certify.dynamics import inverse_dynamics, trig_combo, world_points
from drakevia.certify.taylor import const
from drakevia.model.batch_dynamics import BatchDynamics
from drakevia.model.dynamics_tree import DynamicsTree

# every test here runs with the compiled and with the numpy Taylor-model pass (conftest.passes)
pytestmark = pytest.mark.usefixtures("passes")


def test_tree_view_is_read_only_and_shared(model):
    bd = BatchDynamics.of(model)
    tree = bd.tree
    assert isinstance(tree, DynamicsTree) and bd.tree is tree and tree.n == model.n
    for name in ("parent", "offset_m", "rotation_basis", "motion_basis", "inertia", "ancestors", "damping"):
        with pytest.raises(ValueError):
            getattr(tree, name)[0] = 1.0
    with pytest.raises(TypeError):
        tree.body_pose[0] = None  # type: ignore[index]
    for j in tree.order:  # preorder: a body's parent comes first; path ends at the body
        path = tree.path(j)
        assert path[-1] == j and int(tree.parent[path[0]]) == -1
        assert tree.order.index(j) > (tree.order.index(int(tree.parent[j])) if tree.parent[j] >= 0 else -1)
        np.testing.assert_array_equal(np.flatnonzero(tree.ancestors[j]), sorted(path))


def test_point_models_at_a_single_time_equal_the_float_pass(model):
    """Degree-0 models (exact values, no remainder) through the certificate's pass over the tree view
    reproduce BatchDynamics' torques, floor wrench and points at random states."""
    from drakevia.model.tree_points import point_nodes

    bd = BatchDynamics.of(model)
    tree, rng = bd.tree, np.random.default_rng(4)
    q, v, a = (rng.uniform(-0.5, 0.5, (5, model.n)) * s for s in (1.0, 3.0, 20.0))
    frame = model.config.kicking_sole_frame
    pts = rng.uniform(-0.05, 0.05, (3, 3))
    ev = bd.evaluate(q, v, a, points=[(frame, pts)], gradient=False)
    cos, sin = const(np.cos(q), 0), const(np.sin(q), 0)
    tau, wrench = inverse_dynamics(tree, trig_combo(cos, sin, tree.motion_basis), const(v, 0), const(a, 0))
    np.testing.assert_allclose(tau.c[0], ev.values[:, :model.n], atol=1e-9)
    np.testing.assert_allclose(wrench.c[0], ev.values[:, model.n:model.n + 6], atol=1e-9)
    nodes, local = point_nodes(tree, [(frame, pts)])
    world = world_points(tree, trig_combo(cos, sin, tree.rotation_basis), nodes, local)
    np.testing.assert_allclose(np.stack([w.c[0] for w in world], 1).reshape(5, -1),
                               ev.values[:, model.n + 6:], atol=1e-12)
