"""The certificate's Taylor-model Newton-Euler pass in C (drakevia.certify._taylor_ne) against numpy's, and sound."""

from __future__ import annotations

import numpy as np
import pytest

from drakevia.certify import taylor, taylor_compiled
from drakevia.certify.bound import _point_groups
from drakevia.certify.dynamics import _force_maps, inverse_dynamics, trig_combo, world_points
from drakevia.certify.enclosure import joint_models
from drakevia.certify.taylor import TM
from drakevia.model.batch_dynamics import BatchDynamics
from drakevia.model.passes import numpy_passes


def _models(cons, x, t_lo, t_hi, degree, tree, basis: str = "motion_basis") -> tuple[TM, TM, TM]:
    """The models enclose_rows hands the passes: X_j(q) (K, n, 6, 6) (or, with basis "rotation_basis", the
    bodies' axes (K, n, 3, 3)), qd, qdd (K, n)."""
    q, qd, qdd = joint_models(cons.trajectory(x)._segment_coefficients, cons.param.basis.breaks, t_lo, t_hi,
                              degree)
    cos, sin = q.cos_sin()
    return trig_combo(cos, sin, getattr(tree, basis)), qd, qdd


def _same(got: TM, ref: TM) -> None:
    """Coefficients equal to 1e-12 relative; remainders to 1e-9 relative plus 1e-12 of the largest magnitude
    (in every product their part |a| |b| (1 + 2 ROUND) - pmag(a) pmag(b) cancels, in numpy as in C, to a few
    ulp of the product's magnitude, which is largest near the root)."""
    assert got.c.shape == ref.c.shape and got.r.shape == ref.r.shape
    np.testing.assert_allclose(got.c, ref.c, rtol=1e-12, atol=1e-12 * np.abs(ref.c).max())
    slack = 1e-9 * ref.r + 1e-12 * ref.mag().max()
    assert np.all(np.abs(got.r - ref.r) <= slack), np.max(np.abs(got.r - ref.r) / slack)
    assert np.all(got.r >= 0)


@pytest.mark.parametrize("degree", [1, 2, 3])
@pytest.mark.parametrize("kk", [1, 7, 40, 200])
def test_compiled_equals_numpy(intervals, kernel, cons, ground, tree, degree, kk):
    """The same operations with the same inflation: coefficients equal to rounding, remainders closely."""
    rng = np.random.default_rng(10 * degree + kk)
    x = ground.x() + 0.01 * rng.standard_normal(len(ground.x()))  # off the optimum too
    xform, qd, qdd = _models(cons, x, *intervals(cons, kk, rng), degree, tree)
    tau, root = inverse_dynamics(tree, xform, qd, qdd)
    with numpy_passes():
        tau_ref, root_ref = inverse_dynamics(tree, xform, qd, qdd)
    _same(tau, tau_ref)
    _same(root, root_ref)


def test_compiled_equals_numpy_on_wide_random_models(kernel, tree):
    """Random models with large remainders (every inflation term matters) and degree 0 (constants)."""
    rng = np.random.default_rng(5)
    n = tree.n
    for degree in (0, 1, 2, 3):
        shrink = 0.5 ** np.arange(degree + 1)[:, None, None]
        q, qd, qdd = (TM(rng.uniform(-s, s, (degree + 1, 9, n)) * shrink, rng.uniform(0.0, 0.1 * s, (9, n)))
                      for s in (1.0, 3.0, 20.0))
        cos, sin = q.cos_sin()
        xform = trig_combo(cos, sin, tree.motion_basis)
        got = inverse_dynamics(tree, xform, qd, qdd)
        with numpy_passes():
            ref = inverse_dynamics(tree, xform, qd, qdd)
        for a, b in zip(got, ref):
            _same(a, b)


