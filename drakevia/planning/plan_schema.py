"""Validation of a whole KickPlan document: a plan is a file a user can edit.

``validate_plan`` checks every field's type, every array's shape against
``joint_names`` and ``t_via``, finiteness, the embedded spec, and that the
stored ``samples`` are the trajectory that ``X`` defines; it returns a coerced
copy or raises ``SchemaError`` naming the field, the value and what was expected.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from drakevia import _coerce as _c
from drakevia.errors import InputError, SchemaError

if TYPE_CHECKING:
    from drakevia.planning.spec import KickSpec

__all__ = ["SAMPLE_COLUMNS", "validate_plan"]

# Columns of each samples array: "n" = one per controlled joint.
SAMPLE_COLUMNS: dict[str, int | str] = {"q_rad": "n", "qd_rad_s": "n", "qdd_rad_s2": "n", "tau_nm": "n",
                                        "zmp_m": 2, "com_m": 3, "toe_position_m": 3, "ground_force_n": 3}
SAMPLE_TOLERANCE = 1e-6  # rad, rad/s, rad/s^2 (relative to 1 + |value|): samples are saved to 1e-10
_E = SchemaError


def _array(name: str, value: Any, shape: tuple[int, ...]) -> np.ndarray:
    """A finite float array of exactly ``shape`` from nested lists."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise _E(name, value, f"an array of numbers of shape {shape}") from None
    if arr.shape != shape:
        raise _E(name, f"shape {arr.shape}", f"shape {shape}")
    bad = np.argwhere(~np.isfinite(arr))
    if len(bad):
        index = "".join(f"[{int(i)}]" for i in bad[0])
        raise _E(f"{name}{index}", float(arr[tuple(bad[0])]), "a finite number")
    return arr


def _fields(name: str, value: Any, required: tuple[str, ...], optional: tuple[str, ...] = ()) -> dict:
    data = _c.mapping(name, value, error=_E)
    missing = [k for k in required if k not in data]
    if missing:
        raise _E(name, f"missing {missing}", f"the fields {', '.join(required)}")
    unknown = sorted(set(data) - set(required) - set(optional))
    if unknown:
        raise _E(f"{name}.{unknown[0]}", data[unknown[0]],
                 f"only the fields{_c.did_you_mean(unknown[0], required + optional)} "
                 f"{', '.join(required + optional)}")
    return dict(data)


def _impact(value: Any) -> dict:
    vec = ("position_m", "velocity_m_s", "target_position_m")
    mat = ("rotation", "target_rotation")
    err = ("position_error_m", "rotation_error_deg", "velocity_error_m_s")
    imp = _fields("impact", value, vec + mat + err, ("fixed_velocity_axes", "target_velocity_m_s"))
    for key in vec + ("target_velocity_m_s",) * ("target_velocity_m_s" in imp):
        imp[key] = _array(f"impact.{key}", imp[key], (3,)).tolist()
    for key in mat:
        imp[key] = _array(f"impact.{key}", imp[key], (3, 3)).tolist()
    for key in err:
        imp[key] = _c.number(f"impact.{key}", imp[key], 0.0, error=_E)
    if "fixed_velocity_axes" in imp:
        axes = imp["fixed_velocity_axes"]
        if not isinstance(axes, list) or len(axes) > 3:
            raise _E("impact.fixed_velocity_axes", axes, "a list of up to 3 axes (0, 1, 2)")
        imp["fixed_velocity_axes"] = [_c.integer(f"impact.fixed_velocity_axes[{i}]", a, 0, 2, error=_E)
                                      for i, a in enumerate(axes)]
    return imp


def _spec(data: dict) -> KickSpec:
    from drakevia.planning.spec import KickSpec

    spec_doc = _c.mapping("spec", data["spec"], error=_E)
    try:
        spec = KickSpec.from_dict({k: v for k, v in spec_doc.items() if k != "robot"})
    except InputError as exc:
        raise _E(f"spec.{exc.field}", exc.value, exc.expected) from None
    if not math.isclose(spec.tf_s, data["tf"], rel_tol=0, abs_tol=1e-12):
        raise _E("tf", data["tf"], f"the spec's tf_s = {spec.tf_s:g} s")
    if len(spec.via_times_s) != len(data["t_via"]) or not np.allclose(spec.via_times_s, data["t_via"],
                                                                      rtol=0, atol=1e-12):
        raise _E("t_via", data["t_via"], f"the spec's via_times_s = {list(spec.via_times_s)}")
    return spec


