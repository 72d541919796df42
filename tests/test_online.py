"""Re-planning in mid-kick (issue 17, parts 2 and 3): from the state at t0, toward a moved ball.

One fresh 1-a plan and one re-plan at t0 = 0.3 s with the ball +1 cm forward serve
most tests; the fail-fast cases and the simulated loop (with and without
re-planning) follow. No timed asserts: bench/bench_online.py prints the times.
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import numpy as np
import pytest

from drakevia import InputError
from drakevia.planning.constraints import GridConstraints
from drakevia.planning.joined import JoinedKickPlan
from drakevia.planning.online import OnlineOptions, replan_from_state
from drakevia.planning.results import KickPlan

T0, DX = 0.3, 0.01


@pytest.fixture(scope="module")
def original(ground):
    return ground  # conftest: 1-a, planned once per session


@pytest.fixture(scope="module")
def joined(original, model):
    result = replan_from_state(original, T0, (DX, 0.0), model=model)
    assert isinstance(result, JoinedKickPlan), result.replan
    assert result.success
    return result


def test_keeps_the_executed_part_and_joins_c2(original, joined):
    """Before t0 the motion is the original's; at t0 q, qdot, qddot are continuous (the closed form's
    start conditions), while the jerk may jump (the re-plan is a new decision)."""
    old, new = original.trajectory(), joined.trajectory()
    t = np.linspace(0.0, T0, 301)[:-1]
    for d in range(3):
        assert np.allclose(new.value(t, d), old.value(t, d), atol=1e-12)
        left = new.value(T0 - 1e-7, d)[0]
        right = new.value(T0, d)[0]
        assert np.abs(right - old.value(T0, d)[0]).max() < 1e-9
        assert np.abs(right - left).max() < 1e-4 * (1 + np.abs(right).max())
    assert joined.trajectory().join_gap().max() < 1e-9
    # the new piece ends at the same posture, at rest
    tf = joined.tf
    assert np.allclose(new.value(tf, 0)[0], original.end_positions_rad, atol=1e-12)
    assert np.abs(new.value(tf, 1)[0]).max() < 1e-9 and np.abs(new.value(tf, 2)[0]).max() < 1e-8


def test_new_impact_conditions(original, joined, model):
    """At the impact the toe is at the moved ball's contact point, in the planned posture, with the
    asked velocity (0.9 of the original's), recomputed by forward kinematics from the trajectory."""
    traj = joined.trajectory()
    t_imp = joined.t_via[0]
    assert t_imp == pytest.approx(original.t_via[0])
    q, qd = traj.value(t_imp, 0)[0], traj.value(t_imp, 1)[0]
    target = np.asarray(original.impact["target_position_m"]) + [DX, 0.0, 0.0]
    p, rot = model.frame_pose(joined.toe_frame, q)
    assert np.abs(p - target).max() < 1e-6
    assert np.abs(rot - np.asarray(original.impact["rotation"])).max() < 1e-6
    _, v = model.frame_velocity(joined.toe_frame, q, qd)
    assert np.abs(v - 0.9 * original.impact_velocity_m_s).max() < 1e-6
    assert joined.ball["centre_m"][0] == pytest.approx(original.ball["centre_m"][0] + DX)


def test_constraints_hold_on_a_fine_grid(joined, model):
    """Every constraint on [t0, tf] on a 0.25 ms grid with Drake's own inverse dynamics (not the
    planner's), and both pieces through the plan's own check."""
    spec = joined.kick_spec()
    cons = GridConstraints(model, joined.parameterisation(), spec.limits, dynamics="drake")
    t = np.linspace(0.0, joined.tf - T0, round((joined.tf - T0) / 2.5e-4) + 1)
    values = cons.evaluate(joined.x(), t, gradient=False).values
    assert cons.violation(values).max() <= spec.sip.tolerance
    q = joined.trajectory().value(t + T0)
    lo, hi = model.position_limits_rad.T
    assert (q >= lo - 1e-9).all() and (q <= hi + 1e-9).all()
    report = joined.check(verify_step_s=5e-4, model=model)
    assert max(report.values()) <= spec.sip.tolerance, report


def test_json_round_trip(joined, tmp_path):
    path = joined.save(tmp_path / "j.json")
    back = KickPlan.load(path)
    assert isinstance(back, JoinedKickPlan) and back.schema_version == 2
    t = np.linspace(0.0, joined.tf, 97)
    assert np.allclose(back.trajectory().value(t), joined.trajectory().value(t), atol=1e-12)
    s = back.samples
    assert s["t_s"][0] == 0.0 and s["t_s"][-1] == pytest.approx(joined.tf)
    assert np.all(np.diff(s["t_s"]) > 0)
    assert np.allclose(s["q_rad"], back.trajectory().value(np.asarray(s["t_s"])), atol=1e-8)


def test_too_late_fails_fast_with_the_original(original, model):
    result = replan_from_state(original, 0.78, (DX, 0.0), model=model)
    assert not result.success and not isinstance(result, JoinedKickPlan)
    assert result.replan["fallback"] == "kept the original plan"
    assert "impact" in result.replan["blocking"][0]
    assert result.x().tolist() == original.x().tolist()


def test_unreachable_ball_names_the_blocking_constraint(original, model):
    """A ball 8 cm farther: no motion meets it from t0 = 0.5 s; the caller gets the original plan."""
    result = replan_from_state(original, 0.5, (0.08, 0.0), model=model, options=OnlineOptions(max_rounds=2))
    assert not result.success
    assert result.replan["blocking"] and all(isinstance(b, str) for b in result.replan["blocking"])
    # a blocking row is named with by how much and when (global time, on [t0, tf])
    import re

    for line in result.replan["blocking"]:
        found = re.search(r"exceeded by ([0-9.e+-]+) at t = ([0-9.]+) s", line)
        if found:
            assert float(found.group(1)) > original.kick_spec().sip.tolerance
            assert 0.5 <= float(found.group(2)) <= original.tf
    assert np.allclose(result.trajectory().value([0.9]), original.trajectory().value([0.9]))
    assert max(result.max_violation.values()) <= original.kick_spec().sip.tolerance


def test_a_ball_moved_beyond_the_margin_stops_after_one_round(original, model):
    """The ball 1 cm to the left at t0 = 0.3 s: the first solve's tightened limits conflict and its
    re-solve at the true limits breaks a limit between the grid points; the loop stops there (no second
    round, and no other solver: the SQP found them inconsistent), names that limit, and keeps the original.
    Without the rule the full loop (six rounds) finds no re-plan either."""
    result = replan_from_state(original, T0, (0.0, 0.01), model=model)
    assert not result.success and not isinstance(result, JoinedKickPlan)
    assert "leaves less than the grid margin" in result.status
    tol = original.kick_spec().sip.tolerance
    exceeded = [float(line.split("exceeded by ")[1].split()[0]) for line in result.replan["blocking"]
                if "exceeded by" in line]
    assert exceeded and max(exceeded) > tol
    assert result.x().tolist() == original.x().tolist()
    # the SQP found the tightened limits inconsistent: a proven conflict, SNOPT is not tried
    assert result.replan["solvers"] == ["sqp"]
    full = replan_from_state(original, T0, (0.0, 0.01), model=model, options=OnlineOptions(stop_when_tight=False))
    assert not full.success and "leaves less than" not in full.status


@pytest.mark.parametrize("stop", ["infeasible", "failed", None])
def test_which_solvers_a_failed_re_plan_tries(original, model, monkeypatch, stop):
    """A loop stopped because its solver found round 1's tightened limits inconsistent ends the re-plan;
    one stopped by another failure of that solve (or not stopped so) hands on to the next solver, which
    is told whether the earlier loop stopped so (it then stops at its own first solve's conflict)."""
    import drakevia.planning.online as online

    calls = []

    def attempt(plan, t0, new_spec, state, model, options, info, solver, wall, after_tight):
        calls.append((solver, after_tight))
        return dataclasses.replace(plan, success=False), stop

    monkeypatch.setattr(online, "_attempt", attempt)
    replan_from_state(original, T0, (0.0, 0.01), model=model)
    want = [("sqp", False)] if stop == "infeasible" else [("sqp", False), ("snopt", stop is not None)]
    assert calls == want


def test_the_re_plans_sqp_steps_in_the_jerk_coordinates_to_the_loose_tolerance(original, model, monkeypatch):
    """Every SQP solve of a re-plan from a state gets the step box of the jerk coordinates (X's is 2) and a
    tenth of sip.tolerance as its feasibility (a plan's rounds ask 1e-9); the re-plan still verifies."""
    import drakevia.planning.sqp_solve as sqp_solve
    from drakevia.planning.online_scaled import JERK_STEP_LIMIT

    asked, solve = [], sqp_solve.solve_sqp

    def recording(view, x0, state=None, **kw):
        asked.append((kw["step_limit"], kw["feasibility"]))
        return solve(view, x0, state, **kw)

    monkeypatch.setattr(sqp_solve, "solve_sqp", recording)
    result = replan_from_state(original, T0, (DX, 0.0), model=model)
    assert result.success and asked
    assert set(asked) == {(JERK_STEP_LIMIT, 0.1 * original.kick_spec().sip.tolerance)}
    assert JERK_STEP_LIMIT > 2.0


def test_the_first_solver_that_verifies_serves(joined):
    """The SQP is tried first (the fast one) and its re-plan is the one returned when it verifies."""
    assert joined.replan["solvers"] == ["sqp"] and "SQP" in joined.status


def test_bad_input(original):
    for bad in ("sqp", (), ("sqp", "cplex"), ["sqp"]):
        with pytest.raises(InputError, match="solvers"):
            OnlineOptions(solvers=bad)
    # every option is checked where it is given, named, with what was expected
    for field, bad in (("speed_scale", 0.0), ("speed_scale", "fast"), ("max_rounds", 2.5), ("max_iterations", 0),
                       ("grid_margin", float("nan")), ("time_limit_s", -1.0), ("stop_when_tight", "maybe"),
                       ("iteration_budget", True), ("name", "a\nb"), ("optimality_tolerance", 0.0)):
        with pytest.raises(InputError, match=f"online.{field}"):
            OnlineOptions(**{field: bad})
    assert OnlineOptions(max_rounds="3", stop_when_tight="no").max_rounds == 3  # YAML-style values coerce
    with pytest.raises(InputError, match="t0_s"):
        replan_from_state(original, 2.0)
    with pytest.raises(InputError, match="ball_dx_m"):
        replan_from_state(original, 0.3, (float("nan"), 0.0))
    out = subprocess.run([sys.executable, "-m", "drakevia", "replan", "1-a", "--ball-dx", "0.01"],
                         check=False, capture_output=True, text=True)
    assert out.returncode == 2 and "--at" in out.stderr and "Traceback" not in out.stderr


@pytest.mark.slow
def test_simulated_loop_replans_onto_the_moved_ball(original):
    """1-a, ball +1 cm at 0.3 s, Drake contact simulation: with on-line re-planning from the measured
    state the toe is within 2 mm of the moved contact point at the impact and the ball goes forward;
    without, the toe is where the ball was (about 1 cm off)."""
    from drakevia.sim.online import BallShift
    from drakevia.sim.run import simulate

    shift = BallShift(DX, 0.0, T0)
    with_replan = simulate(original, ball_shift=shift)
    without = simulate(original, ball_shift=BallShift(DX, 0.0, T0, replan=False))
    on, off = with_replan.online, without.online
    assert on is not None and off is not None
    assert on["replans"][0]["replanned"] and on["replans"][0]["success"]
    assert on["impact_position_error_m"] < 2e-3
    assert with_replan.impact["detected"] and with_replan.ball_velocity_after_impact_m_s[0] > 1.0
    assert not with_replan.fell
    assert off["impact_position_error_m"] > 5e-3 > on["impact_position_error_m"]


def test_cli_replan_at_writes_a_plan_that_checks(original, tmp_path):
    """``drakevia replan 1-a --from plan.json --at 0.3 --ball-dx 0.01``, then ``drakevia check`` on it."""
    src = original.save(tmp_path / "1-a.json")
    run = [sys.executable, "-m", "drakevia"]
    out = subprocess.run([*run, "replan", "1-a", "--from", str(src), "--at", str(T0), "--ball-dx", str(DX),
                          "--out", str(tmp_path)], check=False, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    written = tmp_path / "1-a@0.3.json"
    assert isinstance(KickPlan.load(written), JoinedKickPlan)
    check = subprocess.run([*run, "check", str(written), "--step", "0.0005"], check=False, capture_output=True,
                           text=True)
    assert check.returncode == 0 and "join_c2" in check.stdout, check.stdout + check.stderr


def test_schema_2_without_its_pieces_is_refused(original, tmp_path):
    import json

    from drakevia import SchemaError

    data = original.to_dict()
    data["schema_version"] = 2
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(SchemaError, match="t0_s"):
        KickPlan.load(path)
    out = subprocess.run([sys.executable, "-m", "drakevia", "check", str(path)], check=False, capture_output=True,
                         text=True)
    assert out.returncode == 2 and "Traceback" not in out.stderr


def test_new_piece_is_certified_and_the_certificate_is_sound(joined, model):
    """Success needs the proof for all t on [t0, tf]: the joined plan carries it, and each family's
    proven bound is at least the slack sampled densely (0.1 ms) along the new piece."""
    from drakevia.certify import certify_plan

    cert = joined.certificate
    assert cert is not None and cert.proven
    assert any("t0 = 0.3" in note for note in cert.notes)
    spec = joined.kick_spec()
    cons = GridConstraints(model, joined.parameterisation(), spec.limits)
    t = np.linspace(0.0, joined.tf - T0, round((joined.tf - T0) / 1e-4) + 1)
    slack = cons.slack(cons.evaluate(joined.x(), t, gradient=False).values)
    families = np.array(cons.row_family)
    for fam in cert.families:
        if fam.family in set(families):
            assert slack[:, families == fam.family].max() <= fam.bound + 1e-12, fam
    again = certify_plan(joined, model=model)  # recomputed from the plan's own fields
    assert again.proven and {f.family for f in again.families} == {f.family for f in cert.families}


def test_cli_certify_schema_2_proves_both_pieces(joined, tmp_path):
    path = joined.save(tmp_path / "j.json")
    out = subprocess.run([sys.executable, "-m", "drakevia", "certify", str(path)], check=False,
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "executed piece" in out.stdout and "new piece" in out.stdout
    assert out.stdout.count("certified for all t") == 2 and "NOT certified" not in out.stdout


def test_runs_on_the_common_pipeline(original, model, monkeypatch):
    """replan_from_state goes through run_pipeline's stages (prepare -> guess -> program -> loop ->
    finish), with its own prepare stage: the rest of the motion from the state at t0."""
    import drakevia.planning.pipeline as pipeline

    seen = []
    real = pipeline.run_pipeline

    def spy(p):
        seen.append(p)
        return real(p)

    monkeypatch.setattr(pipeline, "run_pipeline", spy)
    result = replan_from_state(original, 0.4, (0.0, 0.0), model=model)
    assert len(seen) == 1 and seen[0].prepare is not pipeline.prepare_problem
    assert not seen[0].raise_on_failure
    assert result.success and isinstance(result, JoinedKickPlan)
    assert pipeline.Pipeline.__dataclass_fields__["prepare"].default is pipeline.prepare_problem


def test_cli_simulate_bad_ball_shift(original, tmp_path):
    """A malformed or too large --ball-shift: one line naming it, exit 2, nothing written."""
    src = original.save(tmp_path / "1-a.json")
    for text, field in (("0.01@0.3", "--ball-shift"), ("0.5,0@0.3", "ball_shift"), ("0.01,0@-1", "t_s")):
        out = subprocess.run([sys.executable, "-m", "drakevia", "simulate", str(src), "--ball-shift", text,
                              "--out", str(tmp_path / "sim")], check=False, capture_output=True, text=True)
        assert out.returncode == 2 and field in out.stderr and "Traceback" not in out.stderr, out.stderr
        assert len(out.stderr.strip().splitlines()) == 1
        assert not (tmp_path / "sim").exists()