def test_compiled_enclosures_hold_the_dynamics(intervals, kernel, cons, ground, tree, model):
    """At densely sampled times of random intervals of a real plan, BatchDynamics' torques and floor wrench
    lie inside the compiled pass's enclosures, at every degree."""
    rng = np.random.default_rng(2)
    traj, bd, n = cons.trajectory(ground.x()), BatchDynamics(model), model.n
    for degree in (1, 2, 3):
        t_lo, t_hi = intervals(cons, 30, rng)
        tau, root = inverse_dynamics(tree, *_models(cons, ground.x(), t_lo, t_hi, degree, tree))
        u = np.concatenate([[0.0, 1.0], rng.random(48)])
        ts = (t_lo[:, None] + u * (t_hi - t_lo)[:, None]).ravel()
        vals = bd.evaluate(traj.value(ts), traj.value(ts, 1), traj.value(ts, 2), points=[],
                           gradient=False).values.reshape(len(t_lo), len(u), -1)
        for model_, got in ((tau, vals[..., :n]), (root, vals[..., n:n + 6])):
            lo, hi = model_.bounds()
            assert np.all(got >= lo[:, None]) and np.all(got <= hi[:, None])
            assert np.all(np.isfinite(hi))


def _raw_args(tree, degree: int = 2, kk: int = 3) -> list:
    rng = np.random.default_rng(0)
    n, c = tree.n, degree + 1
    ins = [rng.random(s) for s in ((c, kk, n, 6, 6), (kk, n, 6, 6), (c, kk, n), (kk, n), (c, kk, n), (kk, n))]
    outs = [np.empty(s) for s in ((c, kk, n), (kk, n), (c, kk, 6), (kk, 6))]
    inputs = taylor_compiled._tree_inputs(tree, _force_maps(tree))
    return [n, kk, degree, *(inputs[name] for name in taylor_compiled._DYNAMICS), *ins, *outs]


_NAMES = ["parent", "order", "maps", "root_inertia", "root_acceleration", "damping", "reflected_inertia", "xform_c",
          "xform_r", "qd_c", "qd_r", "qdd_c", "qdd_r", "tau_c", "tau_r", "root_c", "root_r"]


def test_raw_entry_point_checks_its_buffers(kernel, tree):
    """Wrong size, dtype, layout or a read-only output: ValueError naming the buffer and its shape."""
    args = _raw_args(tree)
    assert kernel.inverse_dynamics(*args) is None
    assert kernel.ROUND == taylor.ROUND and kernel.MAX_DEGREE == 3
    n = tree.n
    for i, name in enumerate(_NAMES):
        bad = list(args)
        bad[3 + i] = np.zeros(args[3 + i].size + 1, dtype=args[3 + i].dtype)
        with pytest.raises(ValueError, match=rf"^{name}: .*expected"):
            kernel.inverse_dynamics(*bad)
    bad = list(args)
    bad[3 + 8] = args[3 + 8][:, :-1]
    with pytest.raises(ValueError, match=rf"xform_r: .*\(3, {n}, 6, 6\)"):
        kernel.inverse_dynamics(*bad)
    for i, wrong in ((0, args[3].astype(float)), (7, args[10].astype(np.float32)),
                     (8, np.asfortranarray(args[11])), (13, args[16].copy())):
        bad = list(args)
        if i == 13:
            wrong.flags.writeable = False
        bad[3 + i] = wrong
        with pytest.raises(ValueError, match=rf"^{_NAMES[i]}: "):
            kernel.inverse_dynamics(*bad)
    bad = list(args)
    bad[4] = args[4][::-1].copy()  # children before their parents
    with pytest.raises(ValueError, match="order, parent"):
        kernel.inverse_dynamics(*bad)
    with pytest.raises(ValueError, match="D = 4"):
        kernel.inverse_dynamics(*([n, 3, 4] + args[3:]))