def _samples(data: dict, spec: KickSpec, n: int) -> dict:
    samples = _fields("samples", data["samples"], ("t_s",) + tuple(SAMPLE_COLUMNS))
    tf = data["tf"]
    k = round(tf / spec.sip.verify_step_s) + 1
    t = _array("samples.t_s", samples["t_s"], (k,))
    if not np.allclose(t, np.linspace(0.0, tf, k), rtol=0, atol=1e-9):
        raise _E("samples.t_s", "times off the grid", f"{k} times evenly spaced over [0, {tf:g}] s")
    arrays = {"t_s": t}
    for key, cols in SAMPLE_COLUMNS.items():
        arrays[key] = _array(f"samples.{key}", samples[key], (k, n if cols == "n" else int(cols)))
    return arrays


def _trajectory_matches(data: dict, arrays: dict) -> None:
    """The stored samples must be the minimum-jerk trajectory that X (and the boundary) defines."""
    from drakevia.trajectory.minjerk import (
        MinJerkBasis,
        ViaPointTrajectory,
        condition_vector,
    )

    try:
        basis = MinJerkBasis(data["tf"], tuple(data["t_via"]))
        traj = ViaPointTrajectory(basis, condition_vector(
            basis, data["start_positions_rad"], data["end_positions_rad"],
            np.array(data["via_positions_rad"]), np.array(data["via_velocities_rad_s"])))
    except (InputError, ValueError) as exc:
        raise _E("t_via", data["t_via"], f"via-point times that define a trajectory ({exc})") from None
    for d, key in enumerate(("q_rad", "qd_rad_s", "qdd_rad_s2")):
        want = traj.value(arrays["t_s"], d)
        err = np.abs(arrays[key] - want) / (1.0 + np.abs(want))
        if err.max() > SAMPLE_TOLERANCE:
            i, j = np.unravel_index(int(np.argmax(err)), err.shape)
            raise _E(f"samples.{key}[{i}][{j}]", float(arrays[key][i, j]),
                     f"{want[i, j]:.9g}, the value of the trajectory that the via-points (X) define "
                     f"(t = {arrays['t_s'][i]:.4f} s, joint {data['joint_names'][j]}): the plan was edited")


def _scalars(data: dict, schema: int) -> None:
    from drakevia.planning.solve_spec import SIP_MODES, SOLVERS

    if isinstance(data["schema_version"], bool) or data["schema_version"] != schema:
        raise _E("schema_version", data["schema_version"], f"{schema} (this drakevia's KickPlan format)")
    data["experiment"] = _c.optional(_c.text, "experiment", data["experiment"], 100, error=_E)
    if not isinstance(data["success"], bool):
        raise _E("success", data["success"], "true or false")
    data["solver"] = _c.choice("solver", data["solver"], SOLVERS, error=_E)
    data["sip_mode"] = _c.choice("sip_mode", data["sip_mode"], SIP_MODES, error=_E)
    for key in ("status", "support_frame", "toe_frame"):
        data[key] = _c.text(key, data[key], 500, error=_E)
    for key in ("urdf", "robot_config"):
        if not isinstance(data[key], str):
            raise _E(key, data[key], "a robot reference (a shipped robot's name or a path)")
    data["solve_time_s"] = _c.number("solve_time_s", data["solve_time_s"], 0.0, error=_E)
    data["cost"] = _c.number("cost", data["cost"], error=_E)
    for key in ("iterations", "grid_points", "sip_rounds", "decision_variables"):
        data[key] = _c.integer(key, data[key], 0, error=_E)
    ev = _c.mapping("evaluations", data["evaluations"], error=_E)
    data["evaluations"] = {k: _c.integer(f"evaluations.{k}", v, 0, error=_E) for k, v in ev.items()}
    for key in ("constraint", "gradient"):
        if key not in data["evaluations"]:
            raise _E("evaluations", ev, f"a count of {key!r} evaluations")
    mv = _c.mapping("max_violation", data["max_violation"], error=_E)
    if not mv:
        raise _E("max_violation", mv, "the largest violation of each constraint family")
    data["max_violation"] = {k: _c.number(f"max_violation.{k}", v, error=_E) for k, v in mv.items()}
    held = _c.mapping("held_joint_positions_rad", data["held_joint_positions_rad"], error=_E)
    data["held_joint_positions_rad"] = {k: _c.number(f"held_joint_positions_rad.{k}", v, error=_E)
                                        for k, v in held.items()}
    if not isinstance(data["notes"], list) or not all(isinstance(x, str) for x in data["notes"]):
        raise _E("notes", data["notes"], "a list of texts")
    if data.get("robot_sha256") is not None and not (
            isinstance(data["robot_sha256"], str) and len(data["robot_sha256"]) == 64):
        raise _E("robot_sha256", data["robot_sha256"], "a SHA-256 hex digest of the robot config")


