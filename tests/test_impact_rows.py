"""The toe's pose and velocity on the kinematic tree, and the impact rows in floats, against Drake.

``model.frame_kinematics`` computes a frame's pose, velocity and first derivatives from the
tree's joint axes; ``planning.impact_rows`` builds the impact rows on them for drakevia's SQP.
Both are held against Drake's own kinematics (values), against central finite differences of
Drake's kinematics (derivatives), and against the AutoDiffXd rows SNOPT is given (rows and
Jacobians), for ground and air kicks and for a re-plan's rows.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from drakevia.model.batch_dynamics import BatchDynamics
from drakevia.model.frame_kinematics import frame_motion, frame_on_tree


@pytest.mark.usefixtures("passes")  # the compiled frame_motion and the numpy one
@pytest.mark.parametrize("seed", range(3))
def test_the_toe_motion_matches_drake_and_finite_differences(model, seed):
    rng = np.random.default_rng(seed)
    tree = BatchDynamics.of(model).tree
    frame = model.config.kicking_toe_frame
    q, v = rng.uniform(-0.6, 0.6, model.n), rng.uniform(-3.0, 3.0, model.n)
    m = frame_motion(tree, *frame_on_tree(tree, frame), q, v)
    p, rot = model.frame_pose(frame, q)
    w, vel = model.frame_velocity(frame, q, v)
    np.testing.assert_allclose(m.position_m, p, atol=1e-14)
    np.testing.assert_allclose(m.rotation, rot, atol=1e-14)
    np.testing.assert_allclose(m.angular_rad_s, w, atol=1e-13)
    np.testing.assert_allclose(m.velocity_m_s, vel, atol=1e-13)
    h, eye = 1e-6, np.eye(model.n)

    def diff(f, wrt_v: bool) -> np.ndarray:
        cols = [(f(q, v + h * e) - f(q, v - h * e)) if wrt_v else (f(q + h * e, v) - f(q - h * e, v))
                for e in eye]
        return np.moveaxis(np.array(cols) / (2 * h), 0, -1)

    pose = lambda qq, vv: model.frame_pose(frame, qq)  # noqa: E731
    velocity = lambda qq, vv: model.frame_velocity(frame, qq, vv)  # noqa: E731
    np.testing.assert_allclose(m.d_position, diff(lambda a, b: pose(a, b)[0], False), atol=1e-8)
    np.testing.assert_allclose(m.d_rotation, diff(lambda a, b: pose(a, b)[1], False), atol=1e-8)
    np.testing.assert_allclose(m.d_angular_q, diff(lambda a, b: velocity(a, b)[0], False), atol=1e-8)
    np.testing.assert_allclose(m.d_angular_v, diff(lambda a, b: velocity(a, b)[0], True), atol=1e-8)
    np.testing.assert_allclose(m.d_velocity_q, diff(lambda a, b: velocity(a, b)[1], False), atol=1e-8)
    np.testing.assert_allclose(m.d_velocity_v, diff(lambda a, b: velocity(a, b)[1], True), atol=1e-8)


def test_the_compiled_frame_motion_is_the_numpy_one_on_every_body(model):
    """Every tree body (chains of every length, the root's included) with a random frame on it, at random
    (q, qd): the compiled motion and derivatives equal the numpy reference to rounding."""
    from drakevia.model.frame_kinematics import numpy_frame_motion
    from drakevia.model.rnea_compiled import available

    assert available()
    tree, rng = BatchDynamics.of(model).tree, np.random.default_rng(5)
    for node in [-1, *range(tree.n)]:
        r_local = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        p_local, q, v = rng.normal(size=3) * 0.1, rng.uniform(-2, 2, tree.n), rng.uniform(-5, 5, tree.n)
        fast, ref = frame_motion(tree, node, r_local, p_local, q, v), numpy_frame_motion(tree, node, r_local,
                                                                                           p_local, q, v)
        for name in ref.__dataclass_fields__:
            np.testing.assert_allclose(getattr(fast, name), getattr(ref, name), rtol=0, atol=1e-12,
                                       err_msg=f"body {node}: {name}")


def test_a_chain_longer_than_the_kernel_takes_falls_back_to_numpy(model, monkeypatch):
    from drakevia.model import rnea_compiled
    from drakevia.model.frame_kinematics import numpy_frame_motion

    tree, rng = BatchDynamics.of(model).tree, np.random.default_rng(2)
    node = max(range(tree.n), key=lambda j: len(tree.path(j)))
    q, v, eye = rng.uniform(-1, 1, tree.n), rng.uniform(-2, 2, tree.n), np.eye(3)
    monkeypatch.setattr(rnea_compiled, "FRAME_MAX_CHAIN", len(tree.path(node)) - 1)
    assert rnea_compiled.frame_motion(tree, node, eye, np.zeros(3), q, v) is None
    got, want = frame_motion(tree, node, eye, np.zeros(3), q, v), numpy_frame_motion(tree, node, eye, np.zeros(3), q, v)
    np.testing.assert_array_equal(got.d_velocity_q, want.d_velocity_q)


def _program(model, name: str, replan: bool):
    """The via-point program of ``name`` (a re-plan's when ``replan``) built once, at a point off its
    optimum."""
    from pydrake.solvers import MathematicalProgram

    from drakevia.planning.experiments import experiment_spec
    from drakevia.planning.pipeline import plan, prepare_problem
    from drakevia.planning.program import ViaPointProgram

    spec = experiment_spec(name)
    problem = prepare_problem(spec, model)
    x = plan(spec, model).x()
    free = problem.param.replan_mask(False) if replan else np.ones(problem.param.n_x, bool)
    target = np.array([1.0, 0.05, 0.3]) if replan else None
    program = ViaPointProgram(problem.cons, problem.task, x, free, target_velocity_m_s=target)
    prog = MathematicalProgram()
    xv = prog.NewContinuousVariables(program.n_free, "X")
    program._add_impact(prog, xv)
    rng = np.random.default_rng(1)
    z = x[free] + rng.normal(scale=0.05, size=program.n_free)
    return program, prog, z


def _drake(fn, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A row function of (q, qdot) evaluated on Drake's AutoDiffXd plant: its values and d/dz."""
    from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

    out = np.atleast_1d(fn(InitializeAutoDiff(z).ravel()))
    return np.asarray(ExtractValue(out), float).ravel(), np.asarray(ExtractGradient(out), float)


@pytest.mark.parametrize(("name", "replan"), [("1-a", False), ("2-a", False), ("2-a", True)])
def test_the_float_impact_rows_are_drakes_autodiff_rows(model, name, replan):
    program, prog, z = _program(model, name, replan)
    task, rows = program.task, program._impact_rows()
    state = program.impact_state  # z (float or AutoDiffXd) -> (q, qdot) at the impact
    velocity = lambda y: model.frame_velocity(task.toe_frame, *state(y))[1]  # noqa: E731
    expected = {"residual": (rows.residual, lambda y: task.residual(model, *state(y))),
                "pose": (rows.pose, lambda y: task.residual(model, *state(y))[:6]),
                "velocity": (rows.velocity, velocity),
                "cost": (lambda y: tuple(np.atleast_1d(a) for a in rows.cost(y)),
                         lambda y: task.cost(model, *state(y)))}
    for label, (fast, drake) in expected.items():
        value, jac = fast(z)
        ad_value, ad_jac = _drake(drake, z)
        np.testing.assert_allclose(value, ad_value, atol=1e-12, err_msg=label)
        np.testing.assert_allclose(np.atleast_2d(jac), ad_jac, atol=1e-10, err_msg=label)
    # every impact row and the cost hand the SQP its float path, and the AutoDiffXd solvers the same rows
    assert set(program.fast_jacobians) == set(range(len(prog.generic_constraints())))
    assert len(program.fast_costs) == len(prog.generic_costs())
    for index, binding in enumerate(prog.generic_constraints()):
        value, jac = program.fast_jacobians[index](z)
        from drakevia.solvers.nlp_view import _call

        ad_value, ad_jac = _call(binding.evaluator(), z, True)
        np.testing.assert_allclose(value, ad_value, atol=1e-12)
        np.testing.assert_allclose(jac, ad_jac, atol=1e-12)


def test_the_ball_speed_objective_keeps_its_autodiff_cost(model):
    """No float path for the ball's launch: its cost stays on AutoDiffXd (the rows still have theirs)."""
    from pydrake.solvers import MathematicalProgram

    from drakevia.planning.experiments import experiment_spec
    from drakevia.planning.pipeline import prepare_problem
    from drakevia.planning.program import ViaPointProgram

    spec = experiment_spec("2-a")
    spec = spec.replace(impact=dataclasses.replace(spec.impact, objective="ball_speed"))
    problem = prepare_problem(spec, model)
    x0 = np.zeros(problem.param.n_x)
    program = ViaPointProgram(problem.cons, problem.task, x0, np.ones(problem.param.n_x, bool))
    prog = MathematicalProgram()
    program._add_impact(prog, prog.NewContinuousVariables(program.n_free, "X"))
    assert program.fast_costs == {} and len(program.fast_jacobians) == 2