def test_degree_above_the_compiled_one_falls_back_to_numpy(kernel, tree):
    rng = np.random.default_rng(1)
    q, qd, qdd = (TM(rng.uniform(-0.1, 0.1, (5, 2, tree.n)), np.zeros((2, tree.n))) for _ in range(3))
    cos, sin = q.cos_sin()
    xform = trig_combo(cos, sin, tree.motion_basis)
    assert taylor_compiled.inverse_dynamics(tree, _force_maps(tree), xform, qd, qdd) is None
    tau, _ = inverse_dynamics(tree, xform, qd, qdd)
    assert tau.degree == 4


@pytest.mark.parametrize("degree", [1, 2, 3])
@pytest.mark.parametrize("kk", [1, 7, 40, 200])
def test_compiled_points_equal_numpy(intervals, kernel, cons, ground, tree, model, degree, kk):
    """The certificate's points (sole corners, toe, shanks, support foot: bodies and the root) in C and numpy."""
    rng = np.random.default_rng(100 + 10 * degree + kk)
    x = ground.x() + 0.01 * rng.standard_normal(len(ground.x()))
    rel = _models(cons, x, *intervals(cons, kk, rng), degree, tree, "rotation_basis")[0]
    nodes, local = _point_groups(cons, BatchDynamics.of(model))
    assert (nodes < 0).any() and (nodes >= 0).any()
    got = world_points(tree, rel, nodes, local)
    with numpy_passes():
        ref = world_points(tree, rel, nodes, local)
    assert len(got) == len(ref) == len(nodes)
    for a, b in zip(got, ref):
        _same(a, b)


def test_compiled_points_hold_the_kinematics(intervals, kernel, cons, ground, tree, model):
    """BatchDynamics' points (``cons._points``, in ``_point_groups``' order) at dense times of random intervals
    lie inside the compiled pass's enclosures, at every degree."""
    rng = np.random.default_rng(3)
    traj, bd, n = cons.trajectory(ground.x()), BatchDynamics(model), model.n
    nodes, local = _point_groups(cons, BatchDynamics.of(model))
    for degree in (1, 2, 3):
        t_lo, t_hi = intervals(cons, 30, rng)
        pts = world_points(tree, _models(cons, ground.x(), t_lo, t_hi, degree, tree, "rotation_basis")[0],
                           nodes, local)
        u = np.concatenate([[0.0, 1.0], rng.random(48)])
        ts = (t_lo[:, None] + u * (t_hi - t_lo)[:, None]).ravel()
        zeros = np.zeros((len(ts), n))
        got = bd.evaluate(traj.value(ts), zeros, zeros, points=cons._points,
                          gradient=False).values[:, n + 6:].reshape(len(t_lo), len(u), len(nodes), 3)
        for i, model_ in enumerate(pts):
            lo, hi = model_.bounds()
            assert np.all(got[:, :, i] >= lo[:, None]) and np.all(got[:, :, i] <= hi[:, None]), i


def test_raw_points_entry_point_checks_its_buffers(kernel, tree):
    rng = np.random.default_rng(0)
    n, kk, count = tree.n, 2, 3
    inputs = taylor_compiled._tree_inputs(tree)
    args = [n, kk, count, 1, *(inputs[name] for name in taylor_compiled._POINTS), np.array([-1, 0, n - 1]),
            rng.random((count, 3)), rng.random((2, kk, n, 3, 3)), rng.random((kk, n, 3, 3)),
            np.empty((2, kk, count, 3)), np.empty((kk, count, 3))]
    assert kernel.world_points(*args) is None
    for i, name in enumerate(["parent", "order", "offset", "nodes", "local", "rel_c", "rel_r", "out_c", "out_r"]):
        bad = list(args)
        bad[4 + i] = np.zeros(args[4 + i].size + 1, dtype=args[4 + i].dtype)
        with pytest.raises(ValueError, match=rf"^{name}: .*expected"):
            kernel.world_points(*bad)
    bad = list(args)
    bad[7] = np.array([0, n, 1])
    with pytest.raises(ValueError, match="nodes: entry 1"):
        kernel.world_points(*bad)