def _replan(value: Any) -> dict | None:
    if value is None:
        return None
    rp = _fields("replan", value, ("of", "scale", "original_velocity_m_s"),
                 ("free", "from_state", "t0_s", "name", "ball_shift_m", "target_velocity_m_s", "fallback",
                  "blocking", "solvers"))
    rp["of"] = _c.optional(_c.text, "replan.of", rp["of"], 100, error=_E)
    rp["scale"] = _c.number("replan.scale", rp["scale"], 0.0, 2.0, open_lo=True, error=_E)
    rp["original_velocity_m_s"] = _array("replan.original_velocity_m_s", rp["original_velocity_m_s"],
                                         (3,)).tolist()
    if "free" in rp:
        rp["free"] = _c.choice("replan.free", rp["free"], ("all", "velocities"), error=_E)
    # a re-plan from the state at t0 (planning.online) says from when, for which ball, and what blocked
    if "from_state" in rp:
        rp["from_state"] = _c.boolean("replan.from_state", rp["from_state"], error=_E)
    if "t0_s" in rp:
        rp["t0_s"] = _c.number("replan.t0_s", rp["t0_s"], 0.0, 100.0, open_lo=True, error=_E)
    for key in ("name", "fallback"):
        if key in rp:
            rp[key] = _c.optional(_c.text, f"replan.{key}", rp[key], 200, error=_E)
    for key, size in (("ball_shift_m", 2), ("target_velocity_m_s", 3)):
        if key in rp:
            rp[key] = _array(f"replan.{key}", rp[key], (size,)).tolist()
    if "blocking" in rp:
        if not isinstance(rp["blocking"], list) or not all(isinstance(b, str) for b in rp["blocking"]):
            raise _E("replan.blocking", rp["blocking"], "a list of the constraints that blocked, as text")
    if "solvers" in rp:  # a re-plan from a state: the solvers it tried, in turn
        from drakevia.planning.solve_spec import SOLVERS

        if not isinstance(rp["solvers"], list) or not all(s in SOLVERS for s in rp["solvers"]):
            raise _E("replan.solvers", rp["solvers"], f"a list of the solvers tried ({', '.join(SOLVERS)})")
    return rp


def _times(name: str, value: Any, lo: float, hi: float) -> list[float]:
    """Via-point times: 1 to 20 numbers, increasing, inside (lo, hi)."""
    times = list(_c.numbers(name, value, min_length=1, max_length=20, error=_E))
    for i, t in enumerate(times):
        if not lo < t < hi or (i and t <= times[i - 1]):
            raise _E(f"{name}[{i}]", t, f"an increasing time inside ({lo:g}, {hi:g}) s")
    return times


