"""The kick planner on the paper's experiments: conditions, constraints between grid points, re-planning."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from drakevia import InputError, SchemaError, UnreachableError
from drakevia.planning.experiments import experiment_spec, replan_case
from drakevia.planning.pipeline import plan, replan
from drakevia.planning.results import KickPlan
from drakevia.planning.task import rot_y


def test_boundary_and_via_conditions(ground):
    traj = ground.trajectory()
    t = np.array([0.0, ground.t_via[0], ground.tf])
    q, qd, qdd = (traj.value(t, d) for d in (0, 1, 2))
    np.testing.assert_allclose(q[0], ground.start_positions_rad, atol=1e-12)
    np.testing.assert_allclose(q[2], ground.end_positions_rad, atol=1e-12)
    np.testing.assert_allclose(qd[[0, 2]], 0.0, atol=1e-12)
    np.testing.assert_allclose(qdd[[0, 2]], 0.0, atol=1e-12)
    np.testing.assert_allclose(q[1], ground.via_positions_rad[0], atol=1e-12)
    np.testing.assert_allclose(qd[1], ground.via_velocities_rad_s[0], atol=1e-12)
    assert ground.decision_variables == 26
    assert ground.iterations > 0 and ground.evaluations["gradient"] >= ground.sip_rounds


@pytest.mark.parametrize("which", ["ground", "air"])
def test_impact_pose_and_velocity(which, request, model):
    result = request.getfixturevalue(which)
    spec = result.kick_spec()
    q, v = np.array(result.via_positions_rad[0]), np.array(result.via_velocities_rad_s[0])
    p, rot = model.frame_pose(result.toe_frame, q)
    _, vel = model.frame_velocity(result.toe_frame, q, v)
    # Independent target: ball centre d ahead of the support toe, contact theta_b below the equator.
    r = spec.ball.height_m
    tb = np.radians(spec.impact.contact_angle_deg)
    toe_x = model.config.support_rectangle.x_m[1]
    target = np.array([toe_x + spec.ball.distance_m - r * np.cos(tb),
                       model.frame_pose(result.toe_frame, np.array(result.start_positions_rad))[0][1],
                       spec.ball.height_m - r * np.sin(tb)])
    assert np.linalg.norm(p - target) < 1e-4
    rel = rot_y(np.radians(spec.impact.foot_angle_deg)).T @ rot
    assert np.degrees(np.arccos(np.clip((np.trace(rel) - 1) / 2, -1, 1))) < 0.1
    assert abs(vel[1]) < 1e-6
    np.testing.assert_allclose(vel, result.impact_velocity_m_s, atol=1e-12)
    assert 1.0 < vel[0] < 3.0
    if which == "ground":
        assert abs(vel[2]) < 1e-6
    else:
        assert vel[2] > 0.05


@pytest.mark.parametrize("which", ["ground", "air", "half"])
def test_constraints_hold_between_grid_points(which, request):
    result = request.getfixturevalue(which)
    assert result.success
    assert result.sip_rounds >= 1 and result.grid_points > 0
    report = result.check(verify_step_s=1e-4)  # 10x finer than the planner's verification grid
    assert set(report) == {"joint_rad", "torque_nm", "zmp_m", "normal_force_n", "foot_height_m", "leg_clearance_m",
                           "ball_distance_m", "torsion_m", "follow_through_m",
                           "impact_record_m", "impact_record_m_s"}  # the recorded impact, recomputed from X
    assert max(report.values()) <= 1e-6, report
    assert max(result.max_violation.values()) <= 1e-6


def test_samples_are_physics_not_copies(ground, model):
    """Recompute torques, ZMP and floor force at sample times straight from the robot model."""
    s = ground.samples
    idx = np.array([0, 211, 800, 1101, 1500])
    q, qd, qdd = (np.array(s[k])[idx] for k in ("q_rad", "qd_rad_s", "qdd_rad_s2"))
    dyn = model.inverse_dynamics(q, qd, qdd)
    np.testing.assert_allclose(dyn.tau_nm, np.array(s["tau_nm"])[idx], atol=1e-8)
    np.testing.assert_allclose(dyn.zmp_m, np.array(s["zmp_m"])[idx], atol=1e-8)
    np.testing.assert_allclose(dyn.force_n, np.array(s["ground_force_n"])[idx], atol=1e-8)
    zmp = np.array(s["zmp_m"])
    lim = ground.limits["zmp_m"]
    assert zmp[:, 0].min() >= lim["x"][0] - 1e-6 and zmp[:, 0].max() <= lim["x"][1] + 1e-6
    tau = np.abs(np.array(s["tau_nm"]))
    assert np.all(tau <= np.array([ground.limits["torque_nm"][j][1] for j in ground.joint_names]) + 1e-6)
    # Standing still at both ends: ZMP at the CoM projection, over the sole centre.
    np.testing.assert_allclose(zmp[[0, -1]], np.array(s["com_m"])[[0, -1], :2], atol=1e-9)
    # The kick is a real motion: the ZMP moves and some limit is reached.
    assert np.ptp(zmp[:, 0]) > 0.005
    assert tau.max() > 0.99 * 3.0


def test_replan_keeps_angles_and_hits_the_target(ground, half, model):
    np.testing.assert_allclose(half.via_positions_rad, ground.via_positions_rad, atol=0)
    target = replan_case("1-a'").scale * ground.impact_velocity_m_s
    np.testing.assert_allclose(half.impact_velocity_m_s, target, atol=1e-6)
    assert half.decision_variables == 13
    assert half.replan["of"] == "1-a"
    assert half.experiment == "1-a'"


def test_nearer_ball_kicks_faster(ground, model):
    near = plan(experiment_spec("1-c"), model)
    far = plan(experiment_spec("1-b"), model)
    assert near.impact_velocity_m_s[0] > ground.impact_velocity_m_s[0] > far.impact_velocity_m_s[0]


def test_fixed_grid_leaves_violations_between_points(model, ground):
    """The paper's fixed 5 ms grid is satisfied on its points but not between them."""
    spec = experiment_spec("1-a")
    fixed = plan(spec.replace(sip=replace(spec.sip, mode="fixed")), model)
    assert fixed.success  # every constraint holds on the 5 ms grid's points ...
    t = np.linspace(0, 1.5, 301)
    grid_values = _constraint_values(model, fixed, t)
    assert grid_values.max() <= 1e-6
    fine = fixed.check(verify_step_s=1e-4)  # ... but not between them
    assert max(fine.values()) > 1e-6, fine
    assert max(ground.check(verify_step_s=1e-4).values()) <= 1e-6


