"""The speed levers keep the mathematics: memoised maps and kinematics, the SIP scan, the KTO maps."""

from __future__ import annotations

import numpy as np
import pytest

from drakevia.model.loading import load_model
from drakevia.planning.experiments import experiment_spec
from drakevia.planning.guess import initial_guess
from drakevia.planning.problem import prepare_problem
from drakevia.planning.sip import SCAN_STRIDE, SipLoop


@pytest.fixture(scope="module")
def problem():
    return prepare_problem(experiment_spec("1-a"), load_model())


def test_memoised_maps_equal_fresh_maps_and_are_read_only(problem):
    param = problem.param
    t = np.linspace(0.0, param.tf, 37)
    for d in (0, 1, 2):
        fixed, w = param.maps(t, d)
        raw = param.basis.maps(t, d)  # the basis itself is not memoised
        np.testing.assert_array_equal(w, raw[:, 6:])
        np.testing.assert_array_equal(fixed, raw[:, :6] @ param.boundary.T)
        again = param.maps(t.copy(), d)
        assert again[1] is w  # the same grid is a hit
        with pytest.raises(ValueError):
            w[0, 0] = 1.0
    # A miss on q makes qdot and qddot too (one pass of the basis): the same arrays as one at a time.
    t3 = np.linspace(0.0, param.tf, 23)[1:-1]
    stacked = param.maps_stack(t3, (0, 1, 2, 3))
    for d, (fixed, w) in enumerate(stacked):
        raw = param.basis.maps(t3, d)
        np.testing.assert_array_equal(w, raw[:, 6:])
        np.testing.assert_array_equal(fixed, raw[:, :6] @ param.boundary.T)
    first = param.maps(t3, 0)
    assert all(param.maps(t3, d)[1] is param.maps(t3, d)[1] for d in (1, 2))
    np.testing.assert_array_equal(first[1], stacked[0][1])
    # Another grid is not confused with the first.
    t2 = t * 0.5
    np.testing.assert_array_equal(param.maps(t2, 1)[1], param.basis.maps(t2, 1)[:, 6:])
    # Boundary conditions changed in place are seen (they are part of the key).
    before = param.boundary.copy()
    try:
        param.boundary[:, 1] = 0.3
        raw = param.basis.maps(t, 1)
        np.testing.assert_array_equal(param.maps(t, 1)[0], raw[:, :6] @ param.boundary.T)
    finally:
        param.boundary[:] = before


def test_memoised_kinematics_return_what_the_model_returns(problem):
    from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

    from drakevia.planning.kinematics_memo import KinematicsMemo as _KinematicsMemo

    model, toe = problem.model, problem.task.toe_frame
    memo = _KinematicsMemo(model)
    x0 = initial_guess(problem)
    q, v = problem.param.impact_state(InitializeAutoDiff(x0).ravel())
    first = memo.frame_velocity(toe, q, v)[1]
    assert memo.frame_velocity(toe, q, v)[1] is first
    truth = model.frame_velocity(toe, q, v)[1]
    np.testing.assert_array_equal(ExtractValue(first), ExtractValue(truth))
    np.testing.assert_array_equal(ExtractGradient(first), ExtractGradient(truth))
    # Same values, other derivatives: a different key, so a different answer.
    q2, v2 = problem.param.impact_state(InitializeAutoDiff(x0, 2.0 * np.eye(len(x0))).ravel())
    np.testing.assert_allclose(ExtractGradient(memo.frame_velocity(toe, q2, v2)[1]),
                               2.0 * ExtractGradient(truth), rtol=1e-12, atol=1e-12)


def test_sip_reports_the_full_verification_grid(problem):
    from drakevia.planning.program import ViaPointProgram

    spec = problem.spec
    x0 = initial_guess(problem)
    prog = ViaPointProgram(problem.cons, problem.task, x0, np.ones(problem.param.n_x, bool))
    loop = SipLoop(prog, problem.cons, spec.sip, spec.solver)
    assert len(loop.scan_t) - 1 == (len(loop.verify_t) - 1) // SCAN_STRIDE
    result = loop.run(x0)
    # The reported check is the full 1 ms grid, not the scan's, and it holds; a 0.1 ms grid agrees.
    assert result.verification.grid_violation.shape[0] == len(loop.verify_t)
    assert max(result.verification.report.values()) <= spec.sip.tolerance
    fine = problem.cons.verify(result.x, np.linspace(0.0, problem.cons.tf, 15001))
    assert max(fine.report.values()) <= spec.sip.tolerance


def test_verification_takes_a_scan_of_the_same_x_and_evaluates_only_the_rest(problem):
    """The full grid's check given the scan of the same X: the same evaluation, bit for bit, the same
    report and maxima; only the times the scan did not have are evaluated."""
    cons, spec = problem.cons, problem.spec
    loop = SipLoop(None, cons, spec.sip, spec.solver)  # type: ignore[arg-type]  # its grids only
    x = initial_guess(problem)
    scan = cons.verify(x, loop.scan_t)
    plain = cons.verify(x, loop.verify_t)
    sizes: list[int] = []
    evaluate = cons.evaluate

    def counted(x, t, gradient=True, free=None):
        sizes.append(len(t))
        return evaluate(x, t, gradient, free)

    cons.evaluate = counted
    try:
        reused = cons.verify(x, loop.verify_t, known=scan.evaluation)
    finally:
        del cons.evaluate
    assert sizes[0] == len(loop.verify_t) - len(loop.scan_t)  # the scan's times are all on the grid
    for name in ("t_s", "values", "q_rad", "qd_rad_s", "qdd_rad_s2", "wrench", "points_m"):
        np.testing.assert_array_equal(getattr(reused.evaluation, name), getattr(plain.evaluation, name))
    assert reused.report == plain.report
    np.testing.assert_array_equal(reused.peak_t_s, plain.peak_t_s)
    np.testing.assert_array_equal(reused.peak_slack, plain.peak_slack)


def test_kto_maps_match_drakes_bspline(problem):
    from pydrake.planning import KinematicTrajectoryOptimization
    from pydrake.trajectories import BsplineTrajectory

    from drakevia.baselines.kto import _SplineMaps

    n, tf = problem.model.n, problem.param.tf
    kto = KinematicTrajectoryOptimization(n, 10, 4, tf)
    maps = _SplineMaps(kto.basis(), n, tf, problem.start_q, problem.end_q, 0.8)
    rng = np.random.default_rng(3)
    ctrl = rng.normal(size=(n, 10))
    traj = BsplineTrajectory(kto.basis(), [ctrl[:, [i]] for i in range(10)])
    x = ctrl.reshape(-1, order="F")
    t = np.linspace(0.0, tf, 23)
    for d in (0, 1, 2):
        want = np.array([traj.EvalDerivative(ti / tf, d)[:, 0] for ti in t]) / tf ** d
        np.testing.assert_allclose(maps.values(x, t, d), want, rtol=1e-10, atol=1e-10)


@pytest.mark.slow
def test_kto_plan_meets_its_samples_and_is_checked_between_them():
    from drakevia.baselines.kto import plan_kto

    model = load_model()
    result = plan_kto(experiment_spec("1-a"), model, sample_step_s=0.02)
    assert result.success
    assert result.sample_violation <= 1e-5  # SNOPT's tolerance on the sampled rows
    # The 0.1 ms check contains the samples' times' neighbourhoods, so it can only find more.
    assert max(result.violation.values()) >= result.sample_violation - 1e-12
    assert result.velocity_m_s[0] > 0.0 and abs(result.velocity_m_s[1]) < 1e-5