def _pieces(data: dict, n: int) -> None:
    """Schema 2's own fields (a motion re-planned at t0, ``planning.joined``): the switch time, the
    state the new piece starts from, and the executed piece, each checked like the plan's own."""
    missing = [k for k in ("t0_s", "switch_state", "executed") if k not in data]
    if missing or data["replan"] is None:
        raise _E("plan", f"missing fields {missing or ['replan']}", "the fields of a motion re-planned at t0 "
                 "(schema_version 2): t0_s, switch_state, executed and its replan record")
    tf = data["tf"]
    data["t0_s"] = _c.number("t0_s", data["t0_s"], 0.0, tf, open_lo=True, open_hi=True, error=_E)
    t0 = data["t0_s"]
    if data["t_via"][0] <= t0:
        raise _E("t_via[0]", data["t_via"][0], f"a time after t0_s = {t0:g} s (the new piece's via-points)")
    state = _fields("switch_state", data["switch_state"], ("q_rad", "qd_rad_s", "qdd_rad_s2"), ("source",))
    for key in ("q_rad", "qd_rad_s", "qdd_rad_s2"):
        state[key] = _array(f"switch_state.{key}", state[key], (n,)).tolist()
    if "source" in state:
        state["source"] = _c.text("switch_state.source", state["source"], 100, error=_E)
    data["switch_state"] = state
    piece = ("tf", "t_via", "start_positions_rad", "end_positions_rad", "via_positions_rad",
             "via_velocities_rad_s", "impact_index")
    done = _fields("executed", data["executed"], piece, ("dropped_via_points",))
    done["tf"] = _c.number("executed.tf", done["tf"], t0, 100.0, error=_E)
    done["t_via"] = _times("executed.t_via", done["t_via"], 0.0, done["tf"])
    m = len(done["t_via"])
    for key in ("start_positions_rad", "end_positions_rad"):
        done[key] = _array(f"executed.{key}", done[key], (n,)).tolist()
    for key in ("via_positions_rad", "via_velocities_rad_s"):
        done[key] = _array(f"executed.{key}", done[key], (m, n)).tolist()
    done["impact_index"] = _c.integer("executed.impact_index", done["impact_index"], 0, m - 1, error=_E)
    if "dropped_via_points" in done:
        done["dropped_via_points"] = _c.integer("executed.dropped_via_points", done["dropped_via_points"], 0,
                                                m, error=_E)
    data["executed"] = done


def validate_plan(data: dict[str, Any], schema: int = 1) -> dict[str, Any]:
    """A checked, coerced copy of a KickPlan document (see the module docstring).

    ``schema`` 2 (a motion re-planned at t0) has two pieces: its samples are checked
    against the joined trajectory by ``JoinedKickPlan`` itself.
    """
    data = dict(data)
    for key, default in (("replan", None), ("notes", []), ("certificate", None), ("robot_sha256", None)):
        data.setdefault(key, default)  # the KickPlan fields with defaults may be left out
    _scalars(data, schema)
    names = data["joint_names"]
    if (not isinstance(names, list) or not names or len(set(map(str, names))) != len(names)
            or not all(isinstance(j, str) and j for j in names)):
        raise _E("joint_names", names, "a non-empty list of distinct joint names")
    n = len(names)
    data["tf"] = _c.number("tf", data["tf"], 0.0, 100.0, open_lo=True, error=_E)
    data["t_via"] = _times("t_via", data["t_via"], 0.0, data["tf"])
    m = len(data["t_via"])
    for key in ("start_positions_rad", "end_positions_rad"):
        data[key] = _array(key, data[key], (n,)).tolist()
    for key in ("via_positions_rad", "via_velocities_rad_s"):
        data[key] = _array(key, data[key], (m, n)).tolist()
    spec = _spec(data)
    data["impact"] = _impact(data["impact"])
    ball = _fields("ball", data["ball"], ("centre_m", "radius_m"), ("contact_point_m", "contact_normal"))
    data["ball"] = {"centre_m": _array("ball.centre_m", ball["centre_m"], (3,)).tolist(),
                    "radius_m": _c.number("ball.radius_m", ball["radius_m"], 0.0, 2.0, open_lo=True,
                                          error=_E)}
    for key in ("contact_point_m", "contact_normal"):  # issue 15: where and how the foot meets the ball
        if key in ball:
            data["ball"][key] = _array(f"ball.{key}", ball[key], (3,)).tolist()
    limits = _c.mapping("limits", data["limits"], error=_E)
    for key in ("joint_rad", "torque_nm", "zmp_m", "support_sole_m"):
        if not isinstance(limits.get(key), dict):
            raise _E(f"limits.{key}", limits.get(key), "a mapping (as drakevia writes it)")
    for key in ("joint_rad", "torque_nm"):
        if set(limits[key]) != set(names):
            raise _E(f"limits.{key}", sorted(limits[key]), "one [min, max] per joint of joint_names")
        for j in names:
            _array(f"limits.{key}.{j}", limits[key][j], (2,))
    for key in ("x", "y"):
        _array(f"limits.support_sole_m.{key}", limits["support_sole_m"].get(key), (2,))
        _array(f"limits.zmp_m.{key}", limits["zmp_m"].get(key), (2,))
    data["replan"] = _replan(data["replan"])
    arrays = _samples(data, spec, n)
    if schema == 1:
        _trajectory_matches(data, arrays)
    else:
        _pieces(data, n)
    data["samples"] = {k: v.tolist() for k, v in arrays.items()}
    return data