def _constraint_values(model, result, t):
    """Violations of the result's own limits at times t, from the Drake model directly."""
    from drakevia.planning.constraints import GridConstraints

    cons = GridConstraints(model, result.parameterisation(), result.kick_spec().limits, dynamics="drake")
    return cons.violation(cons.evaluate(result.x(), t, gradient=False).values)


def test_plan_json_round_trip(ground, tmp_path):
    path = ground.save(tmp_path / "1-a.json")
    loaded = KickPlan.load(path)
    assert loaded == ground
    np.testing.assert_array_equal(loaded.x(), ground.x())


def test_bad_plan_files(tmp_path, ground):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(SchemaError, match="valid JSON"):
        KickPlan.load(bad)
    data = ground.to_dict()
    data["schema_version"] = 99
    with pytest.raises(SchemaError, match="schema_version = 99"):
        KickPlan.from_dict(data)


def test_ball_out_of_reach(model):
    spec = experiment_spec("1-a")
    spec = spec.replace(ball=replace(spec.ball, distance_m=0.60))
    with pytest.raises(UnreachableError, match=r"ball at d = 60.0 cm is out of reach.*reach about \d+\.\d cm"):
        plan(spec, model)


def test_replan_scale_is_validated(ground):
    with pytest.raises(InputError, match="scale"):
        replan(ground, scale=-1.0)


def test_full_replan_baseline(ground, half, model):
    """Re-optimising all of X for the same slower kick: more variables, never a rougher motion."""
    full = replan(ground, scale=replan_case("1-a'").scale, model=model, free_angles=True)
    assert full.decision_variables == 26 and full.replan["free"] == "all"
    np.testing.assert_allclose(full.impact_velocity_m_s, half.impact_velocity_m_s, atol=1e-6)
    assert full.impact["position_error_m"] < 1e-6
    assert full.cost <= half.cost * (1 + 1e-6)  # jerk: the partial answer is feasible for the full problem


def test_ipopt_replans_a_snopt_plan(ground, half, model):
    """A plan from one solver re-plans with the other; both reach the same smoothest motion.
    (Every case with Ipopt alone: tests/test_table1.py.)"""
    spec = experiment_spec("1-a")
    other = replan(ground, scale=replan_case("1-a'").scale, model=model,
                   solver=replace(spec.solver, name="ipopt"))
    assert other.success and other.solver == "ipopt"
    np.testing.assert_allclose(other.impact_velocity_m_s, half.impact_velocity_m_s, atol=1e-6)
    assert abs(other.cost - half.cost) <= 1e-3 * abs(half.cost)
    assert max(other.check(verify_step_s=2e-4).values()) <= 1e-6