@pytest.mark.parametrize("degree", [1, 2, 3])
@pytest.mark.parametrize("kk", [1, 7, 40])
def test_passes_from_cos_sin_equal_the_passes_from_matrices(intervals, kernel, cons, ground, tree, model, degree, kk):
    """Given the joints' (cos, sin), the C passes make each transform and rotation by trig_combo inside: the same
    floats as from trig_combo's arrays, and numpy's (which makes the arrays first) to rounding."""
    rng = np.random.default_rng(300 + 10 * degree + kk)
    x = ground.x() + 0.01 * rng.standard_normal(len(ground.x()))
    q, qd, qdd = joint_models(cons.trajectory(x)._segment_coefficients, cons.param.basis.breaks,
                              *intervals(cons, kk, rng), degree)
    trig = q.cos_sin()
    nodes, local = _point_groups(cons, BatchDynamics.of(model))
    got = inverse_dynamics(tree, trig, qd, qdd)
    pts = world_points(tree, trig, nodes, local)
    for a, b in zip(got, inverse_dynamics(tree, trig_combo(*trig, tree.motion_basis), qd, qdd)):
        assert np.array_equal(a.c, b.c) and np.array_equal(a.r, b.r)
    for a, b in zip(pts, world_points(tree, trig_combo(*trig, tree.rotation_basis), nodes, local)):
        assert np.array_equal(a.c, b.c) and np.array_equal(a.r, b.r)
    with numpy_passes():
        ref, ref_pts = inverse_dynamics(tree, trig, qd, qdd), world_points(tree, trig, nodes, local)
    for a, b in zip([*got, *pts], [*ref, *ref_pts]):
        _same(a, b)


def test_trig_entry_points_check_their_buffers(kernel, tree):
    """The (cos, sin) forms name their five buffers (basis, cos_c, cos_r, sin_c, sin_r) like the others."""
    rng = np.random.default_rng(0)
    n, kk, c = tree.n, 3, 3
    trig = [rng.random(s) for s in ((c, kk, n), (kk, n), (c, kk, n), (kk, n))]
    args = _raw_args(tree, 2, kk)
    dyn = args[:10] + [taylor_compiled._tree_inputs(tree)["motion_basis"], *trig] + args[12:]
    assert kernel.inverse_dynamics_trig(*dyn) is None
    names = _NAMES[:7] + ["basis", "cos_c", "cos_r", "sin_c", "sin_r"] + _NAMES[9:]
    for i, name in enumerate(names):
        bad = list(dyn)
        bad[3 + i] = np.zeros(dyn[3 + i].size + 1, dtype=dyn[3 + i].dtype)
        with pytest.raises(ValueError, match=rf"^{name}: .*expected"):
            kernel.inverse_dynamics_trig(*bad)
    with pytest.raises(TypeError, match="inverse_dynamics_trig takes 23 arguments"):
        kernel.inverse_dynamics_trig(*dyn[:-1])
    inputs = taylor_compiled._tree_inputs(tree)
    pts = [n, kk, 2, 2, *(inputs[name] for name in taylor_compiled._POINTS), np.array([-1, n - 1]), rng.random((2, 3)),
           inputs["rotation_basis"], *trig, np.empty((c, kk, 2, 3)), np.empty((kk, 2, 3))]
    assert kernel.world_points_trig(*pts) is None
    for i, name in enumerate(["parent", "order", "offset", "nodes", "local", "basis", "cos_c", "cos_r", "sin_c",
                              "sin_r", "out_c", "out_r"]):
        bad = list(pts)
        bad[4 + i] = np.zeros(pts[4 + i].size + 1, dtype=pts[4 + i].dtype)
        with pytest.raises(ValueError, match=rf"^{name}: .*expected"):
            kernel.world_points_trig(*bad)
